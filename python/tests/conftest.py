"""Shared parts of the package's tests: the repository, and the `hgmp` command line (the debug
binary that `cargo build` makes) to compare the package with."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def require_all() -> bool:
    return os.environ.get("HGMP_REQUIRE_ALL", "") not in ("", "0")


def unmet(why: str, fix: str) -> None:
    """A prerequisite is missing: fail under HGMP_REQUIRE_ALL (as .ci/run sets), skip otherwise."""
    msg = f"{why}; {fix}"
    if require_all():
        pytest.fail(f"{msg} (HGMP_REQUIRE_ALL is set: every test must run)")
    pytest.skip(msg)


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def hgmp_cli() -> Path:
    """The `hgmp` binary: $HGMP_BIN, or the workspace's debug build."""
    path = Path(os.environ.get("HGMP_BIN", REPO / "target" / "debug" / "hgmp"))
    if not path.is_file():
        unmet(f"no hgmp binary at {path}", "build it with `cargo build -p hgmp` or set HGMP_BIN")
    return path


class Cli:
    def __init__(self, exe: Path, tmp: Path):
        self.exe, self.tmp = exe, tmp

    def run(self, *args: str) -> subprocess.CompletedProcess:
        return subprocess.run([str(self.exe), *args], capture_output=True, text=True, cwd=REPO, timeout=300)

    def report(self, *args: str) -> dict:
        """`hgmp run --transport inproc ARGS --json FILE`, read back."""
        out = self.tmp / f"cli-{len(list(self.tmp.iterdir()))}.json"
        p = self.run("run", "--transport", "inproc", "--quiet", *args, "--json", str(out))
        assert p.returncode == 0, p.stderr
        return json.loads(out.read_text())

    def error(self, *args: str) -> str:
        """The message of a command that fails on bad input (exit code 2), without `error: `."""
        p = self.run(*args)
        assert p.returncode == 2, (p.returncode, p.stderr)
        line = p.stderr.strip()
        assert line.startswith("error: "), line
        return line[len("error: ") :]


@pytest.fixture
def cli(hgmp_cli: Path, tmp_path: Path) -> Cli:
    return Cli(hgmp_cli, tmp_path)

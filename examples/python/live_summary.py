#!/usr/bin/env python3
"""Print tick, gathered and eta_t of a running HGMP mission, from its live feed.

Usage: live_summary.py MISSION [--runtime-dir DIR] [--timeout SECONDS]

Reads the mission's own iceoryx2 config ($HGMP_RUNTIME_DIR/MISSION/config/iceoryx2.toml,
default /tmp/hgmp/MISSION/config/iceoryx2.toml), lists the mission's services, subscribes to
`hgmp/MISSION/live/summary` (docs/live.md describes the message) and prints one line per tick
until the mission's last tick:

    tick 17/1000 gathered 0 eta_t 0.000000 alive 6/6 board 1

Needs the iceoryx2 Python bindings of the version HGMP uses: `pip install iceoryx2==0.10.0`.
Exit codes: 0 the mission ended, 1 it went away before its end or never started in time,
2 bad arguments.
"""

import argparse
import ctypes
import os
import sys
import time

import iceoryx2 as iox2

# The layout version this script reads (`LiveSummary::version`, crates/hgmp-shm/src/live.rs).
SUMMARY_VERSION = 1


class LiveSummary(ctypes.Structure):
    """`hgmp_shm::LiveSummary`: 48 bytes, alignment 8 (docs/live.md)."""

    _fields_ = [
        ("version", ctypes.c_uint32),
        ("tick", ctypes.c_uint32),
        ("iterations", ctypes.c_uint32),
        ("gathered", ctypes.c_uint32),
        ("agents", ctypes.c_uint32),
        ("agents_alive", ctypes.c_uint32),
        ("finished", ctypes.c_uint32),
        ("board", ctypes.c_uint32),
        ("eta_t", ctypes.c_double),
        ("sent_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """The Rust type's `#[type_name]`: iceoryx2 refuses a service of another type."""
        return "hgmp::LiveSummary"


assert ctypes.sizeof(LiveSummary) == 48 and ctypes.alignment(LiveSummary) == 8


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mission")
    ap.add_argument(
        "--runtime-dir",
        default=os.environ.get("HGMP_RUNTIME_DIR", "/tmp/hgmp"),
        help="HGMP's runtime directory (default $HGMP_RUNTIME_DIR or /tmp/hgmp)",
    )
    ap.add_argument("--timeout", type=float, default=20.0,
                    help="seconds to wait for the mission to start (default 20)")
    args = ap.parse_args()

    config_file = os.path.join(args.runtime_dir, args.mission, "config", "iceoryx2.toml")
    service_name = f"hgmp/{args.mission}/live/summary"
    deadline = time.monotonic() + args.timeout
    # The world writes the mission's config when it starts, and creates the live services at
    # its first tick: wait for both.
    while True:
        if os.path.isfile(config_file):
            config = iox2.config.from_file(iox2.FilePath.new(config_file))
            services = [s.name().to_string()
                        for s in iox2.Service.list(config, iox2.ServiceType.Ipc)]
            if service_name in services:
                break
        if time.monotonic() > deadline:
            print(f"error: mission {args.mission}: no {service_name} within {args.timeout} s "
                  f"(is it running, with this runtime directory, {args.runtime_dir}?)",
                  file=sys.stderr)
            return 1
        time.sleep(0.05)
    print(f"mission {args.mission}: {len(services)} services: "
          + ", ".join(sorted(services)), flush=True)

    node = (iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(f"py-watch-{os.getpid()}"))
            .config(config)
            .create(iox2.ServiceType.Ipc))
    service = (node.service_builder(iox2.ServiceName.new(service_name))
               .publish_subscribe(LiveSummary)
               .open())
    subscriber = service.subscriber_builder().create()

    last = None
    while True:
        sample = subscriber.receive()
        while sample is not None:
            s = sample.payload().contents
            if s.version != SUMMARY_VERSION:
                print(f"error: live summary version {s.version}, this script reads "
                      f"{SUMMARY_VERSION}", file=sys.stderr)
                return 1
            if s.tick != last:
                last = s.tick
                print(f"tick {s.tick}/{s.iterations} gathered {s.gathered} "
                      f"eta_t {s.eta_t:.6f} alive {s.agents_alive}/{s.agents} "
                      f"board {s.board}", flush=True)
            if s.finished:
                return 0
            sample = subscriber.receive()
        if not iox2.Service.does_exist(iox2.ServiceName.new(service_name), config,
                                       iox2.MessagingPattern.PublishSubscribe,
                                       iox2.ServiceType.Ipc):
            print(f"error: mission {args.mission} ended before its last tick "
                  f"(last tick seen: {last})", file=sys.stderr)
            return 1
        node.wait(iox2.Duration.from_millis(10))


if __name__ == "__main__":
    sys.exit(main())

"""HGMP from Python: the hunter-and-gatherer multi-robot task allocation scheme (Dadvar et al.,
Complexity 2020) on its Rust engine.

- ``hgmp.run(config=..., seed=..., set={...})``: one mission in this process, its report as
  ``hgmp run --json`` writes it (dicts, lists, numbers), the GIL released while it runs.
- ``hgmp.sweep(...)``: many missions on all cores (or on any ``concurrent.futures.Executor``),
  one row per mission (a pandas DataFrame when pandas is installed).
- ``hgmp.Recording(path)``: the ticks of a recording (``hgmp run --record FILE.hgr``) as NumPy
  arrays.
- ``hgmp.env.parallel_env(...)``: a PettingZoo ParallelEnv in which some agents' moves are a
  policy's (needs gymnasium and pettingzoo).

Bad input raises ``ValueError`` with the message ``hgmp`` prints for it.
"""

from hgmp._hgmp import VERSION as __version__
from hgmp.missions import overrides, run, sweep
from hgmp.recording import Recording

__all__ = ["Recording", "__version__", "overrides", "run", "sweep"]

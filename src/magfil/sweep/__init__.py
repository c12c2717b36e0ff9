"""Parameter sweeps: a TOML or Python grid, run in parallel, resumable, gathered to NetCDF.

* :mod:`~magfil.sweep.config` - what to compute (:class:`SweepConfig`, :func:`load_config`);
* :mod:`~magfil.sweep.store` - where results live (one atomic JSON file per point, the
  gathered :class:`xarray.Dataset`, :func:`open_results`);
* :mod:`~magfil.sweep.runner` - how it is computed (:func:`run_sweep`, :func:`sweep`, and the
  pluggable backends).

See ``docs/sweeps.md``.
"""

from .config import SweepConfig, load_config
from .runner import Backend, ExecutorBackend, SerialBackend, SweepError, run_sweep, sweep
from .store import PointRecord, PointStore, StoreError, gather, open_results

__all__ = [
    "Backend",
    "ExecutorBackend",
    "PointRecord",
    "PointStore",
    "SerialBackend",
    "StoreError",
    "SweepConfig",
    "SweepError",
    "gather",
    "load_config",
    "open_results",
    "run_sweep",
    "sweep",
]

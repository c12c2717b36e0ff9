"""magfil: elastic filaments driven by magnetic torques in viscous fluid.

The public API, re-exported here::

    from magfil import FilamentParams, simulate
    result = simulate(FilamentParams(sperm_number=2.5, m0_fraction=0.05, polarity="opposite"))
    result.displacement_per_cycle()

See ``docs/`` for the model (seed: Gürbüz, Qin, Abbott & Pak, Soft Matter 19, 7100, 2023).
"""

from ._kernel_cache import ensure_consistent as _ensure_consistent

_ensure_consistent()  # before any kernel loads: a cache older than a kernel source is removed

from ._version import __version__  # noqa: E402
from .errors import MagfilError, SolverError  # noqa: E402
from .model import FilamentModel  # noqa: E402
from .observables import classify_mode  # noqa: E402
from .params import FieldSpec, FilamentParams, SolverOptions  # noqa: E402
from .simulation import PERIOD, SimulationResult, simulate  # noqa: E402

__all__ = [
    "PERIOD",
    "FieldSpec",
    "FilamentModel",
    "FilamentParams",
    "MagfilError",
    "SimulationResult",
    "SolverError",
    "SolverOptions",
    "__version__",
    "classify_mode",
    "simulate",
]

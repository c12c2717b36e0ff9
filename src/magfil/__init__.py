"""magfil: elastic filaments driven by magnetic torques in viscous fluid.

The public API, re-exported here::

    from magfil import FilamentParams, simulate
    result = simulate(FilamentParams(sperm_number=2.5, m0_fraction=0.05, polarity="opposite"))
    result.displacement_per_cycle()

See ``docs/`` for the model (seed: Gürbüz, Qin, Abbott & Pak, Soft Matter 19, 7100, 2023).
"""

from ._version import __version__
from .errors import MagfilError, SolverError
from .model import FilamentModel
from .observables import classify_mode
from .params import FieldSpec, FilamentParams, SolverOptions
from .simulation import PERIOD, SimulationResult, simulate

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

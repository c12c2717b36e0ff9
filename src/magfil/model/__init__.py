"""Physics of the multi-link filament: pure functions and small pieces, no solver."""

from .actuation import (
    EndMagnets,
    FreeEnd,
    HeavingEnd,
    LinkMoment,
    LinkMoments,
    MagnetisedSegment,
    PinnedEnd,
    PointMoments,
)
from .clamp import ClampedEnd
from .drag import ResistiveForceTheory
from .fields import PAPER_FIELD, NoField, OscillatingField, make_field, register_field
from .filament import FilamentModel
from .geometry import nodes, pack, point_at, state_size, straight, unpack
from .heads import HeadedDrag, SphereHead
from .protocols import (
    ChoosesNewtonMatrix,
    ClampedEndCondition,
    EndCondition,
    Field,
    Hydrodynamics,
    LoadSource,
)

__all__ = [
    "PAPER_FIELD",
    "ClampedEnd",
    "ClampedEndCondition",
    "EndCondition",
    "EndMagnets",
    "Field",
    "FilamentModel",
    "FreeEnd",
    "HeadedDrag",
    "HeavingEnd",
    "ChoosesNewtonMatrix",
    "Hydrodynamics",
    "LinkMoment",
    "LinkMoments",
    "LoadSource",
    "MagnetisedSegment",
    "NoField",
    "OscillatingField",
    "PinnedEnd",
    "PointMoments",
    "ResistiveForceTheory",
    "SphereHead",
    "make_field",
    "nodes",
    "pack",
    "point_at",
    "register_field",
    "state_size",
    "straight",
    "unpack",
]

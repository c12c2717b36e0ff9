"""Physics of the multi-link filament: pure functions and small pieces, no solver."""

from .actuation import EndMagnets, FreeEnd, HeavingEnd
from .drag import ResistiveForceTheory
from .fields import NoField, OscillatingField
from .filament import FilamentModel
from .geometry import nodes, pack, point_at, state_size, straight, unpack

__all__ = [
    "EndMagnets",
    "FilamentModel",
    "FreeEnd",
    "HeavingEnd",
    "NoField",
    "OscillatingField",
    "ResistiveForceTheory",
    "nodes",
    "pack",
    "point_at",
    "state_size",
    "straight",
    "unpack",
]

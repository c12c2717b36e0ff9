"""Exceptions a user can act on."""


class MagfilError(Exception):
    """Base class of magfil's own errors."""


class SolverError(MagfilError, RuntimeError):
    """The time integrator could not reach the requested end time."""

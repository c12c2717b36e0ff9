"""Exceptions a user can act on."""


class MagfilError(Exception):
    """Base class of magfil's own errors."""


class ComputationError(MagfilError, RuntimeError):
    """A computation failed for a reason other than bad input (CLI exit code 1)."""


class SolverError(ComputationError):
    """The time integrator could not reach the requested end time."""

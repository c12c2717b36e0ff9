"""Subcommands of ``magfil`` that live in their own module.

Each module here defines ``register(subparsers)``; :mod:`magfil.cli` finds and calls them
all, so a new command is one new file. Handlers return an exit code, raise
:class:`~magfil.errors.InputError` for bad input (exit 2) and
:class:`~magfil.errors.ComputationError` when a computation fails (exit 1).
"""

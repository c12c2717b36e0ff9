"""Design in physical units: a filament, its magnets and field -> Sp, Mn, M0, gamma -> speed.

* :mod:`~magfil.design.physics` - the groups of seed §2.3 from SI floats (pure functions);
* :mod:`~magfil.design.units` - text with units (pint) -> SI floats, one-line errors;
* :mod:`~magfil.design.spec` - :class:`Design`, built from flags or TOML by
  :func:`design_from_inputs`;
* :mod:`~magfil.design.study` - the frequency sweep through the sweep engine, its summary
  (fastest, reversal frequencies) and the reverse question (:func:`solve`).

See ``docs/design.md``.
"""

from .spec import Design, design_from_inputs, frequency_path, load_inputs
from .study import RunSettings, Solution, frequency_sweep, solve, summarize

__all__ = [
    "Design",
    "RunSettings",
    "Solution",
    "design_from_inputs",
    "frequency_path",
    "frequency_sweep",
    "load_inputs",
    "solve",
    "summarize",
]

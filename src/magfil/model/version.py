"""The version of the physics: what a stored result was computed with.

``MODEL_VERSION`` names the production model's equations and defaults (the seed's filament,
its field, its end magnets, its drag law, the ``D`` protocol). It is not the package
version: a release that only adds a plot keeps it, and a change that moves a computed ``D``
must bump it, so that stored sweep records made before are recognised as stale and
recomputed (``magfil.sweep``).

It cannot be forgotten: ``tests/test_pinned.py`` checks the production path at the points
of ``tests/data/pinned_production.json`` against the ``D`` recorded there for this
``MODEL_VERSION``; a change that moves them fails until the version is bumped and the file
is regenerated (``python docs/scripts/pinned_production.py``), which refuses to overwrite
the values of an unchanged version.
"""

MODEL_VERSION = "1"

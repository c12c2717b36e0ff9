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

# History: "1" - D by 32-node quadrature (never on main; records of it exist in caches);
# "2" - D by 64-node Gauss-Legendre quadrature checked by a 48-node rule.
MODEL_VERSION = "2"

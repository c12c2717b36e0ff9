"""How far c2 and a of one N = 100 pitchfork reproduce (docs/bifurcations.md, *How far c2 reproduces*).

Opposite polarity, M0 = 0.1, N = 100: the pitchfork located once, then its criticality from
that gait twice (the computation is deterministic), at half and twice the default spacing,
and from the same gait solved again from itself + 1e-7. Prints one line each (c2, fit error,
a, scale, Sp* from the pair, seconds so far); ~2 minutes.

Run: ``python docs/scripts/criticality_noise.py > docs/scripts/output/criticality_noise.txt``
"""

import time

import numpy as np

from magfil.orbit.modemap import (
    pitchfork_criticality,
    symmetric_gait,
    symmetric_test,
    trace_zero,
)
from magfil.params import FilamentParams

base = FilamentParams(sperm_number=1.89, m0_fraction=0.1, polarity="opposite", n_links=100)
ev = symmetric_test("pitchfork", base)
t = time.time()
curve = trace_zero(ev, [0.1], (1.8828, 1.9028), scan_step=0.0025)
gait = curve.states[0]
print("located", curve.p[0], time.time() - t, flush=True)


def show(*label, crit) -> None:
    """One line: the label, c2, its fit error, a, scale, Sp* from the pair, seconds so far."""
    c = crit
    print(
        *label,
        c.coefficient,
        c.error,
        c.amplitude_coefficient,
        c.scale,
        c.parameter,
        time.time() - t,
        flush=True,
    )


for label in ("same gait", "same gait again"):  # deterministic: the same numbers twice
    show(label, crit=pitchfork_criticality(gait))
for sp in (0.000625, 0.0025):
    show("spacing", sp, crit=pitchfork_criticality(gait, spacing=sp))
# the gait re-solved from its own state (a second Newton solve at the same Sp)
g2 = symmetric_gait(gait.params, guess=gait.theta + 1e-7)
print("resolved diff", np.max(np.abs(g2.theta - gait.theta)), flush=True)
show("resolved", crit=pitchfork_criticality(g2))

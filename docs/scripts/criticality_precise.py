"""Is the N = 100 spread of c2 the samples' tolerances? (docs/bifurcations.md, *How far c2
reproduces*).

Opposite polarity, M0 = 0.1, N = 100: the pitchfork located three ways (the windows of the
page's table of runs), and from the first the gait solved again from itself + 1e-7; c2 of
each at the default tolerances (samples corrected to 1e-12 at rtol = 1e-13) and with
``precise=True`` (1e-13 at rtol = 3e-14); then, precise, from the first two located gaits
solved again at the pair's own Sp* (the first's 1.5e-6 off it). Then ``precise=True`` at
N = 10 (M0 = 0.05) and
N = 40 (M0 = 0.05, Mn = 2.9, half the spacing), where the default's numbers are known.
Prints one line each (c2, fit error, a, seconds of that classification); ~7 minutes.

Run: ``python docs/scripts/criticality_precise.py > docs/scripts/output/criticality_precise.txt``
"""

import time

import numpy as np

from magfil.orbit.modemap import pitchfork_criticality, symmetric_gait, symmetric_test, trace_zero
from magfil.params import FilamentParams


def located(n, m0, mn, sp, window, step):
    base = FilamentParams(sperm_number=sp, m0_fraction=m0, mason_number=mn, polarity="opposite", n_links=n)
    curve = trace_zero(symmetric_test("pitchfork", base, q_name="mason_number"), [mn], window, scan_step=step)
    return curve.p[0], curve.states[0]


def show(label, gait, precise, spacing=None):
    t = time.time()
    c = pitchfork_criticality(gait, spacing=spacing, precise=precise)
    print(
        f"{label} {'precise' if precise else 'default'}: c2 {c.coefficient:+.7e} (fit error {c.error:.1e}), "
        f"a {c.amplitude_coefficient:+.6e}, Sp* {c.parameter:.10f} ({time.time() - t:.0f} s)",
        flush=True,
    )
    return c


found = {False: [], True: []}
gaits = []
for label, window, step in (
    ("window 1.8828:1.9028", (1.8828, 1.9028), 0.0025),
    ("window 1.875:1.915", (1.875, 1.915), 0.005),
    ("window 1.88284681:1.90284681", (1.88284681, 1.90284681), 0.0025),
):
    sp, gait = located(100, 0.1, 1.0, 1.89, window, step)
    print(f"N = 100, M0 = 0.1, {label}: pitchfork at Sp = {sp:.8f}", flush=True)
    gaits.append((label, gait))
again = symmetric_gait(gaits[0][1].params, guess=gaits[0][1].theta + 1e-7)
gaits.append(("solved again", again))
for label, gait in gaits:
    for precise in (False, True):
        found[precise].append(show(f"  {label}", gait, precise))
for k in range(2):  # the first two located gaits, solved again at the pair's Sp*
    label, gait = gaits[k]
    at_star = symmetric_gait(gait.params.replace(sperm_number=found[True][k].parameter), guess=gait.theta)
    found[True].append(show(f"  {label}, solved again at the pair's Sp*", at_star, True))
for precise in (False, True):
    for name, values in (
        ("c2", [c.coefficient for c in found[precise]]),
        ("a", [c.amplitude_coefficient for c in found[precise]]),
    ):
        v = np.array(values)
        print(
            f"{'precise' if precise else 'default'} ({v.size}): {name} from {v.min():+.7e} to {v.max():+.7e}, "
            f"spread {np.ptp(v) / abs(v.mean()):.1e} relative",
            flush=True,
        )
_, gait = located(10, 0.05, 1.0, 2.4, (2.40, 2.42), 0.01)
print("N = 10, M0 = 0.05, Mn = 1:", flush=True)
show("  ", gait, True)
_, gait = located(40, 0.05, 2.9, 1.72, (1.70, 1.74), 0.005)
print("N = 40, M0 = 0.05, Mn = 2.9, spacing 0.000625:", flush=True)
show("  ", gait, True, spacing=0.000625)

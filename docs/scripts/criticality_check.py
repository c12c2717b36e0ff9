"""``check=True`` on the pitchforks whose c2 was in doubt (docs/bifurcations.md, *Checking the
spacing*): one truncation-limited, one noise-limited, one clean.

* N = 40, M0 = 0.05, Mn = 2.9 (near the degenerate pitchfork in Mn): the default spacing is
  truncation-limited there (``criticality_spacing.py``: c2 = +5.17e-3 +- 2.3e-3 at 0.00125,
  +7.096e-3 +- 7.3e-5 at 0.000625);
* N = 100, M0 = 0.1, Mn = 1: noise-limited (``criticality_noise.py``: five runs spread by
  1.3e-3 relative, 2.1e-5, against a fit error of 7e-6), from the gait located once and from
  it solved again;
* N = 10, M0 = 0.05, Mn = 1 (Sp* = 2.4083): c2 reproduces to ~1.4e-5 (four locations).

Prints, per case, c2 and its error unchecked and checked (the spacing taken, the other fit's
c2 and fit error), seconds so far; ~3 minutes.

Run: ``python docs/scripts/criticality_check.py > docs/scripts/output/criticality_check.txt``
"""

import time

from magfil.orbit.modemap import pitchfork_criticality, symmetric_gait, symmetric_test, trace_zero
from magfil.params import FilamentParams

t = time.time()


def located(n, m0, mn, sp, window, step):
    base = FilamentParams(sperm_number=sp, m0_fraction=m0, mason_number=mn, polarity="opposite", n_links=n)
    curve = trace_zero(symmetric_test("pitchfork", base, q_name="mason_number"), [mn], window, scan_step=step)
    print(
        f"N = {n}, M0 = {m0}, Mn = {mn}: pitchfork at Sp = {curve.p[0]:.8f} ({time.time() - t:.0f} s)",
        flush=True,
    )
    return curve.states[0]


def report(label, gait) -> None:
    plain = pitchfork_criticality(gait)
    print(
        f"  {label} unchecked: c2 {plain.coefficient:+.5e} (fit error {plain.error:.1e}) ({time.time() - t:.0f} s)"
    )
    c = pitchfork_criticality(gait, check=True)
    print(
        f"  {label} checked: c2 {c.coefficient:+.5e} (error {c.error:.1e}) at spacing {c.spacing:g} "
        f"(fit error {c.fit_error:.1e}); at {c.other.spacing:g} c2 {c.other.coefficient:+.5e} (fit error "
        f"{c.other.fit_error:.1e}) ({time.time() - t:.0f} s)",
        flush=True,
    )


report("", located(40, 0.05, 2.9, 1.72, (1.70, 1.74), 0.005))
gait = located(100, 0.1, 1.0, 1.89, (1.8828, 1.9028), 0.0025)
report("", gait)
report("solved again:", symmetric_gait(gait.params, guess=gait.theta + 1e-7))
report("", located(10, 0.05, 1.0, 2.4, (2.40, 2.42), 0.01))

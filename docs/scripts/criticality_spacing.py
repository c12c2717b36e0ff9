"""Is c2 near the degenerate pitchfork in Mn truncation-limited? (docs/bifurcations.md,
*The degenerate pitchfork in the Mason number*).

N = 40, M0 = 0.05, opposite polarity: the pitchfork of the symmetric gait located at Mn = 2.9
and at 2.86, and c2 measured from its asymmetric pair at several spacings of the samples.
Prints one line per spacing (spacing, c2, fit error, c4, a, Sp* from the pair, seconds);
under a minute.

Run: ``python docs/scripts/criticality_spacing.py > docs/scripts/output/criticality_spacing.txt``
"""

import time

from magfil.orbit.modemap import pitchfork_criticality, symmetric_test, trace_zero
from magfil.params import FilamentParams

t = time.time()
for mn, window, spacings in (
    (2.9, (1.70, 1.74), (0.000625, 0.00125, 0.0025, 0.005)),
    (2.86, (1.72, 1.74), (0.0003125, 0.000625)),
):
    base = FilamentParams(
        sperm_number=1.72, m0_fraction=0.05, mason_number=mn, polarity="opposite", n_links=40
    )
    located = trace_zero(
        symmetric_test("pitchfork", base, q_name="mason_number"), [mn], window, scan_step=0.005
    )
    gait = located.states[0]
    print(f"Mn = {mn}: pitchfork located at Sp = {located.p[0]:.8f} ({time.time() - t:.0f} s)", flush=True)
    for spacing in spacings:
        c = pitchfork_criticality(gait, spacing=spacing)
        print(
            f"  spacing {spacing:g}: c2 {c.coefficient:+.4e} (fit error {c.error:.1e}), c4 {c.quartic:+.4g}, "
            f"a {c.amplitude_coefficient:+.4e}, Sp* {c.parameter:.8f} ({time.time() - t:.0f} s)",
            flush=True,
        )

"""One filament, opposite polarity, in the backward mode of seed Fig. 4(b).

Solves the multi-link filament of seed §2 (N = 100, Sp = 2.3, M0 = 0.05, opposite
polarity) for 25 field periods, prints D after 24 periods, its mode, the per-cycle
displacements of the last five cycles, and saves the run to NetCDF.

Runs in about a second: ``python examples/single_run.py [out.nc]``.
"""

import sys

from magfil import FilamentParams, classify_mode, simulate

params = FilamentParams(sperm_number=2.3, m0_fraction=0.05, polarity="opposite")
result = simulate(params)
print(f"D = {result.displacement_per_cycle():+.5f} per cycle, mode: {classify_mode(result)}")
print("last five cycles:", " ".join(f"{d:+.5f}" for d in result.cycle_displacements()[-5:]))
print(f"{result.nfev} right-hand sides, {result.wall_seconds:.2f} s")
if len(sys.argv) > 1:
    print("saved", result.save(sys.argv[1]))

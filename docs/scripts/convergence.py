"""Convergence of D with the solver tolerance and with the number of links.

Run: ``python docs/scripts/convergence.py > /tmp/conv.md`` (about 2 minutes on 2 cores).
Prints the Markdown tables of ``docs/convergence.md``.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np

from magfil import FilamentParams, SolverOptions, simulate

POINTS = [
    dict(sperm_number=2.5, m0_fraction=0.0, polarity="same"),
    dict(sperm_number=2.0, m0_fraction=0.3, polarity="same"),
    dict(sperm_number=1.8, m0_fraction=0.1, polarity="opposite"),
    dict(sperm_number=2.3, m0_fraction=0.05, polarity="opposite"),
]
TOLS = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9]
REFERENCE_TOL = 1e-10
LINKS = [25, 50, 100, 200]


def D(point: dict, n: int, tol: float) -> tuple[float, float]:
    """(velocity estimator, positions estimator) of D at the default 50 samples per period."""
    r = simulate(FilamentParams(n_links=n, **point), options=SolverOptions(rtol=tol, atol=tol))
    return r.displacement_per_cycle(), r.displacement_per_cycle(estimator="positions")


def label(point: dict) -> str:
    return f"Sp={point['sperm_number']}, M0={point['m0_fraction']}, {point['polarity']}"


def main() -> None:
    jobs = [(i, 100, tol) for i in range(len(POINTS)) for tol in [*TOLS, REFERENCE_TOL]]
    jobs += [(i, n, 1e-9) for i in range(len(POINTS)) for n in LINKS]
    with ProcessPoolExecutor() as pool:
        results = pool.map(
            D, [POINTS[i] for i, _, _ in jobs], [n for _, n, _ in jobs], [t for _, _, t in jobs]
        )
        values = {
            (POINTS[i]["sperm_number"], POINTS[i]["polarity"], POINTS[i]["m0_fraction"], n, t): d
            for (i, n, t), d in zip(jobs, results, strict=True)
        }

    def key(pt, n, t):
        return (pt["sperm_number"], pt["polarity"], pt["m0_fraction"], n, t)

    for e, name in enumerate(["velocity (default)", "positions"]):
        print(f"## D against tolerance, {name} estimator (N = 100, rtol = atol)\n")
        print("Difference from the rtol = 1e-10 value of the same estimator.\n")
        print("| point | " + " | ".join(f"{t:g}" for t in TOLS) + " | D (1e-10) |")
        print("|---|" + "---|" * (len(TOLS) + 1))
        for pt in POINTS:
            ref = values[key(pt, 100, REFERENCE_TOL)][e]
            cells = [f"{values[key(pt, 100, t)][e] - ref:+.1e}" for t in TOLS]
            print(f"| {label(pt)} | " + " | ".join(cells) + f" | {ref:.7f} |")
        print()

    print("## D against N (velocity estimator, rtol = atol = 1e-9)\n")
    print(
        "| point | "
        + " | ".join(f"N={n}" for n in LINKS)
        + " | order (25-50-100) | order (50-100-200) | Richardson (100, 200) |"
    )
    print("|---|" + "---|" * (len(LINKS) + 3))
    for pt in POINTS:
        d = [values[key(pt, n, 1e-9)][0] for n in LINKS]
        p1 = np.log2(abs(d[0] - d[1]) / abs(d[1] - d[2]))
        p2 = np.log2(abs(d[1] - d[2]) / abs(d[2] - d[3]))
        rich = 2 * d[3] - d[2]  # first-order Richardson extrapolation to N -> infinity
        print(
            f"| {label(pt)} | " + " | ".join(f"{x:.6f}" for x in d) + f" | {p1:.2f} | {p2:.2f} | {rich:.6f} |"
        )


if __name__ == "__main__":
    main()

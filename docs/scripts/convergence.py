"""Write ``docs/convergence.md``: D against solver tolerance, output sampling and N.

Run: ``python docs/scripts/convergence.py`` (about 3 minutes on 2 cores). Every number on
the page, and every statement that compares numbers, is computed here.
"""

from __future__ import annotations

import platform
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from magfil import FilamentParams, SolverOptions, simulate
from magfil.simulation import D_CHECK_NODES, D_QUADRATURE_NODES, QUADRATURE_CHECK, QUADRATURE_FLOOR
from magfil.theory import continuum_thrust
from magfil.thrust import heaving_thrust

OUT = Path(__file__).resolve().parents[1] / "convergence.md"
POINTS = [
    dict(sperm_number=2.5, m0_fraction=0.0, polarity="same"),
    dict(sperm_number=2.0, m0_fraction=0.3, polarity="same"),
    dict(sperm_number=1.8, m0_fraction=0.1, polarity="opposite"),
    dict(sperm_number=2.3, m0_fraction=0.05, polarity="opposite"),
]
TOLS = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9]
REFERENCE_TOL = 1e-10
DEFAULT_TOL = SolverOptions().rtol
SAMPLINGS = [5, 20, 50]
LINKS = [25, 50, 100, 200]
HEAVED_LINKS = [4, 8, 16]
ESTIMATORS = ("quadrature", "velocity", "positions")


def run(point: dict, n: int, tol: float, samples: int) -> dict[str, float]:
    r = simulate(
        FilamentParams(n_links=n, **point),
        samples_per_period=samples,
        options=SolverOptions(rtol=tol, atol=tol),
    )
    return {e: r.displacement_per_cycle(estimator=e) for e in ESTIMATORS} | {"nfev": r.nfev}


def label(point: dict) -> str:
    return f"Sp={point['sperm_number']}, M0={point['m0_fraction']}, {point['polarity']}"


def main() -> None:
    jobs = [(i, 100, t, 50) for i in range(len(POINTS)) for t in [*TOLS, REFERENCE_TOL]]
    jobs += [(i, 100, DEFAULT_TOL, s) for i in range(len(POINTS)) for s in SAMPLINGS if s != 50]
    jobs += [(i, n, 1e-9, 50) for i in range(len(POINTS)) for n in LINKS if n != 100]
    with ProcessPoolExecutor() as pool:
        out = list(pool.map(run, *zip(*[(POINTS[i], n, t, s) for i, n, t, s in jobs], strict=True)))
        heaved = list(pool.map(heaving_thrust, [3.0] * 3, [1e-3] * 3, HEAVED_LINKS))
    got = {job: r for job, r in zip(jobs, out, strict=True)}

    def D(i, n=100, tol=DEFAULT_TOL, samples=50, est="quadrature"):
        if n != 100 and (i, n, tol, samples) not in got:
            tol = 1e-9
        return got[(i, n, tol, samples)][est]

    lines = [
        "# Convergence of the displacement per cycle",
        "",
        "Everything on this page was written by `python docs/scripts/convergence.py` "
        f"(machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}). "
        "Points: the single-magnet optimum, a same-polarity two-magnet point and two "
        "opposite-polarity points in the backward mode, where `D` is most sensitive.",
        "",
        "## Three estimators of D",
        "",
        "`D = x_mid(25T) − x_mid(24T)` (seed §3.1) can be read off a run in three ways that are "
        "equal in exact arithmetic:",
        "",
        "* **quadrature** (magfil's default) — the midpoint's x-velocity, from the balance "
        f"equations, integrated over the cycle by {D_QUADRATURE_NODES}-node Gauss–Legendre quadrature at "
        "instants the solver is sampled at besides the output. It does not depend on "
        f"`samples_per_period`. A {D_CHECK_NODES}-node rule checks it: in a cycle where the two differ by "
        f"more than {QUADRATURE_CHECK:g} × rtol + {QUADRATURE_FLOOR:g} (a field with high harmonics, such as a square wave, "
        "which no fixed rule resolves) that cycle's D is taken from the positions instead, which "
        "cannot alias;",
        "* **velocity** — the same velocity at the output samples, trapezoidal rule;",
        "* **positions** — the difference of the two sampled midpoint positions.",
        "",
        "Translation is a neutral direction of the dynamics: every step's local error in the "
        "position is kept for ever, so the positions estimator carries the error of the whole "
        "cycle's steps. The shape is attracted to the periodic orbit, so the velocity's error "
        "stays at the tolerance level.",
        "",
    ]
    for est in ESTIMATORS:
        lines += [
            f"## D against tolerance, {est} estimator (N = 100, 50 samples per period, rtol = atol)",
            "",
            "Difference from the rtol = 1e-10 value of the same estimator.",
            "",
            "| point | " + " | ".join(f"{t:g}" for t in TOLS) + " | D (1e-10) |",
            "|---|" + "---|" * (len(TOLS) + 1),
        ]
        for i, pt in enumerate(POINTS):
            ref = D(i, tol=REFERENCE_TOL, est=est)
            cells = [f"{D(i, tol=t, est=est) - ref:+.1e}" for t in TOLS]
            lines.append(f"| {label(pt)} | " + " | ".join(cells) + f" | {ref:.7f} |")
        lines.append("")
    err_default = {
        est: max(abs(D(i, est=est) - D(i, tol=REFERENCE_TOL, est=est)) for i in range(len(POINTS)))
        for est in ESTIMATORS
    }

    lines += [
        f"## D against output sampling (N = 100, rtol = atol = {DEFAULT_TOL:g})",
        "",
        "| point | " + " | ".join(f"{s} / period" for s in SAMPLINGS) + " | largest difference |",
        "|---|" + "---|" * (len(SAMPLINGS) + 1),
    ]
    spread = 0.0
    for i, pt in enumerate(POINTS):
        ds = [D(i, samples=s) for s in SAMPLINGS]
        spread = max(spread, max(ds) - min(ds))
        lines.append(
            f"| {label(pt)} | " + " | ".join(f"{d:.10f}" for d in ds) + f" | {max(ds) - min(ds):.1e} |"
        )
    lines += [
        "",
        "For contrast, the trapezoidal **velocity** estimator at the same runs "
        "(it does depend on the sampling):",
        "",
        "| point | " + " | ".join(f"{s} / period" for s in SAMPLINGS) + " |",
        "|---|" + "---|" * len(SAMPLINGS),
    ]
    for i, pt in enumerate(POINTS):
        ref = D(i, tol=REFERENCE_TOL)
        lines.append(
            f"| {label(pt)} | "
            + " | ".join(f"{D(i, samples=s, est='velocity') - ref:+.1e}" for s in SAMPLINGS)
            + " |"
        )
    lines += [
        "",
        "(difference from the quadrature value at rtol = 1e-10.)",
        "",
        "## D against N (quadrature estimator, rtol = atol = 1e-9)",
        "",
        "| point | "
        + " | ".join(f"N={n}" for n in LINKS)
        + " | order (25-50-100) | order (50-100-200) | Richardson (100, 200) |",
        "|---|" + "---|" * (len(LINKS) + 3),
    ]
    orders = []
    rel_to_limit = []
    for i, pt in enumerate(POINTS):
        d = [D(i, n=n, tol=1e-9) for n in LINKS]
        p1 = np.log2(abs(d[0] - d[1]) / abs(d[1] - d[2]))
        p2 = np.log2(abs(d[1] - d[2]) / abs(d[2] - d[3]))
        orders += [p1, p2]
        rich = 2 * d[3] - d[2]  # first-order Richardson extrapolation to N -> infinity
        rel_to_limit.append(abs(d[2] / rich - 1.0))
        lines.append(
            f"| {label(pt)} | " + " | ".join(f"{x:.6f}" for x in d) + f" | {p1:.2f} | {p2:.2f} | {rich:.6f} |"
        )
    theory = continuum_thrust(3.0)
    h_err = [abs(f / theory - 1.0) for f in heaved]
    h_order = -np.polyfit(np.log(HEAVED_LINKS), np.log(h_err), 1)[0]
    nfev = got[(0, 100, DEFAULT_TOL, 50)]["nfev"]
    lines += [
        "",
        "## Reading the tables",
        "",
        f"* **Tolerance.** At the default `rtol = atol = {DEFAULT_TOL:g}` the quadrature estimator is "
        f"within {err_default['quadrature']:.1e} of its `rtol = 1e-10` value at all four points "
        f"(velocity estimator at 50 samples: {err_default['velocity']:.1e}; positions: "
        f"{err_default['positions']:.1e}).",
        f"* **Sampling.** With the quadrature estimator, D at 5, 20 and 50 samples per period differs "
        f"by at most {spread:.1e}: the output sampling only sets how much of the run is kept.",
        f"* **Links.** D converges at order {min(orders):.2f}–{max(orders):.2f} in `1/N`. The magnetic "
        "torques act on the end links, whose centres sit `ℓ/2 = 1/(2N)` from the true ends, so the "
        "end-moment boundary condition is met to `O(1/N)`. The torque-free heaved filament of "
        f"Appendix A converges much faster: its thrust at Sp = 3, ε = 1e-3 differs from the continuum "
        f"theory by {', '.join(f'{e:.1e}' for e in h_err)} at N = {', '.join(map(str, HEAVED_LINKS))}, "
        f"order {h_order:.2f} (tested in `tests/test_theory.py`), which supports this reading. The "
        f"seed's N = 100 is within {100 * min(rel_to_limit):.1f}–{100 * max(rel_to_limit):.1f} % of the "
        "N → ∞ limit estimated by first-order Richardson extrapolation (last column).",
        f"* The default tolerance costs {nfev} right-hand sides for 25 periods at N = 100, Sp = 2.5.",
        "",
    ]
    OUT.write_text("\n".join(lines), encoding="utf-8")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()

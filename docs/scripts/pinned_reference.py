"""Reference D of the seed's filament by a route independent of magfil's production path.

Nothing here imports magfil. The balance equations of Gürbüz et al. (Soft Matter 19, 7100,
2023), eqs. (1)-(8), are assembled densely from the paper's formulas as written:

* RFT force density ``f = -(xi_perp n n + xi_par t t) . u`` (eq. 1), integrated over each
  link in closed form for the force (eq. 3) and the torque about the link's left end (eq. 4);
* ``sum F_i = 0`` (eq. 5), ``sum T_i,1 + T0 + TL = 0`` about ``x_1`` (eq. 6), and for
  ``n = 1 .. N-1`` the torque on links ``n+1 .. N`` about ``x_{n+1}``:
  ``sum T_i,n+1 + T_n^e + TL = 0`` (eq. 7), with ``T_n^e = -k (theta_{n+1} - theta_n)`` (eq. 8);
* ``k = N / Sp**4``, ``TL = Mn (1 - M0) (cos th_N sin t - sin th_N)``,
  ``T0 = +-Mn M0 (cos th_1 sin t - sin th_1)`` (§2.2-2.3, B = (1, sin t));

and integrated from the straight filament along +x by scipy's Radau at rtol = atol = 1e-10
with a finite-difference Jacobian. ``D = x_mid(25 T) - x_mid(24 T)`` of the midpoint
``s = 1/2`` from the positions (§3.1). Units: xi_perp = 1, lengths by L, time by 1/omega.

Run: ``python docs/scripts/pinned_reference.py [--out tests/data/pinned_reference.json]``
(about 15 minutes on two idle cores). The production path is compared against the output in
``tests/test_pinned.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small solves: threads only oversubscribe
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

RTOL = ATOL = 1e-10
PERIODS = 25
T = 2.0 * np.pi

# (Sp, M0, polarity, N, Mn, gamma); modes and signs are listed in docs/pinned.md
POINTS = [
    (2.5, 0.0, "same", 100, 1.0, 2.0),
    (2.5, 0.5, "same", 20, 1.0, 2.0),
    (2.5, 0.7, "same", 20, 1.0, 2.0),
    (3.0, 0.1, "same", 20, 2.0, 2.0),
    (1.7, 0.05, "opposite", 20, 1.0, 2.0),
    (2.3, 0.05, "opposite", 100, 1.0, 2.0),
    (5.0, 0.05, "opposite", 20, 1.0, 2.0),
    (1.1, 0.3, "opposite", 20, 1.0, 2.0),
    (2.0, 0.3, "opposite", 20, 1.0, 2.0),
    (3.0, 0.5, "opposite", 20, 1.0, 2.0),
    (1.2, 0.7, "opposite", 20, 1.0, 2.0),
    (2.0, 0.1, "opposite", 20, 1.0, 1.5),
]


def velocities(t, y, n, sp, m0, sign, mn, gamma):
    """``dy/dt`` for ``y = (x_1, y_1, theta_1 .. theta_N)`` from eqs. (1)-(8).

    ``y`` is ``(N + 2,)`` or a batch of states as columns ``(N + 2, b)`` (scipy's
    ``vectorized`` mode, used by its finite-difference Jacobian).
    """
    single = y.ndim == 1
    th = (y[2:, None] if single else y[2:]).T  # (b, N)
    ell = 1.0 / n
    xi_perp, xi_par = 1.0, 1.0 / gamma
    k = n / sp**4
    tx, ty = np.cos(th), np.sin(th)
    nx, ny = -ty, tx  # n = e_z x t
    b = th.shape[0]
    # Left ends of the links, relative to x_1 (eq. 2): x_i - x_1 = ell sum_{j<i} t_j.
    px = ell * (np.cumsum(tx, axis=1) - tx)
    py = ell * (np.cumsum(ty, axis=1) - ty)
    m = n + 2  # unknowns q = (v1x, v1y, omega_1 .. omega_N)
    # Velocity of the left end of link i, xdot_i = v1 + ell sum_{j<i} omega_j n_j, as
    # linear maps of q: rows (b, N, m).
    lower = np.tril(np.ones((n, n)), -1)
    ux = np.zeros((b, n, m))
    uy = np.zeros((b, n, m))
    ux[:, :, 0] = 1.0
    uy[:, :, 1] = 1.0
    ux[:, :, 2:] = ell * lower[None] * nx[:, None, :]
    uy[:, :, 2:] = ell * lower[None] * ny[:, None, :]
    un = nx[:, :, None] * ux + ny[:, :, None] * uy  # n_i . xdot_i
    ut = tx[:, :, None] * ux + ty[:, :, None] * uy  # t_i . xdot_i
    own = np.zeros((n, m))
    own[np.arange(n), 2 + np.arange(n)] = 1.0  # omega_i
    # u(s) = xdot_i + s omega_i n_i on link i, s in [0, ell]; f = -(xi_perp n n + xi_par t t) u.
    # eq. 3: F_i = -xi_perp n (n.xdot ell + omega ell^2 / 2) - xi_par t (t.xdot ell)
    fn = -xi_perp * (un * ell + own * ell**2 / 2.0)
    ft = -xi_par * ut * ell
    fx = nx[:, :, None] * fn + tx[:, :, None] * ft
    fy = ny[:, :, None] * fn + ty[:, :, None] * ft
    # eq. 4: torque about x_i = int s t x f ds = -xi_perp (n.xdot ell^2/2 + omega ell^3/3)
    tq = -xi_perp * (un * ell**2 / 2.0 + own * ell**3 / 3.0)
    rows = np.zeros((b, m, m))
    rhs = np.zeros((b, m))
    rows[:, 0] = fx.sum(axis=1)  # eq. 5
    rows[:, 1] = fy.sum(axis=1)
    tl = mn * (1.0 - m0) * (tx[:, -1] * np.sin(t) - ty[:, -1])
    t0 = sign * mn * m0 * (tx[:, 0] * np.sin(t) - ty[:, 0])
    # eq. 6 about x_1: sum (T_i + (x_i - x_1) x F_i) + T0 + TL = 0
    moment = tq + px[:, :, None] * fy - py[:, :, None] * fx
    rows[:, 2] = moment.sum(axis=1)
    rhs[:, 2] = -(t0 + tl)

    # eq. 7 for n = 1 .. N-1 (0-based j: links j .. N-1 about x_j, the left end of link j):
    # sum_{i>=j} [T_i + (x_i - x_j) x F_i], with suffix sums over i.
    def suffix(a):
        return np.cumsum(a[:, ::-1], axis=1)[:, ::-1]

    s_mom, s_fx, s_fy = suffix(moment), suffix(fx), suffix(fy)
    j = np.arange(1, n)
    rows[:, 2 + j] = s_mom[:, j] - (px[:, j, None] * s_fy[:, j] - py[:, j, None] * s_fx[:, j])
    rhs[:, 2 + j] = -(-k * (th[:, j] - th[:, j - 1]) + tl[:, None])
    q = np.linalg.solve(rows, rhs[..., None])[..., 0].T  # (m, b)
    return q[:, 0] if single else q


def midpoint_x(y, n):
    """x of the centreline point s = 1/2 (eq. 2 summed to the middle)."""
    th = y[2:]
    half, odd = divmod(n, 2)
    x = y[0] + np.cos(th[:half]).sum() / n
    if odd:
        x += 0.5 * np.cos(th[half]) / n
    return x


def reference(point):
    sp, m0, polarity, n, mn, gamma = point
    sign = 1.0 if polarity == "same" else -1.0
    y0 = np.zeros(n + 2)
    start = time.perf_counter()
    sol = solve_ivp(
        velocities,
        (0.0, PERIODS * T),
        y0,
        method="Radau",
        vectorized=True,
        t_eval=[(PERIODS - 1) * T, PERIODS * T],
        rtol=RTOL,
        atol=ATOL,
        args=(n, sp, m0, sign, mn, gamma),
    )
    if not sol.success:
        raise RuntimeError(f"{point}: {sol.message}")
    a, b = sol.y[:, 0], sol.y[:, 1]
    return {
        "sperm_number": sp,
        "m0_fraction": m0,
        "polarity": polarity,
        "n_links": n,
        "mason_number": mn,
        "drag_ratio": gamma,
        "D": float(midpoint_x(b, n) - midpoint_x(a, n)),
        "end_alignment_last_state": float(np.cos(b[-1] - b[2])),
        "nfev": int(sol.nfev),
        "seconds": round(time.perf_counter() - start, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="tests/data/pinned_reference.json")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--links", type=int, default=None, help="only the points with this N (prints them)")
    args = parser.parse_args()
    if args.links is not None:  # a part of the table, e.g. to spread it over machines
        with ProcessPoolExecutor(args.workers) as pool:
            for r in pool.map(reference, [p for p in POINTS if p[3] == args.links]):
                print(json.dumps(r), flush=True)
        return
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        for r in pool.map(reference, sorted(POINTS, key=lambda p: -p[3])):  # the long N = 100 runs first
            print(json.dumps(r), flush=True)
            rows.append(r)
    order = {p: i for i, p in enumerate(POINTS)}
    rows.sort(
        key=lambda r: order[
            tuple(
                r[k]
                for k in ("sperm_number", "m0_fraction", "polarity", "n_links", "mason_number", "drag_ratio")
            )
        ]
    )
    meta = {
        "what": "D after 24 periods by an independent dense eqs. 5-7 + scipy Radau route",
        "script": "docs/scripts/pinned_reference.py",
        "rtol": RTOL,
        "atol": ATOL,
        "periods": PERIODS,
        "points": rows,
    }
    Path(args.out).write_text(json.dumps(meta, indent=1) + "\n")


if __name__ == "__main__":
    main()

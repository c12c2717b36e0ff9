"""Arithmetic that must equal its reference to the last bit: the blocked dense LU against
SUNDIALS' own ``denseGETRF``/``denseGETRS``, the batched Jacobian columns against one
load solve per column, the allocation-free right-hand side against the allocating one.

At the default tolerance a seed run is sensitive to the last bits of its Newton
corrections (LAPACK's ``dgetrf`` in place of SUNDIALS' LU moves ``D`` by 1.3e-6 at the
paper's point), so these fast paths are tested for identity, not closeness.
"""

from __future__ import annotations

import ctypes
import dataclasses

import numpy as np
import pytest

from magfil import FilamentModel, FilamentParams, native
from magfil.dense_lu import lu_factor, lu_solve, lu_solve_blocks, lu_solve_many
from magfil.model import HeavingEnd, batched, geometry, kernels, mobility
from magfil.model.fields import OscillatingField, uniform_values

needs_sundials = pytest.mark.skipif(not native.available(), reason="SUNDIALS' libraries not found")


def _sundials_lu(matrix: np.ndarray):
    """SUNDIALS' ``denseGETRF`` of ``matrix``, then ``denseGETRS`` of a fixed right side."""
    n = matrix.shape[0]
    core = native._LIBS["core"]
    getrf, getrs = core.SUNDlsMat_denseGETRF, core.SUNDlsMat_denseGETRS
    getrf.restype, getrs.restype = ctypes.c_long, None
    a = np.array(matrix.T, order="C")  # row j of a = column j of the matrix
    cols = (ctypes.c_void_p * n)(*[a.ctypes.data + 8 * n * j for j in range(n)])
    piv = (ctypes.c_int * n)()
    flag = getrf(cols, n, n, piv)
    b = np.linspace(-1.0, 2.0, n)
    if flag == 0:
        getrs(cols, n, piv, b.ctypes.data_as(ctypes.c_void_p))
    return flag, a.ravel(), np.array(piv[:], dtype=np.int32), b


def _ours(matrix: np.ndarray):
    n = matrix.shape[0]
    a = np.array(matrix.T, order="C").ravel()
    piv = np.zeros(n, dtype=np.int32)
    flag = lu_factor(a, n, piv)
    b = np.linspace(-1.0, 2.0, n)
    if flag == 0:
        lu_solve(a, n, piv, b)
    return flag, a, piv, b


def _newton_like(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.eye(n) - 0.05 * (0.3 * rng.standard_normal((n, n)) - np.diag(rng.uniform(0.0, 50.0, n)))


def _pivoting(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).standard_normal((n, n))  # pivots on nearly every column


@needs_sundials
@pytest.mark.parametrize("n", [1, 3, 4, 5, 8, 13, 42, 102, 131])
@pytest.mark.parametrize("make", [_newton_like, _pivoting])
def test_blocked_lu_and_solve_are_sundials_bit_for_bit(n, make):
    matrix = make(n, n)
    flag, a, piv, b = _ours(matrix)
    ref_flag, ref_a, ref_piv, ref_b = _sundials_lu(matrix)
    assert flag == ref_flag == 0
    np.testing.assert_array_equal(piv, ref_piv)
    np.testing.assert_array_equal(a, ref_a)
    np.testing.assert_array_equal(b, ref_b)
    if make is _pivoting and n >= 8:
        assert np.count_nonzero(piv != np.arange(n)) >= n // 4  # the test exercises the swaps
    np.testing.assert_allclose(matrix @ b, np.linspace(-1.0, 2.0, n), rtol=1e-9, atol=1e-9)


@needs_sundials
@pytest.mark.parametrize("n, blocks", [(1, 3), (6, 1), (22, 21)])
def test_block_solves_are_each_blocks_own_solve_bit_for_bit(n, blocks):
    """lu_solve_blocks (orbit.shooting.BlockNewton): every block of the right-hand side
    solved with the one factorisation, exactly as lu_solve solves it alone."""
    a = np.array(_pivoting(n, 7).T, order="C").ravel()
    piv = np.zeros(n, dtype=np.int32)
    assert lu_factor(a, n, piv) == 0
    rhs = np.random.default_rng(3).standard_normal(n * blocks)
    together = rhs.copy()
    lu_solve_blocks(a, n, piv, together, blocks)
    for j in range(blocks):
        alone = rhs[j * n : (j + 1) * n].copy()
        lu_solve(a, n, piv, alone)
        assert np.array_equal(together[j * n : (j + 1) * n], alone)
    assert not np.array_equal(together, rhs)


@pytest.mark.parametrize("n, blocks", [(1, 3), (6, 1), (12, 11), (22, 21), (41, 40)])
def test_many_block_solves_equal_the_block_by_block_ones_bit_for_bit(n, blocks):
    """lu_solve_many (the variational equation's Newton solves): the same subtractions and
    divisions per entry as lu_solve_blocks, the loops turned, so the same bits."""
    matrix = _pivoting(n, 11)
    a = np.array(matrix.T, order="C").ravel()
    piv = np.zeros(n, dtype=np.int32)
    assert lu_factor(a, n, piv) == 0
    rhs = np.random.default_rng(4).standard_normal(n * blocks)
    by_block, many = rhs.copy(), rhs.copy()
    lu_solve_blocks(a, n, piv, by_block, blocks)
    lu_solve_many(a, n, piv, many, blocks)
    assert np.array_equal(many, by_block)
    assert n == 1 or np.any(piv != np.arange(n))  # row swaps were applied
    np.testing.assert_allclose(matrix @ many.reshape(blocks, n).T, rhs.reshape(blocks, n).T, atol=1e-9)


def test_zero_multipliers_and_singular_columns_follow_sundials():
    n = 23
    matrix = _newton_like(n, 1)
    matrix[3, 9:] = 0.0  # zero u_kj: SUNDIALS skips those updates (no 0 * inf)
    matrix[:, 14] = 0.0  # singular: no pivot in column 14
    assert _ours(matrix)[0] == _sundials_lu(matrix)[0] == 15
    matrix[:, 14] = 1.0
    ours, ref = _ours(matrix), _sundials_lu(matrix)
    assert ours[0] == ref[0] == 0
    for got, want in zip(ours[1:], ref[1:], strict=True):
        np.testing.assert_array_equal(got, want)


@needs_sundials
def test_not_a_number_takes_sundials_pivots():
    """A NaN never wins the pivot search, and one on the diagonal keeps its row."""
    for where in ((5, 2), (2, 2), (9, 0)):
        matrix = _pivoting(17, 4)
        matrix[where] = np.nan
        ours, ref = _ours(matrix), _sundials_lu(matrix)
        assert ours[0] == ref[0]
        for got, want in zip(ours[1:], ref[1:], strict=True):
            np.testing.assert_array_equal(got, want)  # NaN where NaN


@pytest.mark.parametrize(("n", "prescribed"), [(3, False), (7, True), (37, False), (100, False)])
def test_batched_jacobian_columns_are_one_load_solve_per_column(n, prescribed):
    rng = np.random.default_rng(n)
    theta = 0.8 * np.sin(np.linspace(0.0, 4.0, n)) + 0.1 * rng.standard_normal(n)
    ct, st, K, g, d, *_ = mobility._base_solve(
        theta, 2.0, 1.0, rng.standard_normal(n), np.zeros((n, 2)), prescribed, np.zeros(2)
    )
    own_force, own_torque, own_kappa = (
        rng.standard_normal((n, 2)),
        rng.standard_normal(n),
        rng.standard_normal((n, 2)),
    )
    dtau, df = rng.standard_normal((n, n + 2)), rng.standard_normal((n, 2, n + 2))
    loads = (own_force, own_torque, own_kappa, dtau, df, prescribed)
    J, ref = np.empty((n + 2, n + 2)), np.empty((n + 2, n + 2))
    batched.jacobian_columns(ct, st, 1.0 / n, K, g, d, *loads, J)
    mobility.jacobian_columns_one_by_one(ct, st, 1.0 / n, K, g, d, *loads, ref)
    np.testing.assert_array_equal(J, ref)


def test_allocation_free_rhs_is_the_allocating_one_and_keeps_no_state():
    params = FilamentParams(sperm_number=2.5, m0_fraction=0.3, polarity="opposite", n_links=31)
    model = FilamentModel.from_params(params)
    f = model.fused
    args = (model.spring_constant, f.xi_perp, f.xi_par, f.links, f.strengths, 0.7, -0.4, False, np.zeros(2))
    work = np.full(kernels.rhs_work_size(params.n_links), np.nan)  # whatever a previous call left
    for seed in range(3):
        rng = np.random.default_rng(seed)
        y = geometry.pack(rng.standard_normal(2), 0.5 * rng.standard_normal(params.n_links))
        ours, ref = np.empty(y.size), np.empty(y.size)
        assert kernels.seed_rhs_work(y, *args, ours, work)
        _, omega, _ = mobility._fast_solve(
            y[2:],
            f.xi_perp,
            f.xi_par,
            _torques(model, y, 0.7, -0.4),
            np.zeros((params.n_links, 2)),
            False,
            np.zeros(2),
        )
        kernels.seed_rhs(y, *args, ref)
        np.testing.assert_array_equal(ours, ref)
        np.testing.assert_array_equal(ours[2:], omega)


def _torques(model, y, bx, by):
    theta = y[2:]
    tau = np.empty(theta.size)
    kernels.moment_torques(theta, model.fused.links, model.fused.strengths, bx, by, tau)
    mobility._add_spring_torques(theta, model.spring_constant, tau)
    return tau


@pytest.mark.parametrize("n", [7, 30])
@pytest.mark.parametrize("held", [False, True])
def test_batched_midpoint_velocities_are_the_chain_velocity_state_by_state(n, held):
    params = FilamentParams(sperm_number=2.0, m0_fraction=0.2, polarity="opposite", n_links=n)
    model = FilamentModel.from_params(params)
    if held:
        model = dataclasses.replace(model, left_end=HeavingEnd(0.1))
    rng = np.random.default_rng(n)
    count = 19  # two full batches and a partial one
    times = np.sort(rng.uniform(0.0, 6.0, count))
    states = np.array(
        [geometry.pack(rng.standard_normal(2), 0.7 * rng.standard_normal(n)) for _ in range(count)]
    )
    got = model.midpoint_velocities(times, states)
    f, ell, half = model.fused, 1.0 / n, n // 2
    for r, (t, y) in enumerate(zip(times, states, strict=True)):
        bx, by = model.field.value(t)
        left = model.left_end.left_velocity(t)
        rate = np.empty(n + 2)
        kernels.seed_rhs(
            y, model.spring_constant, f.xi_perp, f.xi_par, f.links, f.strengths, bx, by,
            left is not None, np.zeros(2) if left is None else np.asarray(left, dtype=float), rate,
        )  # fmt: skip
        ux, uy = rate[0], rate[1]
        for i in range(half):
            ux -= ell * rate[2 + i] * np.sin(y[2 + i])
            uy += ell * rate[2 + i] * np.cos(y[2 + i])
        if n % 2:
            ux -= 0.5 * ell * rate[2 + half] * np.sin(y[2 + half])
            uy += 0.5 * ell * rate[2 + half] * np.cos(y[2 + half])
        assert (got[r, 0], got[r, 1]) == (ux, uy)


def test_compiled_field_values_are_value_bit_for_bit():
    field = OscillatingField(b_static=(0.3, 1.0), b_oscillating=(0.5, -1.2), frequency=1.7, phase=0.4)
    times = np.linspace(-3.0, 40.0, 101)
    np.testing.assert_array_equal(uniform_values(field, times), [field.value(t) for t in times])

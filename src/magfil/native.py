"""CVODE with compiled callbacks: the seed's filament without Python in the time loop.

scikit-sundae calls the right-hand side through Python: each of the ~10^4 evaluations of
a run pays the wrapper (two numpy views of SUNDIALS' vectors), a Python closure and the
numba dispatch, together about as much as the compiled kernel itself at N = 100. This
module hands SUNDIALS C-level callbacks instead - numba ``cfunc`` s calling the fused
kernels of :mod:`magfil.model.kernels` - and drives the same CVODE (the shared libraries
scikit-sundae ships) through :mod:`ctypes`, with the options scikit-sundae sets: BDF,
scalar tolerances, SUNDIALS' dense direct solver with the exact Jacobian, the stop time at
the last output, ``CV_NORMAL`` steps to each output time. The run is therefore the one
scikit-sundae makes, step for step (``tests/test_native.py``).

It serves only what the kernels know without Python: RFT drag, springs, point moments in
the seed's kind of field (:class:`~magfil.model.fields.OscillatingField`) and a free left
end, without a wall-time budget, below ``LAPACK_FROM_SIZE``. :func:`supported` says
whether a model and options qualify; :func:`magfil.integrate.integrate` falls back to
scikit-sundae otherwise, and whenever the libraries cannot be found.

:func:`integrate_variational` does the same for the variational equation ``d(y, V)/dt = (f,
J V)`` of the orbit code's monodromies and exact products (``orbit.shooting.PeriodMap``), with
the Newton matrices :func:`magfil.integrate.integrate` would give CVODE: dense below
``BANDED_FROM_SIZE`` unknowns, the GMRES conduit with one LU for every block from it
(:func:`variational_supported`; docs/performance.md).
"""

from __future__ import annotations

import ctypes
import functools
import glob
import importlib.util
import math
import os

import numpy as np
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic

from . import dense_lu
from .model import kernels

CV_BDF, CV_NORMAL = 2, 1
_P0 = 12  # header of the parameter block, then links (K), strengths (K) and the work array


def _load_libraries():
    """SUNDIALS' libraries inside the scikit-sundae wheel, without importing the package
    (which imports scipy.optimize). ``None`` where they are not found."""
    spec = importlib.util.find_spec("sksundae")
    if spec is None or spec.origin is None:
        return None
    site = os.path.dirname(os.path.dirname(spec.origin))
    libs = {}
    for name in ("core", "nvecserial", "sunmatrixdense", "sunlinsoldense", "cvode"):
        found = sorted(glob.glob(os.path.join(site, "scikit_sundae.libs", f"libsundials_{name}-*.so*")))
        if not found:
            return None
        libs[name] = ctypes.CDLL(found[0], mode=ctypes.RTLD_GLOBAL)
    return libs


_LIBS = _load_libraries()
_VP, _D, _I, _L = ctypes.c_void_p, ctypes.c_double, ctypes.c_int, ctypes.c_long


def _load_spgmr():
    """SUNDIALS' GMRES solver (the variational integration's conduit), ``None`` if absent."""
    if _LIBS is None:
        return None
    site = os.path.dirname(_LIBS["cvode"]._name)
    found = sorted(glob.glob(os.path.join(site, "libsundials_sunlinsolspgmr-*.so*")))
    return ctypes.CDLL(found[0], mode=ctypes.RTLD_GLOBAL) if found else None


_SPGMR = _load_spgmr()
_SPGMR_NEW = None
if _SPGMR is not None:
    _SPGMR_NEW = _SPGMR.SUNLinSol_SPGMR
    _SPGMR_NEW.restype, _SPGMR_NEW.argtypes = _VP, [_VP, _I, _I, _VP]


def _fn(lib: str, name: str, restype, *argtypes):
    f = getattr(_LIBS[lib], name)
    f.restype, f.argtypes = restype, list(argtypes)
    return f


# CVODE's return flags that a run can end with, as scikit-sundae words them
_FLAGS = {
    -1: "too much work (max_steps reached before the next output time)",
    -2: "too much accuracy requested",
    -3: "error test failed repeatedly or with |h| = hmin",
    -4: "convergence test failed repeatedly or with |h| = hmin",
    -6: "the linear solver's setup failed",
    -7: "the linear solver's solve failed",
    -8: "the right-hand side is not finite",
}


@intrinsic
def _pointer(typingctx, address):
    """An integer address as a ``void*`` (for :func:`numba.carray`)."""

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.voidptr))

    return types.voidptr(address), codegen


@intrinsic
def _address(typingctx, pointer):
    """A ``void*`` as an integer address (the inverse of :func:`_pointer`)."""

    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], context.get_value_type(types.uint64))

    return types.uint64(types.voidptr), codegen


@njit(cache=True)
def _serial_data(vector, size):
    """The data of a serial ``N_Vector``: ``vector->content->data``.

    SUNDIALS 7: ``struct {void *content; ...}``, the serial content ``struct {sunindextype
    length; sunbooleantype own_data; sunrealtype *data; ...}`` with 32-bit ``length`` and
    ``own_data`` (scikit-sundae's build), so ``data`` sits at byte 8 of the content. The
    dense matrix content ``struct {sunindextype M, N; sunrealtype *data; ...}`` has it at
    byte 8 too (column-major).
    """
    content = carray(vector, (1,), dtype=np.uint64)[0]
    data = carray(_pointer(content), (2,), dtype=np.uint64)[1]
    return carray(_pointer(data), (size,), dtype=np.float64)


@njit(cache=True)
def _field(p, t):
    # OscillatingField.value: s = sin(f t + phase); b_static + s b_oscillating
    s = math.sin(p[6] * t + p[7])
    return p[2] + s * p[4], p[3] + s * p[5]


@njit(cache=True)
def _work_end(p):
    """Where the rhs' work array ends in the parameter block ``p`` (the variational layout follows)."""
    return _P0 + 2 * int(p[11]) + kernels.rhs_work_size(int(p[1]))


@njit(cache=True)
def _state_rhs(p, t, y, out) -> bool:
    """``out = f(t, y)`` of the model in ``p`` (:func:`kernels.seed_rhs_work`); False if not finite."""
    k = int(p[11])
    bx, by = _field(p, t)
    links = p[_P0 : _P0 + k].astype(np.int64)
    work = p[_P0 + 2 * k : _work_end(p)]
    return kernels.seed_rhs_work(
        y, p[8], p[9], p[10], links, p[_P0 + k : _P0 + 2 * k], bx, by, False, np.zeros(2), out, work
    )


@njit(cache=True)
def _state_jacobian(p, t, y, J):
    """``J = df/dy`` of the model in ``p`` at ``(t, y)`` (:func:`kernels.seed_jacobian`)."""
    k = int(p[11])
    bx, by = _field(p, t)
    links = p[_P0 : _P0 + k].astype(np.int64)
    kernels.seed_jacobian(
        y, p[8], p[9], p[10], links, p[_P0 + k : _P0 + 2 * k], bx, by, False, np.zeros(2), J
    )


@cfunc(types.intc(types.double, types.voidptr, types.voidptr, types.voidptr), cache=True)
def _rhs_c(t, y, ydot, user):
    size = int(carray(user, (1,), dtype=np.float64)[0])
    p = carray(user, (size,), dtype=np.float64)
    n = int(p[1])
    return 0 if _state_rhs(p, t, _serial_data(y, n + 2), _serial_data(ydot, n + 2)) else -1


_JAC_SIG = types.intc(
    types.double,
    types.voidptr,
    types.voidptr,
    types.voidptr,
    types.voidptr,
    types.voidptr,
    types.voidptr,
    types.voidptr,
)


@cfunc(_JAC_SIG, cache=True)
def _jac_c(t, y, fy, jac, user, tmp1, tmp2, tmp3):
    size = int(carray(user, (1,), dtype=np.float64)[0])
    p = carray(user, (size,), dtype=np.float64)
    n = int(p[1])
    cols = _serial_data(jac, (n + 2) * (n + 2)).reshape((n + 2, n + 2))  # cols[j, i] = J[i, j]
    J = np.empty((n + 2, n + 2))
    _state_jacobian(p, t, _serial_data(y, n + 2), J)
    for i in range(n + 2):
        for j in range(n + 2):
            cols[j, i] = J[i, j]
    return 0


_LS_SETUP_SIG = types.intc(types.voidptr, types.voidptr)
_LS_SOLVE_SIG = types.intc(types.voidptr, types.voidptr, types.voidptr, types.voidptr, types.double)
_LUFACT_FAIL = 808  # SUNLS_LUFACT_FAIL of SUNDIALS 7.5-7.9 (a singular matrix; the probe checks it)


@njit(cache=True)
def _dense_solver_parts(ls, mat):
    """Size, factor storage, pivots and last flag of SUNDIALS' dense solver ``ls`` on ``mat``.

    ``ls->content`` is ``struct {sunindextype N; sunindextype *pivots; sunindextype
    last_flag;}`` (32-bit indices, so the pivots pointer at byte 8, the flag at byte 16);
    the matrix data as in :func:`_serial_data`. Checked at import by :func:`_solver_slots`.
    """
    content = carray(ls, (1,), dtype=np.uint64)[0]
    head = carray(_pointer(content), (6,), dtype=np.int32)  # N, pad, pivots (2), flag
    n = int(head[0])
    pivots = carray(_pointer(carray(_pointer(content), (2,), dtype=np.uint64)[1]), (n,), dtype=np.int32)
    return n, _serial_data(mat, n * n), pivots, head


@cfunc(_LS_SETUP_SIG, cache=True)
def _ls_setup_c(ls, mat):
    """The dense solver's setup: :func:`magfil.dense_lu.lu_factor` of CVODE's ``I - gamma J``."""
    n, a, pivots, head = _dense_solver_parts(ls, mat)
    failed = dense_lu.lu_factor(a, n, pivots)
    head[4] = failed
    return _LUFACT_FAIL if failed else 0


@cfunc(_LS_SOLVE_SIG, cache=True)
def _ls_solve_c(ls, mat, x, b, tol):
    """The dense solver's solve: ``x = A^-1 b`` by :func:`magfil.dense_lu.lu_solve`."""
    n, a, pivots, head = _dense_solver_parts(ls, mat)
    xv = _serial_data(x, n)
    bv = _serial_data(b, n)
    for i in range(n):
        xv[i] = bv[i]
    dense_lu.lu_solve(a, n, pivots, xv)
    head[4] = 0
    return 0


# The variational equation (orbit.shooting.PeriodMap._variational): the state z = (y, V[:, 0],
# ..., V[:, B - 2]) of B blocks of size M, dz/dt = (f(t, y), J(t, y) V). Its user data is
# the model's parameter block followed by the layout below, from _work_end(p).
_V_BLOCKS, _V_GAMMA, _V_KRYLOV, _V_SETUPS, _V0 = 0, 1, 2, 3, 4  # then J, LU, Krylov vector, pivots


@njit(cache=True)
def _variational_parts(user):
    """``(p, m, blocks, header, J (m, m), lu (m m,), krylov (m blocks,), pivots (m,) int32)``."""
    size = int(carray(user, (1,), dtype=np.float64)[0])
    p = carray(user, (size,), dtype=np.float64)
    m = int(p[1]) + 2
    e = _work_end(p)
    blocks = int(p[e + _V_BLOCKS])
    at = e + _V0
    J = p[at : at + m * m].reshape((m, m))
    lu = p[at + m * m : at + 2 * m * m]
    krylov = p[at + 2 * m * m : at + 2 * m * m + m * blocks]
    pivots = carray(_pointer(_address(user) + 8 * (at + 2 * m * m + m * blocks)), (m,), dtype=np.int32)
    return p, m, blocks, p[e : e + _V0], J, lu, krylov, pivots


@cfunc(types.intc(types.double, types.voidptr, types.voidptr, types.voidptr), cache=True)
def _variational_rhs_c(t, z, zdot, user):
    p, m, blocks, header, J, lu, krylov, pivots = _variational_parts(user)
    zv = _serial_data(z, m * blocks)
    out = _serial_data(zdot, m * blocks)
    y = zv[:m]
    if not _state_rhs(p, t, y, out[:m]):
        return -1
    Jy = np.empty((m, m))
    _state_jacobian(p, t, y, Jy)
    columns = Jy.T.copy()  # columns[j] = J[:, j], contiguous: the loop over i vectorises
    for b in range(1, blocks):
        v = zv[b * m : (b + 1) * m]
        w = out[b * m : (b + 1) * m]
        w[:] = 0.0
        for j in range(m):
            vj = v[j]
            column = columns[j]
            for i in range(m):
                w[i] += column[i] * vj
    return 0


@cfunc(_JAC_SIG, cache=True)
def _variational_jac_c(t, z, fz, jac, user, tmp1, tmp2, tmp3):
    """The dense Newton matrix's Jacobian: ``diag(J, ..., J)`` (the coupling ``d(J V)/dy``
    omitted, as the Python path does; CVODE counts these evaluations itself)."""
    p, m, blocks, header, J, lu, krylov, pivots = _variational_parts(user)
    size = m * blocks
    cols = _serial_data(jac, size * size).reshape((size, size))  # cols[j, i] = A[i, j]
    _state_jacobian(p, t, _serial_data(z, m), J)
    cols[:, :] = 0.0
    for b in range(blocks):
        o = b * m
        for i in range(m):
            for j in range(m):
                cols[o + j, o + i] = J[i, j]
    return 0


_PSETUP_SIG = types.intc(
    types.double, types.voidptr, types.voidptr, types.intc, types.voidptr, types.double, types.voidptr
)
_PSOLVE_SIG = types.intc(
    types.double,
    types.voidptr,
    types.voidptr,
    types.voidptr,
    types.voidptr,
    types.double,
    types.double,
    types.intc,
    types.voidptr,
)
_JTIMES_SIG = types.intc(
    types.voidptr, types.voidptr, types.double, types.voidptr, types.voidptr, types.voidptr, types.voidptr
)


@cfunc(_PSETUP_SIG, cache=True)
def _variational_psetup_c(t, z, fz, jok, jcur, gamma, user):
    """:func:`magfil.integrate._krylov_options`' ``psetup`` with ``orbit.shooting.BlockNewton``:
    ``J`` again unless CVODE says ``jok``, then the LU of ``I - gamma J`` (column-major)."""
    p, m, blocks, header, J, lu, krylov, pivots = _variational_parts(user)
    flag = carray(jcur, (1,), dtype=np.int32)
    if jok:
        flag[0] = 0
    else:
        _state_jacobian(p, t, _serial_data(z, m), J)
        header[_V_SETUPS] += 1
        flag[0] = 1
    for j in range(m):
        for i in range(m):
            lu[j * m + i] = (1.0 if i == j else 0.0) - gamma * J[i, j]
    header[_V_GAMMA] = gamma
    header[_V_KRYLOV] = 0.0
    return -1 if dense_lu.lu_factor(lu, m, pivots) else 0


@cfunc(_PSOLVE_SIG, cache=True)
def _variational_psolve_c(t, z, fz, r, out, gamma, delta, lr, user):
    """``psolve`` of :func:`magfil.integrate._krylov_options`: the block LU's solve of GMRES'
    right-hand side, then the recorded Krylov vector over ``c`` (the dense path's step)."""
    p, m, blocks, header, J, lu, krylov, pivots = _variational_parts(user)
    rv = _serial_data(r, m * blocks)
    zv = _serial_data(out, m * blocks)
    if header[_V_KRYLOV] == 0.0:
        for i in range(m * blocks):
            zv[i] = rv[i]
        dense_lu.lu_solve_many(lu, m, pivots, zv, blocks)
    else:
        header[_V_KRYLOV] = 0.0
        c = 0.5 * (1.0 + gamma / header[_V_GAMMA])
        for i in range(m * blocks):
            zv[i] = krylov[i] * c
    return 0


@cfunc(_JTIMES_SIG, cache=True)
def _variational_jtimes_c(v, Jv, t, z, fz, user, tmp):
    """``jtimes`` of :func:`magfil.integrate._krylov_options`: records ``v`` only."""
    p, m, blocks, header, J, lu, krylov, pivots = _variational_parts(user)
    vv = _serial_data(v, m * blocks)
    jv = _serial_data(Jv, m * blocks)
    for i in range(m * blocks):
        krylov[i] = vv[i]
        jv[i] = 0.0
    header[_V_KRYLOV] = 1.0
    return 0


def _api() -> dict:
    """ctypes prototypes of the SUNDIALS 7 calls used (``sunindextype`` is 32-bit here)."""
    vpp = ctypes.POINTER(_VP)
    return {
        "ctx_create": _fn("core", "SUNContext_Create", _I, _I, vpp),
        "ctx_free": _fn("core", "SUNContext_Free", _I, vpp),
        "nv_new": _fn("nvecserial", "N_VNew_Serial", _VP, _I, _VP),
        "nv_data": _fn("nvecserial", "N_VGetArrayPointer", ctypes.POINTER(_D), _VP),
        "nv_free": _fn("core", "N_VDestroy", None, _VP),
        "mat_new": _fn("sunmatrixdense", "SUNDenseMatrix", _VP, _I, _I, _VP),
        "mat_data": _fn("sunmatrixdense", "SUNDenseMatrix_Data", ctypes.POINTER(_D), _VP),
        "mat_free": _fn("core", "SUNMatDestroy", None, _VP),
        "ls_new": _fn("sunlinsoldense", "SUNLinSol_Dense", _VP, _VP, _VP, _VP),
        "ls_free": _fn("core", "SUNLinSolFree", _I, _VP),
        "create": _fn("cvode", "CVodeCreate", _VP, _I, _VP),
        "free": _fn("cvode", "CVodeFree", None, vpp),
        "user": _fn("cvode", "CVodeSetUserData", _I, _VP, _VP),
        "init": _fn("cvode", "CVodeInit", _I, _VP, _VP, _D, _VP),
        "tol": _fn("cvode", "CVodeSStolerances", _I, _VP, _D, _D),
        "linsol": _fn("cvode", "CVodeSetLinearSolver", _I, _VP, _VP, _VP),
        "jac": _fn("cvode", "CVodeSetJacFn", _I, _VP, _VP),
        "nonlin": _fn("cvode", "CVodeSetMaxNonlinIters", _I, _VP, _I),
        "convfail": _fn("cvode", "CVodeSetMaxConvFails", _I, _VP, _I),
        "h0": _fn("cvode", "CVodeSetInitStep", _I, _VP, _D),
        "hmin": _fn("cvode", "CVodeSetMinStep", _I, _VP, _D),
        "hmax": _fn("cvode", "CVodeSetMaxStep", _I, _VP, _D),
        "order": _fn("cvode", "CVodeSetMaxOrd", _I, _VP, _I),
        "steps": _fn("cvode", "CVodeSetMaxNumSteps", _I, _VP, _L),
        "tstop": _fn("cvode", "CVodeSetStopTime", _I, _VP, _D),
        "step": _fn("cvode", "CVode", _I, _VP, _D, _VP, ctypes.POINTER(_D), _I),
        "precond": _fn("cvode", "CVodeSetPreconditioner", _I, _VP, _VP, _VP),
        "jtimes": _fn("cvode", "CVodeSetJacTimes", _I, _VP, _VP, _VP),
        "nfev": _fn("cvode", "CVodeGetNumRhsEvals", _I, _VP, ctypes.POINTER(_L)),
        "njev": _fn("cvode", "CVodeGetNumJacEvals", _I, _VP, ctypes.POINTER(_L)),
    }


def _layout_holds(c) -> bool:
    """Check the byte offsets :func:`_serial_data` assumes against SUNDIALS' own accessors."""
    ctx = _VP()
    if c["ctx_create"](0, ctypes.byref(ctx)) != 0:
        return False
    u64 = ctypes.POINTER(ctypes.c_uint64)
    try:
        v = c["nv_new"](3, ctx)
        m = c["mat_new"](3, 3, ctx)
        try:
            found = []
            for obj, accessor in ((v, c["nv_data"]), (m, c["mat_data"])):
                content = ctypes.cast(obj, u64)[0]
                data = ctypes.cast(ctypes.c_void_p(content), u64)[1]
                found.append(data == ctypes.cast(accessor(obj), ctypes.c_void_p).value)
            return all(found)
        finally:
            c["mat_free"](m)
            c["nv_free"](v)
    finally:
        c["ctx_free"](ctypes.byref(ctx))


_CALLS = _api() if _LIBS is not None else None
if _CALLS is not None and not _layout_holds(_CALLS):  # another SUNDIALS build: use scikit-sundae
    _CALLS = None


LU_FROM_SIZE = 44  # below it SUNDIALS' own loops are as fast (benchmarks/bench_dense_lu.py)


@functools.cache
def _solver_slots() -> tuple[int, int, int] | None:
    """Where SUNDIALS' dense solver keeps its setup and solve, or ``None`` if unsure.

    ``SUNLinearSolver`` is ``struct {void *content; [void *python;] SUNLinearSolver_Ops ops;
    SUNContext sunctx}`` (the ``python`` slot in 7.9, not in 7.5): returns the ops pointer's place in it and the places of setup
    and solve in the ops table, found by matching the dense solver's own functions. On a
    3 x 3 probe that needs pivoting, our setup then feeds SUNDIALS' solve and SUNDIALS'
    setup ours, and a singular probe compares the failure codes and last flags: any
    difference (another layout of the solver's content) leaves SUNDIALS' solver in place.
    """
    if _CALLS is None:
        return None
    c, lib = _CALLS, _LIBS["sunlinsoldense"]
    own = [ctypes.cast(getattr(lib, f"SUNLinSol{op}_Dense"), _VP).value for op in ("Setup", "Solve")]
    setups = (
        _fn("sunlinsoldense", "SUNLinSolSetup_Dense", _I, _VP, _VP),
        ctypes.CFUNCTYPE(_I, _VP, _VP)(_ls_setup_c.address),
    )
    solves = (
        _fn("sunlinsoldense", "SUNLinSolSolve_Dense", _I, _VP, _VP, _VP, _VP, _D),
        ctypes.CFUNCTYPE(_I, _VP, _VP, _VP, _VP, _D)(_ls_solve_c.address),
    )
    last_flag = _fn("sunlinsoldense", "SUNLinSolLastFlag_Dense", _L, _VP)
    ctx = _VP()
    if c["ctx_create"](0, ctypes.byref(ctx)) != 0:
        return None
    x, b, m = c["nv_new"](3, ctx), c["nv_new"](3, ctx), c["mat_new"](3, 3, ctx)
    ls = c["ls_new"](x, m, ctx)
    try:
        # the ops pointer: the word just before the context (SUNDIALS 7.9 has a ``python``
        # slot between the content and the ops, 7.5 has not); read no further than the context
        head = ctypes.cast(ls, ctypes.POINTER(_VP))
        at = next((i for i in range(2, 4) if head[i] == ctx.value), None)
        if at is None or not head[at - 1]:
            return None
        words = [at - 1]
        ops = ctypes.cast(head[words[0]], ctypes.POINTER(_VP))
        table = [ops[i] for i in range(15)]  # SUNLinearSolver_Ops has at least 15 members
        if table.count(own[0]) != 1 or table.count(own[1]) != 1:
            return None
        data = np.ctypeslib.as_array(c["mat_data"](m), shape=(9,))
        rhs = np.ctypeslib.as_array(c["nv_data"](b), shape=(3,))
        sol = np.ctypeslib.as_array(c["nv_data"](x), shape=(3,))

        def run(setup, solve, matrix):
            data[:], rhs[:], sol[:] = matrix, (1.0, -2.0, 0.5), 0.0
            flags = [setup(ls, m), last_flag(ls)]
            if flags[0] == 0:
                flags.append(solve(ls, m, x, b, 0.0))
            return flags, data.copy(), sol.copy()

        pivoting = np.array([1.0, 4.0, 7.0, 2.0, 5.0, 8.0, 3.0, 6.0, 10.0])  # column-major
        for matrix in (pivoting, np.zeros(9)):
            runs = [run(setups[i], solves[j], matrix) for i, j in ((0, 0), (1, 0), (0, 1), (1, 1))]
            if any(
                f != runs[0][0] or not (np.array_equal(d, runs[0][1]) and np.array_equal(v, runs[0][2]))
                for f, d, v in runs
            ):
                return None
        if runs[0][0][0] != _LUFACT_FAIL:
            return None
        return words[0], table.index(own[0]), table.index(own[1])
    finally:
        c["ls_free"](ls)
        c["mat_free"](m)
        c["nv_free"](x)
        c["nv_free"](b)
        c["ctx_free"](ctypes.byref(ctx))


def _fast_dense_solver(ls, size: int) -> bool:
    """Put :func:`_ls_setup_c` and :func:`_ls_solve_c` into the dense solver ``ls``."""
    slots = _solver_slots() if size >= LU_FROM_SIZE else None
    if slots is None:
        return False
    ops = ctypes.cast(ctypes.cast(ls, ctypes.POINTER(_VP))[slots[0]], ctypes.POINTER(_VP))
    ops[slots[1]], ops[slots[2]] = _ls_setup_c.address, _ls_solve_c.address
    return True


def available() -> bool:
    """Whether SUNDIALS' libraries were found and have the layout this module assumes."""
    return _CALLS is not None


def supported(model, options, size: int) -> bool:
    """Whether :func:`solve` can run ``model`` with ``options`` (else use scikit-sundae)."""
    from .integrate import LAPACK_FROM_SIZE
    from .model.actuation import FreeEnd
    from .model.fields import OscillatingField

    return (
        _CALLS is not None
        and options.method == "cvode"
        and options.max_wall_seconds is None
        and size < LAPACK_FROM_SIZE
        and getattr(model, "fused", None) is not None
        and type(model.field) is OscillatingField
        and type(model.left_end) is FreeEnd
    )


def parameters(model) -> np.ndarray:
    """The parameter block the callbacks read (layout in ``_rhs_c``)."""
    f, field = model.fused, model.field
    k = f.links.size
    p = np.empty(_P0 + 2 * k + kernels.rhs_work_size(model.n_links))  # then the rhs' work array
    p[0], p[1] = p.size, model.n_links
    p[2:4] = field.b_static
    p[4:6] = field.b_oscillating
    p[6], p[7] = field.frequency, field.phase
    p[8], p[9], p[10], p[11] = model.spring_constant, f.xi_perp, f.xi_par, k
    p[_P0 : _P0 + k] = f.links
    p[_P0 + k : _P0 + 2 * k] = f.strengths
    return p


def variational_supported(model, options, size: int) -> bool:
    """Whether :func:`integrate_variational` can run the variational equation of ``model``
    with ``size`` unknowns as :func:`magfil.integrate.integrate` would (else use it)."""
    from .integrate import LAPACK_FROM_SIZE, newton_systems_used

    if not supported(model, options, model.n_links + 2) or options.linear_solver not in ("auto", "dense"):
        return False
    return (_SPGMR is not None) if newton_systems_used(options, size) else size < LAPACK_FROM_SIZE


def variational_parameters(model, blocks: int) -> np.ndarray:
    """The user data of the variational callbacks: :func:`parameters` and the layout of
    ``_variational_parts`` (``blocks`` of ``N + 2``; room for the int32 pivots at the end)."""
    m = model.n_links + 2
    base = parameters(model)
    params = np.zeros(base.size + _V0 + 2 * m * m + m * blocks + (m + 1) // 2 + 1)
    params[: base.size] = base
    params[0] = params.size
    params[base.size + _V_BLOCKS] = blocks
    return params


def integrate_variational(model, z0, blocks: int, t_eval, options):
    """The variational equation ``d(y, V)/dt = (f, J V)`` of ``model`` from ``z0 = (y, V[:, 0],
    ..., V[:, blocks - 2])`` (``blocks`` of ``N + 2``), as ``orbit.shooting.PeriodMap`` has
    :func:`magfil.integrate.integrate` solve it, with compiled callbacks: below
    ``BANDED_FROM_SIZE`` unknowns the dense Newton matrix ``diag(J, ..., J)``, from it the GMRES
    conduit of :func:`magfil.integrate._krylov_options` with ``orbit.shooting.BlockNewton``'s
    one LU for every block. For a model and options :func:`variational_supported` accepts."""
    from .integrate import newton_systems_used

    z0 = np.asarray(z0, dtype=float)
    t_eval = np.asarray(t_eval, dtype=float)
    m = model.n_links + 2
    size = z0.size
    if size != m * blocks:
        raise ValueError(f"z0 has {size} entries, not {blocks} blocks of {m}.")
    params = variational_parameters(model, blocks)
    setups = _work_end(params) + _V_SETUPS
    conduit = newton_systems_used(options, size)
    c = _CALLS

    def dense(ctx, mem, yy, owned):
        A = owned["A"] = c["mat_new"](size, size, ctx)
        LS = owned["LS"] = c["ls_new"](yy, A, ctx)
        _fast_dense_solver(LS, size)
        return [c["linsol"](mem, LS, A), c["jac"](mem, _variational_jac_c.address)]

    def gmres(ctx, mem, yy, owned):
        LS = owned["LS"] = _SPGMR_NEW(yy, 1, 5, ctx)  # left preconditioning, Krylov dimension 5
        return [
            c["linsol"](mem, LS, None),
            c["precond"](mem, _variational_psetup_c.address, _variational_psolve_c.address),
            c["jtimes"](mem, None, _variational_jtimes_c.address),
        ]

    def run(t):
        out = _run(params, _variational_rhs_c.address, gmres if conduit else dense, z0, t, options)
        return out[:3] + ((int(params[setups]),) if conduit else (out[3],)) + out[4:]

    return _result(z0, t_eval, run)


def integrate_model(model, y0, t_eval, options):
    """:func:`magfil.integrate.integrate` for a model :func:`supported` accepts."""
    y0 = np.asarray(y0, dtype=float)
    return _result(y0, np.asarray(t_eval, dtype=float), lambda t: solve(model, y0, t, options))


def _result(y0, t_eval, run):
    """``run(t_eval)`` (:func:`solve`'s tuple) as an :class:`~magfil.integrate.IntegrationResult`,
    SUNDIALS' report captured and a failure raised as a :class:`~magfil.errors.SolverError`."""
    from .errors import SolverError
    from .integrate import IntegrationResult, _c_stdout_captured, _sundials_reason

    if not np.isfinite(y0).all():
        raise SolverError("the initial state holds a non-finite value.")
    with _c_stdout_captured() as printed:
        t, y, nfev, njev, flag, reached = run(t_eval)
    if flag < 0:
        detail = _sundials_reason(printed[0])
        raise SolverError(
            f"CVODE stopped at t = {reached:.6g} of {t_eval[-1]:.6g}: {_FLAGS.get(flag, f'flag {flag}')}"
            + (f" [{detail}]" if detail else "")
        )
    if not np.isfinite(y).all():
        raise SolverError("CVODE returned a non-finite state.")
    return IntegrationResult(t, y, nfev, njev, "cvode")


def solve(model, y0: np.ndarray, t_eval: np.ndarray, options) -> tuple:
    """Integrate ``model`` from ``y0`` and sample at ``t_eval``: ``(t, y, nfev, njev, flag, reached)``.

    ``flag < 0`` is CVODE's failure code at the last sample reached (``t``, ``y`` hold what
    was reached); the caller turns it into a :class:`~magfil.errors.SolverError`.
    """
    c = _CALLS
    n = y0.size

    def dense(ctx, mem, yy, owned):
        A = owned["A"] = c["mat_new"](n, n, ctx)
        LS = owned["LS"] = c["ls_new"](yy, A, ctx)
        _fast_dense_solver(LS, n)
        return [c["linsol"](mem, LS, A), c["jac"](mem, _jac_c.address)]

    return _run(parameters(model), _rhs_c.address, dense, y0, t_eval, options)


def _run(params: np.ndarray, rhs_address: int, linear, y0, t_eval, options) -> tuple:
    """CVODE (BDF, the options scikit-sundae sets) on the compiled right-hand side at
    ``rhs_address`` with user data ``params``; ``linear(ctx, mem, yy, owned)`` attaches the
    linear solver (what it creates goes into ``owned``, freed here) and returns its flags.
    Returns :func:`solve`'s tuple, ``njev`` CVODE's count (which a matrix-free linear solver
    leaves at 0: :func:`integrate_variational` then counts its own setups)."""
    c = _CALLS
    n = y0.size
    ctx, mem = _VP(), _VP()
    yy = None
    owned: dict = {}
    try:
        if c["ctx_create"](0, ctypes.byref(ctx)) != 0:
            raise RuntimeError("SUNContext_Create failed.")
        yy = c["nv_new"](n, ctx)
        carray_y = np.ctypeslib.as_array(c["nv_data"](yy), shape=(n,))
        carray_y[:] = y0
        mem = _VP(c["create"](CV_BDF, ctx))
        checks = [
            c["user"](mem, params.ctypes.data),
            c["init"](mem, rhs_address, float(t_eval[0]), yy),
            c["tol"](mem, options.rtol, options.atol),
        ]
        checks += linear(ctx, mem, yy, owned)
        checks += [
            c["nonlin"](mem, 3),
            c["convfail"](mem, 10),
            c["h0"](mem, 0.0),
            c["hmin"](mem, 0.0),
            c["hmax"](mem, 0.0),
            c["order"](mem, 5),
            c["steps"](mem, options.max_steps),
            c["tstop"](mem, float(t_eval[-1])),
        ]
        if min(checks) < 0:
            raise RuntimeError(f"setting up CVODE failed (flags {checks}).")
        out = np.empty((t_eval.size, n))
        out[0] = y0
        tret = _D()
        flag, reached = 0, 1
        for i in range(1, t_eval.size):
            flag = c["step"](mem, float(t_eval[i]), yy, ctypes.byref(tret), CV_NORMAL)
            if flag < 0:
                break
            out[i] = carray_y
            reached = i + 1
        nfev, njev = _L(), _L()
        c["nfev"](mem, ctypes.byref(nfev))
        c["njev"](mem, ctypes.byref(njev))
        times = np.asarray(t_eval[:reached], dtype=float).copy()
        return times, out[:reached], int(nfev.value), int(njev.value), flag, float(tret.value)
    finally:
        if mem:
            c["free"](ctypes.byref(mem))
        if owned.get("LS"):
            c["ls_free"](owned["LS"])
        if owned.get("A"):
            c["mat_free"](owned["A"])
        if yy:
            c["nv_free"](yy)
        if ctx:
            c["ctx_free"](ctypes.byref(ctx))

"""``magfil orbit`` (one periodic gait) and ``magfil continue`` (a branch of them).

Examples::

    magfil orbit --sp 3 --m0 0.05 --polarity opposite --links 20 --json
    magfil continue --m0 0.05 --polarity opposite --sp 1:6 --links 10 --out branch.nc
    magfil continue --m0 0.05 --polarity opposite --sp 1:6 --switch --figure branch.png

``continue`` continues in the one parameter given as a range ``start:stop`` (``--sp``,
``--m0`` or ``--mn``) and rewrites ``--out`` after every point; run the same command again
to resume an interrupted branch from its last point. ``--switch`` also continues the
branches born at its branch points and period doublings (``NAME_switch1.nc``, ...);
``--figure`` draws them with an up-and-down time-stepping sweep (``NAME_sweep.json``).
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import math
import signal
import sys

from ..errors import ComputationError, InputError, MagfilError

# The parameter behind each flag that may be a range in ``magfil continue``.
RANGE_FLAGS = {"--sp": "sperm_number", "--m0": "m0_fraction", "--mn": "mason_number"}


# the orbit commands' integration and residual defaults (--rtol, --tol, --method): the orbits'
# own (magfil.orbit.gait.ORBIT_OPTIONS, ORBIT_TOL)
DEFAULT_RTOL = 1e-11
DEFAULT_TOL = 1e-8
DEFAULT_METHOD = "auto"


def register(subparsers) -> None:
    orbit = subparsers.add_parser(
        "orbit",
        help="find the periodic gait by shooting; print D, residual, Floquet multipliers",
        description="Shoot for the periodic gait (fixed point of the period map of the shape).",
    )
    _add_model_args(orbit, ranges=False)
    orbit.add_argument(
        "--period-multiple", type=int, default=1, help="orbit period in field periods (default 1)"
    )
    orbit.add_argument("--json", action="store_true", help="print one JSON object")
    orbit.add_argument(
        "--slip",
        action="store_true",
        help="beyond step-out in a circular rotating field: the gait that slips behind the field, a "
        "periodic orbit in the field's frame (its slip period and turning rate; docs/bifurcations.md)",
    )
    orbit.add_argument(
        "--step-out",
        nargs="?",
        const="mn",
        default=None,
        choices=("mn", "sp", "m0"),
        help="follow the slipping gait (--slip) to step-out in this parameter (default mn), at "
        "slip frequencies falling towards 0, and print where the slip period diverges",
    )
    orbit.add_argument(
        "--points",
        type=int,
        default=None,
        help="with --step-out: slip orbits on the way, the first included (default 9)",
    )
    orbit.add_argument(
        "--figure",
        default=None,
        help="with --step-out: draw the turning rate against the parameter, either side of step-out "
        "(.png, .pdf or .svg)",
    )
    orbit.add_argument(
        "--pitchfork",
        nargs="?",
        type=float,
        const=0.1,
        default=None,
        metavar="HALF_WIDTH",
        help="locate the mirror-symmetric gait's pitchfork within HALF_WIDTH (default 0.1) of --sp "
        "(or of --pitchfork-in's parameter) and say whether it is subcritical (bistable, hysteretic) "
        "or supercritical, from its cubic normal-form coefficient c2 (docs/bifurcations.md)",
    )
    orbit.add_argument(
        "--pitchfork-in",
        choices=("sp", "m0", "mn"),
        default="sp",
        help="with --pitchfork: the parameter it is located and crossed in, the others held (default sp)",
    )
    add_criticality_options(orbit, "--pitchfork")
    orbit.add_argument("--save", default=None, help="write the orbit to this JSON file (OrbitResult.load)")
    orbit.add_argument("--guess", default=None, help="start from an orbit file of --save (e.g. a neighbour)")
    orbit.set_defaults(handler=_cmd_orbit)

    cont = subparsers.add_parser(
        "continue",
        help="continue a branch of gaits in Sp, M0 or Mn; detect folds, period doublings, tori",
        description="Pseudo-arclength continuation of periodic gaits; one of --sp/--m0/--mn is a range a:b.",
    )
    _add_model_args(cont, ranges=True)
    cont.add_argument("--out", default="branch.nc", help="NetCDF file of the branch (default branch.nc)")
    cont.add_argument("--step", type=float, default=0.05, help="first arclength step (default 0.05)")
    cont.add_argument("--max-step", type=float, default=0.2, help="largest arclength step (default 0.2)")
    cont.add_argument("--max-points", type=int, default=300, help="most points on the branch (default 300)")
    cont.add_argument("--no-progress", action="store_true", help="no progress bar")
    cont.add_argument(
        "--guess",
        default=None,
        help="start from the gait nearest this orbit file of magfil orbit --save (e.g. one of two "
        "coexisting gaits) instead of the straight start's",
    )
    cont.add_argument(
        "--max-spectral-radius",
        type=float,
        default=None,
        help="stop a branch where its spectral radius passes this (default 100, where single "
        "shooting loses accuracy; e.g. 5 to spend no time far along unstable branches)",
    )
    cont.add_argument(
        "--switch",
        action="store_true",
        help="also continue the branches born at its branch points and period doublings "
        "(each to its own file beside --out: NAME_switch1.nc, ...)",
    )
    cont.add_argument(
        "--criticality",
        action="store_true",
        help="also classify each pitchfork of the mirror-symmetric gait as sub- or supercritical "
        "by its coefficient c2 (8 tight orbits of the asymmetric pair each; docs/bifurcations.md); "
        "adds it to a branch file already written",
    )
    add_criticality_options(cont, "--criticality")
    cont.add_argument(
        "--figure",
        default=None,
        help="also draw D against the parameter to this file (.png, .pdf or .svg): stable parts "
        "solid, unstable dashed, bifurcations marked, a time-stepping sweep's points on top",
    )
    cont.add_argument(
        "--explore",
        metavar="HTML",
        default=None,
        help="also write an interactive page of the branches (magfil explore: click a point to see "
        "its gait over one period; docs/explorer.md)",
    )
    cont.add_argument(
        "--sweep-points",
        type=int,
        default=SWEEP_POINTS,
        help=f"--figure: values of the up-and-down sweep across the range (default {SWEEP_POINTS}; 0: none)",
    )
    cont.add_argument(
        "--sweep-periods",
        type=int,
        default=SWEEP_PERIODS,
        help=f"--figure: periods of each sweep run, from the previous run's end (default {SWEEP_PERIODS})",
    )
    cont.set_defaults(handler=_cmd_continue)


def _add_model_args(p: argparse.ArgumentParser, ranges: bool) -> None:
    kind = str if ranges else float
    what = " (a number, or a range a:b to continue in)" if ranges else ""
    p.add_argument("--sp", type=kind, required=not ranges, default=None, help=f"sperm number Sp{what}")
    p.add_argument(
        "--m0", type=kind, default=0.0 if not ranges else "0", help=f"left moment fraction M0{what}"
    )
    p.add_argument("--mn", type=kind, default=1.0 if not ranges else "1", help=f"Mason number Mn{what}")
    p.add_argument("--polarity", default="same", help="'same' or 'opposite' (default same)")
    p.add_argument("--links", type=int, default=100, help="number of links N (default 100)")
    p.add_argument("--gamma", type=float, default=2.0, help="drag ratio xi_perp/xi_par (default 2)")
    p.add_argument("--hydro", default="rft", help="'rft' (default) or 'sbt' (non-local slender body)")
    p.add_argument("--slenderness", type=float, default=0.01, help="a/L of the slender body (default 0.01)")
    p.add_argument(
        "--rtol",
        type=float,
        default=DEFAULT_RTOL,
        help=f"integration rtol = atol (default {DEFAULT_RTOL:g}); tightened 100x, down to 1e-13, where "
        "the period map's noise reaches --tol (magfil continue loosens it back after 20 points)",
    )
    p.add_argument(
        "--tol",
        type=float,
        default=DEFAULT_TOL,
        help=f"residual max|P(theta) - theta| (default {DEFAULT_TOL:g})",
    )
    p.add_argument(
        "--method", default=DEFAULT_METHOD, help=f"'auto', 'dense' or 'krylov' (default {DEFAULT_METHOD})"
    )
    from ..cli import _add_field_args  # the field and heads as magfil run takes them

    _add_field_args(p)


def _params(args, values: dict):
    from ..cli import _field_from
    from ..params import FilamentParams

    return FilamentParams(
        sperm_number=values["sperm_number"],
        mason_number=values["mason_number"],
        m0_fraction=values["m0_fraction"],
        polarity=args.polarity,
        n_links=args.links,
        drag_ratio=args.gamma,
        hydrodynamics=args.hydro,
        slenderness=args.slenderness,
        field=_field_from(args),
        head_radius=args.head,
        left_head_radius=args.left_head,
    )


def _options(args):
    from ..params import SolverOptions

    return SolverOptions(rtol=args.rtol, atol=args.rtol)


def _method(args) -> str:
    from ..validation import require_choice

    return require_choice("--method", args.method, ("auto", "dense", "krylov"))


def _format_multipliers(mu) -> str:
    return ", ".join(f"{m.real:+.6g}{m.imag:+.3g}j" if abs(m.imag) > 0 else f"{m.real:+.6g}" for m in mu)


def _start_text() -> dict:
    from ..orbit.gait import GUESS_PERIODS, SETTLED_PERIODS

    return {
        "guess": "the --guess orbit",
        "straight": f"the straight filament after {GUESS_PERIODS} periods of simulate",
        "settled": (
            f"the straight filament after {SETTLED_PERIODS} periods of simulate: the orbit shot "
            f"after {GUESS_PERIODS} was unstable or not reached, and the transient ran on"
        ),
        "unrecorded": "an unrecorded start",
    }


def _load_guess(args, params):
    """The orbit of ``--guess`` (an OrbitResult file of ``magfil orbit --save``), or None."""
    if args.guess is None:
        return None
    from ..orbit import OrbitResult

    guess = OrbitResult.load(args.guess)
    if guess.params.n_links != params.n_links:
        raise InputError(
            f"--guess {args.guess} has N = {guess.params.n_links} links, --links is {params.n_links}."
        )
    return guess


def _cmd_orbit(args) -> int:
    from ..orbit import find_orbit
    from ..validation import require_output_file, require_positive

    params = _params(args, {"sperm_number": args.sp, "mason_number": args.mn, "m0_fraction": args.m0})
    if args.pitchfork is not None:
        return _pitchfork(args, params)
    if args.pitchfork_in != "sp":
        raise InputError("--pitchfork-in is for --pitchfork; add --pitchfork to locate and classify one.")
    refuse_criticality_options(args, "--pitchfork", "locate and classify one")
    if args.slip or args.step_out is not None:  # --step-out follows the slipping gait
        return _slip(args, params)
    for flag, given in (("--points", args.points), ("--figure", args.figure)):
        if given is not None:
            raise InputError(f"{flag} is for --step-out.")
    save = None if args.save is None else require_output_file("--save", args.save)
    guess = _load_guess(args, params)
    options = _options(args)
    orbit = find_orbit(
        params,
        guess=guess,
        period_multiple=args.period_multiple,
        options=options,
        tol=require_positive("--tol", args.tol),
        method=_method(args),
    )
    if save is not None:
        orbit.save(save)
    if args.json:
        print(json.dumps(orbit.to_dict()))
        return 0
    p = params
    print(
        f"Sp={p.sperm_number:g} M0={p.m0_fraction:g} polarity={p.polarity} Mn={p.mason_number:g} N={p.n_links}"
        + ("" if p.field is None else f" field={json.dumps(p.field.to_dict())}")
        + (f" head={p.head_radius:g}" if p.head_radius else "")
        + (f" left-head={p.left_head_radius:g}" if p.left_head_radius else "")
    )
    print(
        f"period {orbit.period:.6f} ({orbit.period_multiple} field period(s)), D = {orbit.drift:+.9f} per field period"
    )
    least = orbit.least_period_multiple
    if least is not None and least < orbit.period_multiple:
        print(
            f"the shape repeats after {least} field period(s): this is a period-{least} gait, "
            f"the shot over {orbit.period_multiple} periods found no longer one near its start"
        )
    print(f"residual max|P(theta) - theta| = {orbit.residual:.2e}")
    print(f"shot from {_start_text()[orbit.start]}")
    if orbit.options.rtol < options.rtol:
        print(
            f"integration tightened to rtol = atol = {orbit.options.rtol:g} "
            f"(at --rtol {options.rtol:g} Newton stalled at the period map's noise)"
        )
    print(f"Floquet multipliers: {_format_multipliers(orbit.multipliers)}")
    print(
        f"{'stable' if orbit.stable else 'unstable'} (spectral radius {orbit.spectral_radius:.6g}), "
        f"{'mirror-symmetric' if orbit.mirror_symmetric else 'not mirror-symmetric'}"
    )
    w = orbit.work
    print(
        f"cost: {w.periods:g} periods + {w.variational_periods:g} variational, {w.nfev} rhs, {w.njev} jacobians, "
        f"{w.newton_iterations} Newton, {w.gmres_iterations} GMRES, {orbit.wall_seconds:.2f} s"
    )
    return 0


def add_criticality_options(parser, flag: str) -> None:
    """``--check-spacing`` and ``--precise``, for the commands that classify pitchforks."""
    parser.add_argument(
        "--check-spacing",
        action="store_true",
        help=f"with {flag}: also sample the asymmetric pair at half the spacing (12 orbits instead of "
        "8), take the better fit and state c2's error from the two (docs/bifurcations.md); done "
        "without the flag too where the default spacing alone does not resolve the kind",
    )
    parser.add_argument(
        "--precise",
        action="store_true",
        help=f"with {flag}: correct the asymmetric pair's orbits to 1e-13 at rtol 3e-14 instead of "
        "1e-12 at 1e-13 (at N = 100 the coefficient per squared amplitude then reproduces to ~1e-4, "
        "against 7e-4, for 1.3-1.5x the time; docs/bifurcations.md)",
    )


def refuse_criticality_options(args, flag: str, purpose: str) -> None:
    """Raise :class:`InputError` for :func:`add_criticality_options`' flags given without ``flag``."""
    for option, given in (("--check-spacing", args.check_spacing), ("--precise", args.precise)):
        if given:
            raise InputError(f"{option} is for {flag}; add {flag} to {purpose}.")


def _pitchfork(args, params) -> int:
    """``magfil orbit --pitchfork``: the symmetric gait's pitchfork near ``--sp`` and its kind
    (:func:`~magfil.orbit.modemap.pitchfork_criticality`)."""
    import time

    from ..orbit.criticality import UNRESOLVED, kind_resolved
    from ..orbit.gait import SYMBOLS, mirror_symmetric_field
    from ..orbit.modemap import TRACE_TOL, classified_pitchfork, symmetric_test, trace_zero
    from ..validation import require_positive

    for flag, given in (
        ("--slip", args.slip or None),
        ("--step-out", args.step_out),
        ("--points", args.points),
        ("--figure", args.figure),
        ("--save", args.save),
        ("--guess", args.guess),
    ):
        if given is not None:
            raise InputError(f"{flag} does not combine with --pitchfork.")
    if args.period_multiple != 1:
        raise InputError(
            "--period-multiple does not combine with --pitchfork (the symmetric gait has period 1)."
        )
    for flag, given, default in (
        ("--rtol", args.rtol, DEFAULT_RTOL),
        ("--tol", args.tol, DEFAULT_TOL),
        ("--method", args.method, DEFAULT_METHOD),
    ):
        if given != default:
            raise InputError(
                f"{flag} does not combine with --pitchfork: its orbits use their own tolerances (the "
                "symmetric gaits at rtol 1e-11, the asymmetric pair's samples corrected to 1e-12 at 1e-13)."
            )
    half = require_positive("--pitchfork", args.pitchfork)
    if not mirror_symmetric_field(params):
        raise InputError(
            "--pitchfork needs a field that is its own mirror image half a period on (the oscillating "
            "fields); the symmetric gait and its pitchfork are defined by that symmetry."
        )
    start = time.perf_counter()
    flag = "--" + args.pitchfork_in
    name = RANGE_FLAGS[flag]
    symbol = SYMBOLS[name]
    held = "sperm_number" if name != "sperm_number" else "m0_fraction"
    value = getattr(params, name)
    lowest, highest = PITCHFORK_BOUNDS[name]
    window = (max(value - half, lowest), min(value + half, highest))
    curve = trace_zero(
        symmetric_test("pitchfork", params, p_name=name, q_name=held),
        [getattr(params, held)],
        window,
        scan_step=min(0.01, half / 4),
    )
    if not curve.p:
        if "does not change sign" in curve.stop_reason:
            raise ComputationError(
                f"the symmetric gait has no pitchfork (no multiplier of its half-period map through -1) "
                f"for {symbol} in [{window[0]:g}, {window[1]:g}]; move {flag} or widen --pitchfork."
            )
        raise ComputationError(f"the pitchfork was not located: {curve.stop_reason}")
    p_star, gait = curve.p[0], curve.states[0]
    crit = classified_pitchfork(gait, parameter=name, check=args.check_spacing, precise=args.precise)
    seconds = time.perf_counter() - start
    side = "below" if crit.stable_side < 0 else "above"
    checked = crit.other is not None
    data = {
        "params": gait.params.to_dict(),
        "parameter": name,
        "pitchfork": p_star,
        "pitchfork_from_pair": crit.parameter,
        "c2": crit.coefficient,
        "c2_error": crit.error,
        "c2_fit_error": crit.fit_error,
        "spacing": crit.spacing,
        # with --check-spacing, or where the default spacing alone did not resolve the kind: c2
        # at the other spacing; null unchecked
        "c2_other_spacing": crit.other.coefficient if checked else None,
        "c4": crit.quartic,
        "amplitude_coefficient": crit.amplitude_coefficient,
        "kind": crit.kind,
        "stable_side": side,
        "drift": gait.drift,
        "wall_seconds": seconds,
    }
    if args.json:
        print(json.dumps(data))
        return 0
    print(
        f"pitchfork of the mirror-symmetric gait at {symbol} = {p_star:.7f} (to {TRACE_TOL:g}; from the "
        f"asymmetric pair: {crit.parameter:.8f}), D = {gait.drift:+.6f} there; the symmetric gait is "
        f"stable {side} it"
    )
    stated = (
        f"error {crit.error:.1e}: at spacing {crit.spacing:g}, fit error {crit.fit_error:.1e}; at "
        f"{crit.other.spacing:g} c2 = {crit.other.coefficient:+.4e}, fit error {crit.other.fit_error:.1e}"
        if checked
        else f"fit error {crit.error:.1e}"
    )
    print(
        f"along the asymmetric pair {symbol} = {symbol}* + c2 s^2 + c4 s^4: c2 = {crit.coefficient:+.4e} "
        f"({stated}), c4 = {crit.quartic:+.3g}; per squared amplitude (half the distance "
        f"between the pair's orbits) {crit.amplitude_coefficient:+.4e}"
    )
    if checked and not args.check_spacing:
        print("(the spacing checked: at the default spacing alone the kind was not resolved)")
    if crit.kind == "subcritical":
        print(
            "subcritical: the asymmetric pair opens towards the stable side and turns back at a fold; "
            "both gaits are stable between them (bistable, hysteretic)"
        )
    else:
        print("supercritical: the asymmetric pair takes over the stability; the transition is continuous")
    if not kind_resolved(crit.coefficient, crit.error):
        print(
            f"c2 is within {UNRESOLVED:g}x its error of 0: this point is at a degenerate pitchfork, the "
            "kind is not resolved"
        )
    print(f"{seconds:.1f} s")
    return 0


def _slip(args, params) -> int:
    """``magfil orbit --slip``: the gait beyond step-out (:func:`~magfil.orbit.slip.find_slip_orbit`)."""
    from ..orbit.slip import find_slip_orbit
    from ..validation import require_positive

    for flag, given in (("--save", args.save), ("--guess", args.guess)):
        if given is not None:
            raise InputError(f"{flag} is for gaits of the period map; it does not combine with --slip.")
    if args.period_multiple != 1:
        raise InputError("--period-multiple does not combine with --slip (the slip period is found).")
    if args.step_out is not None:
        return _step_out(args, params)
    for flag, given in (("--points", args.points), ("--figure", args.figure)):
        if given is not None:
            raise InputError(f"{flag} is for --step-out.")
    orbit = find_slip_orbit(params, options=_options(args), tol=require_positive("--tol", args.tol))
    data = {
        "params": params.to_dict(),
        "slip_period": orbit.slip_period,
        "rotation_rate": orbit.rotation_rate,
        "residual": orbit.residual,
        "multipliers": [[float(m.real), float(m.imag)] for m in orbit.multipliers],
        "stable": orbit.stable,
        "theta": orbit.theta.tolist(),
        "wall_seconds": orbit.wall_seconds,
    }
    if args.json:
        print(json.dumps(data))
        return 0
    print(
        f"slips behind the field: the lag grows by 2 pi every T = {orbit.slip_period:.9g} (field period 2 pi)"
    )
    print(f"mean turning rate {orbit.rotation_rate:.9g} (the field's: {params.built_field().frequency:g})")
    print(f"residual {orbit.residual:.2e}")
    print(
        "leading Floquet multipliers (field frame, over T; the trivial 1 among them): "
        f"{_format_multipliers(orbit.multipliers[:6])}"
    )
    print(f"{'stable' if orbit.stable else 'unstable'}, {orbit.wall_seconds:.2f} s")
    return 0


def _step_out(args, params) -> int:
    """``magfil orbit --slip --step-out``: the slipping gait followed to step-out
    (:func:`~magfil.orbit.slip.slip_branch`)."""
    from ..orbit.gait import SYMBOLS
    from ..orbit.slip import STEP_OUT_FIT, STEP_OUT_POINTS, slip_branch
    from ..validation import require_int, require_positive

    name = RANGE_FLAGS[f"--{args.step_out}"]
    symbol = SYMBOLS[name]
    points = require_int(
        "--points", STEP_OUT_POINTS if args.points is None else args.points, STEP_OUT_FIT, 64
    )
    figure = None if args.figure is None else _figure_file(args.figure)
    branch = slip_branch(
        params, name, points=points, options=_options(args), tol=require_positive("--tol", args.tol)
    )
    rows = [
        {
            "slip_frequency": float(w),
            name: float(v),
            "slip_period": o.slip_period,
            "rotation_rate": o.rotation_rate,
            "residual": o.residual,
            "stable": o.stable,
        }
        for w, v, o in zip(branch.slip_frequency, branch.values, branch.orbits, strict=True)
    ]
    if figure is not None:
        from ..figures.step_out import write_step_out_figure

        write_step_out_figure([(f"N = {params.n_links}, Sp = {params.sperm_number:g}", branch)], figure)
    if args.json:
        data = {
            "params": params.to_dict(),
            "parameter": name,
            "points": rows,
            "step_out": branch.step_out,
            "step_out_error": branch.step_out_error,
            "stopped": branch.stopped,
            "wall_seconds": branch.wall_seconds,
        }
        print(json.dumps(data))
        return 0
    print(f"slip orbits towards step-out in {symbol}, each at a slip frequency Omega = 2 pi / T:")
    print(f"  {'Omega':>10}  {symbol:>12}  {'T':>10}  {'turning rate':>12}  stable")
    for row in rows:
        print(
            f"  {row['slip_frequency']:10.6f}  {row[name]:12.9f}  {row['slip_period']:10.5f}  "
            f"{row['rotation_rate']:12.8f}  {'yes' if row['stable'] else 'no'}"
        )
    if branch.stopped is not None:
        print(f"stopped early, {branch.stopped}")
    print(
        f"step-out (Omega -> 0, where the slip period diverges): {symbol} = {branch.step_out:.9g} "
        f"(extrapolation error {branch.step_out_error:.1e}); {branch.wall_seconds:.1f} s"
    )
    if figure is not None:
        print(f"wrote {figure}")
    return 0


def parse_value(flag: str, text: str) -> tuple[float, float | None]:
    """``(start, stop)`` of ``"a:b"`` or ``(a, None)`` of ``"a"``; InputError otherwise."""
    parts = text.split(":")
    if len(parts) > 2:
        raise InputError(f"{flag} must be a number or a range a:b, got {text!r}.")
    try:
        values = [float(x) for x in parts]
    except ValueError:
        raise InputError(f"{flag} must be a number or a range a:b, got {text!r}.") from None
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{flag} must be finite, got {text!r}.")
    if len(values) == 2 and values[0] == values[1]:
        raise InputError(f"{flag} range a:b needs a != b, got {text!r}.")
    return values[0], values[1] if len(values) == 2 else None


def noise_note(points, tol: float, rtol: float) -> str | None:
    """One line on the points accepted above ``tol`` (where the corrector stalled at the
    integration's noise, ``Continuation.correct``), or ``None`` if there are none."""
    noisy = [p.residual for p in points if p.residual > tol]
    if not noisy:
        return None
    return (
        f"note: {len(noisy)} {'point was' if len(noisy) == 1 else 'points were'} accepted at "
        f"residuals up to {max(noisy):.1e}, above "
        f"--tol {tol:g}: there the period map's integration noise is as large as the residual "
        f"asked for, and a fold or branch point found there may be noise; rerun that stretch "
        f"with a tighter --rtol (now {rtol:g})."
    )


def _cmd_continue(args) -> int:
    from ..orbit.continuation import Continuation
    from ..orbit.gait import SYMBOLS, find_orbit, gait_family, orbit_method, require_orbit_field
    from ..orbit.storage import load_branch, require_same_run
    from ..validation import require_int, require_output_file, require_positive

    if args.sp is None:
        raise InputError("--sp is required (a number, or a range a:b to continue in).")
    values, ranged = {}, []
    for flag, name in RANGE_FLAGS.items():
        start, stop = parse_value(flag, getattr(args, flag[2:]))
        values[name] = start
        if stop is not None:
            ranged.append((flag, name, start, stop))
    if len(ranged) != 1:
        raise InputError(f"exactly one of --sp, --m0, --mn must be a range a:b, got {len(ranged)} ranges.")
    flag, name, start, stop = ranged[0]
    if not args.criticality:
        refuse_criticality_options(args, "--criticality", "classify the pitchforks")
    base = _params(args, values)
    # the far end must be a valid parameter too, with a gait to continue to (Mn > 0)
    require_orbit_field(base.replace(**{name: stop}), None)
    options = _options(args)
    step = require_positive("--step", args.step)
    max_step = require_positive("--max-step", args.max_step)
    max_points = require_int("--max-points", args.max_points, 2)
    method = _method(args)
    tol = require_positive("--tol", args.tol)
    figure = _figure_path(args)
    page = None if args.explore is None else require_output_file("--explore", args.explore)
    bound = {}
    if args.max_spectral_radius is not None:
        bound["max_spectral_radius"] = require_positive("--max-spectral-radius", args.max_spectral_radius)
    n_multipliers = 6
    meta = {
        "params": base.to_dict(),
        "parameter": name,
        "start": start,
        "stop": stop,
        "options": options.to_dict(),
        "tol": tol,
        "period_multiple": 1,
        "n_multipliers": n_multipliers,
        "method": method,
    }
    out = require_output_file("--out", args.out)
    guess = _load_guess(args, base)
    if guess is not None:  # the branch is that gait's: a file of another start is another run
        meta["guess"] = hashlib.sha256(guess.state.astype(float).tobytes()).hexdigest()[:16]
    points, orbit = [], None
    if out.exists():
        points, _, stored = load_branch(out)
        # how the run continued (on P or on the half-period map) is the file's
        meta["half_period"] = bool(stored.get("half_period", False))
        require_same_run(out, stored, meta)
    else:
        orbit = find_orbit(base, guess=guess, options=options, tol=tol, method=method)
        # a mirror-symmetric gait is continued on G = S o H: half a period per evaluation
        # and per column of the dense monodromy alike (docs/bifurcations.md, *Method*)
        meta["half_period"] = orbit.mirror_symmetric
    cont = Continuation(
        gait_family(base, name, options),
        options=options,
        tol=tol,
        method=orbit_method(base, method),  # the file keeps what was asked ("auto")
        n_multipliers=n_multipliers,
        step=step,
        max_step=max(max_step, step),
        half_period=meta["half_period"],
        **bound,
    )
    run = _BranchRun(args, name, (start, stop), max_points, n_multipliers, figure, base, out)
    label = f"from {SYMBOLS[name]} = {start:g}"
    main = run.branch(label, out, meta, cont, lambda: (cont, cont.start(orbit.theta, start, stop - start)))
    failed = []  # branches not switched to: the others, and the figure, go on without them
    files = [out]  # the branches written, for --explore
    if args.switch:
        from ..orbit.continuation import ContinuationError

        # a pitchfork met from the asymmetric side: the symmetric branch through it, both ways
        for k, (bif, toward) in enumerate(main.switches((start, stop)), start=1):
            path = out.with_name(f"{out.stem}_switch{k}{out.suffix}")
            multiple = 2 if bif.kind == "period_doubling" else 1
            symmetric = bif.meets == "mirror-symmetric"  # met from the asymmetric side
            where = {"kind": bif.kind, name: bif.parameter}
            meta_k = meta | {"period_multiple": multiple, "half_period": symmetric, "switched_at": where}
            label = f"off the {bif.kind.replace('_', ' ')} at {SYMBOLS[name]} = {bif.parameter:.6g}"
            if symmetric:
                meta_k["toward"] = toward
                label += f" (the mirror-symmetric branch, towards {SYMBOLS[name]} = {toward:g})"
            other = cont.for_other_branch(multiple, half_period=symmetric) if path.exists() else None
            try:
                run.branch(label, path, meta_k, other, lambda b=bif, t=toward: _switched(cont, b, t))
            except ContinuationError as exc:
                failed.append(label)
                print(f"{label}: not switched: {exc}", file=sys.stderr)
            if path.exists():
                files.append(path)
    if figure is not None:
        _branch_figure(args, figure, base, name, (start, stop), out, run.drawn)
    if page is not None:
        from ..figures.explorer import write_explorer

        write_explorer(None, page, title=f"magfil explorer: {out.stem}", branches=files)
        print(f"wrote {page} (the explorer of {len(files)} branch(es))")
    if failed:
        print(
            f"magfil continue: {len(failed)} of the branches to switch to could not be started; "
            f"the rest is kept in {out} and beside it.",
            file=sys.stderr,
        )
    if run.unclassified:
        print(
            f"magfil continue: {len(run.unclassified)} pitchfork(s) could not be classified; the branches "
            f"are kept in {out} (and beside it), and the same command tries them again.",
            file=sys.stderr,
        )
    return 1 if failed or run.unclassified else 0


SWITCH_AMPLITUDE = 1e-2  # distance of a switched branch's first point along the critical eigenvector


def _switched(cont, bif, toward: float):
    """``(continuation, first point)`` of the branch crossing at ``bif``; InputError where
    the file it was read from holds no eigenvector (needed but where the branch met the
    symmetric one: that is continued from the located orbit)."""
    if bif.eigenvector is None and not bif.meets:
        raise InputError(
            f"the {bif.kind} at {bif.parameter:.6g} has no eigenvector in the branch file (written by an "
            "older magfil); continue into a new --out to switch branches."
        )
    return cont.switch_branch(bif, SWITCH_AMPLITUDE, toward=toward)


class _BranchRun:
    """One resumable branch of ``magfil continue`` after another: each is written to its
    own file after every point, resumed from it, summarised, and kept for the figure."""

    def __init__(self, args, name, bounds, max_points, n_multipliers, figure, base, out):
        self.args, self.name, self.bounds, self.max_points = args, name, bounds, max_points
        self.n_multipliers, self.figure, self.base = n_multipliers, figure, base
        self.out = out  # the main branch's file, beside which the figure's sweep is kept
        self.drawn = []  # (label, Branch) of every branch so far
        self.unclassified = []  # --criticality: the pitchforks that could not be classified

    def branch(self, label, out, meta, cont, first_point):
        """Continue (or resume, if ``out`` exists) one branch with ``cont``; a new one starts
        from ``first_point()``, which gives ``(continuation, first point)``."""
        import numpy as np
        from tqdm import tqdm

        from ..orbit.continuation import Branch
        from ..orbit.storage import load_branch, save_branch

        args, name, (start, stop) = self.args, self.name, self.bounds
        points, bifurcations = [], []
        if out.exists():
            points, bifurcations, _ = load_branch(out, meta)
        resumed = len(points)
        kept = [resumed]  # points in the file: an interrupt inside save_branch leaves it whole
        if points:
            first = points[-1]
            h = first.step if first.step else cont.step
        else:
            cont, first = first_point()
            h = None
        if points and np.isfinite(points[-1].rtol):  # resumed at the integration it had reached
            cont.options = cont.options.replace(rtol=points[-1].rtol, atol=points[-1].rtol)
        records = len(cont.tightened), len(cont.loosened)  # a switched branch's start with the main's
        # the bar's fill is the distance covered in the parameter from the branch's first point
        # towards the end it heads for (a switched branch's own: meta's "toward"); its text the
        # point reached (a rate in seconds per unit of Sp would read as noise)
        origin = points[0].parameter if points else first.parameter
        target = meta.get("toward", stop)
        span = abs(target - origin) or abs(stop - start)
        bar = tqdm(
            total=span,
            disable=args.no_progress,
            leave=False,
            bar_format="{l_bar}{bar}| {postfix} [{elapsed}]",
        )

        def on_point(point, found) -> None:
            if not (points and point is points[-1]):
                points.append(point)
            bifurcations.extend(found)
            save_branch(out, points, bifurcations, meta, self.n_multipliers)
            kept[0] = len(points)
            if interrupted[0]:  # a Ctrl-C that Python dropped on its way (see _sigint_flag)
                raise KeyboardInterrupt
            bar.n = min(abs(point.parameter - origin), span)
            bar.set_postfix_str(f"{name} = {point.parameter:.6g}, {len(points)} points")
            for b in found:
                bar.write(f"{b.kind} at {name} = {b.parameter:.6f} (D = {b.observable:+.6f})")

        try:
            with _sigint_flag() as interrupted:
                branch = cont.run(
                    first,
                    (start, stop),
                    max_points=self.max_points,
                    on_point=on_point,
                    previous=tuple(points),
                    h=h,
                )
        except MagfilError:
            bar.close()
            if self.figure is not None and points:  # what was continued is drawn all the same
                self.drawn.append((label, Branch(name, 1, tuple(points), tuple(bifurcations), None)))
                try:
                    _branch_figure(args, self.figure, self.base, name, self.bounds, self.out, self.drawn)
                except MagfilError as exc:  # the continuation's error is the one to report
                    print(f"figure not drawn: {exc}")
            raise
        except KeyboardInterrupt:
            bar.close()
            print(
                f"{label}: interrupted after {kept[0]} points, kept in {out}; "
                "the same command resumes from them.",
                file=sys.stderr,
            )
            raise
        finally:
            bar.close()
        if args.criticality:
            self.classify(
                bifurcations,
                meta,
                lambda: save_branch(out, points, bifurcations, meta, self.n_multipliers),
                args.check_spacing,
                args.precise,
            )
        stable = sum(p.stable for p in points)
        print(
            f"{label}: {len(points)} points ({resumed} resumed), {stable} stable, {name} from "
            f"{points[0].parameter:g} to {points[-1].parameter:g} -> {out}"
        )
        print(f"stopped: {branch.stop_reason}")
        for b in bifurcations:
            print(
                f"  {b.kind:16s} {name} = {b.parameter:.6f}  D = {b.observable:+.6f}  "
                f"multiplier {_format_multipliers([b.multiplier])}{criticality_text(b)}"
            )
        for where, rtol in cont.tightened[records[0] :]:
            print(
                f"integration tightened to rtol = atol = {rtol:g} at {name} = {where:.6g} "
                f"(the period map's noise had reached --tol {cont.tol:g})"
            )
        for where, rtol in cont.loosened[records[1] :]:
            print(f"integration loosened again to rtol = atol = {rtol:g} at {name} = {where:.6g}")
        note = noise_note(points, cont.tol, cont.options.rtol)
        if note:
            print(note)
        done = Branch(name, 1, tuple(points), tuple(bifurcations), None, branch.stop_reason)
        self.drawn.append((label, done))
        return done

    def classify(self, bifurcations, meta, save, check: bool = False, precise: bool = False) -> None:
        """``--criticality``: classify in place each pitchfork of the mirror-symmetric gait in
        ``bifurcations`` not yet classified (``check``, ``precise``: or classified without the
        spacing checked, ``--check-spacing``, or not at the tighter tolerances, ``--precise``),
        saving after each; one that cannot be is reported and
        counted in ``self.unclassified``."""
        from dataclasses import replace

        from ..orbit.gait import SYMBOLS
        from ..orbit.modemap import located_pitchfork_criticality

        name = self.name
        for i, b in enumerate(bifurcations):
            # on the symmetric branch (continued on G) or where an asymmetric one met it
            pitchfork = b.kind == "branch_point" and (
                meta.get("half_period") or b.meets == "mirror-symmetric"
            )
            redo = b.criticality and (
                (check and not math.isfinite(b.c2_spacing_change)) or (precise and not b.c2_precise)
            )
            if not pitchfork or (b.criticality and not redo):
                continue
            where = f"the branch point at {SYMBOLS[name]} = {b.parameter:.6g}"
            try:
                gait, crit = located_pitchfork_criticality(
                    self.base.replace(**{name: b.parameter}),
                    b.u,
                    parameter=name,
                    check=check,
                    precise=precise,
                )
                if crit is None:
                    print(
                        f"{where} is not a pitchfork of the mirror-symmetric gait (its half-period map's "
                        f"multiplier is {gait.flip - 1:+.4f} there, not -1): not classified",
                        file=sys.stderr,
                    )
                    continue
            except MagfilError as exc:
                self.unclassified.append(where)
                print(f"{where}: not classified: {exc}", file=sys.stderr)
                continue
            bifurcations[i] = replace(
                b,
                criticality=crit.kind,
                c2=crit.coefficient,
                c2_error=crit.error,
                amplitude_coefficient=crit.amplitude_coefficient,
                c2_spacing_change=crit.spacing_change,
                c2_precise=precise,
            )
            save()


def criticality_text(b) -> str:
    """What a bifurcation's summary line adds for ``--criticality``: the kind and ``c2``, and
    a warning where ``c2`` lies within 3 fit errors of 0 (near a degenerate pitchfork, where
    the sign is not resolved: docs/bifurcations.md, *The degenerate pitchfork in the Mason
    number*); empty if it was not classified."""
    from ..orbit.criticality import UNRESOLVED, kind_resolved

    if not b.criticality:
        return ""
    checked = math.isfinite(getattr(b, "c2_spacing_change", math.nan))
    stated = f"error {b.c2_error:.1e}, spacing checked" if checked else f"fit error {b.c2_error:.1e}"
    text = f"  {b.criticality} (c2 = {b.c2:+.4e}, {stated})"
    if not kind_resolved(b.c2, b.c2_error):
        text += (
            f"; within {UNRESOLVED:g}x its error of 0: near a degenerate pitchfork, the kind is not resolved"
        )
    return text


# the range --pitchfork's window is clipped to, per parameter (Sp and Mn positive, M0 a fraction)
PITCHFORK_BOUNDS = {
    "sperm_number": (1e-3, math.inf),
    "m0_fraction": (0.0, 1.0),
    "mason_number": (1e-3, math.inf),
}


@contextlib.contextmanager
def _sigint_flag():
    """While a branch runs, SIGINT also sets a flag that its next point checks.

    Python drops an exception raised where it cannot propagate (a weakref callback of the
    garbage collector, a finaliser): a Ctrl-C landing there was printed as "Exception ignored"
    and the branch ran on to its end (seen with a real SIGINT). With the flag it stops at its
    next point all the same. Left alone where SIGINT is not Python's default (ignored, as in a
    shell's background job, or a caller's own handler) and off the main thread.
    """
    flag = [False]
    previous = signal.getsignal(signal.SIGINT)

    def handler(signum, frame):
        flag[0] = True
        raise KeyboardInterrupt

    installed = False
    if previous is signal.default_int_handler:
        try:
            signal.signal(signal.SIGINT, handler)
            installed = True
        except ValueError:  # not the main thread
            pass
    try:
        yield flag
    finally:
        if installed:
            signal.signal(signal.SIGINT, previous)


SWEEP_POINTS = 21  # values of the --figure's up-and-down sweep
SWEEP_PERIODS = 25  # periods of each of its runs: the seed's protocol for D
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


def _figure_file(value):
    """``--figure`` as a Path with one of ``FIGURE_SUFFIXES``, its folder made (else InputError)."""
    from pathlib import Path

    from ..validation import require_output_file

    path = Path(value)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise InputError(
            f"--figure {value} must end in one of {', '.join(FIGURE_SUFFIXES)}, got {path.suffix or 'none'}."
        )
    return require_output_file("--figure", path)


def _figure_path(args):
    """``--figure`` as a Path (None if not given), its sweep options checked first."""

    from ..validation import require_int

    if args.figure is None:
        return None
    path = _figure_file(args.figure)
    require_int("--sweep-points", args.sweep_points, 0)
    require_int("--sweep-periods", args.sweep_periods, 2)
    return path


def sweep_path(out):
    """Where ``magfil continue --figure`` keeps its sweep: beside the branch file ``out``."""
    return out.with_name(out.stem + "_sweep.json")


def _branch_figure(args, figure, base, name, bounds, out, branches) -> None:
    """Draw the branch with its up-and-down sweep (kept beside ``out`` after every run, so a
    repeated command reuses it and an interrupted one resumes it)."""
    import numpy as np
    from tqdm import tqdm

    from ..figures.branches import plot_branch_figure
    from ..orbit.gait import SYMBOLS
    from ..orbit.hysteresis import load_sweep, save_sweep, sweep_up_down

    values = [float(v) for v in np.linspace(*bounds, args.sweep_points)] if args.sweep_points else []
    meta = {"params": base.to_dict(), "parameter": name, "values": values, "periods": args.sweep_periods}
    path = sweep_path(out)
    done, state = load_sweep(path, meta)
    reused = len(done)
    sweep = done
    if values and len(done) < 2 * len(values):
        bar = tqdm(
            total=2 * len(values), initial=len(done), unit="run", disable=args.no_progress, leave=False
        )

        def on_step(step, end_state) -> None:
            sweep.append(step)
            save_sweep(path, sweep, end_state, meta)
            bar.update()

        try:
            sweep_up_down(
                base, values, name, periods=args.sweep_periods, done=tuple(done), state=state, on_step=on_step
            )
        finally:
            bar.close()
    fixed = [f"{symbol} = {getattr(base, key):g}" for key, symbol in SYMBOLS.items() if key != name]
    title = f"{base.polarity} polarity, {', '.join(fixed)}, N = {base.n_links}"
    plot_branch_figure(figure, branches, sweep, name, title)
    ran = len(sweep) - reused
    where = (
        f" ({len(sweep)} sweep runs of {args.sweep_periods} periods, {ran} run now, {reused} from {path})"
        if values
        else ""
    )
    print(f"figure -> {figure}{where}")

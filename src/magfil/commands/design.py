"""``magfil design``: a filament in physical units -> its groups, speeds, modes and reversals.

See ``docs/design.md``. Inputs come from flags or a TOML file (``--config``; flags win).
"""

from __future__ import annotations

import json
import math
import re
import sys

import numpy as np

from ..errors import InputError
from .orbit import add_criticality_options, refuse_criticality_options

EXIT_FAILED = 1
# Flags that are design inputs (TOML keys with underscores); value types are text with units.
_TEXT_INPUTS = {
    "length": "filament length L, e.g. 10mm",
    "radius": "filament radius a, e.g. 0.3mm (sets ln(L/a) of the drag and I = pi a^4 / 4)",
    "modulus": "Young's modulus E, e.g. 3MPa (A = E pi a^4 / 4)",
    "bending_stiffness": "bending stiffness A in N*m^2, instead of --modulus",
    "viscosity": "fluid viscosity mu, e.g. 10Pa*s (drag by seed eq. 1)",
    "drag": "drag coefficients 'xi_perp, xi_par' in Pa*s, instead of --viscosity",
    "moments": "end moments 'm0, mL' (left, right), e.g. '3.4e-4 A*m^2, 3.0e-3 A*m^2'",
    "magnet_volumes": "magnet volumes 'V0, VL', e.g. '0.2mm^3, 2mm^3', instead of --moments",
    "remanence": "remanence B_r of the magnets with --magnet-volumes, e.g. 1.2T (m = B_r V / mu_0)",
    "field": "field amplitude b, e.g. 10mT (B = b e_x + b sin(2 pi f t) e_y)",
    "freq": "frequency or range, e.g. 0.05-2Hz",
}


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "design",
        help="design in physical units: groups, speed, modes and reversals over a frequency range",
        description="Turn a filament, its end magnets and the field, in physical units, into the groups "
        "Sp, Mn, M0 and gamma (seed §2.3) at each frequency, simulate them and report the speed "
        "U = D L f, the mode, the fastest and the reversal frequencies. With --solve, find instead "
        "the length or M0 that meets a target speed or reversal frequency. See docs/design.md.",
    )
    p.add_argument("--config", metavar="TOML", help="read the inputs from a TOML file (flags override it)")
    for key, text in _TEXT_INPUTS.items():
        p.add_argument("--" + key.replace("_", "-"), dest=key, metavar="Q", help=text)
    p.add_argument("--polarity", help="'same' or 'opposite' (default same)")
    p.add_argument("--points", type=int, help="frequencies in a range (default 12)")
    p.add_argument("--spacing", help="'log' (default) or 'linear' spacing of the frequencies")
    p.add_argument(
        "--gamma",
        help="'slender' (default): gamma = xi_perp/xi_par from ln(L/a); 'paper': the seed's gamma = 2",
    )
    p.add_argument("--links", type=int, help="links N of the model (default 50)")
    p.add_argument("--periods", type=int, help="field periods per run, D over the last (default 25)")
    p.add_argument("--groups-only", action="store_true", help="print the groups and stop (no simulation)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.add_argument(
        "--out", metavar="NC", help="write the results (with the gaits) to NetCDF, for magfil explore"
    )
    p.add_argument("--figure", metavar="PNG", help="plot speed against frequency, coloured by mode")
    p.add_argument(
        "--gaits",
        action="store_true",
        help="also continue the gaits as periodic orbits over the frequency range: the transitions "
        "(folds, pitchforks) in Hz and the windows where two stable gaits coexist (docs/design.md)",
    )
    p.add_argument(
        "--criticality",
        action="store_true",
        help="with --gaits: also say whether each pitchfork of the mirror-symmetric gait is subcritical "
        "(hysteretic in f) or supercritical, by its coefficient c2 in ln f (docs/design.md)",
    )
    add_criticality_options(p, "--criticality")
    p.add_argument(
        "--explore",
        metavar="HTML",
        help="with --gaits: write an interactive page of the gaits' branches against f (click a "
        "point to see its gait over one period; docs/explorer.md)",
    )
    p.add_argument(
        "--cache", metavar="DIR", help="point store shared by designs (default ~/.cache/magfil/points)"
    )
    p.add_argument("--processes", type=int, metavar="N", help="local processes (default: all cores)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    rev = p.add_argument_group("the reverse question (--solve)")
    rev.add_argument("--solve", choices=("length", "m0"), help="find the length or M0 that meets the target")
    rev.add_argument(
        "--target-speed", metavar="Q", help="target speed, e.g. 0.5mm/s (negative: backward); with --at"
    )
    rev.add_argument("--at", metavar="F", help="frequency of the target speed, e.g. 0.3Hz")
    rev.add_argument("--target-reversal", metavar="F", help="frequency at which the swimmer should reverse")
    rev.add_argument(
        "--within", metavar="RANGE", help="bracket of the unknown: '5mm-20mm' or, for m0, '0-0.5'"
    )
    p.set_defaults(handler=_cmd_design)


def _inputs(args) -> dict:
    from ..design import load_inputs

    data = load_inputs(args.config) if args.config else {}
    for key in (*_TEXT_INPUTS, "polarity", "points", "spacing", "gamma", "links", "periods"):
        value = getattr(args, key)
        if value is not None:
            data[key] = value
    return data


def _settings(args, data):
    from pathlib import Path

    from ..design import RunSettings
    from ..design.study import DEFAULT_LINKS, DEFAULT_PERIODS
    from ..validation import require_int

    if args.processes is not None and args.processes < 1:
        raise InputError(f"--processes must be an integer >= 1, got {args.processes}.")
    return RunSettings(
        n_links=require_int("--links", data.get("links", DEFAULT_LINKS), 2, 2000),
        periods=require_int("--periods", data.get("periods", DEFAULT_PERIODS), 2),
        cache=Path(args.cache).expanduser() if args.cache else None,
        workers=args.processes,
        progress=not args.no_progress and not args.json,
    )


def _describe(design) -> list[str]:
    d = design
    parts = [f"L = {d.length * 1e3:.4g} mm"]
    if math.isfinite(d.radius):
        parts.append(f"a = {d.radius * 1e3:.4g} mm")
    parts += [
        f"A = {d.bending_stiffness:.4g} N*m^2",
        f"xi_perp = {d.xi_perp:.4g} Pa*s",
        f"xi_par = {d.xi_par:.4g} Pa*s",
        f"m0 = {d.moments[0]:.4g} A*m^2",
        f"mL = {d.moments[1]:.4g} A*m^2",
        f"b = {d.field * 1e3:.4g} mT",
    ]
    slender = f"L/a = {d.length / d.radius:.4g}, " if math.isfinite(d.radius) else ""
    if d.gamma_source == "paper":
        gamma = f"gamma = 2 (the seed's value, --gamma paper; the filament's own xi_perp/xi_par is {d.xi_perp / d.xi_par:.4g})"
    else:
        gamma = f"gamma = xi_perp/xi_par = {d.drag_ratio:.4g} ({slender}--gamma slender; --gamma paper uses the seed's 2)"
    return [
        "design: " + ", ".join(parts),
        f"M0 = {d.m0_fraction:.4g}, {d.polarity} polarity, {gamma}",
    ]


def _groups_table(design) -> list[str]:
    lines = [f"{'f (Hz)':>10} {'Sp':>8} {'Mn':>9}"]
    for r in design.groups():
        lines.append(f"{r['f']:10.4g} {r['Sp']:8.4f} {r['Mn']:9.4g}")
    return lines


def _results_table(ds) -> list[str]:
    lines = [f"{'f (Hz)':>10} {'Sp':>8} {'Mn':>9} {'D (L/cycle)':>12} {'U (mm/s)':>10}  mode"]
    for i in range(ds.sizes["frequency"]):
        mode = str(ds["mode"].values[i]) if ds["status"].values[i] == "ok" else str(ds["status"].values[i])
        lines.append(
            f"{ds['frequency'].values[i]:10.4g} {ds['sperm_number'].values[i]:8.4f} "
            f"{ds['mason_number'].values[i]:9.4g} {ds['D'].values[i]:+12.5f} "
            f"{ds['speed'].values[i] * 1e3:+10.4g}  {mode}"
        )
    return lines


def _summary_lines(summary) -> list[str]:
    out = []
    for key, label in (("fastest_forward", "fastest forward"), ("fastest_backward", "fastest backward")):
        best = summary[key]
        if best is None:
            out.append(f"{label}: none in this range")
        else:
            out.append(f"{label}: {best['speed'] * 1e3:+.4g} mm/s at f = {best['f']:.4g} Hz ({best['mode']})")
    rev = [
        f"{f:.4g} Hz (between {lo:.4g} and {hi:.4g} Hz)"
        for f, (lo, hi) in zip(summary["reversals"], summary["reversal_brackets"], strict=True)
    ]
    out.append(
        "reversal frequencies (D = 0, interpolated): " + (", ".join(rev) if rev else "none in this range")
    )
    return out


def _weak_warning(design) -> str:
    from ..design.spec import WEAK_MASON

    return (
        f"magfil design: warning: Mn < {WEAK_MASON:g} at every frequency (at most "
        f"{max(design.mason_numbers()):.3g}): the magnets are too weak to bend or move this filament; "
        "expect D ~ 0. Use stronger magnets or field, or lower frequencies."
    )


def _m0_range(text: str) -> tuple[float, float]:
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*(?:-|\.\.|to)\s*([0-9]*\.?[0-9]+)\s*", text or "")
    if not m:
        raise InputError(f"--within for m0 needs a range of fractions such as '0-0.5', got {text!r}.")
    return float(m.group(1)), float(m.group(2))


def _cmd_solve(args, design, settings) -> int:
    from ..design import solve, units

    if args.within is None:
        raise InputError(
            "--solve needs --within, the bracket of the unknown ('5mm-20mm', or '0-0.5' for m0)."
        )
    if (args.target_speed is None) == (args.target_reversal is None):
        raise InputError("--solve needs one of --target-speed (with --at) or --target-reversal.")
    if args.target_speed is not None:
        if args.at is None:
            raise InputError("--target-speed needs --at, the frequency at which to reach it.")
        target = units.quantity("speed", args.target_speed)
        frequency = units.positive("frequency", args.at)
    else:
        target, frequency = 0.0, units.positive("frequency", args.target_reversal)
    bracket = units.value_range("length", args.within) if args.solve == "length" else _m0_range(args.within)
    sol = solve(design, args.solve, bracket, frequency, target, settings)
    if args.json:
        print(json.dumps(sol.to_dict()))
        return 0
    scale, unit = (1e3, " mm") if sol.unknown == "length" else (1.0, "")
    scan = ", ".join(f"{r['value'] * scale:.4g}{unit}: {r['speed'] * 1e3:+.4g}" for r in sol.scan)
    print(f"scan of {sol.unknown} at f = {frequency:.4g} Hz (speed in mm/s): {scan}")
    value = f"L = {sol.value * 1e3:.4g} mm" if sol.unknown == "length" else f"M0 = {sol.value:.4g}"
    g = sol.design.groups()[0]
    print(
        f"{value}: U = {sol.speed * 1e3:+.4g} mm/s (target {sol.target_speed * 1e3:+.4g} mm/s) at "
        f"f = {frequency:.4g} Hz, D = {sol.D:+.5f}, {sol.mode}; Sp = {g['Sp']:.4f}, Mn = {g['Mn']:.4g}, "
        f"M0 = {g['M0']:.4g}, gamma = {g['gamma']:.4g} ({sol.evaluations} runs)"
    )
    return 0


def _cmd_design(args) -> int:
    from ..design import design_from_inputs, frequency_sweep, summarize
    from ..sweep.store import write_dataset

    data = _inputs(args)
    if args.solve is not None and data.get("freq") is None:
        data["freq"] = args.at or args.target_reversal or "1Hz"  # the groups are shown at the target
    design = design_from_inputs(data)
    settings = _settings(args, data)
    design.check_supported()
    if design.too_weak:
        print(_weak_warning(design), file=sys.stderr)
    if args.explore and not args.gaits:
        raise InputError("--explore draws the gaits' branches: it needs --gaits.")
    if args.criticality and not args.gaits:
        raise InputError("--criticality classifies the gaits' pitchforks: it needs --gaits.")
    if not args.criticality:
        refuse_criticality_options(args, "--criticality", "classify the pitchforks")
    if args.solve is not None:
        if args.gaits:
            raise InputError("--gaits answers for a frequency range; it does not combine with --solve.")
        return _cmd_solve(args, design, settings)
    if args.explore:
        from ..validation import require_output_file

        require_output_file("--explore", args.explore)  # refused before anything is computed
    if not args.json:
        print("\n".join(_describe(design)))
        print("dimensionless groups (seed §2.3):")
        print("\n".join(_groups_table(design)))
        sys.stdout.flush()
    if args.groups_only:
        if args.json:
            print(json.dumps({"design": design.to_dict(), "groups": design.groups()}))
        return 0
    ds = frequency_sweep(design, settings)
    summary = summarize(ds)
    gaits = _gaits(args, design, settings) if args.gaits else None
    if gaits is not None:
        ds.attrs["gaits"] = json.dumps(gaits.to_dict())
    if args.out:
        write_dataset(ds, args.out)
    if args.figure:
        from ..figures.design import plot_design

        plot_design(ds, summary, args.figure, gaits=gaits)
    page = _gaits_page(args, design, gaits) if args.explore and gaits is not None and gaits.branches else None
    failed = int((ds["status"] != "ok").sum()) + int(args.gaits and gaits is None)
    failed += len(gaits.unclassified) if gaits is not None else 0
    if args.json:
        rows = [
            dict(
                r,
                D=_finite(ds["D"].values[i]),
                speed=_finite(ds["speed"].values[i]),
                mode=str(ds["mode"].values[i]),
                status=str(ds["status"].values[i]),
            )
            for i, r in enumerate(design.groups())
        ]
        payload = {"design": design.to_dict(), "n_links": settings.n_links, "periods": settings.periods}
        payload |= {"rows": rows, "summary": summary, "too_weak": design.too_weak}
        if args.out:
            payload["out"] = args.out
        if args.figure:
            payload["figure"] = args.figure
        if page is not None:
            payload["explore"] = str(page)
        if gaits is not None:
            payload["gaits"] = gaits.to_dict()
        print(json.dumps(payload))
    else:
        print(f"results (N = {settings.n_links} links, D over cycle {settings.periods}):")
        print("\n".join(_results_table(ds)))
        print("\n".join(_summary_lines(summary)))
        if gaits is not None:
            print("\n".join(_gait_lines(gaits)))
        for label, path in (("results", args.out), ("figure", args.figure), ("gaits page", page)):
            if path:
                print(f"wrote {label} {path}")
    return 0 if failed == 0 else EXIT_FAILED


def _gaits_page(args, design, gaits):
    """The explorer page of the gaits' branches (``--explore``): its path."""
    from ..figures.explorer import design_gaits_table, write_explorer

    title = f"magfil explorer: the gaits of the design (N = {gaits.n_links})"
    return write_explorer(None, args.explore, title=title, table=design_gaits_table(gaits, design))


def _gaits(args, design, settings):
    """The gaits of ``design`` as periodic orbits over its frequency range (``--gaits``)."""
    from tqdm import tqdm

    from ..design.gaits import design_gaits

    lo, hi = math.log(min(design.frequencies)), math.log(max(design.frequencies))
    bar = tqdm(
        total=hi - lo, disable=not settings.progress, leave=False, bar_format="{l_bar}{bar}| {postfix}"
    )

    def on_point(label, point) -> None:
        bar.n = min(max(point.parameter - lo, 0.0), hi - lo)
        bar.set_postfix_str(f"{label}: f = {math.exp(point.parameter):.5g} Hz")

    from ..errors import ComputationError

    try:
        return design_gaits(
            design,
            settings.n_links,
            on_point=on_point,
            criticality=args.criticality,
            check=args.check_spacing,
            precise=args.precise,
        )
    except ComputationError as exc:  # the time-stepping results are still reported and written
        print(f"magfil design: the gaits were not continued: {exc}", file=sys.stderr)
        return None
    finally:
        bar.close()


def _gait_lines(gaits) -> list[str]:
    lines = [f"gaits as periodic orbits (N = {gaits.n_links} links; docs/design.md, docs/bifurcations.md):"]
    for label, b in gaits.branches:
        f = np.exp(b.parameter)
        # the continued parameter is ln f: its values in the reasons, in Hz
        reason = re.sub(
            r"log_frequency = (-?[0-9.]+(?:e-?[0-9]+)?)",
            lambda m: f"f = {math.exp(float(m.group(1))):.5g} Hz",
            b.stop_reason,
        )
        lines.append(
            f"  {label}: {len(b.points)} orbits, f {f.min():.5g} to {f.max():.5g} Hz, "
            f"{int(np.sum(b.stable))} stable; {reason}"
        )
    names = {"fold": "fold", "branch_point": "pitchfork (branch point)", "period_doubling": "period doubling"}
    for t in gaits.transitions:
        lines.append(
            f"  {names.get(t.kind, t.kind)} at f = {t.frequency:.5g} Hz (Sp = {t.sperm_number:.5f}, "
            f"Mn = {t.mason_number:.4g}): U = {t.speed * 1e3:+.4g} mm/s there{_kind_text(t)}"
        )
    if not gaits.coexistence:
        lines.append("  no two stable gaits coexist at any frequency of the range")
    for w in gaits.coexistence:
        (a0, a1), (b0, b1) = w.speeds
        lines.append(
            f"  two stable gaits coexist for f in [{w.f_lo:.5g}, {w.f_hi:.5g}] Hz: U = {a0 * 1e3:+.4g} to "
            f"{a1 * 1e3:+.4g} mm/s, or {b0 * 1e3:+.4g} to {b1 * 1e3:+.4g} mm/s; which one the swimmer "
            "takes depends on the history of the field"
        )
    for why in gaits.skipped:
        lines.append(f"  not traced: {why}")
    return lines


def _kind_text(t) -> str:
    """A classified pitchfork's kind in the design's terms (``--criticality``); empty if not."""
    from ..orbit.criticality import UNRESOLVED, kind_resolved

    if not t.criticality:
        return ""
    what = (
        "the asymmetric gaits open towards the side where the symmetric one is stable: a window "
        "of two stable gaits beside it, hysteresis in f"
        if t.criticality == "subcritical"
        else "the asymmetric gaits take over its stability: a continuous change, no hysteresis"
    )
    text = f"; {t.criticality} (c2 = {t.c2:+.4e} in ln f, error {t.c2_error:.1e}): {what}"
    if not kind_resolved(t.c2, t.c2_error):
        text += f"; c2 is within {UNRESOLVED:g}x its error of 0: the kind is not resolved"
    return text


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None

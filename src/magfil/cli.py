"""The ``magfil`` command line: argument parsing only; the work is the public API's.

Exit codes: 0 success, 1 a computation failed (solver), 2 bad input, 130 interrupted.
Errors are one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from ._version import __version__
from .errors import ComputationError, InputError, MagfilError

EXIT_FAILED = 1
EXIT_USAGE = 2

# CLI flag for each parameter field, so that errors name what the user typed.
_FLAG_OF = {
    "sperm_number": "--sp",
    "mason_number": "--mn",
    "m0_fraction": "--m0",
    "polarity": "--polarity",
    "n_links": "--links",
    "drag_ratio": "--gamma",
    "rtol": "--rtol",
    "atol": "--atol",
    "periods": "--periods",
    "samples_per_period": "--samples",
    "amplitude": "--eps",
    "max_wall_seconds": "--max-wall-seconds",
    "sp": "--sp",
    "eps": "--eps",
    "field": "--field",
    "head_radius": "--head",
    "left_head_radius": "--left-head",
    "hydrodynamics": "--hydro",
    "slenderness": "--slenderness",
}


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit code 2."""

    def error(self, message: str):  # noqa: D102 - argparse API
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        sys.exit(EXIT_USAGE)


class UsageError(InputError):
    """Bad input detected by the CLI itself."""


def _flagged(message: str) -> str:
    """Prefix a validation message with the flag of the field it names."""
    for field, flag in _FLAG_OF.items():
        if message.startswith(field + " "):
            return f"{flag} ({field}){message[len(field) :]}"
    return message


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _add_filament_args(p: argparse.ArgumentParser, sp_required: bool = True) -> None:
    p.add_argument("--sp", type=_finite_float, required=sp_required, help="sperm number Sp > 0")
    p.add_argument(
        "--m0", type=_finite_float, default=0.0, help="left-end moment fraction M0 in [0, 1] (default 0)"
    )
    p.add_argument("--polarity", default="same", help="'same' or 'opposite' (default same)")
    p.add_argument("--mn", type=_finite_float, default=1.0, help="Mason number Mn >= 0 (default 1)")
    p.add_argument("--links", type=int, default=100, help="number of links N >= 2 (default 100)")
    p.add_argument("--hydro", default="rft", help="'rft' (default) or 'sbt' (non-local slender body)")
    p.add_argument(
        "--slenderness",
        type=_finite_float,
        default=0.01,
        help="radius / length a/L of the slender body (default 0.01)",
    )
    p.add_argument(
        "--gamma", type=_finite_float, default=2.0, help="drag ratio xi_perp/xi_par > 0 (default 2)"
    )


def _add_field_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--field",
        metavar="KIND",
        default=None,
        help="field by name: oscillating (default, the seed's (1, sin t)), rotating, elliptical, "
        "square, fourier, dipole, none (docs/model.md)",
    )
    p.add_argument(
        "--field-param",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="a parameter of --field, VALUE in JSON (e.g. frequency=2, position=[-5,0]); repeatable",
    )
    p.add_argument(
        "--head",
        type=_finite_float,
        default=0.0,
        help="radius a/L of a spherical head at the right end (default 0)",
    )
    p.add_argument(
        "--left-head",
        type=_finite_float,
        default=0.0,
        help="radius a/L of a head at the left end (default 0)",
    )


def _field_from(args):
    """The :class:`FieldSpec` named by ``--field`` and ``--field-param`` (``None`` without them)."""
    from .params import FieldSpec

    if args.field is None:
        if args.field_param:
            raise UsageError("--field-param needs --field KIND.")
        return None
    params = {}
    for item in args.field_param:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise UsageError(f"--field-param must be KEY=VALUE, got {item!r}.")
        try:
            params[key] = json.loads(text)
        except json.JSONDecodeError as exc:
            if text.lstrip()[:1] in ("[", "{", '"'):  # meant as JSON: say so, not later per character
                raise UsageError(f"--field-param {item}: VALUE is not valid JSON ({exc.msg}).") from None
            params[key] = text
    return FieldSpec(args.field, params)


def _add_solver_args(p: argparse.ArgumentParser) -> None:
    from .params import SolverOptions

    d = SolverOptions()
    p.add_argument(
        "--rtol", type=_finite_float, default=d.rtol, help=f"relative tolerance (default {d.rtol:g})"
    )
    p.add_argument(
        "--atol", type=_finite_float, default=d.atol, help=f"absolute tolerance (default {d.atol:g})"
    )
    p.add_argument("--method", default=d.method, help="cvode (default), BDF, Radau or LSODA")
    p.add_argument(
        "--linear-solver",
        default=d.linear_solver,
        help="CVODE's Newton systems: auto (default: banded, O(N), from N = 198 where the pieces "
        "allow), dense or banded (docs/performance.md)",
    )
    p.add_argument(
        "--max-wall-seconds",
        type=_finite_float,
        default=None,
        help="stop with a solver error after this many seconds (default: no limit)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="magfil", description="Magnetically driven elastic filaments at low Reynolds number."
    )
    parser.add_argument("--version", action="version", version=f"magfil {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    run = sub.add_parser("run", help="simulate one filament and print its displacement per cycle D")
    _add_filament_args(run)
    _add_field_args(run)
    run.add_argument("--periods", type=int, default=25, help="field periods to simulate, >= 2 (default 25)")
    run.add_argument("--samples", type=int, default=50, help="output samples per period (default 50)")
    _add_solver_args(run)
    run.add_argument("--save", metavar="PATH", help="write the run to NetCDF")
    run.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    run.set_defaults(handler=_cmd_run)

    sweep = sub.add_parser(
        "sweep",
        help="run a parameter grid from a TOML config",
        description="Run a parameter grid from a TOML config: on a local process pool over all "
        "cores (default), or on Dask (docs/cluster.md).",
    )
    sweep.add_argument("config", help="TOML file (see examples/)")
    sweep.add_argument("--out", help="output NetCDF (default: [output].path of the config)")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument(
        "--processes",
        type=int,
        metavar="N",
        help="local process pool of N (1: in this process; default: all cores)",
    )
    where.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="start a local Dask cluster of N worker processes (magfil[dask])",
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster of this scheduler, tcp://HOST:PORT or a scheduler file (magfil[dask])",
    )
    sweep.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    sweep.add_argument(
        "--retry-failed",
        action="store_true",
        help="recompute the points stored as failed (by default they are kept as failed)",
    )
    sweep.set_defaults(handler=_cmd_sweep)

    rep = sub.add_parser("reproduce", help="reproduce the seed paper's figures, movies and report")
    rep.add_argument("--out", default="reproduction", help="output folder (default ./reproduction)")
    rep.add_argument("--quick", action="store_true", help="coarser grids, same figures (minutes)")
    rep.add_argument(
        "--processes", type=int, metavar="N", default=None, help="local processes (default: all cores)"
    )
    rep.add_argument("--no-movies", action="store_true", help="skip the animations")
    rep.set_defaults(handler=_cmd_reproduce)

    thr = sub.add_parser("thrust", help="time-averaged thrust of a filament heaved at one end (Appendix A)")
    thr.add_argument("--sp", type=_finite_float, required=True, help="sperm number Sp > 0")
    thr.add_argument(
        "--eps", type=_finite_float, default=0.1, help="heave amplitude epsilon > 0 (default 0.1)"
    )
    thr.add_argument("--links", type=int, default=50, help="number of links N >= 2 (default 50)")
    thr.add_argument("--gamma", type=_finite_float, default=2.0, help="drag ratio (default 2)")
    thr.add_argument("--periods", type=int, default=10, help="periods to simulate, >= 2 (default 10)")
    thr.add_argument(
        "--end",
        choices=("pinned", "clamped"),
        default="pinned",
        help="driven end's angle: free (pinned, Appendix A; default) or held along +x (clamped)",
    )
    thr.add_argument("--json", action="store_true", help="print one JSON object")
    thr.set_defaults(handler=_cmd_thrust)

    ani = sub.add_parser("animate", help="make a GIF (and MP4 if possible) of one run")
    _add_filament_args(ani)
    _add_field_args(ani)
    ani.add_argument("--periods", type=int, default=3, help="periods to show (default 3)")
    ani.add_argument("--skip", type=int, default=0, help="periods to simulate before showing (default 0)")
    ani.add_argument("--out", default="magfil.gif", help="output .gif or .mp4 (default magfil.gif)")
    ani.add_argument("--fps", type=int, default=20, help="frames per second (default 20)")
    ani.set_defaults(handler=_cmd_animate)
    _register_command_modules(sub)
    return parser


def _register_command_modules(sub) -> None:
    """Add the subcommands that live in :mod:`magfil.commands`, one module each.

    Each module there defines ``register(subparsers)``, which adds its parser and sets
    ``handler``; it imports its heavy dependencies inside the handler, so that ``magfil``
    starts fast whatever the number of commands.
    """
    import importlib
    import pkgutil

    from . import commands

    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"{commands.__name__}.{info.name}").register(sub)


# ------------------------------------------------------------------------- commands
def _params_from(args):
    from .params import FilamentParams

    return FilamentParams(
        sperm_number=args.sp,
        mason_number=args.mn,
        m0_fraction=args.m0,
        polarity=args.polarity,
        n_links=args.links,
        drag_ratio=args.gamma,
        field=_field_from(args),
        head_radius=args.head,
        left_head_radius=args.left_head,
        hydrodynamics=args.hydro,
        slenderness=args.slenderness,
    )


def _options_from(args):
    from .params import SolverOptions

    return SolverOptions(
        rtol=args.rtol,
        atol=args.atol,
        method=args.method,
        max_wall_seconds=args.max_wall_seconds,
        linear_solver=args.linear_solver,
    )


def _require_periods(args) -> None:
    from .validation import MIN_PERIODS

    if args.periods < MIN_PERIODS:
        raise UsageError(f"--periods must be an integer >= {MIN_PERIODS}, got {args.periods}.")


def _cmd_run(args) -> int:
    from .observables import classify_mode
    from .simulation import simulate

    params = _params_from(args)
    options = _options_from(args)
    _require_periods(args)
    from .validation import MIN_SAMPLES_PER_PERIOD

    if args.samples < MIN_SAMPLES_PER_PERIOD:
        raise UsageError(f"--samples must be an integer >= {MIN_SAMPLES_PER_PERIOD}, got {args.samples}.")
    result = simulate(params, periods=args.periods, samples_per_period=args.samples, options=options)
    D = result.displacement_per_cycle()
    mode = classify_mode(result)
    if args.save:
        result.save(args.save)
    if args.json:
        payload = {
            "D": D,
            "mode": mode,
            "params": params.to_dict(),
            "periods": args.periods,
            "solver": options.to_dict() | {"nfev": result.nfev, "njev": result.njev},
            "wall_seconds": result.wall_seconds,
            "version": __version__,
            "hydrodynamics": params.hydrodynamics,
            "slenderness": params.slenderness if params.hydrodynamics == "sbt" else None,
            "min_self_distance": _closest_approach(result),
        }
        if "contact_warning" in result.attrs:
            payload["contact_warning"] = result.attrs["contact_warning"]
        if args.save:
            payload["saved"] = args.save
        print(json.dumps(payload))
    else:
        p = params
        print(
            f"Sp={p.sperm_number:g} M0={p.m0_fraction:g} polarity={p.polarity} Mn={p.mason_number:g} "
            f"N={p.n_links} "
            + (
                f"sbt slenderness={p.slenderness:g}"
                if p.hydrodynamics == "sbt"
                else f"gamma={p.drag_ratio:g}"
            )
            + ("" if p.field is None else f" field={json.dumps(p.field.to_dict())}")
        )
        print(f"D = {D:+.6f} per cycle (cycle {args.periods - 1}->{args.periods}), mode: {mode}")
        print(
            f"solver {options.method}: {result.nfev} rhs, {result.njev} jacobians, {result.wall_seconds:.2f} s"
        )
        if args.save:
            print(f"saved {args.save}")
    return 0


def _closest_approach(result) -> float:
    """Minimum self-distance of non-adjacent parts over the run (``magfil.model.sbt``)."""
    if "min_self_distance" in result.attrs:
        return result.attrs["min_self_distance"]
    from .model.sbt import closest_approach, contact_arc

    return closest_approach(result.states, contact_arc(result.params.slenderness))


def _cmd_sweep(args) -> int:
    from .sweep import load_config, run_sweep

    for flag, value in (("--processes", args.processes), ("--workers", args.workers)):
        if value is not None and value < 1:
            raise UsageError(f"{flag} must be an integer >= 1, got {value}.")
    dask_flag = (
        "--scheduler" if args.scheduler is not None else "--workers" if args.workers is not None else None
    )
    if dask_flag is not None:
        try:
            import distributed  # noqa: F401 - only to tell a missing extra from a bad sweep
        except ImportError:
            raise UsageError(
                f"{dask_flag} needs Dask distributed, which is not installed: pip install magfil[dask]"
            ) from None
    config = load_config(args.config)
    if args.out:
        config = config.with_output(args.out)
    ds = run_sweep(
        config,
        workers=args.processes,
        progress=not args.no_progress,
        scheduler=args.scheduler,
        dask_workers=args.workers,
        retry_failed=args.retry_failed,
    )
    failed = int((ds["status"] != "ok").sum())
    stale = int(ds.attrs.get("n_recomputed_stale", 0))
    if stale:
        print(
            f"{stale} stored point(s) were from model version other than {ds.attrs['model_version']} "
            "(stale) and were recomputed",
            file=sys.stderr,
        )
    print(f"{ds.attrs.get('n_points', ds['D'].size)} points, {failed} failed -> {config.output}")
    if failed:
        print(f"rerun with --retry-failed to recompute the {failed} failed point(s)", file=sys.stderr)
    return 0 if failed == 0 else EXIT_FAILED


def _cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    if args.processes is not None and args.processes < 1:
        raise UsageError(f"--processes must be an integer >= 1, got {args.processes}.")
    report = reproduce(args.out, quick=args.quick, workers=args.processes, movies=not args.no_movies)
    print(f"wrote {report}")
    return 0


def _cmd_thrust(args) -> int:
    from .theory import continuum_thrust
    from .thrust import heaving_thrust

    _require_periods(args)
    if args.eps <= 0:
        raise UsageError(f"--eps must be > 0, got {args.eps}.")
    num = heaving_thrust(
        args.sp,
        amplitude=args.eps,
        n_links=args.links,
        drag_ratio=args.gamma,
        periods=args.periods,
        end=args.end,
    )
    theory = continuum_thrust(args.sp, drag_ratio=args.gamma, end=args.end)
    if args.json:
        print(
            json.dumps(
                {
                    "thrust": num,
                    "theory": theory,
                    "sp": args.sp,
                    "eps": args.eps,
                    "links": args.links,
                    "end": args.end,
                }
            )
        )
    else:
        print(
            f"Sp={args.sp:g} eps={args.eps:g} N={args.links} ({args.end} end): F_p/eps^2 = {num:.6f} (multi-link), "
            f"{theory:.6f} (continuum theory)"
        )
    return 0


def _cmd_animate(args) -> int:
    from .figures.movies import animate_run

    params = _params_from(args)
    if args.periods < 1:
        raise UsageError(f"--periods must be an integer >= 1, got {args.periods}.")
    paths = animate_run(params, periods=args.periods, skip=args.skip, out=args.out, fps=args.fps)
    for path in paths:
        print(f"wrote {path}")
    return 0


def _failure_kind(exc: Exception) -> str:
    from .errors import SolverError

    return "solver failed" if isinstance(exc, SolverError) else "failed"


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an internal error")
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):
        parser.print_help()
        return EXIT_USAGE
    try:
        return args.handler(args)
    except ComputationError as exc:
        print(f"magfil {args.command}: {_failure_kind(exc)}: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except (InputError, MagfilError) as exc:  # bad input, or a bad file named by it
        print(f"magfil {args.command}: error: {_flagged(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:  # a missing or unreadable file named on the command line
        print(
            f"magfil {args.command}: error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "),
            file=sys.stderr,
        )
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"magfil {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug in magfil, not the user's input
        if args.debug:
            raise
        print(
            f"magfil {args.command}: internal error: {type(exc).__name__}: {exc} "
            "(this is a bug in magfil; run again with --debug to see the traceback)",
            file=sys.stderr,
        )
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())

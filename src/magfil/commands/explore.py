"""``magfil explore RESULTS.nc``: an interactive, self-contained HTML page of a result.

See ``docs/explorer.md``.
"""

from __future__ import annotations


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "explore",
        help="write an interactive HTML page (D against Sp, click a point to animate its gait)",
        description="Write one self-contained HTML file (opens offline) showing D against Sp for every "
        "curve of a sweep or magfil design result, coloured by mode; hover for the numbers, click a "
        "point to animate its last cycle (stored with [output] shapes = true). Given branch files of "
        "magfil continue instead, D against the continued parameter, each branch solid where stable "
        "and dashed where not, its bifurcations marked, each point's gait simulated over one period "
        "from its orbit. See docs/explorer.md.",
    )
    p.add_argument(
        "results",
        nargs="+",
        help="NetCDF written by magfil sweep or magfil design --out; or one or more branch files "
        "of magfil continue (e.g. branch.nc branch_switch1.nc)",
    )
    p.add_argument("--out", default=None, help="output HTML (default: the first RESULTS with .html)")
    p.add_argument("--title", default=None, help="page title (default: the result's name)")
    p.set_defaults(handler=_cmd_explore)


def _cmd_explore(args) -> int:
    from pathlib import Path

    from ..errors import InputError
    from ..figures.explorer import write_explorer
    from ..orbit.storage import is_branch_file
    from ..sweep import open_results

    first = args.results[0]
    out = Path(args.out) if args.out else Path(first).with_suffix(".html")
    branches = [path for path in args.results if is_branch_file(path)]
    if branches:
        if len(branches) != len(args.results):
            other = next(path for path in args.results if path not in branches)
            raise InputError(
                f"{other} is not a branch file of magfil continue, as {branches[0]} is; give branch files only."
            )
        title = args.title or f"magfil explorer: {Path(first).stem}"
        path = write_explorer(None, out, title=title, branches=branches)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB, {len(branches)} branch(es), with gaits)")
        return 0
    if len(args.results) > 1:
        raise InputError(
            f"give one sweep or design result at a time (got {len(args.results)} files); several files "
            "are for branches of magfil continue."
        )
    ds = open_results(first)
    title = args.title or f"magfil explorer: {ds.attrs.get('name', Path(first).stem)}"
    path = write_explorer(ds, out, title=title)
    has = "with gaits" if "shape_x" in ds.variables else "without gaits ([output] shapes = true stores them)"
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB, {int(ds['D'].notnull().sum())} points, {has})")
    return 0

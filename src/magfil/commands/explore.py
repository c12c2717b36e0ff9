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
        "point to animate its last cycle (stored with [output] shapes = true). See docs/explorer.md.",
    )
    p.add_argument("results", help="NetCDF written by magfil sweep or magfil design --out")
    p.add_argument("--out", default=None, help="output HTML (default: RESULTS with .html)")
    p.add_argument("--title", default=None, help="page title (default: the result's name)")
    p.set_defaults(handler=_cmd_explore)


def _cmd_explore(args) -> int:
    from pathlib import Path

    from ..figures.explorer import write_explorer
    from ..sweep import open_results

    ds = open_results(args.results)
    out = Path(args.out) if args.out else Path(args.results).with_suffix(".html")
    title = args.title or f"magfil explorer: {ds.attrs.get('name', Path(args.results).stem)}"
    path = write_explorer(ds, out, title=title)
    has = "with gaits" if "shape_x" in ds.variables else "without gaits ([output] shapes = true stores them)"
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB, {int(ds['D'].notnull().sum())} points, {has})")
    return 0

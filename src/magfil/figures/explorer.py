"""A self-contained interactive HTML page of a sweep or design result (Bokeh, inline JS).

Left: ``D`` against ``Sp``, one line per curve and one marker per point coloured by mode;
hovering shows the point's numbers, clicking (tapping) one shows its gait. Right: that
point's centreline over the last cycle (24 frames x 33 nodes, stored by sweeps with
``[output] shapes = true`` and by ``magfil design``), the midpoint trajectory over the
cycle in red, a play/pause button and a frame slider. The page loads no file and no
network resource: BokehJS is inlined (``bokeh.resources.INLINE``, about 1 MB of the page).

A curve is the set of points along the dimension that carries ``sperm_number`` (the
``sperm_number`` axis of a grid, or ``frequency`` / ``point`` of a path); every other
dimension (``m0_fraction``, ``polarity``, ``mason_number``, ...) makes separate curves.
Branches of ``magfil continue`` (:func:`branch_table`) make the same page with the continued
parameter across: each branch a line, solid where its gaits are stable and dashed where they
are not, its bifurcations marked by kind, and each point's gait one period of
:func:`~magfil.simulation.simulate` from its orbit (a gait of an unstable branch too: from
the orbit itself, the transient it would leave on takes longer than the period shown).
Model names a page test can query with ``Bokeh.documents[0].get_model_by_name``:
``"points"`` (the markers), ``"gaits"`` (the stored shapes), ``"filament"``,
``"midpoint"``, ``"frame"`` (the slider), ``"play"``, ``"info"``, ``"d_plot"``.
"""

from __future__ import annotations

import json
import math
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..params import FilamentParams, SolverOptions
from .branches import stability_runs
from .style import MODE_POINT_COLORS

FRAME_MS = 80  # animation step, ms per frame (24 frames: about 2 s per cycle)
GAIT_HALF_WIDTH = 0.75  # half-width of the square gait view, in units of L
# D varying by less than this (a filament turning in a rotating field: D ~ 1e-10) is drawn
# over +-D_FLAT_SPAN about its mean instead of autoscaled
D_FLAT, D_FLAT_SPAN = 1e-6, 1e-3
PARAMETERS = tuple(f.name for f in fields(FilamentParams))
_SHOWN = {  # hover label of each column
    "sp": "Sp",
    "mn": "Mn",
    "m0": "M0",
    "polarity": "polarity",
    "gamma": "gamma",
    "D": "D (L/cycle)",
    "mode": "mode",
}


def _curve_dim(ds) -> str:
    if "sperm_number" not in ds.variables:
        fixed = json.loads(ds.attrs.get("fixed", "{}"))
        if "sperm_number" in fixed:
            raise InputError(
                f"the explorer plots D against Sp, and this sweep holds Sp fixed at {fixed['sperm_number']:g}; "
                "sweep sperm_number (a [grid] axis or a [path] field) to explore it."
            )
        raise InputError("the results have no sperm_number: not a magfil sweep or design result.")
    dims = ds["sperm_number"].dims
    if len(dims) != 1:
        raise InputError(f"sperm_number must vary along one dimension, it has {dims!r}.")
    return dims[0] if dims else ""


def explorer_table(ds) -> dict[str, Any]:
    """The points of ``ds`` as flat columns, with each point's curve and gait (``None`` if absent).

    Returns a dict with ``columns`` (name -> list; ``x`` is ``sp``, the page's abscissa),
    ``curves`` (label -> point indices in ``Sp`` order), ``gaits`` (``(P, frames, nodes, 2)``
    array or ``None``) and ``x_label``.
    """
    import xarray as xr

    if "D" not in ds.variables:
        raise InputError("the results have no D variable: not a magfil sweep or design result.")
    D = ds["D"]
    curve_dim = _curve_dim(ds)
    others = [d for d in D.dims if d != curve_dim]
    order = others + ([curve_dim] if curve_dim else [])
    D = D.transpose(*order)
    fixed = json.loads(ds.attrs.get("fixed", "{}"))
    defaults = {f.name: f.default for f in fields(FilamentParams)}

    def column(name: str) -> np.ndarray:
        if name in ds.variables:
            return xr.broadcast(ds[name], D)[0].transpose(*order).values.ravel()
        return np.full(D.size, fixed.get(name, defaults.get(name)), dtype=object)

    ok = np.isfinite(D.values.ravel())
    if "status" in ds.variables:
        ok &= column("status") == "ok"
    columns: dict[str, Any] = {
        "sp": column("sperm_number").astype(float),
        "mn": column("mason_number").astype(float),
        "m0": column("m0_fraction").astype(float),
        "polarity": column("polarity").astype(str),
        "gamma": column("drag_ratio").astype(float),
        "D": D.values.ravel().astype(float),
        "mode": column("mode").astype(str) if "mode" in ds.variables else np.full(D.size, "unknown"),
    }
    if "frequency" in ds.variables:
        columns["f"] = column("frequency").astype(float)
    if "speed" in ds.variables:
        columns["speed_mm_s"] = column("speed").astype(float) * 1e3
    # A curve label for each point: the values of the dimensions other than the curve's.
    labels = []
    for idx in np.ndindex(*D.shape[: len(others)]) if others else [()]:
        parts = [
            f"{d}={_fmt(ds[d].values[i]) if d in ds.variables else i}"
            for d, i in zip(others, idx, strict=True)
        ]
        labels += [", ".join(parts) or _default_label(columns)] * (D.shape[-1] if curve_dim else 1)
    labels = np.array(labels, dtype=object)
    gaits = None
    if "shape_x" in ds.variables:
        sx = ds["shape_x"].transpose(*order, "frame", "node").values
        sy = ds["shape_y"].transpose(*order, "frame", "node").values
        gaits = np.stack([sx, sy], axis=-1).reshape(D.size, sx.shape[-2], sx.shape[-1], 2)
        ok &= np.isfinite(gaits).all(axis=(1, 2, 3))
    keep = np.flatnonzero(ok)
    if keep.size == 0:
        raise InputError("the results hold no finished point to show.")
    columns = {k: np.asarray(v)[keep] for k, v in columns.items()}
    labels = labels[keep]
    if gaits is not None:
        gaits = gaits[keep]
    curves: dict[str, list[int]] = {}
    for i, label in enumerate(labels):
        curves.setdefault(str(label), []).append(i)
    for label, idx in curves.items():
        curves[label] = sorted(idx, key=lambda i: columns["sp"][i])
    columns["curve"] = labels.astype(str)
    columns["x"] = columns["sp"]
    return {"columns": columns, "curves": curves, "gaits": gaits, "x_label": "sperm number Sp"}


# A branch point's gait is simulated at these: at simulate's default 1e-7, two periods from
# an orbit near a fold (N = 8, Sp = 2.422, multiplier near 1) gave D 6e-5 off the orbit's
GAIT_OPTIONS = SolverOptions(rtol=1e-9, atol=1e-9)
BRANCH_MARKERS = {
    "fold": "circle",
    "branch_point": "square",
    "period_doubling": "diamond",
    "torus": "triangle",
}
_PARAMETER_LABEL = {"sperm_number": "sperm number Sp", "mason_number": "Mason number Mn", "m0_fraction": "M0"}


def branch_table(paths) -> dict[str, Any]:
    """The points of branches written by ``magfil continue`` (their files, ``paths``, all in
    the same parameter) as the explorer's table.

    Each point's gait is one field period of :func:`~magfil.simulation.simulate` from its
    orbit (the last of ``2 m`` periods for a period-``m`` branch: the explorer shows one field
    period), at ``GAIT_OPTIONS``: a display, whose ``D`` (column ``run_D``) agrees with the
    branch's to about ``1e-6``. Its mode is
    :func:`~magfil.observables.classify_mode`'s. Returns the keys of :func:`explorer_table`,
    with one curve per file, and ``lines`` (each branch as runs of stable and unstable
    segments) and ``bifurcations`` (columns ``x``, ``D``, ``kind``, ``marker``, ``curve``).
    """
    from ..orbit.storage import load_branch

    parameter, entries = None, []
    for path in paths:
        points, bifurcations, meta = load_branch(path)
        name = meta.get("parameter")
        if parameter is None:
            parameter = name
        elif name != parameter:
            raise InputError(
                f"the branches continue different parameters: {parameter} in {paths[0]}, {name} in {path}."
            )
        base = FilamentParams.from_dict(meta["params"])
        label = Path(path).stem if all(Path(path).stem != e[0] for e in entries) else str(path)
        at = lambda p, base=base, name=name: base.replace(**{name: p})  # noqa: E731
        entries.append((label, points, bifurcations, int(meta.get("period_multiple", 1)), at))
    return _branches_table(entries, _PARAMETER_LABEL.get(parameter, parameter))


def design_gaits_table(gaits, design) -> dict[str, Any]:
    """The branches of :func:`~magfil.design.gaits.design_gaits` for ``design`` as the
    explorer's table, as :func:`branch_table` does for branch files: across, the frequency in
    Hz (column ``x`` and ``f``; the page's axis is logarithmic), and each point's speed
    ``U = D L f`` in mm/s (``speed_mm_s``)."""
    from ..design import physics
    from ..design.gaits import params_at

    entries = [
        (
            label,
            b.points,
            b.bifurcations,
            b.period_multiple,
            lambda p: params_at(design, math.exp(p), gaits.n_links),
        )
        for label, b in gaits.branches
    ]
    table = _branches_table(entries, "frequency f (Hz)", x_of=math.exp)
    cols = table["columns"]
    cols["f"] = cols["x"]
    cols["speed_mm_s"] = np.array(
        [physics.speed(d, design.length, f) * 1e3 for d, f in zip(cols["D"], cols["f"], strict=True)]
    )
    table["x_log"] = True
    return table


def bifurcation_text(b) -> str:
    """A bifurcation's kind as the page shows it: with its criticality where ``magfil
    continue --criticality`` classified it (``pitchfork, subcritical (c2 = -5.63e-02)``)."""
    criticality = getattr(b, "criticality", "")
    if criticality:
        return f"pitchfork, {criticality} (c2 = {b.c2:+.3e})"
    return b.kind.replace("_", " ")


def _branches_table(entries, x_label: str, x_of=lambda p: p) -> dict[str, Any]:
    """The table of ``entries`` ``(label, points, bifurcations, period multiple, at)``, with
    ``at(parameter)`` the filament at a point and ``x_of(parameter)`` its abscissa."""
    rows: list[dict] = []
    gaits, curves, lines = [], {}, []
    bifs: dict[str, list] = {"x": [], "D": [], "kind": [], "marker": [], "curve": []}
    for label, points, bifurcations, multiple, at in entries:
        curves[label] = list(range(len(rows), len(rows) + len(points)))
        for point in points:
            row, gait = _branch_point(at(point.parameter), point, multiple)
            rows.append(row | {"x": x_of(point.parameter), "curve": label})
            gaits.append(gait)
        x, y = np.array([x_of(p.parameter) for p in points]), np.array([p.observable for p in points])
        runs = stability_runs([p.stable for p in points])
        lines += [{"label": label, "x": x[seg], "y": y[seg], "stable": stable} for seg, stable in runs]
        for b in bifurcations:
            row = (
                x_of(b.parameter),
                b.observable,
                bifurcation_text(b),
                BRANCH_MARKERS.get(b.kind, "x"),
                label,
            )
            for key, value in zip(bifs, row, strict=True):
                bifs[key].append(value)
    if not rows:
        raise InputError("the branches hold no point to show.")
    texts = ("polarity", "mode", "stability", "curve", "kind", "marker")
    columns = {k: np.array([r[k] for r in rows], dtype=object if k in texts else float) for k in rows[0]}
    return {
        "columns": columns,
        "curves": curves,
        "gaits": np.asarray(gaits),
        "x_label": x_label,
        "gait_title": "gait over one field period (click a point)",
        "frame_title": "frame (of the field period)",
        "lines": lines,
        "bifurcations": {k: np.array(v, dtype=object if k in texts else float) for k, v in bifs.items()},
    }


def _branch_point(params: FilamentParams, point, multiple: int) -> tuple[dict, np.ndarray]:
    """The explorer's row of one branch point and its gait ``(frames, nodes, 2)`` over the last
    field period of ``2 multiple`` periods of simulate from the orbit."""
    from ..model import geometry
    from ..observables import SHAPE_FRAMES, classify_mode, last_cycle_shapes
    from ..simulation import simulate

    run = simulate(
        params,
        periods=2 * multiple,
        samples_per_period=2 * SHAPE_FRAMES,
        options=GAIT_OPTIONS,
        initial_state=geometry.pack((0.0, 0.0), point.u),
    )
    row = {
        "sp": params.sperm_number,
        "mn": params.mason_number,
        "m0": params.m0_fraction,
        "polarity": params.polarity,
        "gamma": params.drag_ratio,
        "D": point.observable,
        "run_D": run.displacement_per_cycle(),
        "mode": classify_mode(run),
        "stability": "stable" if point.stable else "unstable",
    }
    return row, last_cycle_shapes(run)


def _fmt(value) -> str:
    return f"{value:g}" if isinstance(value, (float, np.floating)) else str(value)


def _default_label(columns) -> str:
    return f"M0={columns['m0'][0]:g}, {columns['polarity'][0]}"


def build_explorer(ds, title: str = "magfil explorer"):
    """The Bokeh layout of the explorer for the results ``ds`` (see the module docstring)."""
    return _page(explorer_table(ds), title)


def build_branch_explorer(paths, title: str = "magfil explorer"):
    """The Bokeh layout of the explorer for branch files of ``magfil continue``."""
    return _page(branch_table(paths), title)


def _page(table: dict, title: str):
    """The page of a table of :func:`explorer_table` or :func:`branch_table`."""
    from bokeh.layouts import column, row
    from bokeh.models import (
        ColumnDataSource,
        CustomJS,
        Div,
        HoverTool,
        Range1d,
        Slider,
        TapTool,
        Toggle,
    )
    from bokeh.palettes import Category10_10
    from bokeh.plotting import figure
    from bokeh.transform import factor_cmap

    cols = table["columns"]
    gaits = table["gaits"]
    n = len(cols["D"])
    data = {k: (v.tolist() if v.dtype == object else v) for k, v in cols.items()}
    data["index"] = np.arange(n)
    points = ColumnDataSource(data, name="points")
    tooltips = [
        (label, f"@{name}{{0.0000}}" if name in ("sp", "mn", "D", "m0", "gamma") else f"@{name}")
        for name, label in _SHOWN.items()
    ]
    if "f" in cols:
        tooltips.insert(0, ("f (Hz)", "@f{0.0000}"))
    if "speed_mm_s" in cols:
        tooltips.append(("U (mm/s)", "@speed_mm_s{0.0000}"))
    if "stability" in cols:
        tooltips.append(("gait", "@stability"))
    tooltips.append(("curve", "@curve"))

    plot = figure(
        name="d_plot",
        title=title,
        width=620,
        height=460,
        x_axis_label=table["x_label"],
        x_axis_type="log" if table.get("x_log") else "linear",
        y_axis_label="displacement per cycle D (units of L)",
        tools="pan,wheel_zoom,box_zoom,reset,save",
    )
    D = np.asarray(cols["D"], dtype=float)
    if np.ptp(D) < D_FLAT:  # autoscaled, a D that does not vary would show its round-off
        plot.y_range = Range1d(float(D.mean()) - D_FLAT_SPAN, float(D.mean()) + D_FLAT_SPAN)
    colour = {label: Category10_10[k % 10] for k, label in enumerate(table["curves"])}
    # a branch: solid where its gaits are stable, dashed where not; a sweep's curves: solid
    runs = table.get("lines") or [
        {"label": label, "x": cols["x"][idx], "y": cols["D"][idx], "stable": True}
        for label, idx in table["curves"].items()
    ]
    for run in runs:
        plot.line(
            np.asarray(run["x"], dtype=float),
            np.asarray(run["y"], dtype=float),
            color=colour[run["label"]],
            line_width=1.5,
            line_dash="solid" if run["stable"] else "dashed",
            legend_label=run["label"][:60],
        )
    modes = sorted(set(cols["mode"]))
    marker = plot.scatter(
        "x",
        "D",
        source=points,
        size=9,
        line_color="black",
        line_width=0.5,
        fill_color=factor_cmap("mode", [MODE_POINT_COLORS.get(m, "#000000") for m in modes], modes),
        selection_line_color="black",
        selection_line_width=2.5,
        nonselection_fill_alpha=0.5,
    )
    plot.add_tools(HoverTool(renderers=[marker], tooltips=tooltips), TapTool(renderers=[marker]))
    bifs = table.get("bifurcations")
    if bifs is not None and len(bifs["x"]):
        found = plot.scatter(
            "x",
            "D",
            source=ColumnDataSource({k: list(v) for k, v in bifs.items()}, name="bifurcations"),
            marker="marker",
            size=13,
            fill_color=None,
            line_color="black",
            line_width=2,
        )
        hover = [("bifurcation", "@kind"), ("at", "@x{0.000000}"), ("D", "@D{0.00000}"), ("curve", "@curve")]
        plot.add_tools(HoverTool(renderers=[found], tooltips=hover))
    # Mode legend from markers with no data: a legend on the selectable renderer loses its
    # glyphs once a point is selected (Bokeh 3.9).
    for m in modes:
        plot.scatter(
            [np.nan],
            [np.nan],
            size=9,
            line_color="black",
            line_width=0.5,
            fill_color=MODE_POINT_COLORS.get(m, "#000000"),
            legend_label=m,
        )
    plot.legend.location = "top_right"
    plot.legend.click_policy = "hide"
    plot.legend.label_text_font_size = "8pt"
    plot.hspan(y=0.0, line_color="black", line_width=0.6, line_dash="dotted")

    has_gaits = gaits is not None
    frames = gaits.shape[1] if has_gaits else 1
    nodes = gaits.shape[2] if has_gaits else 2
    if has_gaits:
        # Centred on the midpoint at the start of the cycle: the gait fits the view whatever the drift.
        mid0 = gaits[:, 0, nodes // 2, :]
        rel = gaits - mid0[:, None, None, :]
        gx = [a.ravel() for a in rel[..., 0].astype(np.float32)]
        gy = [a.ravel() for a in rel[..., 1].astype(np.float32)]
    else:
        gx = gy = [np.zeros(0, dtype=np.float32)] * n
    gait_src = ColumnDataSource({"sx": gx, "sy": gy}, name="gaits")
    filament = ColumnDataSource({"x": [], "y": []}, name="filament")
    midpoint = ColumnDataSource({"x": [], "y": []}, name="midpoint")
    current = ColumnDataSource({"x": [], "y": []}, name="current")
    h = GAIT_HALF_WIDTH
    gait_plot = figure(
        name="gait_plot",
        title=table.get("gait_title", "gait over the last cycle (click a point)"),
        width=460,
        height=460,
        x_range=Range1d(-h, h),
        y_range=Range1d(-h, h),
        x_axis_label="x - x_mid(start) (L)",
        y_axis_label="y - y_mid(start) (L)",
        tools="pan,wheel_zoom,reset,save",
    )
    gait_plot.line(
        "x", "y", source=midpoint, color="red", line_width=1.2, legend_label="midpoint over the cycle"
    )
    gait_plot.line("x", "y", source=filament, color="black", line_width=3)
    gait_plot.scatter("x", "y", source=current, color="red", size=7)
    gait_plot.legend.location = "top_left"
    slider = Slider(
        start=0,
        end=max(frames - 1, 1),
        value=0,
        step=1,
        title=table.get("frame_title", "frame (of the last cycle)"),
        name="frame",
        width=300,
        disabled=not has_gaits,
    )
    play = Toggle(label="Play / Pause", button_type="success", name="play", width=140, disabled=not has_gaits)
    info = Div(
        text=(
            "Click a point to see its gait."
            if has_gaits
            else "No gaits stored: rerun the sweep with [output] shapes = true."
        ),
        name="info",
        width=460,
    )
    args = dict(
        points=points,
        gaits=gait_src,
        filament=filament,
        midpoint=midpoint,
        current=current,
        slider=slider,
        info=info,
        play=play,
    )
    draw = f"""
const NODES = {nodes}, FRAMES = {frames}, MID = {nodes // 2};
function draw(i, f) {{
  if (i == null || i < 0) return;
  const sx = gaits.data.sx[i], sy = gaits.data.sy[i];
  if (sx.length == 0) return;
  const x = Array.from(sx.slice(f * NODES, (f + 1) * NODES));
  const y = Array.from(sy.slice(f * NODES, (f + 1) * NODES));
  filament.data = {{x: x, y: y}};
  current.data = {{x: [x[MID]], y: [y[MID]]}};
}}
"""
    on_select = CustomJS(
        args=args,
        code=draw
        + """
const sel = points.selected.indices;
if (sel.length == 0) return;
const i = sel[0];
window.magfil_point = i;
const sx = gaits.data.sx[i], sy = gaits.data.sy[i];
const mx = [], my = [];
for (let f = 0; f < FRAMES; f++) { mx.push(sx[f * NODES + MID]); my.push(sy[f * NODES + MID]); }
midpoint.data = {x: mx, y: my};
const d = points.data;
let text = `<b>point ${i}</b>: Sp = ${d.sp[i].toFixed(4)}, Mn = ${d.mn[i].toPrecision(4)}, M0 = ${d.m0[i].toFixed(4)}, ` +
  `${d.polarity[i]}, gamma = ${d.gamma[i].toFixed(4)}<br>D = ${d.D[i].toFixed(5)} L/cycle, ${d.mode[i]}`;
if (d.stability !== undefined) text += `, ${d.stability[i]} gait (${d.curve[i]})`;
if (d.f !== undefined) text += `<br>f = ${d.f[i].toPrecision(4)} Hz, U = ${d.speed_mm_s[i].toPrecision(4)} mm/s`;
info.text = text;
draw(i, slider.value);
""",
    )
    points.selected.js_on_change("indices", on_select)
    slider.js_on_change("value", CustomJS(args=args, code=draw + "draw(window.magfil_point, slider.value);"))
    play.js_on_change(
        "active",
        CustomJS(
            args=args,
            code=f"""
if (play.active) {{
  window.magfil_timer = setInterval(() => {{ slider.value = (slider.value + 1) % (slider.end + 1); }}, {FRAME_MS});
}} else if (window.magfil_timer != null) {{
  clearInterval(window.magfil_timer);
  window.magfil_timer = null;
}}
""",
        ),
    )
    return row(plot, column(gait_plot, row(play, slider), info))


def write_explorer(ds, path: str | Path, title: str = "magfil explorer", branches=None, table=None) -> Path:
    """Write the explorer of ``ds`` (or, with ``branches``, of those branch files of
    ``magfil continue``; or of a ``table`` such as :func:`design_gaits_table`'s; ``ds`` then
    ``None``) to one self-contained HTML file (BokehJS inlined)."""
    from bokeh.embed import file_html
    from bokeh.resources import INLINE

    if table is None:
        table = explorer_table(ds) if branches is None else branch_table(branches)
    html = file_html(_page(table, title), INLINE, title=title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(html, encoding="utf-8")
    return path

"""Animations of runs and the seed paper's ESI Movies 1-4.

Each frame shows, per panel, the filament centreline, its end magnets as arrows along the
end tangents (blue: moment along the tangent, orange: against it; length grows with the
moment's share), the midpoint trajectory since the first shown frame in red, and a
vertical black line at the midpoint's position in that first frame (seed Figs. 3-4). A
corner inset shows the field ``B(t) = (1, sin t)`` of seed §2.2; the header gives the time
in field periods ``T = 2 pi``.

* :func:`animate_run` - one run, the function behind ``magfil animate``;
* :func:`animate_comparison` - two or more runs side by side, one panel each;
* :func:`make_paper_movies` - ESI Movies 1-4, one multi-panel file per movie.

A GIF is always written; an MP4 as well when imageio-ffmpeg (the ``video`` extra) is
installed. Frames are drawn one at a time on an Agg canvas and handed to the writers as
they are made: the MP4 encoder streams them to disk; the GIF encoder (Pillow) keeps each
as a palette image, about one byte per pixel, until it writes the file.

Example
-------
>>> from magfil.params import FilamentParams
>>> paths = animate_run(FilamentParams(2.5, n_links=20), periods=1, out="run.gif")  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, MagfilError
from ..params import FilamentParams, SolverOptions
from ..simulation import PERIOD, SimulationResult, simulate
from ..validation import MIN_PERIODS, MIN_SAMPLES_PER_PERIOD, require_count

FRAMES_PER_PERIOD = 30  # frames drawn per field period by default
DPI = 100  # pixels per inch of the frames
PANEL_WIDTH = 4.8  # inches per panel; 480 px, a multiple of the 16-px video macro-block
FIG_HEIGHT = 4.32  # inches; 432 px, a multiple of 16 too
HEADER = 0.85  # inches at the top for the time, the field inset and the magnet key
PAD = 0.12  # free space around the filament's extent in a panel, in filament lengths

FILAMENT_COLOR = "0.15"
TRAJECTORY_COLOR = "red"  # as in seed Figs. 3-4
START_LINE_COLOR = "black"  # as in seed Figs. 3-4
ALONG_COLOR = "tab:blue"  # end moment along the local tangent
AGAINST_COLOR = "tab:orange"  # end moment against it (opposite polarity, left end)
MAGNET_MIN_LENGTH = 0.05  # arrow length of a vanishing moment share, filament lengths
MAGNET_GAIN = 0.2  # extra arrow length per unit moment share

VIDEO_EXTRA = "pip install magfil[video]"


class VideoEncoderMissing(MagfilError, ValueError):
    """An MP4 was asked for but imageio-ffmpeg, the MP4 encoder, is not installed."""


def mp4_encoder_available() -> bool:
    """Whether imageio-ffmpeg and its ffmpeg binary can be found."""
    try:
        import imageio_ffmpeg
    except ImportError:
        return False
    try:
        imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:
        return False
    return True


# ----------------------------------------------------------------------------- public API
def animate_run(
    params: FilamentParams,
    periods: int = 3,
    skip: int = 0,
    out: str | Path = "magfil.gif",
    fps: int = 20,
    frames_per_period: int = FRAMES_PER_PERIOD,
    options: SolverOptions = SolverOptions(),
) -> list[Path]:
    """Simulate one filament and animate field periods ``skip .. skip + periods``.

    Parameters
    ----------
    params
        The filament.
    periods
        Field periods shown (>= 1).
    skip
        Periods simulated before the first shown frame (>= 0), to pass the transient.
    out
        ``*.gif``, or ``*.mp4`` for an MP4 beside a GIF of the same name.
    fps
        Frames per second of the movie.
    frames_per_period
        Frames drawn per field period; ``periods * frames_per_period + 1`` in all.

    Returns
    -------
    list of Path
        The GIF, then the MP4 if one was asked for.

    Raises
    ------
    VideoEncoderMissing
        ``out`` ends in ``.mp4`` and imageio-ffmpeg is not installed (checked before any
        work is done).
    """
    return animate_comparison(
        [params],
        labels=None,
        periods=periods,
        skip=skip,
        out=out,
        fps=fps,
        frames_per_period=frames_per_period,
        options=options,
    )


def animate_comparison(
    params_list: Sequence[FilamentParams],
    labels: Sequence[str] | None = None,
    periods: int = 3,
    skip: int = 0,
    out: str | Path = "comparison.gif",
    fps: int = 20,
    frames_per_period: int = FRAMES_PER_PERIOD,
    options: SolverOptions = SolverOptions(),
    title: str | None = None,
) -> list[Path]:
    """Animate several runs side by side, one panel each, over the same time window.

    All panels share one length scale (the same span in x and y), each centred on its own
    run, so that shapes and distances compare directly. ``labels`` (one per run) head the
    panels above the parameter line; ``title`` heads the movie. Other arguments and the
    return value are those of :func:`animate_run`.
    """
    params_list = list(params_list)
    if not params_list:
        raise InputError("params_list must hold at least one FilamentParams, got none.")
    if labels is not None and len(labels) != len(params_list):
        raise InputError(f"labels must give one label per run ({len(params_list)}), got {len(labels)}.")
    periods = require_count("periods", periods, 1)
    skip = require_count("skip", skip, 0)
    fps = require_count("fps", fps, 1)
    frames_per_period = require_count("frames_per_period", frames_per_period, MIN_SAMPLES_PER_PERIOD)
    paths = _output_paths(out)  # fails early on a bad suffix or a missing encoder
    results = [
        simulate(
            p, periods=max(skip + periods, MIN_PERIODS), samples_per_period=frames_per_period, options=options
        )
        for p in params_list
    ]
    first = skip * frames_per_period
    last = (skip + periods) * frames_per_period
    render = _MovieFigure(results, labels, first, last, title)
    _write(render.frames(), paths, fps)
    return paths


@dataclass(frozen=True)
class PaperMovie:
    """One ESI movie: its runs, panel labels and time window."""

    name: str
    title: str
    runs: tuple[FilamentParams, ...]
    labels: tuple[str, ...]
    skip: int  # periods before the first frame
    periods: int  # periods shown


def paper_movies(n_links: int = 100, periods: int | None = None) -> tuple[PaperMovie, ...]:
    """The four ESI movies of the seed (§3), for ``n_links`` links.

    Movies 1-3 start after a transient of one period; Movie 4 starts at ``t = 0`` to show
    the re-orientation of the ``M0 = 0.7`` filament. Each shows 5 periods (Movie 3, whose
    filaments swim slowly, 10) unless ``periods`` sets one length for all.
    """

    def shown(default: int) -> int:
        return default if periods is None else periods

    def same(sp, m0=0.0):
        return FilamentParams(sp, m0_fraction=m0, polarity="same", n_links=n_links)

    def opposite(sp, m0):
        return FilamentParams(sp, m0_fraction=m0, polarity="opposite", n_links=n_links)

    return (
        PaperMovie(
            "movie1_same_polarity_M0_0",
            "ESI Movie 1: one magnet (M0 = 0); D peaks near Sp = 2.5",
            (same(1.0), same(2.5), same(5.0)),
            ("stiff, nearly reciprocal", "optimal propulsion", "floppy, deformation localised"),
            skip=1,
            periods=shown(5),
        ),
        PaperMovie(
            "movie2_opposite_polarity_modes",
            "ESI Movie 2: opposite polarity, M0 = 0.05",
            (opposite(1.7, 0.05), opposite(2.3, 0.05), opposite(5.0, 0.05)),
            ("forward mode", "backward mode", "horseshoe mode"),
            skip=1,
            periods=shown(5),
        ),
        PaperMovie(
            "movie3_same_polarity_mirror",
            "ESI Movie 3: same polarity, Sp = 2.5: mirror images swim apart",
            (same(2.5, 0.7), same(2.5, 0.3)),
            ("M0 = 0.7: swims left", "M0 = 0.3: swims right"),
            skip=1,
            periods=shown(10),
        ),
        PaperMovie(
            "movie4_opposite_polarity_reorientation",
            "ESI Movie 4: opposite polarity, Sp = 1.1, from t = 0",
            (opposite(1.1, 0.7), opposite(1.1, 0.3)),
            ("M0 = 0.7: turns ~180 degrees first", "M0 = 0.3"),
            skip=0,
            periods=shown(6),
        ),
    )


def make_paper_movies(
    out_dir: str | Path, quick: bool = False, fps: int = 20, video: bool | None = None
) -> list[Path]:
    """Write ESI Movies 1-4 into ``out_dir``, one multi-panel file per movie.

    Parameters
    ----------
    out_dir
        Folder, created if missing.
    quick
        ``N = 50``, 24 frames per period, 2 periods each (seconds); else ``N = 100``,
        30 frames per period and the lengths of :func:`paper_movies` (about a minute).
    video
        Also write MP4s: ``None`` (default) when imageio-ffmpeg is installed, ``False``
        never, ``True`` always (raises :class:`VideoEncoderMissing` without it).

    Returns
    -------
    list of Path
        Per movie its GIF, then its MP4 if written.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if video is None:
        video = mp4_encoder_available()
    n_links, frames_per_period, periods = (50, 24, 2) if quick else (100, 30, None)
    suffix = ".mp4" if video else ".gif"
    written: list[Path] = []
    for movie in paper_movies(n_links=n_links, periods=periods):
        written += animate_comparison(
            movie.runs,
            labels=movie.labels,
            periods=movie.periods,
            skip=movie.skip,
            out=out_dir / (movie.name + suffix),
            fps=fps,
            frames_per_period=frames_per_period,
            title=movie.title,
        )
    return written


# ----------------------------------------------------------------------------- internals
def _output_paths(out: str | Path) -> list[Path]:
    """``[gif]`` or ``[gif, mp4]`` for ``out``; checks the suffix and the MP4 encoder."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise InputError(f"out must end in .gif or .mp4, got {str(out)!r}.")
    if suffix == ".mp4" and not mp4_encoder_available():
        raise VideoEncoderMissing(
            f"writing {out.name} needs the MP4 encoder imageio-ffmpeg, which is not installed: "
            f"run `{VIDEO_EXTRA}` or ask for a .gif instead."
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    return [out.with_suffix(".gif"), out] if suffix == ".mp4" else [out]


def _write(frames: Iterable[np.ndarray], paths: list[Path], fps: int) -> None:
    """Stream RGB frames ``(H, W, 3)`` uint8 into a GIF (``paths[0]``) and an MP4 if listed."""
    from PIL import Image

    gif = paths[0]
    mp4_writers = []
    if len(paths) > 1:
        import imageio.v2 as imageio

        mp4_writers.append(
            imageio.get_writer(
                paths[1],
                format="FFMPEG",
                mode="I",
                fps=fps,
                codec="libx264",
                pixelformat="yuv420p",
                quality=8,
                macro_block_size=16,
                ffmpeg_log_level="error",
            )
        )

    def images() -> Iterator:
        for frame in frames:
            for writer in mp4_writers:
                writer.append_data(frame)
            yield Image.fromarray(frame)

    try:
        stream = images()
        first = next(stream)
        # Pillow pulls the remaining frames from the generator as it encodes the GIF.
        first.save(gif, save_all=True, append_images=stream, duration=round(1000 / fps), loop=0)
    finally:
        for writer in mp4_writers:
            writer.close()


def _describe(p: FilamentParams) -> str:
    return f"Sp = {p.sperm_number:g}, M0 = {p.m0_fraction:g}, {p.polarity} polarity"


def _field(t: float) -> tuple[float, float]:
    """``B(t) = (1, sin t)`` of seed §2.2."""
    return 1.0, math.sin(t)


class _MovieFigure:
    """One Agg figure with a panel per run, redrawn for each sample in ``first..last``."""

    def __init__(
        self,
        results: list[SimulationResult],
        labels: Sequence[str] | None,
        first: int,
        last: int,
        title: str | None,
    ) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.results = results
        self.first, self.last = first, last
        self.title = title
        self.nodes = [r.nodes[first : last + 1] for r in results]  # each (F, N + 1, 2)
        self.mids = [r.midpoint[first : last + 1] for r in results]  # each (F, 2)
        self.times = results[0].times[first : last + 1]

        n = len(results)
        width = PANEL_WIDTH * n
        self.fig = Figure(figsize=(width, FIG_HEIGHT), dpi=DPI)
        FigureCanvasAgg(self.fig)
        self.fig.patch.set_facecolor("white")

        # Panel boxes, in inches, then one length scale for all panels.
        left, right, bottom = 0.55, 0.2, 0.45
        title_room = 0.45 if labels is not None else 0.3
        box_w = PANEL_WIDTH - left - right
        box_h = FIG_HEIGHT - HEADER - title_room - bottom
        limits = _shared_limits(self.nodes, box_h / box_w)

        self.panels = []
        for j, (result, lim) in enumerate(zip(results, limits, strict=True)):
            ax = self.fig.add_axes(
                [(j * PANEL_WIDTH + left) / width, bottom / FIG_HEIGHT, box_w / width, box_h / FIG_HEIGHT]
            )
            ax.set_xlim(lim[0])
            ax.set_ylim(lim[1])
            ax.set_aspect("equal", adjustable="box")
            ax.set_xlabel("x / L", labelpad=1)
            if j == 0:
                ax.set_ylabel("y / L", labelpad=1)
            ax.tick_params(labelsize=8, pad=2)
            ax.grid(alpha=0.15)
            head = _describe(result.params)
            if labels is not None:
                head = f"{labels[j]}\n{head}"
            ax.set_title(head, fontsize=9, pad=4)
            self.panels.append(_Panel(ax, result.params, self.nodes[j], self.mids[j]))

        self.header = self.fig.text(
            0.5,
            1 - 0.3 / FIG_HEIGHT,
            "",
            ha="center",
            va="center",
            fontsize=11,
        )
        self.field = _FieldInset(self.fig, width)
        key_x = 1 - 0.15 / width
        self.fig.text(
            key_x, 1 - 0.25 / FIG_HEIGHT, "magnet along t", color=ALONG_COLOR, ha="right", fontsize=8
        )
        self.fig.text(
            key_x, 1 - 0.45 / FIG_HEIGHT, "magnet against t", color=AGAINST_COLOR, ha="right", fontsize=8
        )
        self.fig.text(
            key_x, 1 - 0.65 / FIG_HEIGHT, "midpoint path", color=TRAJECTORY_COLOR, ha="right", fontsize=8
        )

        # Blitting: draw the static parts (axes, ticks, labels) once and keep the pixels;
        # each frame restores them and draws only the moving artists on top.
        self.moving = [self.header, *self.field.artists]
        for panel in self.panels:
            self.moving += panel.artists
        for artist in self.moving:
            artist.set_animated(True)
        self.fig.canvas.draw()
        self.background = self.fig.canvas.copy_from_bbox(self.fig.bbox)

    def draw(self, k: int) -> np.ndarray:
        """Frame ``k`` (0-based within the window) as RGB ``(H, W, 3)`` uint8."""
        t = float(self.times[k])
        text = f"t = {t / PERIOD:.2f} T"
        if self.title:
            text = f"{self.title}     {text}"
        self.header.set_text(text)
        self.field.update(t)
        for panel in self.panels:
            panel.update(k)
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for artist in self.moving:
            self.fig.draw_artist(artist)
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def frames(self) -> Iterator[np.ndarray]:
        for k in range(self.last - self.first + 1):
            yield self.draw(k)


class _Panel:
    """The artists of one run: filament, end magnets, midpoint trail and start line."""

    def __init__(self, ax, params: FilamentParams, nodes: np.ndarray, mids: np.ndarray) -> None:
        self.params, self.nodes, self.mids = params, nodes, mids
        ax.axvline(mids[0, 0], color=START_LINE_COLOR, lw=1.0, zorder=1)
        (self.trail,) = ax.plot([], [], color=TRAJECTORY_COLOR, lw=1.2, zorder=2)
        (self.line,) = ax.plot([], [], color=FILAMENT_COLOR, lw=2.2, solid_capstyle="round", zorder=3)
        (self.mid,) = ax.plot([], [], "o", color=TRAJECTORY_COLOR, ms=4, zorder=4)
        self.shift = ax.text(
            0.03, 0.04, "", transform=ax.transAxes, fontsize=8, color=TRAJECTORY_COLOR, zorder=6
        )
        # End moments (seed §2.2): m_0 = +-M0 t_1 at s = 0, m_L = (1 - M0) t_N at s = 1.
        self.ends, signs, colors, lengths = [], [], [], []
        if params.m0_fraction > 0:
            self.ends.append(0)
            sign = 1.0 if params.polarity == "same" else -1.0
            signs.append(sign)
            colors.append(ALONG_COLOR if sign > 0 else AGAINST_COLOR)
            lengths.append(MAGNET_MIN_LENGTH + MAGNET_GAIN * params.m0_fraction)
        if params.m0_fraction < 1:
            self.ends.append(-1)
            signs.append(1.0)
            colors.append(ALONG_COLOR)
            lengths.append(MAGNET_MIN_LENGTH + MAGNET_GAIN * (1.0 - params.m0_fraction))
        self.scale = (np.array(signs) * np.array(lengths))[:, None]  # (M, 1)
        self.magnets = ax.quiver(
            np.zeros(len(self.ends)),
            np.zeros(len(self.ends)),
            np.ones(len(self.ends)),
            np.zeros(len(self.ends)),
            color=colors,
            angles="xy",
            scale_units="xy",
            scale=1.0,
            pivot="middle",
            width=0.013,
            headwidth=3.0,
            headlength=3.5,
            headaxislength=3.2,
            zorder=5,
        )
        self.artists = [self.trail, self.line, self.mid, self.magnets, self.shift]

    def update(self, k: int) -> None:
        x = self.nodes[k]  # (N + 1, 2)
        self.line.set_data(x[:, 0], x[:, 1])
        self.trail.set_data(self.mids[: k + 1, 0], self.mids[: k + 1, 1])
        self.mid.set_data([self.mids[k, 0]], [self.mids[k, 1]])
        self.shift.set_text(f"midpoint x - start: {self.mids[k, 0] - self.mids[0, 0]:+.3f}")
        # End tangents t_1 = x_1 - x_0 and t_N = x_N - x_{N-1}, normalised.
        t = np.array([x[1] - x[0] if e == 0 else x[-1] - x[-2] for e in self.ends])
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        v = t * self.scale
        self.magnets.set_offsets(np.array([x[0] if e == 0 else x[-1] for e in self.ends]))
        self.magnets.set_UVC(v[:, 0], v[:, 1])


class _FieldInset:
    """A corner inset with the field direction ``B(t)`` against the +-45 degree sweep."""

    def __init__(self, fig, width: float) -> None:
        size = HEADER - 0.1
        ax = fig.add_axes([0.08 / width, 1 - (size + 0.05) / FIG_HEIGHT, size / width, size / FIG_HEIGHT])
        ax.set_xlim(-0.25, 1.25)
        ax.set_ylim(-0.75, 0.75)
        ax.set_aspect("equal")
        ax.axis("off")
        r = 1.0 / math.sqrt(2.0)  # |B| <= sqrt 2: scale the arrow to at most length 1
        for s in (-1.0, 1.0):
            ax.plot([0, r], [0, s * r], color="0.75", lw=0.8, ls="--")
        ax.plot([0, 1.0], [0, 0], color="0.75", lw=0.8)
        ax.text(1.05, 0.55, "B(t)", fontsize=8, ha="center", va="center", color="purple")
        self.arrow = ax.quiver(
            [0.0], [0.0], [1.0], [0.0], color="purple", angles="xy", scale_units="xy", scale=1.0, width=0.06
        )
        self.artists = [self.arrow]

    def update(self, t: float) -> None:
        bx, by = _field(t)
        self.arrow.set_UVC([bx / math.sqrt(2.0)], [by / math.sqrt(2.0)])


def _shared_limits(nodes: list[np.ndarray], aspect: float) -> list[tuple[tuple, tuple]]:
    """Per-panel ``((x0, x1), (y0, y1))``: one span for all, each centred on its run.

    ``nodes`` are ``(F, N + 1, 2)`` over the shown window; ``aspect`` is the panel box's
    height over width, matched so that equal-aspect axes fill their box.
    """
    lo = [x.reshape(-1, 2).min(axis=0) for x in nodes]
    hi = [x.reshape(-1, 2).max(axis=0) for x in nodes]
    span = np.max([h - low for h, low in zip(hi, lo, strict=True)], axis=0) + 2 * PAD  # (2,)
    span = np.maximum(span, [span[1] / aspect, span[0] * aspect])
    out = []
    for h, low in zip(hi, lo, strict=True):
        c = 0.5 * (h + low)
        out.append(((c[0] - span[0] / 2, c[0] + span[0] / 2), (c[1] - span[1] / 2, c[1] + span[1] / 2)))
    return out

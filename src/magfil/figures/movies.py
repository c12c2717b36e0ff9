"""Animations of runs and the seed paper's ESI Movies 1-4.

Each frame shows, per panel, the filament centreline, its end magnets as arrows along the
end tangents (blue: moment along the tangent, orange: against it; length grows with the
moment's share), the midpoint trajectory since the first shown frame in red, and a
vertical black line at the midpoint's position in that first frame (seed Figs. 3-4). A
corner inset shows the run's field ``B(t)`` (default the seed's ``(1, sin t)``, §2.2); the header gives the time
in field periods ``T = 2 pi``.

* :func:`animate_run` - one run, the function behind ``magfil animate``;
* :func:`animate_comparison` - two or more runs side by side, one panel each;
* :func:`make_paper_movies` - ESI Movies 1-4, one multi-panel file per movie
  (:func:`paper_movie_jobs` and :func:`render_paper_movie` render them one at a time, in parallel
  if wished); the drawing itself is in :mod:`magfil.figures.movie_frames`.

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

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, MagfilError
from ..params import FilamentParams, SolverOptions
from ..simulation import simulate
from ..validation import MIN_PERIODS, MIN_SAMPLES_PER_PERIOD, require_count
from .movie_frames import DPI, FIG_HEIGHT, PANEL_WIDTH, MovieFigure

FRAMES_PER_PERIOD = 30  # frames drawn per field period by default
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
    render = MovieFigure(results, labels, first, last, title)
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


@dataclass(frozen=True)
class MovieJob:
    """One movie to render: picklable, so that movies can be rendered in parallel."""

    movie: PaperMovie
    out: Path  # *.gif, or *.mp4 for an MP4 beside a GIF
    fps: int
    frames_per_period: int


def paper_movie_jobs(
    out_dir: str | Path, quick: bool = False, fps: int = 20, video: bool | None = None
) -> list[MovieJob]:
    """The jobs of :func:`make_paper_movies` (same arguments), to render one by one or in parallel.

    Creates ``out_dir``.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if video is None:
        video = mp4_encoder_available()
    n_links, frames_per_period, periods = (50, 24, 2) if quick else (100, 30, None)
    suffix = ".mp4" if video else ".gif"
    return [
        MovieJob(movie, out_dir / (movie.name + suffix), fps, frames_per_period)
        for movie in paper_movies(n_links=n_links, periods=periods)
    ]


def render_paper_movie(job: MovieJob) -> list[Path]:
    """Simulate and write one :class:`MovieJob`; returns its GIF, then its MP4 if written."""
    movie = job.movie
    return animate_comparison(
        movie.runs,
        labels=movie.labels,
        periods=movie.periods,
        skip=movie.skip,
        out=job.out,
        fps=job.fps,
        frames_per_period=job.frames_per_period,
        title=movie.title,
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
    return [path for job in paper_movie_jobs(out_dir, quick, fps, video) for path in render_paper_movie(job)]


# ----------------------------------------------------------------------------- internals
GIF_COLORS = 255  # palette size of the GIFs (at most 256)
FASTOCTREE = 2  # PIL.Image.Quantize.FASTOCTREE (the enum exists only from Pillow 9.1)
NO_DITHER = 0  # PIL.Image.Dither.NONE: nearest palette colour, no noise between frames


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
        # One palette for the whole GIF, from the first frame (it already shows every colour:
        # the filament, the magnets, the trail's marker, the field arrow); mapping each frame
        # to it is ~10x cheaper than Pillow's default adaptive palette per frame, which made
        # GIF encoding most of a movie's cost, and the file is smaller.
        palette = None
        for frame in frames:
            for writer in mp4_writers:
                writer.append_data(frame)
            image = Image.fromarray(frame)
            if palette is None:
                palette = image.quantize(colors=GIF_COLORS, method=FASTOCTREE)
            yield image.quantize(palette=palette, dither=NO_DITHER)

    try:
        stream = images()
        first = next(stream)
        # Pillow pulls the remaining frames from the generator as it encodes the GIF.
        first.save(gif, save_all=True, append_images=stream, duration=round(1000 / fps), loop=0)
    finally:
        for writer in mp4_writers:
            writer.close()


__all__ = [
    "DPI",
    "FIG_HEIGHT",
    "FRAMES_PER_PERIOD",
    "PANEL_WIDTH",
    "MovieJob",
    "PaperMovie",
    "VideoEncoderMissing",
    "animate_comparison",
    "animate_run",
    "make_paper_movies",
    "mp4_encoder_available",
    "paper_movie_jobs",
    "paper_movies",
    "render_paper_movie",
]

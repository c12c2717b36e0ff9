"""What a sweep computes: :class:`SweepConfig` and its TOML form, :func:`load_config`.

A sweep is the Cartesian product of the values in ``grid`` (one axis per swept field, in
the order given), each point run with the ``fixed`` filament fields, the same number of
``periods`` and the same :class:`~magfil.params.SolverOptions`. Everything is checked when
the config is built, before any simulation starts: a bad key or value raises
:class:`ValueError` with one sentence that starts with the key's path, for example
``grid.sperm_number[2]: sperm_number must be > 0, got -1.0.``

The TOML layout (see ``docs/sweeps.md`` and ``examples/``)::

    name = "fig3a"
    periods = 25
    samples_per_period = 50
    [grid]
    sperm_number = {start = 0.5, stop = 6, num = 56}   # or a list of values
    m0_fraction = [0.0, 0.05, 0.1, 0.3, 0.5]
    [fixed]
    n_links = 100
    [solver]
    rtol = 1e-7
    [field]              # optional: the field of every point (default the seed's B = (1, sin t))
    kind = "dipole"
    position = [-10.0, 0.0]
    [output]
    path = "fig3a.nc"    # relative to the config file's folder
    shapes = false       # true: also keep each point's last-cycle gait (docs/explorer.md)

A *path* is a list of points traversed together instead of a product: ``[path]`` maps
filament fields to equal-length lists, zipped along one dimension ``point`` that comes
before the grid axes (``magfil design`` walks (Sp, Mn) along a frequency range this way)::

    [path]
    sperm_number = [1.5, 2.0, 2.9]
    mason_number = [3.4, 1.9, 0.8]
    [grid]               # optional with a path: each path point runs the whole grid
    m0_fraction = [0.0, 0.1]
"""

from __future__ import annotations

import itertools
import math
import sys
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields, replace
from dataclasses import field as dc_field
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..params import FieldSpec, FilamentParams, SolverOptions
from ..validation import MIN_PERIODS, MIN_SAMPLES_PER_PERIOD
from ..validation import require_int as _require_int
from ..validation import show as _show

# The field is the [field] table of the whole sweep, not a value to put in [fixed] or [grid].
FILAMENT_FIELDS = tuple(f.name for f in fields(FilamentParams) if f.name != "field")
SOLVER_FIELDS = tuple(f.name for f in fields(SolverOptions))
GRID_KEYS = FILAMENT_FIELDS + ("periods",)  # fields that may span a grid axis
TOP_LEVEL_KEYS = (
    "name",
    "periods",
    "samples_per_period",
    "grid",
    "fixed",
    "solver",
    "field",
    "output",
    "path",
)
OUTPUT_KEYS = ("path", "shapes")
PATH_DIM = "point"  # the dimension along which the fields of a [path] vary together
LINSPACE_KEYS = ("start", "stop", "num")
LINSPACE_DIGITS = 12  # linspace values are rounded to this many significant digits
MAX_POINTS = 1_000_000  # every point is built (and checked) up front: ~10 s at this size
_PLACEHOLDER_SP = 1.0  # a valid sperm_number, to check one other field on its own


@dataclass(frozen=True)
class GridPoint:
    """One point of a sweep: its index into the grid and what to run there."""

    index: tuple[int, ...]
    params: FilamentParams
    periods: int


@dataclass(frozen=True)
class SweepConfig:
    """A validated parameter sweep.

    Parameters
    ----------
    grid
        Swept fields in axis order, each mapped to its values (non-empty, no repeats).
        Keys are :class:`~magfil.params.FilamentParams` fields or ``"periods"``.
    fixed
        The non-swept :class:`~magfil.params.FilamentParams` fields; the rest take their
        defaults. ``sperm_number`` has no default, so it must be in ``grid`` or ``fixed``.
    periods
        Field periods per run (>= 2), ignored when ``"periods"`` is a grid axis.
    samples_per_period
        Output samples per period (>= 4); they set how the mode is classified, not ``D``.
    solver
        Integration settings shared by every point.
    output
        The gathered NetCDF file; the point store is the folder ``<output>.points``.
    name
        A label carried into the dataset's attributes.
    field
        The field of every point (``None``: the seed's); the ``[field]`` table, a
        :class:`~magfil.params.FieldSpec` in its dict form (``kind`` plus parameters).
    path
        Filament fields mapped to equal-length value lists that vary together along the
        first dimension, ``"point"`` (empty: no path). With a path, ``grid`` may be empty.
    shapes
        Also store each point's gait over the last cycle
        (:func:`~magfil.observables.last_cycle_shapes`) and gather it as ``shape_x`` and
        ``shape_y`` (``docs/explorer.md``, about 13 kB per point in NetCDF).
    store
        The point store folder (default ``<output>.points``); points are named by the hash
        of their inputs, so one store may serve many sweeps (``magfil design`` shares one).

    Examples
    --------
    >>> cfg = SweepConfig.from_dict({"grid": {"sperm_number": [1, 2]}, "fixed": {"n_links": 20}})
    >>> cfg.shape, cfg.points()[1].params.sperm_number
    ((2,), 2.0)
    """

    grid: dict[str, tuple]
    fixed: dict[str, Any] = dc_field(default_factory=dict)
    periods: int = 25
    samples_per_period: int = 50
    solver: SolverOptions = SolverOptions()
    output: Path = Path("sweep.nc")
    name: str = "sweep"
    field: FieldSpec | None = None
    path: dict[str, tuple] = dc_field(default_factory=dict)
    shapes: bool = False
    store: Path | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if self.field is not None:
            set_(self, "field", _checked("field", FieldSpec.from_dict, self.field))
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"name: must be a non-empty string, got {self.name!r}.")
        set_(self, "periods", _checked("periods", _require_int, "periods", self.periods, MIN_PERIODS))
        set_(
            self,
            "samples_per_period",
            _checked(
                "samples_per_period",
                _require_int,
                "samples_per_period",
                self.samples_per_period,
                MIN_SAMPLES_PER_PERIOD,
            ),
        )
        if not isinstance(self.solver, SolverOptions):
            raise InputError(f"solver: must be a SolverOptions, got {type(self.solver).__name__}.")
        if not isinstance(self.output, (str, Path)):
            raise InputError(f"output.path: must be a path, got {self.output!r}.")
        set_(self, "output", Path(self.output))
        if not isinstance(self.shapes, bool):
            raise InputError(f"output.shapes: must be true or false, got {self.shapes!r}.")
        if self.store is not None:
            if not isinstance(self.store, (str, Path)):
                raise InputError(f"store: must be a path, got {self.store!r}.")
            set_(self, "store", Path(self.store))
        set_(self, "fixed", _checked_fixed(self.fixed))
        set_(self, "path", _checked_path(self.path, self.fixed))
        if self.grid or not self.path:
            set_(self, "grid", _checked_grid(self.grid, self.fixed))
        else:
            set_(self, "grid", {})
        both = sorted(set(self.grid) & set(self.path))
        if both:
            raise InputError(f"{both[0]}: is in both [grid] and [path]; give it in one of them.")
        if math.prod(self.shape) > MAX_POINTS:
            raise InputError(
                f"grid: {' x '.join(str(n) for n in self.shape)} points exceed the "
                f"limit of {MAX_POINTS}; split the sweep."
            )
        if all("sperm_number" not in t for t in (self.grid, self.fixed, self.path)):
            raise InputError(
                "sperm_number: must be given in [grid] or [fixed] (it has no default), or in [path]."
            )
        # Build every point now so that no combination can fail once the sweep has started.
        points = []
        for index, values in zip(self._indices(), self._combinations(), strict=True):
            if self.path:  # values = (path index, *grid values)
                point = {k: v[values[0]] for k, v in self.path.items()}
                point |= dict(zip(self.grid, values[1:], strict=True))
            else:
                point = dict(zip(self.grid, values, strict=True))
            periods = point.pop("periods", self.periods)
            try:
                params = FilamentParams(**self.fixed, **point, field=self.field)
            except ValueError as exc:
                raise InputError(f"grid point {point}: {exc}") from None
            points.append(GridPoint(index=index, params=params, periods=periods))
        set_(self, "_points", tuple(points))

    # ------------------------------------------------------------------ the grid
    @property
    def dims(self) -> tuple[str, ...]:
        """The grid axes, in order (after ``"point"`` for a path): the dataset's dimensions."""
        return ((PATH_DIM,) if self.path else ()) + tuple(self.grid)

    @property
    def path_length(self) -> int:
        """Points along the path (0 without a path)."""
        return len(next(iter(self.path.values()))) if self.path else 0

    @property
    def shape(self) -> tuple[int, ...]:
        return ((self.path_length,) if self.path else ()) + tuple(len(v) for v in self.grid.values())

    @property
    def n_points(self) -> int:
        return math.prod(self.shape)

    @property
    def store_path(self) -> Path:
        """The point store folder: ``store`` if given, else beside the output, ``<output>.points``."""
        if self.store is not None:
            return self.store
        return self.output.with_name(self.output.name + ".points")

    def points(self) -> tuple[GridPoint, ...]:
        """Every grid point, in C order of the grid axes."""
        return self._points  # type: ignore[attr-defined]

    def _indices(self) -> Iterator[tuple[int, ...]]:
        return itertools.product(*(range(n) for n in self.shape))

    def _combinations(self) -> Iterator[tuple]:
        if self.path:
            return itertools.product(range(self.path_length), *self.grid.values())
        return itertools.product(*self.grid.values())

    # ------------------------------------------------------------------ conversions
    def with_output(self, path: str | Path) -> SweepConfig:
        """The same sweep writing to ``path`` (and storing points beside it)."""
        return replace(self, output=Path(path).expanduser())

    def to_dict(self) -> dict[str, Any]:
        """The TOML structure of this config (grids as lists); inverse of :meth:`from_dict`."""
        data: dict[str, Any] = {"name": self.name}
        if "periods" not in self.grid:
            data["periods"] = self.periods
        data["samples_per_period"] = self.samples_per_period
        if self.grid or not self.path:
            data["grid"] = {k: list(v) for k, v in self.grid.items()}
        if self.path:
            data["path"] = {k: list(v) for k, v in self.path.items()}
        data["fixed"] = dict(self.fixed)
        data["solver"] = self.solver.to_dict()
        if self.field is not None:
            data["field"] = self.field.to_dict()
        data["output"] = {"path": str(self.output)} | ({"shapes": True} if self.shapes else {})
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], base_dir: str | Path | None = None) -> SweepConfig:
        """Build a config from the TOML structure (see the module docstring).

        ``base_dir`` is where a relative ``output.path`` points from (default: the current
        folder). Without ``[output]`` the output is ``<base_dir>/<name>.nc``.
        """
        if not isinstance(data, Mapping):
            raise InputError(f"a sweep config must be a table of keys, got {type(data).__name__}.")
        _reject_unknown(data, TOP_LEVEL_KEYS, "the top level")
        base = Path(base_dir) if base_dir is not None else Path()
        path = _table(data, "path")
        _reject_unknown(path, FILAMENT_FIELDS, "[path]")
        grid = data.get("grid", {} if path else None)
        if not isinstance(grid, Mapping) or not (grid or path):
            raise InputError("grid: a sweep needs a [grid] table with at least one swept key.")
        _reject_unknown(grid, GRID_KEYS, "[grid]")
        if "periods" in grid and "periods" in data:
            raise InputError("periods: is both a grid axis and a top-level key; give it once.")
        fixed = _table(data, "fixed")
        _reject_unknown(fixed, FILAMENT_FIELDS, "[fixed]")
        solver_table = _table(data, "solver")
        _reject_unknown(solver_table, SOLVER_FIELDS, "[solver]")
        try:
            solver = SolverOptions(**solver_table)
        except ValueError as exc:
            raise InputError(_with_key_path("solver", SOLVER_FIELDS, str(exc))) from None
        name = data.get("name", "sweep")
        output_table = _table(data, "output")
        _reject_unknown(output_table, OUTPUT_KEYS, "[output]")
        out_path = output_table.get("path", f"{name}.nc" if isinstance(name, str) and name else "sweep.nc")
        if not isinstance(out_path, (str, Path)) or not str(out_path):
            raise InputError(f"output.path: must be a non-empty string, got {out_path!r}.")
        output = Path(out_path).expanduser()
        if not output.is_absolute():
            output = base / output
        kwargs: dict[str, Any] = {}
        if "field" in data:
            kwargs["field"] = _table(data, "field")
        for key in ("periods", "samples_per_period"):
            if key in data:
                kwargs[key] = data[key]
        if path:
            kwargs["path"] = {k: _path_values(k, v) for k, v in path.items()}
        if "shapes" in output_table:
            kwargs["shapes"] = output_table["shapes"]
        return cls(
            grid={k: _grid_values(k, v) for k, v in grid.items()},
            fixed=dict(fixed),
            solver=solver,
            output=output,
            name=name,
            **kwargs,
        )


def load_config(path: str | Path) -> SweepConfig:
    """Read and validate a sweep config from a TOML file.

    A relative ``[output] path`` resolves against the file's folder; without ``name`` the
    sweep is named after the file.
    """
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(f"config file {path} does not exist.") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:  # TOML is UTF-8 text
        raise InputError(f"config file {path} is not valid TOML: {exc}.") from None
    data.setdefault("name", path.stem)
    return SweepConfig.from_dict(data, base_dir=path.parent)


# ---------------------------------------------------------------------- validation
def _reject_unknown(table: Mapping, allowed: tuple[str, ...], where: str) -> None:
    unknown = [k for k in table if k not in allowed]
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r} in {where}; allowed keys are {', '.join(allowed)}.")


def _table(data: Mapping, key: str) -> Mapping:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise InputError(f"{key}: must be a table ([{key}]), got {value!r}.")
    return value


def _grid_values(key: str, spec: Any) -> tuple:
    """A grid axis from a list of values or a ``{start, stop, num}`` linspace table."""
    if isinstance(spec, Mapping):
        _reject_unknown(spec, LINSPACE_KEYS, f"grid.{key}")
        missing = [k for k in LINSPACE_KEYS if k not in spec]
        if missing:
            raise InputError(
                f"grid.{key}: a linspace table needs start, stop and num; {missing[0]} is missing."
            )
        start = _checked(f"grid.{key}.start", _real, spec["start"])
        stop = _checked(f"grid.{key}.stop", _real, spec["stop"])
        num = _checked(f"grid.{key}.num", _require_int, "num", spec["num"], 1, MAX_POINTS)
        if num == 1:
            return (start,)
        step = (stop - start) / (num - 1)
        # Rounded so that coordinates print, compare and hash as the values a user would type.
        return tuple(float(f"{start + i * step:.{LINSPACE_DIGITS}g}") for i in range(num))
    if isinstance(spec, (str, bytes)) or not hasattr(spec, "__iter__"):
        raise InputError(
            f"grid.{key}: must be a list of values or a {{start, stop, num}} table, got {spec!r}; "
            "put single values in [fixed]."
        )
    values = tuple(v.item() if hasattr(v, "item") else v for v in spec)  # numpy scalars -> Python
    if not values:
        raise InputError(f"grid.{key}: must hold at least one value.")
    return values


def _real(value: Any) -> float:
    # An int past the float range makes math.isfinite raise OverflowError: check the float.
    if isinstance(value, bool) or not isinstance(value, (int, float)) or abs(value) > sys.float_info.max:
        raise InputError(f"must be a finite real number, got {_show(value)}.")
    if not math.isfinite(value):
        raise InputError(f"must be a finite real number, got {value!r}.")
    return float(value)


def _checked(key_path: str, check, *args):
    """``check(*args)`` with its ValueError prefixed by ``key_path``."""
    try:
        return check(*args)
    except ValueError as exc:
        raise InputError(f"{key_path}: {exc}") from None


def _with_key_path(table: str, names: tuple[str, ...], message: str) -> str:
    """Prefix a field's validation message with ``table.field``."""
    for name in names:
        if message.startswith(name + " "):
            return f"{table}.{name}: {message}"
    return f"{table}: {message}"


def _one_field(name: str, value: Any) -> Any:
    """``value`` as :class:`FilamentParams` stores it, checked on its own."""
    others = {} if name == "sperm_number" else {"sperm_number": _PLACEHOLDER_SP}
    return getattr(FilamentParams(**others, **{name: value}), name)


def _checked_fixed(fixed: Mapping[str, Any]) -> dict[str, Any]:
    if not isinstance(fixed, Mapping):
        raise InputError(f"fixed: must be a table of filament parameters, got {fixed!r}.")
    _reject_unknown(fixed, FILAMENT_FIELDS, "[fixed]")
    return {k: _checked(f"fixed.{k}", _one_field, k, v) for k, v in fixed.items()}


def _checked_grid(grid: Mapping[str, Any], fixed: Mapping[str, Any]) -> dict[str, tuple]:
    if not isinstance(grid, Mapping) or not grid:
        raise InputError("grid: a sweep needs at least one swept key.")
    _reject_unknown(grid, GRID_KEYS, "[grid]")
    out: dict[str, tuple] = {}
    for key, values in grid.items():
        if key in fixed:
            raise InputError(f"{key}: is in both [grid] and [fixed]; give it in one of them.")
        values = _grid_values(key, values)
        checked = []
        for i, value in enumerate(values):
            if key == "periods":
                value = _checked(f"grid.periods[{i}]", _require_int, "periods", value, MIN_PERIODS)
            else:
                value = _checked(f"grid.{key}[{i}]", _one_field, key, value)
            if value in checked:
                raise InputError(
                    f"grid.{key}[{i}]: value {value!r} repeats grid.{key}[{checked.index(value)}]; "
                    "grid values must be distinct."
                )
            checked.append(value)
        out[key] = tuple(checked)
    return out


def _path_values(key: str, spec: Any) -> tuple:
    """A path field's values: a non-empty list (repeats allowed: a path may revisit a point)."""
    if isinstance(spec, (str, bytes, Mapping)) or not hasattr(spec, "__iter__"):
        raise InputError(f"path.{key}: must be a list of values, got {_show(spec)}.")
    values = tuple(v.item() if hasattr(v, "item") else v for v in spec)  # numpy scalars -> Python
    if not values:
        raise InputError(f"path.{key}: must hold at least one value.")
    return values


def _checked_path(path: Mapping[str, Any], fixed: Mapping[str, Any]) -> dict[str, tuple]:
    if not isinstance(path, Mapping):
        raise InputError(f"path: must be a table of filament parameters, got {_show(path)}.")
    _reject_unknown(path, FILAMENT_FIELDS, "[path]")
    out: dict[str, tuple] = {}
    for key, values in path.items():
        if key in fixed:
            raise InputError(f"{key}: is in both [path] and [fixed]; give it in one of them.")
        values = _path_values(key, values)
        out[key] = tuple(_checked(f"path.{key}[{i}]", _one_field, key, v) for i, v in enumerate(values))
    lengths = {k: len(v) for k, v in out.items()}
    if len(set(lengths.values())) > 1:
        detail = ", ".join(f"{k} has {n}" for k, n in lengths.items())
        raise InputError(f"path: every field needs the same number of values; {detail}.")
    return out

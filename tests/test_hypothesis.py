"""Property-based checks of every input path: arbitrary values give a valid object or one
clear :class:`ValueError` naming what was wrong - never another exception, a hang or a
silently different value (issue #4, "Hardened inputs").

The allowed ranges below are written out from ``docs/supported.md`` on purpose, not
imported from :mod:`magfil.params`, so that a change of either shows up here.

Hypothesis runs derandomized (a fixed seed per test) with a modest number of examples, so
the file is deterministic and takes a few seconds; raise ``MAGFIL_HYPOTHESIS_EXAMPLES`` for
a deeper search.
"""

from __future__ import annotations

import contextlib
import io
import math
import numbers
import os
import re
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from magfil import cli
from magfil.params import FilamentParams, SolverOptions
from magfil.sweep import SweepConfig, load_config

settings.register_profile(
    "magfil",
    derandomize=True,
    deadline=None,
    database=None,
    max_examples=int(os.environ.get("MAGFIL_HYPOTHESIS_EXAMPLES", "60")),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
PROFILE = settings.get_profile("magfil")

# ------------------------------------------------------------------ the specification
# docs/supported.md, "Validation rules".
SP_RANGE = (0.1, 1e3)
MN_MAX = 1e6
GAMMA_RANGE = (1e-3, 1e3)
N_RANGE = (2, 2000)
MAX_STEPS_RANGE = (1, 2**31 - 1)


def _real(v) -> float | None:
    """The float a real field stores, or None if ``v`` is not a finite real."""
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        return None
    try:
        x = float(v)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


def _integer(v) -> int | None:
    if isinstance(v, bool):
        return None
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return None


def _in(x, lo, hi):
    return x is not None and lo <= x <= hi


FILAMENT_SPEC = {
    "sperm_number": lambda v: (x := _real(v)) is not None and _in(x, *SP_RANGE),
    "mason_number": lambda v: (x := _real(v)) is not None and _in(x, 0.0, MN_MAX),
    "m0_fraction": lambda v: (x := _real(v)) is not None and _in(x, 0.0, 1.0),
    "polarity": lambda v: isinstance(v, str) and v in ("same", "opposite"),
    "n_links": lambda v: _in(_integer(v), *N_RANGE),
    "drag_ratio": lambda v: (x := _real(v)) is not None and _in(x, *GAMMA_RANGE),
}
SOLVER_SPEC = {
    "rtol": lambda v: (x := _real(v)) is not None and 0.0 < x < 1.0,
    "atol": lambda v: (x := _real(v)) is not None and 0.0 < x < 1.0,
    "method": lambda v: isinstance(v, str) and v in ("cvode", "BDF", "Radau", "LSODA"),
    "max_steps": lambda v: _in(_integer(v), *MAX_STEPS_RANGE),
    "max_wall_seconds": lambda v: v is None or ((x := _real(v)) is not None and x > 0),
}
STRING_FIELDS = {"polarity", "method"}
INT_FIELDS = {"n_links", "max_steps"}


def _stored(name, v):
    """What a valid value ``v`` of field ``name`` must be stored as."""
    if name in STRING_FIELDS or v is None:
        return v
    if name in INT_FIELDS:
        return _integer(v)
    return float(v)


# ------------------------------------------------------------------ value strategies
# Ints past the float range; 10**5000 cannot even be printed (Python's 4300-digit limit).
HUGE_INTS = st.sampled_from([10**400, -(10**400), 2**63, 2**31, 10**7, -(10**7)])
UNPRINTABLE_INT = st.just(10**5000)
NUMPY_VALUES = st.sampled_from(
    [np.float64(2.0), np.float32(0.5), np.int64(7), np.int32(3), np.bool_(True), np.array([1.0]), np.nan]
)
STRINGS = st.one_of(
    st.sampled_from(["same", "opposite", "cvode", "BDF", "Radau", "LSODA", "", "2.5", "SAME", " same"]),
    st.text(max_size=8),
)
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-5, max_value=3000),
    HUGE_INTS,
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-2.0, max_value=3.0),
    st.floats(min_value=1e-4, max_value=1e7),
    STRINGS,
    NUMPY_VALUES,
)
ANY_VALUE = st.one_of(SCALARS, st.lists(SCALARS, max_size=3), st.dictionaries(STRINGS, SCALARS, max_size=2))
ANY_PARAMETER = st.one_of(ANY_VALUE, UNPRINTABLE_INT)  # parameter objects must cope with it too


def _names(message: str, names) -> bool:
    return any(re.search(rf"(^|[\s.\[(']){re.escape(n)}\b", message) for n in names)


def _check_dataclass(cls, spec, kwargs):
    bad = [k for k, v in kwargs.items() if not spec[k](v)]
    try:
        obj = cls(**kwargs)
    except ValueError as exc:
        assert bad, f"{cls.__name__}({kwargs!r}) rejected valid input: {exc}"
        message = str(exc)
        assert "\n" not in message and message.endswith(".")
        assert _names(message, bad), f"{message!r} names none of the bad fields {bad}"
        return
    assert not bad, f"{cls.__name__}({kwargs!r}) accepted invalid {bad}"
    for k, v in kwargs.items():
        got, want = getattr(obj, k), _stored(k, v)
        assert got == want and type(got) is type(want), (k, v, got)
    assert cls.from_dict(obj.to_dict()) == obj  # a valid object round-trips


def _field_values(spec, valid):
    """Per field: mostly a valid value (from ``valid``), sometimes anything."""
    return st.fixed_dictionaries({}, optional={k: st.one_of(valid[k], ANY_PARAMETER) for k in spec})


VALID_FILAMENT = {
    "sperm_number": st.floats(*SP_RANGE) | st.integers(1, 1000),
    "mason_number": st.floats(0.0, MN_MAX) | st.just(0),
    "m0_fraction": st.floats(0.0, 1.0) | st.sampled_from([0, 1]),
    "polarity": st.sampled_from(["same", "opposite"]),
    "n_links": st.integers(*N_RANGE) | st.sampled_from([2.0, 100.0, np.int64(50)]),
    "drag_ratio": st.floats(*GAMMA_RANGE),
}
VALID_SOLVER = {
    "rtol": st.floats(1e-14, 0.5),
    "atol": st.floats(1e-14, 0.5),
    "method": st.sampled_from(["cvode", "BDF", "Radau", "LSODA"]),
    "max_steps": st.integers(*MAX_STEPS_RANGE),
    "max_wall_seconds": st.none() | st.floats(1e-6, 1e6),
}


# ------------------------------------------------------------------ parameter objects
@PROFILE
@given(
    sp=st.one_of(VALID_FILAMENT["sperm_number"], ANY_PARAMETER),
    rest=_field_values(FILAMENT_SPEC, VALID_FILAMENT),
)
def test_filament_params_accept_exactly_the_documented_values(sp, rest):
    rest.pop("sperm_number", None)
    _check_dataclass(FilamentParams, FILAMENT_SPEC, {"sperm_number": sp, **rest})


@PROFILE
@given(kwargs=_field_values(SOLVER_SPEC, VALID_SOLVER))
def test_solver_options_accept_exactly_the_documented_values(kwargs):
    _check_dataclass(SolverOptions, SOLVER_SPEC, kwargs)


@PROFILE
@given(
    data=st.dictionaries(
        st.one_of(st.sampled_from(list(FILAMENT_SPEC)), STRINGS, st.integers(), st.none()),
        ANY_VALUE,
        max_size=7,
    )
)
def test_filament_params_from_dict_never_raises_anything_but_value_error(data):
    try:
        FilamentParams.from_dict(data)
    except ValueError as exc:
        assert "\n" not in str(exc)


# ------------------------------------------------------------------ the sweep config
def _valid_config():
    return {
        "name": "h",
        "periods": 3,
        "samples_per_period": 8,
        "grid": {"sperm_number": [1.0, 2.0, 3.0], "m0_fraction": {"start": 0.0, "stop": 1.0, "num": 3}},
        "fixed": {"n_links": 10, "polarity": "same"},
        "solver": {"rtol": 1e-6},
        "output": {"path": "h.nc"},
    }


TABLES = ("grid", "fixed", "solver", "output")
UNKNOWN_KEY = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12).filter(
    lambda k: (
        k not in set(FILAMENT_SPEC) | set(SOLVER_SPEC) | {"periods", "path", "start", "stop", "num"}
        and k not in ("name", "samples_per_period", *TABLES)
    )
)


def _bad_int(minimum):
    integral = lambda v: float(v).is_integer() and v >= minimum  # noqa: E731
    return st.one_of(
        st.integers(max_value=minimum - 1), st.floats().filter(lambda v: not integral(v)), STRINGS, st.none()
    )


def _bad_value(spec_name, spec):
    return ANY_VALUE.filter(lambda v: not spec[spec_name](v))


@st.composite
def broken_configs(draw):
    """A valid config with exactly one thing wrong, and the key path the error must name."""
    cfg = _valid_config()
    kind = draw(
        st.sampled_from(
            [
                "unknown",
                "fixed",
                "grid_value",
                "grid_empty",
                "grid_duplicate",
                "solver",
                "top",
                "both",
                "linspace",
            ]
        )
    )
    if kind == "unknown":
        where = draw(st.sampled_from([None, *TABLES, "linspace"]))
        key = draw(UNKNOWN_KEY)
        table = {None: cfg, "linspace": cfg["grid"]["m0_fraction"]}.get(where, cfg.get(where))
        table[key] = draw(ANY_VALUE)
        return cfg, [repr(key)]
    if kind == "fixed":
        name = draw(st.sampled_from(list(FILAMENT_SPEC)))
        cfg["grid"].pop(name, None)
        cfg["fixed"][name] = draw(_bad_value(name, FILAMENT_SPEC))
        return cfg, [f"fixed.{name}"]
    if kind == "grid_value":
        name = draw(st.sampled_from(["sperm_number", "mason_number", "n_links", "drag_ratio", "polarity"]))
        cfg["fixed"].pop(name, None)
        good = {"polarity": ["same", "opposite"], "n_links": [4, 6]}.get(name, [1.0, 2.0])
        # (A grid turns numpy values into Python ones with .item(), so leave arrays out.)
        bad = draw(
            _bad_value(name, FILAMENT_SPEC).filter(lambda v: not isinstance(v, (list, dict, np.ndarray)))
        )
        i = draw(st.integers(0, len(good)))
        cfg["grid"][name] = [*good[:i], bad, *good[i:]]
        return cfg, [f"grid.{name}[{i}]"]
    if kind == "grid_empty":
        cfg["grid"]["mason_number"] = []
        return cfg, ["grid.mason_number"]
    if kind == "grid_duplicate":
        values = draw(st.lists(st.floats(0.1, 10.0), min_size=1, max_size=4, unique=True))
        j = draw(st.integers(0, len(values)))
        cfg["grid"]["sperm_number"] = [*values[:j], values[0], *values[j:]]
        return cfg, ["grid.sperm_number["]
    if kind == "solver":
        name = draw(st.sampled_from(list(SOLVER_SPEC)))
        cfg["solver"][name] = draw(_bad_value(name, SOLVER_SPEC).filter(lambda v: v is not None))
        return cfg, [f"solver.{name}"]
    if kind == "top":
        key = draw(st.sampled_from(["periods", "samples_per_period", "name", *TABLES]))
        cfg[key] = draw(
            {
                "periods": _bad_int(2),
                "samples_per_period": _bad_int(4),
                "name": st.one_of(st.just(""), st.integers(), st.none(), st.lists(STRINGS, max_size=1)),
            }.get(
                key,
                st.one_of(SCALARS, st.lists(SCALARS, max_size=2)).filter(lambda v: not isinstance(v, dict)),
            )
        )
        if key == "grid" and cfg[key] == []:
            cfg[key] = 0  # an empty list is falsy: still "no grid", named the same way
        return cfg, [key, "output.path"] if key in ("name", "output") else [key]
    if kind == "both":
        cfg["fixed"]["sperm_number"] = 2.0
        return cfg, ["sperm_number"]
    # linspace: a missing or bad start / stop / num
    key = draw(st.sampled_from(["start", "stop", "num"]))
    lin = cfg["grid"]["m0_fraction"]
    if draw(st.booleans()):
        del lin[key]
    else:
        lin[key] = draw(
            st.one_of(
                STRINGS, st.none(), st.booleans(), st.just(math.nan), HUGE_INTS.filter(lambda v: v < 10**1000)
            )
            if key != "num"
            else st.one_of(
                st.integers(max_value=0), st.floats().filter(lambda v: not float(v).is_integer()), STRINGS
            )
        )
    return cfg, ["grid.m0_fraction"]


@PROFILE
@given(case=broken_configs())
def test_a_config_with_one_fault_names_it(case, tmp_path):
    cfg, names = case
    with pytest.raises(ValueError) as info:
        SweepConfig.from_dict(cfg, base_dir=tmp_path)
    message = str(info.value)
    assert "\n" not in message
    assert any(n in message for n in names), f"{message!r} does not name {names}"


CONFIG_TREE = st.recursive(
    SCALARS,
    lambda inner: (
        st.lists(inner, max_size=3)
        | st.dictionaries(
            st.one_of(st.sampled_from(["start", "stop", "num", "path"]), STRINGS), inner, max_size=3
        )
    ),
    max_leaves=8,
)
GRIDS = st.dictionaries(
    st.sampled_from([*FILAMENT_SPEC, "periods"]) | STRINGS,
    st.lists(SCALARS, max_size=3)
    | st.fixed_dictionaries(
        {"start": SCALARS, "stop": SCALARS, "num": st.integers(-2, 5) | HUGE_INTS | SCALARS}
    )
    | CONFIG_TREE,
    max_size=3,
)


@PROFILE
@given(
    data=st.fixed_dictionaries(
        {},
        optional={
            "grid": GRIDS,
            "fixed": st.dictionaries(st.sampled_from(list(FILAMENT_SPEC)) | STRINGS, SCALARS, max_size=3)
            | CONFIG_TREE,
            "solver": st.dictionaries(st.sampled_from(list(SOLVER_SPEC)) | STRINGS, SCALARS, max_size=3)
            | CONFIG_TREE,
            "output": st.dictionaries(st.just("path") | STRINGS, SCALARS, max_size=2) | CONFIG_TREE,
            "periods": SCALARS,
            "samples_per_period": SCALARS,
            "name": SCALARS,
        },
    ),
    extra=st.dictionaries(STRINGS, CONFIG_TREE, max_size=1),
)
def test_any_config_structure_gives_a_config_or_one_value_error(data, extra, tmp_path):
    data = {**data, **extra}
    try:
        cfg = SweepConfig.from_dict(data, base_dir=tmp_path)
    except ValueError as exc:
        assert "\n" not in str(exc) and str(exc)
        return
    # Valid: every point is a validated parameter set and the grid is what was asked.
    assert cfg.n_points == len(cfg.points()) >= 1
    for key, values in cfg.grid.items():
        assert len(set(values)) == len(values) >= 1, key


# --------------------------------------------------------------------------- TOML files
def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"


def _toml(cfg: dict) -> str:
    lines = [f"{k} = {_toml_value(v)}" for k, v in cfg.items() if not isinstance(v, dict)]
    for table, body in cfg.items():
        if isinstance(body, dict):
            lines.append(f"[{table}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in body.items()]
    return "\n".join(lines) + "\n"


def test_a_written_toml_config_loads_as_its_dict(tmp_path):
    path = tmp_path / "h.toml"
    path.write_text(_toml(_valid_config()))
    assert load_config(path) == SweepConfig.from_dict(_valid_config(), base_dir=tmp_path)


@PROFILE
@given(
    position=st.floats(0.0, 1.0),
    junk=st.sampled_from(
        ["[", "]", "=", '"', "{", "[[grid]]", "\n[grid]\n", "x = ", "= 1", "\x00", "é", "1e", "\\"]
    ),
    cut=st.booleans(),
)
def test_a_corrupted_toml_file_is_a_value_error_naming_the_file(position, junk, cut, tmp_path):
    text = _toml(_valid_config())
    i = int(position * len(text))
    text = text[:i] if cut else text[:i] + junk + text[i:]
    path = tmp_path / "broken config.toml"
    path.write_text(text, encoding="utf-8")
    _check_load(path)


def _check_load(path):
    """``load_config(path)``: a config, or one ValueError that names the file if it is not TOML."""
    try:
        tomllib.loads(path.read_bytes().decode("utf-8"))
        is_toml = True
    except (UnicodeDecodeError, tomllib.TOMLDecodeError):
        is_toml = False
    try:
        load_config(path)
    except ValueError as exc:
        message = str(exc)
        assert "\n" not in message and message
        if not is_toml:
            assert str(path) in message, message
        return
    assert is_toml


@PROFILE
@given(blob=st.binary(max_size=64))
def test_arbitrary_bytes_as_a_config_file_give_one_value_error(blob, tmp_path):
    path = tmp_path / "blob.toml"
    path.write_bytes(blob)
    _check_load(path)


def test_a_huge_grid_is_refused_before_it_is_built():
    with pytest.raises(ValueError, match="grid.sperm_number"):
        SweepConfig.from_dict({"grid": {"sperm_number": {"start": 1, "stop": 2, "num": 10**9}}})
    many = {"start": 0.0, "stop": 1.0, "num": 1000}
    with pytest.raises(ValueError, match="points"):
        SweepConfig.from_dict(
            {"grid": {"sperm_number": {"start": 1, "stop": 2, "num": 1001}, "m0_fraction": many}}
        )


# ------------------------------------------------------------------------------- the CLI
def _main(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(argv)
        except SystemExit as exc:  # argparse's own errors
            code = exc.code
    return code, out.getvalue(), err.getvalue()


NUMBER_TEXT = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "1e400", "", "x", "1,5", "0x10", "--", "1e-300"]),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.integers(-(10**30), 10**30).map(str),
)
# Per flag, values that must be refused (after the type conversion of argparse or by the
# validation of the parameters): nothing here may start a simulation.
BAD_FLAG_VALUES = {
    "--sp": st.sampled_from(["0", "-1", "0.09", "2000", "nan", "inf", "x", ""]),
    "--m0": st.sampled_from(["-0.01", "1.01", "nan", "2", "one"]),
    "--mn": st.sampled_from(["-1", "1e7", "inf", "-inf", "a"]),
    "--links": st.sampled_from(["1", "0", "-5", "2001", "10.5", "1e3", "x", "99999999999999999999"]),
    "--gamma": st.sampled_from(["0", "-2", "1e-4", "1e4", "nan"]),
    "--polarity": st.sampled_from(["north", "", "Same", "0", "same "]),
    "--periods": st.sampled_from(["1", "0", "-2", "2.5", "x", "1000000000"]),
    "--samples": st.sampled_from(["3", "0", "-1", "4.5", "x"]),
    "--rtol": st.sampled_from(["0", "1", "2", "-1e-6", "nan"]),
    "--atol": st.sampled_from(["0", "1.5", "-1", "inf"]),
    "--method": st.sampled_from(["euler", "rk45", "CVODE", "bdf", ""]),
}
GOOD_FLAG_VALUES = {
    "--m0": st.sampled_from(["0", "0.5", "1"]),
    "--mn": st.sampled_from(["0.01", "1", "100"]),
    "--polarity": st.sampled_from(["same", "opposite"]),
    "--gamma": st.sampled_from(["1", "2"]),
    "--rtol": st.sampled_from(["1e-6"]),
    "--method": st.sampled_from(["cvode", "BDF"]),
}


@st.composite
def bad_run_argv(draw):
    bad = draw(st.lists(st.sampled_from(list(BAD_FLAG_VALUES)), min_size=1, max_size=3, unique=True))
    argv = {flag: draw(BAD_FLAG_VALUES[flag]) for flag in bad}
    for flag, values in GOOD_FLAG_VALUES.items():
        if flag not in argv and draw(st.booleans()):
            argv[flag] = draw(values)
    # Whatever else happens, a valid run would be tiny.
    argv.setdefault("--sp", "2")
    argv.setdefault("--links", "3")
    argv.setdefault("--periods", "2")
    argv.setdefault("--samples", "4")
    words = ["run"]
    for flag, value in draw(st.permutations(list(argv.items()))):
        words += [f"{flag}={value}"]  # "=" form: a value such as "-1" is not taken for a flag
    if draw(st.booleans()):
        words.append("--json")
    return words


@PROFILE
@given(argv=bad_run_argv())
def test_every_bad_run_argument_exits_2_with_one_line(argv):
    code, out, err = _main(argv)
    assert code == 2, (argv, code, out, err)
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("magfil run: error: "), lines[0]


@PROFILE
@given(values=st.fixed_dictionaries({f: NUMBER_TEXT for f in ("--sp", "--mn", "--m0", "--gamma", "--rtol")}))
def test_random_numbers_never_crash_the_cli(values):
    """Random numbers: refused with exit 2 and one line, or a (tiny) run that exits 0 or 1."""
    argv = ["run", "--links", "3", "--periods", "2", "--samples", "4"]
    argv += [f"{flag}={value}" for flag, value in values.items()]
    code, out, err = _main(argv)
    assert "Traceback" not in err
    if code == 2:
        assert out == "" and len(err.strip().splitlines()) == 1, err
    else:
        assert code in (0, 1), (argv, code, err)
        if code == 1:
            assert err.startswith("magfil run: solver failed: ") and len(err.strip().splitlines()) == 1


def test_a_tiny_valid_run_through_main_exits_0():
    code, out, err = _main(["run", "--sp", "2", "--links", "2", "--periods", "2", "--samples", "4", "--json"])
    assert code == 0 and err == "", err
    assert '"D"' in out

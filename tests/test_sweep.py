"""Sweeps: config validation, the crash-safe point store, resume, failures, the CLI.

Simulations here are tiny (N = 10 links, 3 periods) so the whole file runs in seconds; what
is checked is bookkeeping (which points were computed, what was stored), not physics.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from magfil.errors import SolverError
from magfil.params import FilamentParams, SolverOptions
from magfil.sweep import (
    PointRecord,
    PointStore,
    StoreError,
    SweepConfig,
    gather,
    load_config,
    open_results,
    run_sweep,
    sweep,
)
from magfil.sweep import runner as runner_module
from magfil.sweep.store import RECORD_FORMAT, point_key

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

SMALL = {  # 3 x 2 = 6 points, ~0.02 s each
    "name": "small",
    "periods": 3,
    "samples_per_period": 8,
    "grid": {"sperm_number": [1.5, 3.0, 4.5], "polarity": ["same", "opposite"]},
    "fixed": {"n_links": 10, "m0_fraction": 0.3},
}


def small_config(tmp_path: Path, **changes) -> SweepConfig:
    data = json.loads(json.dumps(SMALL)) | changes
    return SweepConfig.from_dict(data, base_dir=tmp_path)


def write_toml(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(textwrap.dedent(text))
    return path


def error_of(data: dict, tmp_path: Path) -> str:
    with pytest.raises(ValueError) as info:
        SweepConfig.from_dict(data, base_dir=tmp_path)
    return str(info.value)


@pytest.fixture
def counted(monkeypatch):
    """Count (and optionally sabotage) the simulations run in this process."""
    calls: list[FilamentParams] = []
    real = runner_module.simulate
    hooks: dict = {}

    def simulate(params, **kwargs):
        calls.append(params)
        if "before" in hooks:
            hooks["before"](params, len(calls))
        return real(params, **kwargs)

    monkeypatch.setattr(runner_module, "simulate", simulate)
    simulate.calls = calls
    simulate.hooks = hooks
    return simulate


def point_files(config: SweepConfig) -> list[Path]:
    return sorted(config.store_path.iterdir())


# ---------------------------------------------------------------------- config
def test_example_configs_hold_the_paper_grids():
    for name, polarity in [("fig3a_same_polarity", "same"), ("fig4a_opposite_polarity", "opposite")]:
        cfg = load_config(EXAMPLES / f"{name}.toml")
        sp = np.array(cfg.grid["sperm_number"])
        assert len(sp) >= 30 and sp.min() == 0.5 and sp.max() == 6.0
        assert np.all(np.diff(sp) > 0)
        assert cfg.grid["m0_fraction"] == (0.0, 0.05, 0.1, 0.3, 0.5)
        assert cfg.grid["polarity"] == (polarity,)
        assert cfg.periods == 25 and cfg.fixed["n_links"] == 100
        assert cfg.output.parent == EXAMPLES
    demo = load_config(EXAMPLES / "quick_demo.toml")
    assert demo.n_points == 6 and demo.fixed["n_links"] == 20 and demo.periods == 5


def test_toml_is_parsed_in_order_with_linspace_and_relative_output(tmp_path):
    path = write_toml(
        tmp_path,
        """
        periods = 4
        [grid]
        m0_fraction = [0.0, 0.05]
        sperm_number = {start = 0.5, stop = 6, num = 12}
        [fixed]
        n_links = 30
        [solver]
        rtol = 1e-6
        [output]
        path = "out/run.nc"
        """,
    )
    cfg = load_config(path)
    assert cfg.name == "sweep"  # the file's stem
    assert cfg.dims == ("m0_fraction", "sperm_number") and cfg.shape == (2, 12)
    assert cfg.grid["sperm_number"][:3] == (0.5, 1.0, 1.5)  # exact, not 0.9999999999999999
    assert cfg.solver == SolverOptions(rtol=1e-6)
    assert cfg.output == tmp_path / "out" / "run.nc"
    assert cfg.store_path == tmp_path / "out" / "run.nc.points"
    assert cfg.with_output("x/y.nc").output == Path("x/y.nc")
    assert SweepConfig.from_dict(cfg.to_dict()) == cfg
    first, last = cfg.points()[0], cfg.points()[-1]
    assert first.index == (0, 0) and first.params == FilamentParams(0.5, m0_fraction=0.0, n_links=30)
    assert last.index == (1, 11) and last.params.sperm_number == 6.0 and last.periods == 4


@pytest.mark.parametrize(
    ("data", "named"),
    [
        ({"bogus": 1}, "'bogus' in the top level"),
        ({"grid": {"sperm_number": [1.0], "speed": [1.0]}}, "'speed' in [grid]"),
        ({"fixed": {"n_link": 10}}, "'n_link' in [fixed]"),
        ({"solver": {"rtoll": 1e-6}}, "'rtoll' in [solver]"),
        ({"output": {"file": "x.nc"}}, "'file' in [output]"),
        (
            {"grid": {"sperm_number": {"start": 1, "stop": 2, "num": 3, "step": 1}}},
            "'step' in grid.sperm_number",
        ),
    ],
)
def test_unknown_keys_at_every_level_are_errors(tmp_path, data, named):
    base = {"grid": {"sperm_number": [1.0]}}
    message = error_of(base | data, tmp_path)
    assert named in message and message.startswith("unknown key")


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"grid": {"sperm_number": [0.5, 1.0, -1.0]}},
            "grid.sperm_number[2]: sperm_number must be > 0, got -1.0.",
        ),
        (
            {"grid": {"sperm_number": [1.0, "2"]}},
            "grid.sperm_number[1]: sperm_number must be a real number, got '2'.",
        ),
        (
            {"grid": {"sperm_number": [1.0], "m0_fraction": [0.0, 1.5]}},
            "grid.m0_fraction[1]: m0_fraction must lie in [0, 1], got 1.5.",
        ),
        (
            {"grid": {"sperm_number": [1.0], "polarity": ["same", "up"]}},
            "grid.polarity[1]: polarity must be 'same' or 'opposite', got 'up'.",
        ),
        ({"grid": {"sperm_number": 1.0}}, "grid.sperm_number: must be a list of values"),
        ({"grid": {"sperm_number": []}}, "grid.sperm_number: must hold at least one value."),
        (
            {"grid": {"sperm_number": [1.0, 1]}},
            "grid.sperm_number[1]: value 1.0 repeats grid.sperm_number[0]",
        ),
        ({"grid": {"sperm_number": {"start": 1, "stop": 2}}}, "grid.sperm_number: a linspace table needs"),
        (
            {"grid": {"sperm_number": [1.0], "periods": [5, 1]}},
            "grid.periods[1]: periods must be an integer >= 2",
        ),
        (
            {"grid": {"sperm_number": [1.0]}, "fixed": {"n_links": 2.5}},
            "fixed.n_links: n_links must be an integer",
        ),
        (
            {"grid": {"sperm_number": [1.0]}, "solver": {"rtol": "tight"}},
            "solver.rtol: rtol must be a real number",
        ),
        (
            {"grid": {"sperm_number": [1.0]}, "solver": {"method": "euler"}},
            "solver.method: method must be one of",
        ),
        ({"grid": {"sperm_number": [1.0]}, "periods": "25"}, "periods: periods must be an integer >= 2"),
        (
            {"grid": {"sperm_number": [1.0]}, "samples_per_period": 2},
            "samples_per_period: samples_per_period",
        ),
        ({"grid": {"sperm_number": [1.0]}, "fixed": "n_links=10"}, "fixed: must be a table"),
        ({"grid": {"sperm_number": [1.0]}, "output": {"path": 3}}, "output.path: must be a non-empty string"),
        ({"grid": {"sperm_number": [1.0]}, "name": ""}, "name: must be a non-empty string"),
        ({"grid": {}}, "grid: a sweep needs"),
        ({"grid": {"m0_fraction": [0.0]}}, "sperm_number: must be given in [grid] or [fixed]"),
        (
            {"grid": {"sperm_number": [1.0, 2.0]}, "fixed": {"sperm_number": 1.0}},
            "sperm_number: is in both [grid] and [fixed]",
        ),
        ({"grid": {"sperm_number": [1.0], "periods": [3]}, "periods": 3}, "periods: is both a grid axis"),
    ],
)
def test_bad_values_name_their_key(tmp_path, data, message):
    got = error_of(data, tmp_path)
    assert got.startswith(message), got
    assert "\n" not in got


def test_toml_errors_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="not valid TOML"):
        load_config(write_toml(tmp_path, "[grid]\nsperm_number = [1.0]\nsperm_number = [2.0]\n"))
    with pytest.raises(ValueError, match="does not exist"):
        load_config(tmp_path / "nope.toml")


# ---------------------------------------------------------------------- store
def a_record(sp=2.0, status="ok") -> PointRecord:
    return PointRecord(
        params=FilamentParams(sperm_number=sp, n_links=10),
        periods=3,
        samples_per_period=8,
        solver=SolverOptions(rtol=1e-6),
        status=status,
        D=0.0123 if status == "ok" else None,
        mode="forward" if status == "ok" else "",
        message="" if status == "ok" else "CVODE failed: too much work",
        wall_seconds=0.5,
        nfev=321,
    )


def test_point_key_depends_on_every_input_and_only_on_values():
    p = FilamentParams(sperm_number=2.0, n_links=10)
    base = point_key(p, 3, 8, SolverOptions())
    assert base == point_key(FilamentParams(sperm_number=2, n_links=10.0), 3, 8, SolverOptions())
    assert point_key(p.replace(m0_fraction=-0.0), 3, 8, SolverOptions()) == base
    others = {
        point_key(p.replace(drag_ratio=2.5), 3, 8, SolverOptions()),
        point_key(p, 4, 8, SolverOptions()),
        point_key(p, 3, 9, SolverOptions()),
        point_key(p, 3, 8, SolverOptions(atol=1e-8)),
        point_key(p, 3, 8, SolverOptions(method="BDF")),
    }
    assert base not in others and len(others) == 5


def test_store_round_trip_is_atomic_and_leaves_no_temp_files(tmp_path):
    store = PointStore(tmp_path / "s.points")
    assert store.keys() == set()
    ok, bad = a_record(2.0), a_record(3.0, status="failed")
    for record in (ok, bad):
        path = store.write(record)
        assert path.name == f"{record.key}.json"
    assert sorted(p.name for p in store.root.iterdir()) == sorted(f"{r.key}.json" for r in (ok, bad))
    assert store.read(ok.key) == ok and store.read(bad.key) == bad
    assert store.read("0" * 24) is None
    data = json.loads(store.path_of(ok.key).read_text())
    assert data["format"] == RECORD_FORMAT and data["version"] and data["hostname"]
    assert data["params"]["sperm_number"] == 2.0 and data["solver"]["rtol"] == 1e-6


def test_a_failed_write_keeps_the_old_record_and_no_temp_file(tmp_path, monkeypatch):
    store = PointStore(tmp_path / "s.points")
    old = a_record()
    store.write(old)

    def crash(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(OSError, match="disk full"):
        store.write(PointRecord(**{**old.__dict__, "D": 9.9}))
    monkeypatch.undo()
    assert store.read(old.key) == old
    assert [p.name for p in store.root.iterdir()] == [f"{old.key}.json"]
    # A writer killed before its rename leaves a hidden temp file: ignored, never read.
    (store.root / f".{old.key}.json.host.1.abcd.tmp").write_text('{"half": ')
    assert store.keys() == {old.key}


@pytest.mark.parametrize(
    "content",
    ['{"format": "magfil.sweep.point/1", "key": ', '{"some": "other tool"}', "[1, 2]", "\xff\xfe"],
)
def test_a_corrupt_record_is_an_error_naming_the_file(tmp_path, content, counted):
    cfg = small_config(tmp_path)
    key = point_key(cfg.points()[0].params, cfg.periods, cfg.samples_per_period, cfg.solver)
    path = cfg.store_path / f"{key}.json"
    cfg.store_path.mkdir()
    path.write_bytes(content.encode("latin-1"))
    with pytest.raises(StoreError, match="delete it to recompute") as info:
        PointStore(cfg.store_path).read(key)
    assert str(path) in str(info.value)
    with pytest.raises(StoreError, match=str(path)):  # checked before anything runs
        run_sweep(cfg, workers=1, progress=False)
    assert counted.calls == []


def test_a_record_under_the_wrong_name_or_a_foreign_file_is_an_error(tmp_path):
    store = PointStore(tmp_path / "s.points")
    record = a_record()
    store.write(record)
    wrong = store.path_of("f" * 24)
    store.path_of(record.key).rename(wrong)
    with pytest.raises(StoreError, match=str(wrong)):
        store.read("f" * 24)
    (store.root / "notes.txt").write_text("hello")
    with pytest.raises(StoreError, match="notes.txt"):
        store.keys()


# ---------------------------------------------------------------------- running
def test_dataset_layout_and_netcdf_round_trip(tmp_path):
    cfg = small_config(tmp_path)
    ds = run_sweep(cfg, workers=1, progress=False)
    assert ds["D"].dims == ("sperm_number", "polarity") and ds["D"].shape == (3, 2)
    assert list(ds["polarity"].values) == ["same", "opposite"]
    assert list(ds["sperm_number"].values) == [1.5, 3.0, 4.5]
    assert set(ds.data_vars) == {"D", "status", "mode", "message", "wall_seconds", "nfev"}
    assert (ds["status"] == "ok").all() and np.isfinite(ds["D"]).all()
    assert set(np.unique(ds["mode"].values)) <= {"forward", "backward", "horseshoe", "stationary"}
    assert (ds["nfev"] > 0).all() and (ds["wall_seconds"] > 0).all()
    a = ds.attrs
    assert a["n_points"] == 6 and a["n_ok"] == 6 and a["n_failed"] == 0 and a["n_missing"] == 0
    assert json.loads(a["fixed"]) == {"n_links": 10, "m0_fraction": 0.3}
    assert SolverOptions.from_dict(json.loads(a["solver"])) == cfg.solver
    assert a["periods"] == 3 and a["samples_per_period"] == 8 and a["name"] == "small"
    assert SweepConfig.from_dict(json.loads(a["config"])) == cfg
    back = open_results(cfg.output)
    assert back.identical(ds)
    assert list(back["status"].values.ravel()) == ["ok"] * 6  # strings survive h5netcdf
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp output files
    # The same point from a single run agrees with the sweep's record.
    from magfil.observables import classify_mode
    from magfil.simulation import simulate

    one = simulate(FilamentParams(3.0, m0_fraction=0.3, polarity="opposite", n_links=10), 3, 8)
    assert ds["D"].sel(sperm_number=3.0, polarity="opposite") == one.displacement_per_cycle()
    assert ds["mode"].sel(sperm_number=3.0, polarity="opposite") == classify_mode(one)


def test_interrupted_sweep_resumes_with_only_the_missing_points(tmp_path, counted):
    reference = run_sweep(small_config(tmp_path / "ref"), workers=1, progress=False)
    assert len(counted.calls) == 6

    cfg = small_config(tmp_path / "run")
    counted.calls.clear()

    def interrupt_third(params, n):
        if n == 3:
            raise KeyboardInterrupt

    counted.hooks["before"] = interrupt_third
    with pytest.raises(KeyboardInterrupt):
        run_sweep(cfg, workers=1, progress=False)
    assert len(point_files(cfg)) == 2 and not cfg.output.exists()
    partial = gather(cfg)
    assert (partial["status"] == "missing").sum() == 4 and partial.attrs["n_missing"] == 4
    assert np.isnan(partial["D"].values[partial["status"].values == "missing"]).all()

    del counted.hooks["before"]
    counted.calls.clear()
    resumed = run_sweep(cfg, workers=1, progress=False)
    assert len(counted.calls) == 4
    assert resumed[["D", "status", "mode", "message"]].equals(reference[["D", "status", "mode", "message"]])

    # Delete one record: a rerun computes that point alone and leaves the others untouched.
    files = point_files(cfg)
    mtimes = {p: p.stat().st_mtime_ns for p in files[1:]}
    files[0].unlink()
    counted.calls.clear()
    again = run_sweep(cfg, workers=1, progress=False)
    assert len(counted.calls) == 1
    assert {p: p.stat().st_mtime_ns for p in files[1:]} == mtimes
    assert again["D"].equals(reference["D"])

    # Nothing left to do: nothing is computed.
    counted.calls.clear()
    run_sweep(cfg, workers=1, progress=False)
    assert counted.calls == []


def test_a_failing_point_is_recorded_and_the_sweep_goes_on(tmp_path, counted):
    def fail_at_3(params, n):
        if params.sperm_number == 3.0 and params.polarity == "same":
            raise SolverError("CVODE failed: too much work at t = 1.2")

    counted.hooks["before"] = fail_at_3
    cfg = small_config(tmp_path)
    ds = run_sweep(cfg, workers=1, progress=False)
    bad = ds.sel(sperm_number=3.0, polarity="same")
    assert bad["status"] == "failed" and np.isnan(bad["D"]) and bad["mode"] == ""
    assert "too much work" in str(bad["message"].values)
    assert int((ds["status"] == "ok").sum()) == 5 and ds.attrs["n_failed"] == 1
    assert len(counted.calls) == 6
    counted.calls.clear()
    run_sweep(cfg, workers=1, progress=False)  # a failure is kept, not retried ...
    assert counted.calls == []
    del counted.hooks["before"]
    ds = run_sweep(cfg, workers=1, progress=False, retry_failed=True)  # ... unless asked
    assert len(counted.calls) == 1 and (ds["status"] == "ok").all()


def test_a_real_solver_failure_is_recorded(tmp_path):
    cfg = small_config(tmp_path, grid={"sperm_number": [2.0]}, solver={"max_steps": 1})
    ds = run_sweep(cfg, workers=1, progress=False)
    assert ds["status"].item() == "failed" and ds["message"].item()
    assert ds["nfev"].item() == -1


def test_process_pool_and_custom_executor_match_the_serial_run(tmp_path):
    cfg = small_config(tmp_path / "serial")
    serial = run_sweep(cfg, workers=1, progress=False)
    pooled = run_sweep(small_config(tmp_path / "pool"), workers=2, progress=False)
    with ThreadPoolExecutor(max_workers=2) as pool:
        threaded = run_sweep(small_config(tmp_path / "threads"), executor=pool, progress=False)
    for other in (pooled, threaded):
        assert other[["D", "status", "mode"]].equals(serial[["D", "status", "mode"]])


def test_interrupt_on_a_custom_executor_cancels_pending_points(tmp_path, counted):
    def interrupt_second(params, n):
        if n == 2:
            raise KeyboardInterrupt
        if n > 2:
            time.sleep(0.5)  # the worker is busy while the sweep reacts to the interrupt

    counted.hooks["before"] = interrupt_second
    cfg = small_config(tmp_path)
    with ThreadPoolExecutor(max_workers=1) as pool, pytest.raises(KeyboardInterrupt):
        run_sweep(cfg, executor=pool, progress=False)
    # The point finished before the interrupt was kept; the pending ones were cancelled
    # (the worker had already taken the next one when the interrupt arrived).
    assert len(point_files(cfg)) == 1 and len(counted.calls) == 3


def test_sweep_function_in_memory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ds = sweep(
        {"sperm_number": [2.0, 4.0]},
        fixed={"n_links": 10},
        periods=3,
        samples_per_period=8,
        solver={"rtol": 1e-6},
        workers=1,
        progress=False,
    )
    assert ds["D"].shape == (2,) and (ds["status"] == "ok").all()
    assert json.loads(ds.attrs["solver"])["rtol"] == 1e-6
    assert list(tmp_path.iterdir()) == []  # nothing written outside the temporary folder
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        sweep({"sperm_number": [2.0]}, fixed={"n_links": 10}, periods=3, workers=0, progress=False)


# ---------------------------------------------------------------------- CLI
def run_cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "magfil.cli", *args], cwd=cwd, capture_output=True, text=True, timeout=120
    )


def test_cli_runs_the_quick_demo(tmp_path):
    out = tmp_path / "tmp" / "x.nc"
    proc = run_cli(
        "sweep", str(EXAMPLES / "quick_demo.toml"), "--out", str(out), "--processes", "1", cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"6 points, 0 failed -> {out}"
    ds = open_results(out)
    assert ds["D"].shape == (3, 2) and (ds["status"] == "ok").all()
    assert "6/6" in proc.stderr  # the progress bar


def test_cli_reports_a_bad_config_in_one_line(tmp_path):
    path = write_toml(tmp_path, "[grid]\nsperm_number = [1.0, -2.0]\n")
    proc = run_cli("sweep", str(path), "--no-progress", cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "grid.sperm_number[1]" in lines[0], proc.stderr
    assert not (tmp_path / "sweep.nc.points").exists()


# ---------------------------------------------------------------------- model versions
def test_records_of_another_model_version_are_recomputed_never_mixed(tmp_path, counted, monkeypatch):
    from magfil.sweep import store as store_module

    cfg = small_config(tmp_path)
    first = run_sweep(cfg, workers=1, progress=False)
    assert first.attrs["model_version"] == store_module.MODEL_VERSION and first.attrs["n_stale"] == 0
    # Age two records: they were "computed with other physics" (and one from before versions).
    files = point_files(cfg)
    for path, version in zip(files[:2], ("0-old-physics", None), strict=True):
        data = json.loads(path.read_text())
        data["D"] = 123.0  # what the old physics gave: must never reach the dataset
        if version is None:
            del data["model_version"]
        else:
            data["model_version"] = version
        path.write_text(json.dumps(data))
    stale_gathered = store_module.gather(cfg)
    assert stale_gathered.attrs["n_stale"] == 2 and int((stale_gathered["status"] == "missing").sum()) == 2
    assert not (stale_gathered["D"] == 123.0).any()
    counted.calls.clear()
    again = run_sweep(cfg, workers=1, progress=False)
    assert len(counted.calls) == 2 and again.attrs["n_recomputed_stale"] == 2
    np.testing.assert_array_equal(again["D"].values, first["D"].values)
    assert all(
        json.loads(p.read_text())["model_version"] == store_module.MODEL_VERSION for p in point_files(cfg)
    )


def test_a_bug_is_not_cached_as_a_failed_point(tmp_path, counted):
    def bug(params, n):
        raise ValueError("an internal slip")  # not an InputError: a bug in magfil

    counted.hooks["before"] = bug
    cfg = small_config(tmp_path)
    with pytest.raises(ValueError, match="internal slip"):
        run_sweep(cfg, workers=1, progress=False)
    assert not cfg.store_path.exists() or point_files(cfg) == []


def test_cli_sweep_retry_failed_and_stale_report(tmp_path):
    cfg_path = write_toml(
        tmp_path,
        """
        name = "retry"
        periods = 2
        samples_per_period = 4
        [grid]
        sperm_number = [2.0]
        [fixed]
        n_links = 6
        [solver]
        max_steps = 1
        """,
    )
    cmd = [sys.executable, "-m", "magfil.cli", "sweep", str(cfg_path), "--processes", "1", "--no-progress"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 1 and "--retry-failed" in done.stderr
    (record,) = [p for p in (tmp_path / "retry.nc.points").iterdir()]
    data = json.loads(record.read_text())
    data["model_version"] = "0-old-physics"
    record.write_text(json.dumps(data))
    done = subprocess.run([*cmd, "--retry-failed"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 1 and "1 stored point(s) were from model version other than" in done.stderr

"""Sweep paths (points traversed together) and stored gaits (``[output] shapes``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from magfil.observables import SHAPE_FRAMES, SHAPE_NODES, last_cycle_shapes
from magfil.params import FilamentParams
from magfil.simulation import simulate
from magfil.sweep import PointStore, SweepConfig, load_config, run_sweep
from magfil.sweep.store import PointRecord


def _path_config(tmp_path, shapes=False, **extra):
    data = {
        "path": {"sperm_number": [1.5, 3.0], "mason_number": [3.0, 1.0]},
        "fixed": {"n_links": 10},
        "periods": 3,
        "samples_per_period": 12,
        "output": {"shapes": shapes},
    } | extra
    return SweepConfig.from_dict(data, base_dir=tmp_path)


def test_path_zips_its_fields_and_runs_each_grid_point(tmp_path):
    cfg = _path_config(tmp_path, grid={"m0_fraction": [0.0, 0.2]})
    assert cfg.dims == ("point", "m0_fraction") and cfg.shape == (2, 2)
    got = {
        p.index: (p.params.sperm_number, p.params.mason_number, p.params.m0_fraction) for p in cfg.points()
    }
    assert got[(1, 0)] == (3.0, 1.0, 0.0) and got[(0, 1)] == (1.5, 3.0, 0.2)
    assert SweepConfig.from_dict(cfg.to_dict(), base_dir=tmp_path) == cfg


def test_path_point_equals_a_direct_simulation(tmp_path):
    cfg = _path_config(tmp_path)
    ds = run_sweep(cfg, workers=1, progress=False)
    assert ds["D"].dims == ("point",)
    np.testing.assert_array_equal(ds["sperm_number"].values, [1.5, 3.0])
    direct = simulate(FilamentParams(sperm_number=3.0, mason_number=1.0, n_links=10), 3, 12)
    assert float(ds["D"][1]) == pytest.approx(direct.displacement_per_cycle(), abs=1e-12)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (
            {"path": {"sperm_number": [1, 2], "mason_number": [1]}},
            "same number of values; sperm_number has 2",
        ),
        ({"path": {"sperm_number": [1, -2]}}, r"path.sperm_number\[1\]: sperm_number must be > 0"),
        ({"path": {"sperm_number": [1]}, "grid": {"sperm_number": [2]}}, "in both"),
        ({"path": {"sperm_numbr": [1]}}, "unknown key 'sperm_numbr' in \\[path\\]"),
        ({"path": {"sperm_number": []}}, "at least one value"),
        (
            {"grid": {"sperm_number": [1]}, "output": {"shapes": "yes"}},
            "output.shapes: must be true or false",
        ),
    ],
)
def test_bad_paths_name_their_key(data, match):
    with pytest.raises(ValueError, match=match):
        SweepConfig.from_dict(data)


def test_shapes_are_the_resampled_last_cycle(tmp_path):
    cfg = _path_config(tmp_path, shapes=True)
    ds = run_sweep(cfg, workers=1, progress=False)
    assert ds["shape_x"].shape == (2, SHAPE_FRAMES, SHAPE_NODES)
    run = simulate(FilamentParams(sperm_number=1.5, mason_number=3.0, n_links=10), 3, 12)
    nodes = run.nodes
    # Frame 0 is the sample at t = 2T exactly, and the end nodes are the filament's ends.
    np.testing.assert_allclose(ds["shape_x"][0, 0, [0, -1]], nodes[24, [0, -1], 0], atol=2e-6)
    # Frame 12 of 24 is half a cycle on: sample 24 + 6, node 16 of 33 is the midpoint s = 1/2.
    np.testing.assert_allclose(ds["shape_y"][0, 12, 16], run.midpoint[30, 1], atol=2e-6)
    # The chord stays within the resampling error of a unit length filament.
    gait = last_cycle_shapes(run)
    length = np.linalg.norm(np.diff(gait, axis=1), axis=-1).sum(axis=1)
    assert np.all((length > 0.95) & (length <= 1.0 + 1e-9))


def test_a_store_without_shapes_is_completed_and_old_records_still_read(tmp_path):
    plain = _path_config(tmp_path)
    run_sweep(plain, workers=1, progress=False)
    key = next(iter(PointStore(plain.store_path).keys()))
    text = (plain.store_path / f"{key}.json").read_text()
    assert "shapes" not in json.loads(text)  # records without shapes are as before
    with_shapes = _path_config(tmp_path, shapes=True)
    ds = run_sweep(with_shapes, workers=1, progress=False)
    assert np.isfinite(ds["shape_x"].values).all()
    record = PointStore(plain.store_path).read(key)
    assert record.shape_array.shape == (SHAPE_FRAMES, SHAPE_NODES, 2)
    assert PointRecord.from_json(json.loads(json.dumps(record.to_json()))) == record


def test_toml_path_and_shared_store(tmp_path):
    toml = tmp_path / "p.toml"
    toml.write_text(
        "periods = 3\nsamples_per_period = 12\n[path]\nsperm_number = [2.0, 2.5]\nmason_number = [1, 2]\n"
        "[fixed]\nn_links = 10\n[output]\nshapes = true\n"
    )
    cfg = load_config(toml)
    assert cfg.shapes and cfg.path["mason_number"] == (1.0, 2.0)
    shared = SweepConfig.from_dict(cfg.to_dict(), base_dir=tmp_path)
    from dataclasses import replace

    shared = replace(shared, store=tmp_path / "cache")
    assert shared.store_path == tmp_path / "cache"
    run_sweep(shared, workers=1, progress=False)
    assert len(PointStore(tmp_path / "cache").keys()) == 2

"""``magfil explore``: the page's data, its self-containedness, and a real browser clicking it.

The browser test drives the system Chromium headless through Selenium and the system
chromedriver (Debian: ``apt-get install chromium chromium-driver``); it is skipped, saying
why, where either is missing. It saves ``docs/img/explorer.png``, the picture in
``docs/explorer.md``.
"""

from __future__ import annotations

import re
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from magfil import cli
from magfil.errors import InputError
from magfil.figures.explorer import branch_table, explorer_table, write_explorer
from magfil.sweep import SweepConfig, open_results, run_sweep

SCREENSHOT = Path(__file__).resolve().parents[1] / "docs" / "img" / "explorer.png"
CHROMIUM = next(
    (p for p in ("/usr/bin/chromium", shutil.which("chromium") or "") if p and Path(p).exists()), None
)
CHROMEDRIVER = next(
    (p for p in ("/usr/bin/chromedriver", shutil.which("chromedriver") or "") if p and Path(p).exists()), None
)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """A small opposite-polarity sweep with stored gaits: 7 Sp x 2 M0 (about 3 s)."""
    tmp = tmp_path_factory.mktemp("explore")
    cfg = SweepConfig.from_dict(
        {
            "name": "explorer-test",
            "grid": {"m0_fraction": [0.0, 0.1], "sperm_number": [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0]},
            "fixed": {"n_links": 16, "polarity": "opposite"},
            "periods": 4,
            "samples_per_period": 24,
            "output": {"path": "sweep.nc", "shapes": True},
        },
        base_dir=tmp,
    )
    run_sweep(cfg, workers=1, progress=False)
    return cfg.output


def test_table_has_one_curve_per_m0_in_sp_order(results):
    ds = open_results(results)
    table = explorer_table(ds)
    assert list(table["curves"]) == ["m0_fraction=0", "m0_fraction=0.1"]
    cols = table["columns"]
    for idx in table["curves"].values():
        assert np.all(np.diff(cols["sp"][idx]) > 0) and len(idx) == 7
    assert set(cols["polarity"]) == {"opposite"}  # from the sweep's [fixed]
    assert table["gaits"].shape == (14, 24, 33, 2)
    i = int(np.flatnonzero((cols["m0"] == 0.1) & (cols["sp"] == 2.5))[0])
    np.testing.assert_array_equal(
        table["gaits"][i, ..., 0], ds["shape_x"].sel(m0_fraction=0.1, sperm_number=2.5)
    )


def test_page_is_self_contained(results, tmp_path, capsys):
    out = tmp_path / "page.html"
    assert cli.main(["explore", str(results), "--out", str(out)]) == 0
    assert "with gaits" in capsys.readouterr().out
    html = out.read_text()
    assert not re.search(r"<script[^>]+src=", html) and not re.search(r"<link[^>]+href=", html)
    assert "Bokeh.set_log_level" in html or "bokeh" in html.lower()


def test_a_file_that_is_not_a_result_is_refused(tmp_path, capsys):
    import xarray as xr

    path = tmp_path / "other.nc"
    xr.Dataset({"T": ("x", [1.0, 2.0])}).to_netcdf(path, engine="h5netcdf")
    assert cli.main(["explore", str(path)]) == 2
    assert "not a magfil sweep or design result" in capsys.readouterr().err
    with pytest.raises(InputError):
        explorer_table(xr.Dataset({"D": ("x", [np.nan])}, coords={"sperm_number": ("x", [1.0])}))


@pytest.fixture(scope="module")
def branch(tmp_path_factory):
    """A branch of magfil continue through a fold: the rotating field's synchronous gait at
    its step-out (N = 4, Sp = 0.5, Mn from 0.0836 down through 1/12; about 7 s)."""
    path = tmp_path_factory.mktemp("branch") / "step_out.nc"
    argv = ["continue", "--field", "rotating", "--mn", "0.0836:0.08", "--sp", "0.5", "--links", "4"]
    argv += ["--max-points", "14", "--rtol", "1e-9", "--tol", "1e-7", "--no-progress", "--out", str(path)]
    assert cli.main(argv) == 0
    return path


def test_a_branch_page_has_its_points_their_gaits_and_the_fold(branch):
    """The branch's points with the gait of each orbit over one period: its D that of the
    branch, and (the synchronous gait is steady in the field's frame) each frame the first
    turned by 2 pi / 24 more, with its end-to-end length unchanged."""
    from magfil.orbit.storage import load_branch

    points, bifurcations, _ = load_branch(branch)
    table = branch_table([branch])
    cols, gaits = table["columns"], table["gaits"]
    assert table["x_label"] == "Mason number Mn" and list(table["curves"]) == ["step_out"]
    np.testing.assert_array_equal(cols["x"], [p.parameter for p in points])
    np.testing.assert_allclose(cols["mn"], cols["x"])
    assert list(cols["stability"]) == ["stable" if p.stable else "unstable" for p in points]
    assert np.max(np.abs(cols["run_D"] - cols["D"])) <= 1e-6
    assert gaits.shape == (len(points), 24, 33, 2)
    chord = gaits[:, :, -1] - gaits[:, :, 0]
    turn = np.diff(np.unwrap(np.arctan2(chord[..., 1], chord[..., 0]), axis=1), axis=1)
    np.testing.assert_allclose(turn, 2 * np.pi / 24, atol=1e-5)
    length = np.hypot(chord[..., 0], chord[..., 1])
    assert np.max(np.abs(length - length[:, :1])) <= 1e-6
    # the fold, marked; the branch solid (stable) up to it and dashed (unstable) after
    (fold,) = bifurcations
    bifs = table["bifurcations"]
    assert list(bifs["kind"]) == ["fold"] and list(bifs["marker"]) == ["circle"]
    assert bifs["x"][0] == fold.parameter and abs(12 * fold.parameter - 1) <= 1e-4
    assert [run["stable"] for run in table["lines"]] == [True, False]


def test_a_classified_pitchfork_shows_its_kind_on_the_page():
    from types import SimpleNamespace

    from magfil.figures.explorer import bifurcation_text

    sub = SimpleNamespace(kind="branch_point", criticality="subcritical", c2=-0.056272)
    assert bifurcation_text(sub) == "pitchfork, subcritical (c2 = -5.627e-02)"
    assert bifurcation_text(SimpleNamespace(kind="branch_point", criticality="")) == "branch point"
    assert bifurcation_text(SimpleNamespace(kind="period_doubling")) == "period doubling"


def test_cli_explores_branch_files_and_refuses_a_mix(branch, results, tmp_path, capsys):
    out = tmp_path / "branch.html"
    assert cli.main(["explore", str(branch), "--out", str(out)]) == 0
    assert "1 branch(es), with gaits" in capsys.readouterr().out
    html = out.read_text()
    assert not re.search(r"<script[^>]+src=", html) and '"bifurcations"' in html
    assert cli.main(["explore", str(branch), str(results)]) == 2
    err = capsys.readouterr().err
    assert f"{results} is not a branch file of magfil continue" in err and err.count("\n") == 1
    assert cli.main(["explore", str(results), str(results)]) == 2
    assert "give one sweep or design result at a time" in capsys.readouterr().err


def _driver():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--window-size=1180,800",
    ):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def _wait(driver, script, *args, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = driver.execute_script(script, *args)
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for: {script}")


def _open(driver, page) -> None:
    """Load ``page`` and wait until Bokeh has drawn its plot."""
    driver.get(page.as_uri())
    _wait(
        driver,
        "return window.Bokeh && Bokeh.documents.length > 0 && "
        "Bokeh.index.find_one(Bokeh.documents[0].get_model_by_name('d_plot')) != null",
    )


def _click(driver, x, y) -> None:
    """A real pointer click at the page's pixel ``(x, y)``."""
    from selenium.webdriver.common.actions.action_builder import ActionBuilder

    click = ActionBuilder(driver)
    click.pointer_action.move_to_location(int(round(x)), int(round(y))).click()
    click.perform()


_MODEL = "return Bokeh.documents[0].get_model_by_name(arguments[0])"
_POSITION = """
const doc = Bokeh.documents[0];
const view = Bokeh.index.find_one(doc.get_model_by_name('d_plot'));
const pts = doc.get_model_by_name('points');
const i = arguments[0];
const box = view.canvas_view.el.getBoundingClientRect();
return [box.left + view.frame.x_scale.compute(pts.data.x[i]), box.top + view.frame.y_scale.compute(pts.data.D[i])];
"""


@pytest.mark.skipif(
    CHROMIUM is None or CHROMEDRIVER is None,
    reason="no chromium and chromedriver (apt-get install chromium chromium-driver)",
)
def test_clicking_a_point_animates_its_gait_in_chromium(results, tmp_path):
    pytest.importorskip("selenium", reason="selenium is in magfil[test]")
    ds = open_results(results)
    table = explorer_table(ds)
    cols, gaits = table["columns"], table["gaits"]
    target = int(np.flatnonzero((cols["m0"] == 0.1) & (cols["sp"] == 3.0))[0])
    rel = gaits[target] - gaits[target, 0, 16]  # the page centres the gait on the starting midpoint
    page = write_explorer(
        ds, tmp_path / "explorer.html", title="magfil explorer: opposite polarity, M0 = 0, 0.1"
    )
    driver = _driver()
    try:
        _open(driver, page)
        assert driver.execute_script(_MODEL + ".data.x.length", "filament") == 0
        x, y = driver.execute_script(_POSITION, target)
        _click(driver, x, y)
        _wait(driver, _MODEL + ".selected.indices.length > 0", "points", timeout=5)
        assert driver.execute_script(_MODEL + ".selected.indices", "points") == [target]
        shown_x = driver.execute_script(_MODEL + ".data.x", "filament")
        shown_y = driver.execute_script(_MODEL + ".data.y", "filament")
        np.testing.assert_allclose(shown_x, rel[0, :, 0], atol=1e-6)  # frame 0 of that point
        np.testing.assert_allclose(shown_y, rel[0, :, 1], atol=1e-6)
        mid = driver.execute_script(_MODEL + ".data.x", "midpoint")
        np.testing.assert_allclose(mid[:24], rel[:, 16, 0], atol=1e-6)  # the midpoint's cycle
        # The slider moves the filament to another frame of the same point.
        driver.execute_script(_MODEL + ".value = 6", "frame")
        np.testing.assert_allclose(
            driver.execute_script(_MODEL + ".data.y", "filament"), rel[6, :, 1], atol=1e-6
        )
        # Play advances the frames by itself; pause stops them.
        driver.execute_script(_MODEL + ".active = true", "play")
        _wait(driver, _MODEL + ".value != 6", "frame", timeout=5)
        driver.execute_script(_MODEL + ".active = false", "play")
        driver.execute_script(_MODEL + ".value = 9", "frame")
        time.sleep(0.3)
        assert driver.execute_script(_MODEL + ".value", "frame") == 9
        severe = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert severe == [], severe
        SCREENSHOT.parent.mkdir(parents=True, exist_ok=True)
        assert driver.save_screenshot(str(SCREENSHOT))
    finally:
        driver.quit()


@pytest.mark.skipif(
    CHROMIUM is None or CHROMEDRIVER is None,
    reason="no chromium and chromedriver (apt-get install chromium chromium-driver)",
)
def test_selecting_a_branch_point_shows_its_gait_in_chromium(branch, tmp_path):
    pytest.importorskip("selenium", reason="selenium is in magfil[test]")
    table = branch_table([branch])
    cols, gaits = table["columns"], table["gaits"]
    page = write_explorer(None, tmp_path / "branch.html", branches=[branch])
    driver = _driver()
    try:
        _open(driver, page)
        assert driver.execute_script(_MODEL + ".data.kind", "bifurcations") == ["fold"]
        # its D is flat (~1e-10: the filament turns in place), so the axis is not autoscaled to
        # the round-off; the points past the fold then lie within pixels of each other, so one
        # is selected through the model (the sweep page's test clicks with the pointer)
        y_range = [driver.execute_script(_MODEL + f".y_range.{end}", "d_plot") for end in ("start", "end")]
        assert np.allclose(y_range, np.mean(cols["D"]) + np.array([-1e-3, 1e-3]), atol=1e-9)
        target = int(np.flatnonzero(cols["stability"] == "unstable")[-1])
        rel = gaits[target] - gaits[target, 0, 16]
        driver.execute_script(_MODEL + ".selected.indices = [arguments[1]]", "points", target)
        _wait(driver, _MODEL + ".selected.indices.length > 0", "points", timeout=5)
        assert driver.execute_script(_MODEL + ".selected.indices", "points") == [target]
        np.testing.assert_allclose(
            driver.execute_script(_MODEL + ".data.x", "filament"), rel[0, :, 0], atol=1e-6
        )
        np.testing.assert_allclose(
            driver.execute_script(_MODEL + ".data.y", "filament"), rel[0, :, 1], atol=1e-6
        )
        info = driver.execute_script(_MODEL + ".text", "info")
        assert f"L/cycle, {cols['mode'][target]}, unstable gait (step_out)" in info, info
        severe = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert severe == [], severe
    finally:
        driver.quit()


def test_a_design_result_is_one_curve_with_frequencies_and_speeds(tmp_path):
    from magfil.design import RunSettings, design_from_inputs, frequency_sweep

    design = design_from_inputs(
        {
            "length": "10mm",
            "radius": "0.3mm",
            "modulus": "3MPa",
            "viscosity": "10Pa*s",
            "moments": "3.4e-4 A*m^2, 3.0e-3 A*m^2",
            "polarity": "opposite",
            "field": "10mT",
            "freq": "0.5-1Hz",
            "points": 2,
        }
    )
    ds = frequency_sweep(design, RunSettings(n_links=12, periods=3, workers=1, cache=tmp_path / "cache"))
    table = explorer_table(ds)
    cols = table["columns"]
    assert list(table["curves"]) == ["M0=0.101796, opposite"]
    np.testing.assert_allclose(cols["f"], [0.5, 1.0])
    np.testing.assert_allclose(cols["speed_mm_s"], ds["speed"].values * 1e3)
    assert table["gaits"].shape == (2, 24, 33, 2)
    assert write_explorer(ds, tmp_path / "design.html").stat().st_size > 1e6

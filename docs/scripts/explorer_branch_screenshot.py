"""The picture of the branch explorer in docs/explorer.md: ``docs/img/explorer_branch.png``.

Continues the bistable case of docs/bifurcations.md (N = 8, opposite polarity, M0 = 0.05,
down from Sp = 2.425 with ``--switch``: the asymmetric gait through its fold into the
pitchfork, and the symmetric gait both ways from it), writes the explorer page of the three
branch files, opens it in headless Chromium (Selenium and the system chromedriver, as
tests/test_explorer.py does), clicks the asymmetric branch's point nearest Sp = 2.4215 (a
stable backward gait inside the bistable window) and saves the screenshot.

Run: ``python docs/scripts/explorer_branch_screenshot.py`` (about a minute).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from magfil import cli
from magfil.figures.explorer import branch_table, write_explorer

OUT = Path(__file__).resolve().parents[1] / "img" / "explorer_branch.png"
POSITION = """
const doc = Bokeh.documents[0];
const view = Bokeh.index.find_one(doc.get_model_by_name('d_plot'));
const pts = doc.get_model_by_name('points');
const box = view.canvas_view.el.getBoundingClientRect();
return [box.left + view.frame.x_scale.compute(pts.data.x[arguments[0]]),
        box.top + view.frame.y_scale.compute(pts.data.D[arguments[0]])];
"""


def main() -> None:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.actions.action_builder import ActionBuilder

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bistable.nc"
        argv = ["continue", "--m0", "0.05", "--polarity", "opposite", "--sp", "2.425:2.418", "--links", "8"]
        if cli.main([*argv, "--switch", "--no-progress", "--out", str(out)]) != 0:
            sys.exit("the continuation failed")
        files = [out, *sorted(Path(tmp).glob("bistable_switch*.nc"))]
        table = branch_table(files)
        cols = table["columns"]
        on_main = np.flatnonzero((cols["curve"] == "bistable") & (cols["stability"] == "stable"))
        target = int(on_main[np.argmin(np.abs(cols["x"][on_main] - 2.4215))])
        title = "magfil explorer: N = 8, opposite polarity, M0 = 0.05 (bistable window)"
        page = write_explorer(None, Path(tmp) / "bistable.html", title=title, branches=files)
        options = webdriver.ChromeOptions()
        options.binary_location = "/usr/bin/chromium"
        for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1180,800"):
            options.add_argument(arg)
        driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
        try:
            driver.get(page.as_uri())
            time.sleep(2.0)
            x, y = driver.execute_script(POSITION, target)
            click = ActionBuilder(driver)
            click.pointer_action.move_to_location(int(round(x)), int(round(y))).click()
            click.perform()
            time.sleep(0.5)
            driver.execute_script("Bokeh.documents[0].get_model_by_name('frame').value = 6")
            time.sleep(0.5)
            OUT.parent.mkdir(parents=True, exist_ok=True)
            driver.save_screenshot(str(OUT))
        finally:
            driver.quit()
        print(
            f"clicked point {target}: Sp = {cols['x'][target]:.6f}, D = {cols['D'][target]:+.6f}, {cols['mode'][target]}"
        )
        print(f"wrote {OUT}")


if __name__ == "__main__":
    main()

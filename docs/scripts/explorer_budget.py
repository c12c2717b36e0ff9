"""The size budget of docs/explorer.md: a 40-point sweep with and without stored gaits.

Runs 80 small simulations (N = 10, 3 periods; about 10 s) in a temporary folder and prints
the bytes per point record, of the gathered NetCDF and of the explorer page.

    python docs/scripts/explorer_budget.py
"""

import os
import tempfile
from pathlib import Path

from magfil.figures.explorer import write_explorer
from magfil.sweep import SweepConfig, run_sweep

with tempfile.TemporaryDirectory() as tmp:
    sizes = {}
    for shapes in (False, True):
        cfg = SweepConfig.from_dict(
            {
                "grid": {"sperm_number": {"start": 1.0, "stop": 5.0, "num": 20}, "m0_fraction": [0.0, 0.1]},
                "fixed": {"n_links": 10},
                "periods": 3,
                "samples_per_period": 24,
                "output": {"path": f"shapes_{shapes}.nc", "shapes": shapes},
            },
            base_dir=tmp,
        )
        ds = run_sweep(cfg, workers=1, progress=False)
        record = sum(p.stat().st_size for p in cfg.store_path.iterdir()) / cfg.n_points
        page = write_explorer(ds, Path(tmp) / f"shapes_{shapes}.html")
        sizes[shapes] = (os.path.getsize(cfg.output), os.path.getsize(page))
        print(
            f"shapes={shapes}: {cfg.n_points} points, record {record:.0f} B/point, "
            f"NetCDF {sizes[shapes][0]} B, page {sizes[shapes][1]} B"
        )
    n = 40
    print(
        f"per point with shapes: NetCDF +{(sizes[True][0] - sizes[False][0]) / n:.0f} B, "
        f"page +{(sizes[True][1] - sizes[False][1]) / n:.0f} B"
    )

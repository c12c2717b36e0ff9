"""A small sweep from Python: D against Sp for both polarities at M0 = 0.1 (seed Figs. 3a, 4a).

Solves 2 x 8 filaments (N = 50, 25 periods) on all local cores, writes
``sweep_api.nc`` (plus its resumable point store ``sweep_api.nc.points/``) and prints the
table of D and modes. About 10 s on two cores: ``python examples/sweep_api.py``.
"""

from magfil.sweep import sweep

ds = sweep(
    grid={"polarity": ["same", "opposite"], "sperm_number": [1.0, 1.5, 1.8, 2.0, 2.5, 3.0, 4.0, 5.0]},
    fixed={"m0_fraction": 0.1, "n_links": 50},
    output="sweep_api.nc",
)
for pol in ds["polarity"].values:
    row = ds.sel(polarity=pol)
    cells = [
        f"{sp:g}:{d:+.3f}({m[0]})"
        for sp, d, m in zip(row["sperm_number"].values, row["D"].values, row["mode"].values, strict=True)
    ]
    print(f"{pol:>8}: " + "  ".join(cells))

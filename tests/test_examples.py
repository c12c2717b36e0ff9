"""The example scripts run as a user would run them (smoke tests)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.parametrize("script", ["single_run.py", "sweep_api.py"])
def test_example_runs(script, tmp_path):
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / script)], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr
    assert "D = " in out.stdout or "opposite:" in out.stdout


@pytest.mark.parametrize("config", sorted(p.name for p in EXAMPLES.glob("*.toml")))
def test_example_configs_are_valid(config):
    from magfil.sweep import load_config

    cfg = load_config(EXAMPLES / config)
    assert cfg.n_points >= 1

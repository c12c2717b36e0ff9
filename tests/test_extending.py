"""The worked examples of docs/extending.md: a new field and a new load source, each one file
plus one registering line. The doc shows the files verbatim (checked here), and each example
is run against an independent truth."""

import importlib.util
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from magfil import FilamentParams, simulate
from magfil.model import FilamentModel, NoField, geometry, make_field
from magfil.model.actuation import make_source

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples" / "extending"


def load(name):
    """Import an example file once (its registering line runs at import)."""
    key = f"magfil_example_{name}"
    if key not in sys.modules:
        spec = importlib.util.spec_from_file_location(key, EXAMPLES / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[key] = module  # dataclasses look their module up while the file runs
        spec.loader.exec_module(module)
    return sys.modules[key]


@pytest.mark.parametrize("name", ["triangle_field", "body_force"])
def test_the_doc_shows_the_example_files_verbatim(name):
    doc = (ROOT / "docs" / "extending.md").read_text()
    blocks = re.findall(r"<!-- file: examples/extending/(\w+)\.py -->\n```python\n(.*?)```", doc, re.S)
    shown = dict(blocks)
    assert shown[name] == (EXAMPLES / f"{name}.py").read_text()


def test_triangle_field_is_the_limit_of_its_fourier_series():
    """tri(t) = (8 / pi**2) sum_k (-1)**k sin((2k+1) t) / (2k+1)**2: D of the series tends to
    D of the new kind as harmonics are added (from 1 to 100 harmonics the error falls ~60x)."""
    triangle = load("triangle_field").TriangleField
    assert make_field("triangle", by=2.0).value(math.pi / 2) == (1.0, 2.0)
    assert isinstance(make_field("triangle"), triangle)
    p = FilamentParams(sperm_number=2.0, n_links=12, field={"kind": "triangle"})
    assert FilamentParams.from_dict(p.to_dict()) == p
    D = simulate(p, periods=3).displacement_per_cycle()

    def series(K):
        sin_y = [0.0] * (2 * K)
        for k in range(K):
            sin_y[2 * k] = 8 / math.pi**2 * (-1) ** k / (2 * k + 1) ** 2
        q = p.replace(field={"kind": "fourier", "mean": [1.0, 0.0], "sin_y": sin_y})
        return simulate(q, periods=3).displacement_per_cycle()

    errors = [abs(series(K) - D) for K in (1, 100)]
    assert errors[1] < 0.05 * errors[0]
    assert errors[1] < 1e-3 * abs(D)


@pytest.mark.parametrize(("g", "speed"), [((0.0, -0.3), (0.0, -0.3)), ((0.3, 0.0), (0.6, 0.0))])
def test_body_force_sediments_a_straight_rod_at_the_rft_speed(g, speed):
    """A straight rod under a uniform force per length g moves without turning at g / xi_perp
    broadside and g / xi_par = gamma g lengthwise (RFT, xi_perp = 1, gamma = 2)."""
    load("body_force")
    source = make_source("body_force", g=g)
    model = FilamentModel(n_links=8, spring_constant=8.0, field=NoField(), sources=(source,))
    y = geometry.straight(8)
    rate = model.rhs(0.0, y)
    np.testing.assert_allclose(geometry.unpack(rate)[0], speed, atol=1e-13)
    np.testing.assert_allclose(geometry.unpack(rate)[1], 0.0, atol=1e-13)
    bent = geometry.pack([0.1, 0.2], np.linspace(-0.5, 0.7, 8))
    h = 1e-6
    fd = np.stack(
        [(model.rhs(0, bent + h * e) - model.rhs(0, bent - h * e)) / (2 * h) for e in np.eye(10)], -1
    )
    J = model.jacobian(0.0, bent)
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-8 * np.abs(J).max())
    pb = model.power_balance(0.0, bent)
    assert pb["input"] == pytest.approx(pb["dissipation"] + pb["elastic_rate"], rel=1e-9)

"""The mode classifier (docs/modes.md) on constructed shapes and on known runs of seed Fig. 4."""

import numpy as np
import pytest

from magfil import FilamentParams, simulate
from magfil.observables import classify, classify_mode, end_alignment


def test_alignment_of_straight_and_folded_shapes():
    straight = np.zeros((5, 10))
    folded = np.tile(np.linspace(0, np.pi, 10), (5, 1))  # a half circle: ends antiparallel
    assert end_alignment(straight) == pytest.approx(1.0)
    assert end_alignment(folded) == pytest.approx(-1.0)


@pytest.mark.parametrize(
    "D, alignment, mode",
    [
        (0.05, 0.9, "forward"),
        (-0.05, 0.4, "backward"),
        (0.01, -0.5, "horseshoe"),
        (-0.01, -0.5, "horseshoe"),
        (1e-6, 1.0, "stationary"),
        (-1e-6, 0.9, "stationary"),
    ],
)
def test_classify_rules(D, alignment, mode):
    assert classify(D, alignment) == mode


@pytest.mark.parametrize(
    "sp, m0, expected",
    [(1.7, 0.05, "forward"), (2.3, 0.05, "backward"), (5.0, 0.05, "horseshoe"), (3.0, 0.1, "horseshoe")],
)
def test_modes_of_seed_fig4_panels(sp, m0, expected):
    """Seed Fig. 4(b)-(c): the panels the paper labels forward, backward and horseshoe."""
    r = simulate(
        FilamentParams(sperm_number=sp, m0_fraction=m0, polarity="opposite", n_links=50),
        samples_per_period=20,
    )
    assert classify_mode(r) == expected

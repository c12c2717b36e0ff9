"""One rule everywhere: the API, the CLI, sweep configs, the heaved filament and movies."""

from __future__ import annotations

import pytest

from magfil import FilamentParams, simulate
from magfil.cli import main
from magfil.errors import InputError
from magfil.sweep import SweepConfig
from magfil.thrust import heaving_thrust
from magfil.validation import MIN_PERIODS, MIN_SAMPLES_PER_PERIOD

P = FilamentParams(sperm_number=2.0, n_links=6)


def _config(**top):
    return SweepConfig.from_dict({"grid": {"sperm_number": [2.0]}, "fixed": {"n_links": 6}} | top)


@pytest.mark.parametrize(
    "call",
    [
        lambda periods: simulate(P, periods=periods),
        lambda periods: _config(periods=periods),
        lambda periods: heaving_thrust(2.0, n_links=6, periods=periods),
    ],
    ids=["simulate", "sweep-config", "thrust"],
)
def test_periods_below_the_minimum_are_refused_with_the_same_rule(call):
    with pytest.raises(InputError, match=rf"periods must be an integer >= {MIN_PERIODS}"):
        call(MIN_PERIODS - 1)


@pytest.mark.parametrize(
    "call",
    [
        lambda s: simulate(P, periods=2, samples_per_period=s),
        lambda s: _config(samples_per_period=s),
        lambda s: heaving_thrust(2.0, n_links=6, periods=2, samples_per_period=s),
    ],
    ids=["simulate", "sweep-config", "thrust"],
)
def test_samples_below_the_minimum_are_refused_with_the_same_rule(call):
    with pytest.raises(
        InputError, match=rf"samples_per_period must be an integer >= {MIN_SAMPLES_PER_PERIOD}"
    ):
        call(MIN_SAMPLES_PER_PERIOD - 1)


@pytest.mark.parametrize("command", ["run", "thrust"])
def test_the_cli_refuses_the_same_periods_with_exit_2(command, capsys):
    assert main([command, "--sp", "2", "--links", "6", "--periods", str(MIN_PERIODS - 1)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f">= {MIN_PERIODS}" in err[0]


def test_an_internal_error_is_not_reported_as_bad_input(monkeypatch, capsys):
    import magfil.simulation

    def broken(*args, **kwargs):
        raise ValueError("an internal slip")

    monkeypatch.setattr(magfil.simulation, "simulate", broken)
    assert main(["run", "--sp", "2", "--links", "6", "--periods", "2"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "internal error" in err[0] and "--debug" in err[0]
    with pytest.raises(ValueError, match="internal slip"):
        main(["--debug", "run", "--sp", "2", "--links", "6", "--periods", "2"])

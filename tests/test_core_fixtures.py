"""The JSON fixtures the Rust tests and benches read are the Python defaults (no drift)."""

from __future__ import annotations

import json
from pathlib import Path

from chutesim.mc import MonteCarlo
from chutesim.mc.dispersions import Dispersions

DATA = Path(__file__).resolve().parents[1] / "rust" / "core" / "tests" / "data"


def test_notional_fixture_is_the_default_scenario(default_scenario) -> None:
    fixture = json.loads((DATA / "notional_laydown.json").read_text())
    assert fixture == default_scenario.to_core_dict()


def test_monte_carlo_fixtures_are_the_default_study(default_scenario) -> None:
    mc = MonteCarlo(default_scenario, Dispersions.default(), seed=1)
    assert json.loads((DATA / "mc_default_scenario.json").read_text()) == json.loads(
        mc.scenario_json
    )
    assert json.loads((DATA / "mc_default_dispersions.json").read_text()) == json.loads(
        mc.dispersions_json
    )

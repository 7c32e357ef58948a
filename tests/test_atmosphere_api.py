"""chutesim.atmosphere(): the core's atmosphere without flying, against the US76 table points
(the same file the Rust tests read), and the output names the core declares once."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import chutesim
from chutesim import _core
from chutesim.errors import ScenarioError
from chutesim.flight.trajectory import STAGE_KEYS, SUMMARY_KEYS, SUMMARY_UNITS

US76 = Path(__file__).resolve().parent / "reference" / "us76" / "us76_table_points.csv"


def _rows() -> list[dict[str, str]]:
    with US76.open() as f:
        return [r for r in csv.DictReader(f) if r["altitude_given_as"].strip() == "Z"]


def test_matches_the_us76_table_points() -> None:
    rows = _rows()
    assert len(rows) >= 10
    z = np.array([float(r["z_geometric_m"]) for r in rows])
    air = chutesim.atmosphere(z)
    for i, r in enumerate(rows):
        assert air["temperature_k"][i] == pytest.approx(float(r["T_K"]), abs=1e-3)
        assert air["pressure_pa"][i] == pytest.approx(float(r["p_Pa"]), rel=5e-5)
        assert air["density_kg_m3"][i] == pytest.approx(float(r["rho_kg_m3"]), rel=5e-5)


def test_scalar_array_offset_and_a_flight_agree(default_scenario) -> None:
    one = chutesim.atmosphere(60.0)
    assert set(one) == {"temperature_k", "pressure_pa", "density_kg_m3", "speed_of_sound_mps"}
    assert all(isinstance(v, float) for v in one.values())
    grid = chutesim.atmosphere(np.full((2, 3), 60.0))
    assert grid["density_kg_m3"].shape == (2, 3)
    assert np.all(grid["density_kg_m3"] == one["density_kg_m3"])
    hot = chutesim.atmosphere(60.0, temperature_offset_k=15.0)
    assert hot["temperature_k"] == pytest.approx(one["temperature_k"] + 15.0)
    assert hot["pressure_pa"] == pytest.approx(one["pressure_pa"], rel=1e-12)
    # The release speed of the default (Mach 0.95 at 60 m) is 0.95 of this speed of sound.
    traj = chutesim.simulate(default_scenario, dt_out=0.1)
    assert traj["airspeed_mps"][0] == pytest.approx(0.95 * one["speed_of_sound_mps"], rel=1e-12)


def test_outside_the_model_is_clamped_and_warned() -> None:
    with pytest.warns(RuntimeWarning, match="table_clamped: environment.atmosphere"):
        air = chutesim.atmosphere([90_000.0, 86_000.0])
    assert air["pressure_pa"][0] == air["pressure_pa"][1]
    with pytest.raises(ScenarioError) as info:
        chutesim.atmosphere(math.nan)
    assert info.value.field == "alt_m"
    with pytest.raises(ScenarioError):
        chutesim.atmosphere(0.0, temperature_offset_k=-400.0)


def test_output_names_are_the_cores_one_list(default_scenario) -> None:
    """The summary keys, their units and the Monte Carlo output columns all come from
    _core.summary_fields() / stage_fields()."""
    assert SUMMARY_KEYS == tuple(n for n, _ in _core.summary_fields())
    assert SUMMARY_UNITS["impact_speed_mps"] == "m/s"
    assert STAGE_KEYS[1:] == tuple(n for n, _ in _core.stage_fields())
    s = default_scenario
    raw = _core.run_batch(s.to_json(), '{"dispersions": []}', 1, 0, 1, threads=1)
    stage_cols = [f"{st.name}.{k}" for st in s.stages for k in STAGE_KEYS[1:]]
    assert list(raw["output_names"]) == [*SUMMARY_KEYS, *stage_cols]
    summary = chutesim.simulate(s).summary()
    for k in SUMMARY_KEYS:
        assert summary[k] == pytest.approx(raw["outputs"][k][0], rel=1e-12, nan_ok=True), k

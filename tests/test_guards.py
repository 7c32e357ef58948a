"""No silently wrong answer (issue 11, items 1-3 and 7): each reproducer through the Python API,
the command line and Monte Carlo, with the status, message or warning it must now give."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import chutesim
from chutesim import Scenario, simulate
from chutesim.cli import app as cli
from chutesim.errors import EventError, ScenarioError
from chutesim.flight.trajectory import WARNING_CODES as TRAJ_WARNING_CODES
from chutesim.mc import STATUS_NAMES, WARNING_CODES, MonteCarlo

G0 = 9.80665
REVERSED = {"stages.descent.normal_force": {"kind": "axisymmetric", "cn_alpha_per_rad": 0.0}}


@pytest.fixture(scope="module")
def nominal() -> Scenario:
    return Scenario.default()


def _energy_bound(traj: chutesim.Trajectory, v0: float, alt0: float) -> float:
    apex = max(traj.summary()["apex_alt_m"], alt0)
    return math.sqrt(v0 * v0 + 2.0 * G0 * apex)


def test_new_statuses_and_warning_codes_come_from_the_core() -> None:
    for name in ("canopy_reversed", "early_impact", "energy_gain", "step_limit"):
        assert name in STATUS_NAMES
    assert WARNING_CODES == TRAJ_WARNING_CODES
    assert WARNING_CODES[:3] == ("table_clamped", "ref_area_mismatch", "wind_table_short")


@pytest.mark.parametrize("model", ["9dof", "12dof"])
@pytest.mark.parametrize("cn", [0.0, 1e-6])
def test_reversed_canopy_is_its_own_status(nominal: Scenario, model: str, cn: float) -> None:
    edit = {"stages.descent.normal_force": {"kind": "axisymmetric", "cn_alpha_per_rad": cn}}
    traj = simulate(nominal.with_values(edit), model=model)
    assert traj.status == "canopy_reversed"
    assert not traj.ok
    assert "end.max_canopy_alpha_deg" in traj.message
    assert math.isnan(traj.summary()["impact_speed_mps"])


def test_reversed_canopy_without_the_limit_stays_within_the_energy_bound(
    nominal: Scenario,
) -> None:
    sc = nominal.with_values({**REVERSED, "end.max_canopy_alpha_deg": 180.0})
    traj = simulate(sc)
    s = traj.summary()
    v0 = float(traj["speed_mps"][0])
    assert traj.status == "impact"
    assert s["impact_speed_mps"] < _energy_bound(traj, v0, 60.0)
    # Measured: 54.4 m/s (2061 m/s before the canopy force model held past 90 deg).
    assert 30.0 < s["impact_speed_mps"] < 80.0
    assert float(np.nanmax(traj["canopy_alpha_deg"])) > 90.0


def test_energy_audit_catches_a_thrusting_table(nominal: Scenario) -> None:
    ca = -np.asarray(nominal.forebody.aero.ca)
    traj = simulate(nominal.with_values({"forebody.aero.ca": ca}))
    assert traj.status == "energy_gain"
    assert "rose by" in traj.message
    off = simulate(nominal.with_values({"forebody.aero.ca": ca, "end.energy_tolerance": 0.0}))
    assert off.status != "energy_gain"
    assert math.isnan(off.summary()["energy_rise"])  # not audited


def test_nominal_summary_has_no_warnings_and_no_energy_rise(nominal: Scenario) -> None:
    s = simulate(nominal).summary()
    assert s["warnings"] == [] and s["warning_flags"] == 0
    assert s["energy_rise"] < 1e-6


def test_early_impact_is_reported_and_named(nominal: Scenario) -> None:
    traj = simulate(nominal.with_values({"release.flight_path_deg": -20.0}))
    assert traj.status == "early_impact" and not traj.ok
    for name in ("stage1_line_stretch", "stage1_cut_away", "stage2_line_stretch"):
        assert name in traj.message
    s = traj.summary()
    assert s["impact_time_s"] == pytest.approx(0.532, abs=0.01)


def test_cli_early_impact_exits_1_naming_the_events(
    default_scenario, tmp_path: Path, capsys
) -> None:
    path = tmp_path / "dive.toml"
    default_scenario.with_values({"release.flight_path_deg": -20.0}).to_toml(path)
    assert cli.main(["run", str(path)]) == 1
    err = capsys.readouterr().err
    assert "status early_impact" in err
    for name in ("stage1_line_stretch", "stage1_cut_away", "stage2_line_stretch"):
        assert name in err


def test_table_clamping_is_warned_in_summary_cli_and_json(
    default_scenario, tmp_path: Path, capsys
) -> None:
    sc = default_scenario.with_values({"release.mach": 1.6})
    w = simulate(sc).summary()["warnings"]
    want = "table_clamped: forebody.aero mach reached 1.60 > 1.20 for "
    assert any(x.startswith(want) for x in w)
    path = tmp_path / "fast.toml"
    sc.to_toml(path)
    assert cli.main(["run", str(path)]) == 0
    out = capsys.readouterr().out
    assert "Warnings (2)" in out and "table_clamped: forebody.aero mach" in out
    assert cli.main(["run", str(path), "--json"]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)
    assert doc["warnings"] == w
    assert "chutesim: warning: table_clamped" in cap.err


def test_smaller_diameter_warns_that_the_reference_area_rules_the_drag(default_scenario) -> None:
    sc = default_scenario.with_values({"stages.descent.diameter_m": 6.0})
    (w,) = simulate(sc).summary()["warnings"]
    assert w.startswith("ref_area_mismatch: stages[1] `descent` ref_area_m2")


def test_step_budget(nominal: Scenario) -> None:
    traj = simulate(nominal.with_values({"end.max_steps": 40}))
    assert traj.status == "step_limit"
    assert traj.summary()["n_steps"] == 40


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        ({"end.max_canopy_alpha_deg": 0.0}, "end.max_canopy_alpha_deg"),
        ({"end.max_steps": 0}, "end.max_steps"),
        ({"end.max_steps": 2.5}, "end.max_steps"),
        ({"end.energy_tolerance": -0.1}, "end.energy_tolerance"),
    ],
)
def test_new_limits_are_validated(nominal: Scenario, edit: dict, field: str) -> None:
    with pytest.raises(ScenarioError) as info:
        nominal.with_values(edit)
    assert info.value.field == field


def _events_json(nominal: Scenario, events: list[dict]) -> str:
    doc = json.loads(nominal.to_json())
    doc["events"] = events
    return json.dumps(doc)


def test_core_refuses_disreef_without_reefing_and_a_second_attached_canopy(
    nominal: Scenario,
) -> None:
    """The two rules that were only checked in Python now hold in the core, where Monte Carlo
    samples are built."""
    from chutesim import _core

    base = json.loads(nominal.to_json())["events"]
    disreef = [
        *base,
        {
            "name": "d",
            "trigger": {"kind": "time", "t_s": 6.0},
            "action": {"kind": "disreef", "stage": "descent"},
        },
    ]
    with pytest.raises(EventError, match="no reefing"):
        _core.simulate(_events_json(nominal, disreef))
    attached = [dict(e) for e in base]
    attached[1] = {**attached[1], "trigger": {"kind": "time", "t_s": 6.0}}
    attached[2] = {**attached[2], "trigger": {"kind": "time", "t_s": 5.1}}
    with pytest.raises(EventError, match="still attached"):
        _core.simulate(_events_json(nominal, attached))


def test_monte_carlo_keeps_non_nominal_samples_out_and_counts_warnings(default_scenario) -> None:
    # Dispersing the descent normal force down to zero: before the fix 1,280 such samples
    # counted as ok with impact speeds up to 1.9e8 m/s.
    from chutesim.mc.dispersions import Dispersion, Dispersions, Uniform

    base = default_scenario.with_values({"release.mach": 1.25})
    disp = Dispersions(
        [
            Dispersion(
                "stages.descent.normal_force.cn_alpha_per_rad", Uniform(0.0, 0.004), "absolute"
            ),
            Dispersion("release.flight_path_deg", Uniform(-25.0, 0.0), "absolute"),
        ]
    )
    res = MonteCarlo(base, disp, seed=3).run(120, threads=2, progress=False)
    st = res.statistics()
    assert st["failed_by_status"].get("early_impact", 0) > 0
    assert set(st["failed_by_status"]) <= {"early_impact", "canopy_reversed"}
    assert st["warnings"]["table_clamped"] == 120
    landed = res.reached_ground
    v = res.column("impact_speed_mps")[landed]
    assert np.all(np.isfinite(v)) and v.max() < 340.0
    # Every sample clamped the Mach 1.2 forebody table: those that landed are kept out of
    # the statistics (tests/test_mc_kept_out.py), none is in them.
    assert st["n_ok"] == 0 and st["n_kept_out"] == int(np.count_nonzero(landed)) > 0
    assert st["kept_out_by_warning"] == {"table_clamped": st["n_kept_out"]}
    assert st["impact_speed_mps"] == {"n": 0}
    flags = res.column("warning_flags")
    assert flags.dtype.kind in "iu" and np.all(flags & 1)


def test_a_uniform_wind_is_not_a_short_wind_table(default_scenario) -> None:
    # A wind_perturbation on a scenario without a wind table is a uniform wind: no table top
    # to run past, so no wind_table_short warning (a two-point table ending low still warns).
    calm = default_scenario
    windy = calm.with_value("environment.wind_perturbation.speed_mps", 5.0)
    codes = [w.split(":")[0] for w in chutesim.simulate(windy).summary()["warnings"]]
    assert "wind_table_short" not in codes
    short = calm.with_value(
        "environment.wind", {"alt_m": [0.0, 10.0], "north_mps": [1.0, 1.0], "east_mps": [0.0, 0.0]}
    )
    codes = [w.split(":")[0] for w in chutesim.simulate(short).summary()["warnings"]]
    assert "wind_table_short" in codes

"""The Rust core against the independent NumPy/SciPy oracle (tests/oracle/ninedof_numpy.py),
and the numerical check of the 9-DOF derivation (tests/oracle/derivation_check.py)."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from oracle import derivation_check, ninedof_numpy

TIGHT = 1e-10


def test_derivation_closed_form_matches_independent_formulations():
    """nine.rs's closed-form riser tension / swing acceleration equals Kane's equations in
    minimal coordinates and an inertial-frame Lagrange-multiplier solve to 1e-10; the paper's
    Eqs 7-8 (with the riser force in the sums) are the y, z components of it."""
    res = derivation_check.run(n=200, seed=2024)
    bad = {k: v for k, v in res.items() if not v <= derivation_check.TOLERANCES[k]}
    assert not bad, f"residuals above tolerance: {bad}"


@pytest.fixture(scope="module")
def notional() -> dict:
    return ninedof_numpy.load_notional()


@pytest.fixture(scope="module")
def oracle_tight(notional) -> dict:
    return ninedof_numpy.fly(notional, rtol=TIGHT, atol=TIGHT)


def _variant(notional: dict) -> dict:
    """The notional case with most optional physics switched on (3-D motion): wind, hot day,
    elevated ground, inverse-square gravity, CG offset, Iyy != Izz, roll control with a
    command, a rolled/yawed/pitched release with rates, reefing with a timer, a time-history
    inflation, added mass, swivel stiffness, nose impact."""
    sc = copy.deepcopy(notional)
    sc["environment"] = {
        "temperature_offset_k": 12.0,
        "ground_alt_msl_m": 350.0,
        "gravity": {"kind": "inverse_square"},
        "wind": {
            "alt_m": [0.0, 50.0, 200.0],
            "north_mps": [2.0, -4.0, -8.0],
            "east_mps": [3.0, 6.0, 9.0],
            "speed_scale": 1.2,
            "direction_offset_deg": 25.0,
        },
    }
    fb = sc["forebody"]
    fb.update(
        {"izz_kgm2": 1170.0, "cg_offset_y_m": 0.01, "cg_offset_z_m": -0.015}
    )  # Izz <= Ixx + Iyy (a rigid body)
    fb["aero"].update({"cnr_per_rad": -150.0, "cn_scale": 1.1})
    sc["roll_control"] = {"active_at_release": True, "bank_cmd_deg": 10.0}
    sc["release"].update(
        {
            "heading_deg": 30.0,
            "flight_path_deg": 5.0,
            "alpha_deg": 2.0,
            "beta_deg": -1.5,
            "roll_deg": 20.0,
            "p_dps": 10.0,
            "q_dps": -3.0,
            "r_dps": 2.0,
            "downrange_m": 10.0,
            "crossrange_m": -5.0,
        }
    )
    st1, st2 = sc["stages"]
    st1["ct_scale"] = 0.95
    st2.update(
        {
            "added_mass_coeff": 0.5,
            "reefing": [{"fraction": 0.3, "disreef_after_s": 0.8}],
            "torsion_stiffness_nm_per_rad": 20.0,
            "inflation": {
                "kind": "time",
                "t_s": [0.0, 0.3, 0.6, 1.0],
                "fraction": [0.0, 0.5, 0.9, 1.0],
            },
        }
    )
    sc["events"].append(
        {
            "name": "rc_off",
            "trigger": {"kind": "after_event", "event": "stage2_line_stretch", "dt_s": 0.0},
            "action": {"kind": "roll_control_off"},
        }
    )
    sc["end"] = {"impact_point": "nose", "max_canopy_swing_deg": 80.0}
    return sc


def _ned(y: np.ndarray) -> np.ndarray:
    return ninedof_numpy.dcm_from_quat(y[6:10]) @ y[3:6]


def test_oracle_notional_is_in_the_expected_envelope(oracle_tight):
    """The oracle on its own: the README's rough pitch-plane estimate of the notional case."""
    out = oracle_tight
    assert out["status"] == "impact"
    y = out["final_state"]
    v = _ned(y)
    speed = float(np.linalg.norm(v))
    assert 13.0 <= out["impact_time_s"] <= 17.0
    assert 800.0 <= y[0] <= 1200.0
    assert abs(y[1]) < 1e-6  # pitch-plane case
    assert 17.0 <= speed <= 25.0
    assert math.degrees(math.atan2(v[2], math.hypot(v[0], v[1]))) > 80.0
    assert 120.0 <= out["apex_alt_m"] <= 200.0
    assert 5.0 <= out["apex_time_s"] <= 7.0
    assert [name for name, _ in out["events"]] == [
        "release",
        "stage1_line_stretch",
        "stage1_cut_away",
        "stage2_line_stretch",
        "impact",
    ]
    assert np.all(np.isfinite(out["states"]))


def _compare_at_impact(scenario: dict, oracle: dict) -> dict:
    """Flies `scenario` in the Rust core at rtol = atol = 1e-10 and asserts that the impact
    time, position and velocity agree with the oracle's to 1e-6 relative."""
    core = pytest.importorskip("chutesim._core")
    solver = {"method": "dopri5", "rtol": TIGHT, "atol": TIGHT}
    out = core.simulate(json.dumps(scenario), solver=solver, dt_out=None)
    assert out["status"] == "impact"
    t_rust = out["summary"]["impact_time_s"]
    states = np.asarray(out["states"])
    assert states.shape[1] == ninedof_numpy.NSTATE
    assert out["t_s"][-1] == pytest.approx(t_rust, rel=0, abs=1e-12)
    y_rust = states[-1]
    assert oracle["status"] == "impact"
    y_orc = oracle["final_state"]
    t_orc = oracle["impact_time_s"]

    assert abs(t_orc / t_rust - 1.0) < 1e-6, (t_orc, t_rust)
    # Norm-relative errors (crossrange and altitude are ~0 at impact).
    pos = np.linalg.norm(y_orc[0:3] - y_rust[0:3]) / np.linalg.norm(y_rust[0:3])
    vel_body = np.linalg.norm(y_orc[3:6] - y_rust[3:6]) / np.linalg.norm(y_rust[3:6])
    vel_ned = np.linalg.norm(_ned(y_orc) - _ned(y_rust)) / np.linalg.norm(_ned(y_rust))
    assert pos < 1e-6, pos
    assert vel_body < 1e-6, vel_body
    assert vel_ned < 1e-6, vel_ned
    # The apex (root-found by both) as a further check.
    assert out["summary"]["apex_alt_m"] == pytest.approx(oracle["apex_alt_m"], rel=1e-6)
    return out


def test_rust_core_agrees_with_oracle_at_impact(notional, oracle_tight):
    """The notional case, both at rtol = atol = 1e-10: agreement to 1e-6 at impact."""
    _compare_at_impact(notional, oracle_tight)


def test_rust_core_agrees_with_oracle_with_optional_physics(notional):
    """A 3-D variant exercising the optional physics, both at 1e-10: agreement to 1e-6."""
    pytest.importorskip("chutesim._core")
    scenario = _variant(notional)
    oracle = ninedof_numpy.fly(scenario, rtol=TIGHT, atol=TIGHT)
    out = _compare_at_impact(scenario, oracle)
    assert abs(oracle["final_state"][1]) > 1.0  # it did leave the pitch plane
    assert [e["kind"] for e in out["events"]].count("disreef:descent") == 1

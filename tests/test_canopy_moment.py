"""The 12-DOF canopy as an aerodynamic body (``stages[k].aero_moment``,
``stages[k].apparent_mass``; docs/model.md §12.1-§12.3): defaults and zero inputs unchanged
bit for bit, typed errors outside the 12-DOF, the energy audit with the tensor, and the
notional case's canopy rocking damped by Cmq (the figure of docs/validation.md §8)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from validation.canopy_moment import damped, fly_damped, rocking_rms_deg

import chutesim
from chutesim import ApparentMass, CanopyMoment, Earth, Scenario, ScenarioError, simulate
from chutesim.scenario.toml_io import parse_toml_text

#: Today's 12-DOF impact speed of the notional case (COMMON: bit for bit).
IMPACT_12DOF = 20.77120050076799
STABLE = CanopyMoment(
    alpha_deg=np.array([0.0, 10.0, 30.0, 180.0]),
    cm=np.array([0.0, -0.02, -0.05, 0.0]),
    cmq_per_rad=-0.5,
)
TENSOR = ApparentMass(axial_coeff=1.0, normal_coeff=0.5, rotational_coeff=0.1)


@pytest.fixture(scope="module")
def base() -> Scenario:
    """The notional case as a 12-DOF scenario (the inputs need it at validation)."""
    return Scenario.default().with_value("model", "12dof")


def test_defaults_are_off(base: Scenario) -> None:
    for s in base.stages:
        assert s.aero_moment is None and s.apparent_mass is None


def test_zero_moment_is_todays_12dof_bit_for_bit(base: Scenario) -> None:
    assert simulate(base, model="12dof").summary()["impact_speed_mps"] == IMPACT_12DOF
    zero = damped(base, cmq_per_rad=0.0)
    assert zero.stage("descent").aero_moment is not None
    assert simulate(zero, model="12dof").summary()["impact_speed_mps"] == IMPACT_12DOF


@pytest.mark.parametrize("model", ["9dof", "3dof"])
@pytest.mark.parametrize("field", ["aero_moment", "apparent_mass"])
def test_outside_the_12dof_it_is_an_error_naming_the_field(
    base: Scenario, model: str, field: str
) -> None:
    value = STABLE if field == "aero_moment" else TENSOR
    sc = base.with_value(f"stages.descent.{field}", value)
    with pytest.raises(ScenarioError, match=rf"`stages\[1\]\.{field}`.*12dof"):
        simulate(sc, model=model)
    # The scenario's own model is checked when it is built.
    with pytest.raises(ScenarioError, match=rf"`stages\[1\]\.{field}`"):
        sc.with_value("model", model)


def test_the_tensor_excludes_the_scalar_added_mass(base: Scenario) -> None:
    with pytest.raises(ScenarioError, match=r"`stages\[1\]\.apparent_mass`.*added_mass_coeff"):
        base.with_values(
            {"stages.descent.apparent_mass": TENSOR, "stages.descent.added_mass_coeff": 0.5}
        )


def test_an_axisymmetric_table_starts_at_zero_with_zero(base: Scenario) -> None:
    bad = CanopyMoment(alpha_deg=np.array([0.0, 90.0]), cm=np.array([0.01, 0.0]), cmq_per_rad=0)
    with pytest.raises(chutesim.ChutesimError, match=r"stages\[1\]\.aero_moment\.cm"):
        base.with_value("stages.descent.aero_moment", bad)


@settings(max_examples=25, deadline=None)
@given(cmq=st.floats(-50.0, 50.0, allow_nan=False))
def test_only_a_damping_cmq_is_accepted(cmq: float) -> None:
    sc_or_error = None
    try:
        sc_or_error = damped(Scenario.default(), cmq_per_rad=cmq)
    except ScenarioError as e:
        assert cmq > 0.0 and "`stages[0].aero_moment.cmq_per_rad`" in str(e)
        return
    sc = sc_or_error
    if cmq <= 0.0:
        chutesim.compile(sc, model="12dof")
    else:
        with pytest.raises(ScenarioError, match=r"`stages\[0\]\.aero_moment\.cmq_per_rad`"):
            chutesim.compile(sc, model="12dof")


def test_the_documented_fragment_flies(base: Scenario) -> None:
    text = (
        "aero_moment = { alpha_deg = [0.0, 10.0, 30.0, 180.0], cm = [0.0, -0.02, -0.05, 0.0], "
        "cmq_per_rad = -0.5 }\n"
        "apparent_mass = { axial_coeff = 1.0, normal_coeff = 0.5, rotational_coeff = 0.1 }\n"
    )
    doc = Path(__file__).resolve().parents[1] / "docs" / "scenario-format.md"
    assert text.split("\n")[0] in doc.read_text(encoding="utf-8")
    frag = parse_toml_text(text, "fragment")
    sc = base.with_values(
        {
            "stages.descent.aero_moment": CanopyMoment(**frag["aero_moment"]),
            "stages.descent.apparent_mass": ApparentMass(**frag["apparent_mass"]),
        }
    )
    traj = simulate(sc, model="12dof")
    assert traj.status == "impact"
    assert not any(w.startswith("energy_gain") for w in traj.summary()["warnings"])
    # The stiffer, heavier canopy changes the flight, but not by much.
    assert abs(traj.summary()["impact_speed_mps"] - IMPACT_12DOF) < 2.0


def test_the_tensor_flies_on_the_rotating_earth(base: Scenario) -> None:
    """Once refused there: the tensor acts on the motion relative to the turning air
    (docs/model.md §12.2); the rotation moves the flight by centimetres, as without it."""
    sc = base.with_values({"stages.descent.apparent_mass": TENSOR, "release.lat_deg": 45.0})
    flat = simulate(sc, model="12dof")
    rot = simulate(sc.with_value("environment.earth", Earth("wgs84")), model="12dof")
    assert flat.status == rot.status == "impact"
    assert not any(w.startswith("energy_gain") for w in rot.summary()["warnings"])
    d = rot.summary()["impact_speed_mps"] - flat.summary()["impact_speed_mps"]
    assert 0.0 < abs(d) < 0.1


def test_the_audit_still_catches_a_rise_with_the_tensor(base: Scenario) -> None:
    ca = -np.asarray(base.forebody.aero.ca)
    sc = base.with_values({"forebody.aero.ca": ca, "stages.descent.apparent_mass": TENSOR})
    traj = simulate(sc, model="12dof")
    assert traj.status == "energy_gain" and "rose by" in traj.message


def test_cmq_damps_the_notional_canopy_rocking(base: Scenario) -> None:
    pair = fly_damped(base)
    assert pair.today.status == pair.damped.status == "impact"
    for name in ("stage1_line_stretch", "stage2_line_stretch"):
        t0 = pair.today.event(name).t_s
        today = rocking_rms_deg(pair.today, t0 + 1.0, t0 + 4.0)
        with_cmq = rocking_rms_deg(pair.damped, t0 + 1.0, t0 + 4.0)
        assert with_cmq < 0.5 * today, (name, today, with_cmq)
    assert math.isfinite(pair.damped.summary()["impact_speed_mps"])

"""A flight turned to another release heading is the same flight, turned (flat Earth, still
air): every summary output but the impact point and the north-referenced angles is the same,
the impact point is heading 0's rotated, and the heading shifts by the turn. With roll control
on too, since it holds the bank about the body axis from the vertical plane, which does not
depend on the heading (docs/model.md §1, §8). On the paper's north-referenced roll angle the
controller failed on any other heading (the lifting stage never climbed at 90 deg)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import chutesim
from chutesim.mc import MonteCarlo
from chutesim.mc.dispersions import Dispersions
from chutesim.scenario.model import Action, Event, Scenario, Trigger

#: Outputs referenced to the north axis: the impact point (compared rotated), its geodetic
#: place, the paper's pitch-yaw-roll (tied to north by definition) and the heading (shifted).
NORTH_REFERENCED = {
    "impact_downrange_m",
    "impact_crossrange_m",
    "impact_lat_deg",
    "impact_lon_deg",
    "impact_theta_deg",
    "impact_psi_deg",
    "impact_phi_deg",
    "impact_heading_deg",
}
#: Angles that are 0 in a planar flight, compared to 1e-9 deg absolute.
NEAR_ZERO_ANGLES = {"impact_bank_deg"}
#: Times of a smooth maximum (found on the dense output): a rounding-level change of the
#: curve, 1e-16 relative, moves its peak by ~sqrt(1e-16) of the curve's time scale, so these
#: are compared to 1e-6 s.
PEAK_TIMES = {"apex_time_s", "peak_riser_force_time_s"}
REL = 1e-9

#: The dispersion file's roll-control window: on from release until the stage-1 cut-away.
ROLL_CONTROL_OFF = Event(
    name="roll_control_off",
    trigger=Trigger(kind="after_event", event="stage1_cut_away", dt_s=0.0),
    action=Action(kind="roll_control_off"),
)


def _scenario(roll_control: bool) -> Scenario:
    """The default flight, rolled and yawing at release so that the flight is not planar and the
    controller has work to do."""
    base = Scenario.default().with_values(
        {"release.roll_deg": 25.0, "release.beta_deg": 2.0, "release.p_dps": 30.0}
    )
    if not roll_control:
        return base
    return dataclasses.replace(base, events=(*base.events, ROLL_CONTROL_OFF)).with_values(
        {"roll_control.active_at_release": True}
    )


SCENARIOS = {rc: _scenario(rc) for rc in (False, True)}
_BASELINES: dict[tuple[str, bool], dict[str, Any]] = {}


def _flown(model: str, rc: bool) -> Scenario:
    """The scenario the model flies: the 3-DOF (drag only: the lifting stage does not lift)
    from 600 m, so that it lands under its descent canopy too."""
    sc = SCENARIOS[rc]
    return sc.with_values({"release.alt_m": 600.0}) if model == "3dof" else sc


def _baseline(model: str, rc: bool) -> dict[str, Any]:
    key = (model, rc)
    if key not in _BASELINES:
        _BASELINES[key] = chutesim.simulate(_flown(model, rc), model=model).summary()
    return _BASELINES[key]


def _close(
    a: float,
    b: float,
    key: str,
    rel: float = REL,
    peak_time_s: float = 1e-6,
    angle_deg: float | None = None,
) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if angle_deg is not None and key.endswith("_deg"):
        return abs(a - b) <= angle_deg
    if key in NEAR_ZERO_ANGLES:
        return abs(a - b) <= 1e-9
    if key in PEAK_TIMES:
        return abs(a - b) <= peak_time_s
    return abs(a - b) <= rel * max(abs(a), abs(b))


def assert_turned(
    s0: dict[str, Any],
    s: dict[str, Any],
    heading_deg: float,
    rel: float = REL,
    peak_time_s: float = 1e-6,
    angle_deg: float | None = None,
) -> None:
    """`s` is `s0` turned by `heading_deg` about the vertical (to `rel`; the times of smooth
    maxima to `peak_time_s`; with `angle_deg`, every angle to that, absolute)."""
    assert s["status"] == s0["status"] == "impact"
    assert s["warnings"] == s0["warnings"]
    for key, v0 in s0.items():
        if isinstance(v0, float) and key not in NORTH_REFERENCED:
            assert _close(v0, s[key], key, rel, peak_time_s, angle_deg), (key, v0, s[key])
    for st0, st1 in zip(s0["stages"], s["stages"], strict=True):
        for key, v0 in st0.items():
            if isinstance(v0, float):
                ok = _close(v0, st1[key], key, rel, peak_time_s, angle_deg)
                assert ok, (st0["name"], key, v0, st1[key])
    h = math.radians(heading_deg)
    n0, e0 = s0["impact_downrange_m"], s0["impact_crossrange_m"]
    n, e = n0 * math.cos(h) - e0 * math.sin(h), n0 * math.sin(h) + e0 * math.cos(h)
    miss = math.hypot(s["impact_downrange_m"] - n, s["impact_crossrange_m"] - e)
    assert miss <= rel * math.hypot(n0, e0), miss
    turn = (s["impact_heading_deg"] - s0["impact_heading_deg"] - heading_deg) % 360.0
    assert min(turn, 360.0 - turn) <= (1e-9 if angle_deg is None else angle_deg), turn


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    heading_deg=st.floats(0.0, 360.0, allow_nan=False),
    model=st.sampled_from(["9dof", "12dof", "3dof"]),
    roll_control=st.booleans(),
)
def test_any_heading_flies_the_same_flight_turned(
    heading_deg: float, model: str, roll_control: bool
) -> None:
    sc = _flown(model, roll_control).with_values({"release.heading_deg": heading_deg})
    s = chutesim.simulate(sc, model=model).summary()
    assert_turned(_baseline(model, roll_control), s, heading_deg)


@pytest.mark.parametrize("heading_deg", [45.0, 90.0, 180.0, 270.0])
def test_roll_control_climbs_on_every_heading(default_scenario, heading_deg: float) -> None:
    """The issue's reproducer: roll control on from release, heading 0 / 45 / 90 / 180 / 270."""
    sc = default_scenario.with_values(
        {"release.heading_deg": heading_deg, "roll_control.active_at_release": True}
    )
    s0 = chutesim.simulate(sc.with_values({"release.heading_deg": 0.0})).summary()
    s = chutesim.simulate(sc).summary()
    assert s["status"] == "impact"
    assert s["apex_alt_m"] == pytest.approx(s0["apex_alt_m"], rel=1e-9)
    assert s0["apex_alt_m"] > 150.0


def test_roll_control_near_vertical_is_loud(default_scenario) -> None:
    """Left on into the near-vertical descent, the controller holds a bank that is undefined
    there: the flight says so with a warning (and the result depends on rounding there)."""
    sc = default_scenario.with_values({"roll_control.active_at_release": True})
    s = chutesim.simulate(sc).summary()
    codes = [w.split(":")[0] for w in s["warnings"]]
    assert "roll_control_vertical" in codes
    # The dispersion file's window (off at the stage-1 cut-away) does not warn.
    assert chutesim.simulate(SCENARIOS[True]).summary()["warnings"] == []


def test_attitude_channels_are_heading_independent() -> None:
    """pitch_deg and bank_deg are the same on another heading; heading_deg shifts; the paper's
    theta, psi, phi do not simply shift (they are referenced to north)."""
    sc = SCENARIOS[True]
    t0 = chutesim.simulate(sc, dt_out=0.05)
    t1 = chutesim.simulate(sc.with_values({"release.heading_deg": 120.0}), dt_out=0.05)
    np.testing.assert_allclose(t1["pitch_deg"], t0["pitch_deg"], rtol=0, atol=1e-7)
    np.testing.assert_allclose(t1["bank_deg"], t0["bank_deg"], rtol=0, atol=1e-7)
    turn = (t1["heading_deg"] - t0["heading_deg"] - 120.0 + 180.0) % 360.0 - 180.0
    assert np.max(np.abs(turn)) < 1e-7
    assert np.max(np.abs(t1["theta_deg"] - t0["theta_deg"])) > 1.0


def _shifted_wind_direction(tmp: Path, shift_deg: float) -> Dispersions:
    """The default dispersions with the wind perturbation's direction (uniform over the circle)
    drawn on [shift, 360 + shift): the same draw of every sample turns with the release."""
    doc = Dispersions.default().to_dict()
    for d in doc["dispersions"]:
        if d.get("path") == "environment.wind_perturbation.toward_deg":
            assert (d["low"], d["high"]) == (0.0, 360.0)
            d["low"], d["high"] = shift_deg, 360.0 + shift_deg
    return Dispersions.from_dict(doc)


def test_monte_carlo_at_heading_137_matches_heading_0(default_scenario, tmp_path: Path) -> None:
    """The default study (roll control on in the lifting stage, every release dispersion) at
    heading 137 deg with its wind directions turned by the same 137 deg: every sample is heading
    0's sample turned, so the statistics are the same (CEP, impact-speed percentiles) and no
    sample fails that did not."""
    n = 96
    base = default_scenario
    r0 = MonteCarlo(base, Dispersions.default(), seed=7).run(n, threads=2)
    turned = base.with_values({"release.heading_deg": 137.0})
    r1 = MonteCarlo(turned, _shifted_wind_direction(tmp_path, 137.0), seed=7).run(n, threads=2)
    s0, s1 = r0.statistics(), r1.statistics()
    assert s1["n_ok"] == s0["n_ok"] == n
    assert s1["failed_by_status"] == s0["failed_by_status"]
    for key in ("cep50_m", "cep90_m", "cep50_aim_m", "mean_miss_m"):
        assert s1[key] == pytest.approx(s0[key], rel=1e-8), key
    for p in ("p1", "p5", "p50", "p95", "p99", "mean", "std"):
        a, b = s0["impact_speed_mps"][p], s1["impact_speed_mps"][p]
        assert b == pytest.approx(a, rel=1e-9), p
    for p in ("p5", "p50", "p95"):
        a, b = s0["apex_alt_m"][p], s1["apex_alt_m"][p]
        assert b == pytest.approx(a, rel=1e-9), p


def _deployed() -> Scenario:
    """The default flight with its descent stage deployed from a pack (`deploy` at the
    cut-away) instead of appearing at line stretch."""
    from chutesim import Deployment

    sc = SCENARIOS[False].with_value(
        "stages.descent.deployment",
        Deployment(pack_cds_m2=0.5, lines_ea_n=1.0e6, lines_damping_ratio=0.2),
    )
    events = tuple(
        dataclasses.replace(e, action=Action.deploy("descent"))
        if e.name == "stage2_line_stretch"
        else e
        for e in sc.events
    )
    return dataclasses.replace(sc, events=events)


def _with_canopy_moment() -> Scenario:
    """The default flight with a damping moment on both canopies (12-DOF only)."""
    from chutesim import CanopyMoment

    sc = SCENARIOS[False].with_value("model", "12dof")
    for name in ("lifting", "descent"):
        sc = sc.with_value(
            f"stages.{name}.aero_moment",
            CanopyMoment(alpha_deg=[0.0, 180.0], cm=[0.0, 0.0], cmq_per_rad=-0.5),
        )
    return sc


def _cluster() -> Scenario:
    """The three-canopy descent cluster of docs/systems.md, one canopy skipping its reef,
    released rolled and yawing like the flights above."""
    from validation.cluster import descent_cluster

    return descent_cluster(skip_reef=1).with_values(
        {"release.roll_deg": 25.0, "release.beta_deg": 2.0, "release.p_dps": 30.0}
    )


#: The 0.3.0 systems a turn about the vertical must leave alone: a deployed pack (flown by the
#: 12-DOF, estimated by the 9-DOF), the 12-DOF canopy's moment, a cluster with a failure.
NEW_SYSTEMS = {
    "deployed-9dof": (_deployed, "9dof"),
    "deployed-12dof": (_deployed, "12dof"),
    "canopy-moment-12dof": (_with_canopy_moment, "12dof"),
    "cluster-9dof": (_cluster, "9dof"),
    "cluster-12dof": (_cluster, "12dof"),
}


#: Their tolerance, flown at rtol 1e-9. A turn changes the arithmetic in its last bits; the
#: turn-invariant error norm keeps the default flights on the same steps, but the stiff
#: snatch of a flown pack (dozens of rejected steps) lets such a bit flip an accept/reject
#: decision at some headings, after which two flights differ at the integrator's tolerance:
#: at the default rtol 1e-6 the flown snatch peak moved by up to 0.2 % over nine headings
#: (38,683 N at most headings, 38,759 N at 137°), at 1e-8 by 2e-5, at 1e-10 by 2e-7 — it
#: converges to one value, so it is accuracy, not a frame. At 1e-9 the worst of these cases
#: differ by 2e-6 (the snatch peak) and 1e-4 deg (the impact bank). A frame error shows at
#: percents and degrees.
NEW_SYSTEMS_SOLVER = {"rtol": 1e-9}
NEW_SYSTEMS_REL = 1e-5
NEW_SYSTEMS_ANGLE_DEG = 1e-3


@pytest.mark.parametrize("case", sorted(NEW_SYSTEMS))
@pytest.mark.parametrize("heading_deg", [137.0, 251.5])
def test_the_new_systems_turned_to_a_heading_fly_the_same_flight_turned(
    case: str, heading_deg: float
) -> None:
    make, model = NEW_SYSTEMS[case]
    sc = make()
    fly = dict(model=model, solver=NEW_SYSTEMS_SOLVER)
    s0 = chutesim.simulate(sc, **fly).summary()
    s = chutesim.simulate(sc.with_values({"release.heading_deg": heading_deg}), **fly)
    assert_turned(
        s0,
        s.summary(),
        heading_deg,
        rel=NEW_SYSTEMS_REL,
        peak_time_s=1e-4,
        angle_deg=NEW_SYSTEMS_ANGLE_DEG,
    )

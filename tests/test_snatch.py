"""Deployment and snatch (issue 23 §2, docs/model.md §5.4): the 12-DOF's flown pack against
the closed-form pack deceleration and the spring-mass snatch, the 9-DOF's estimate, the
inputs' checks, the snatch margin, and the scenario fields through studies. The cases are
``tests/validation/snatch.py``'s (the validation report's §10 plots them)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from validation.snatch import (
    damped_snatch_peak,
    fly_snatch,
    pack_stretch_closed_form,
    snatch_scenario,
)

import chutesim
from chutesim import Action, Deployment, Event, Failure, Scenario, Trigger
from chutesim.errors import EventError, ScenarioError
from chutesim.mc.dispersions import Dispersion, Dispersions
from chutesim.mc.distributions import Uniform
from chutesim.mc.study import MonteCarlo


@pytest.fixture(scope="module")
def base() -> Scenario:
    return Scenario.default()


def test_undamped_snatch_is_the_spring_mass_peak(base: Scenario) -> None:
    c = fly_snatch(snatch_scenario(base))
    assert c.stage["snatch_is_estimate"] == 0.0
    # F_max = dV sqrt(k m_red) to 1 % (measured: about 5e-9).
    assert c.force_n == pytest.approx(c.force_closed_n, rel=1e-2)
    assert c.force_n == pytest.approx(c.force_closed_n, rel=1e-6)


def test_line_stretch_time_is_the_closed_form_pack_deceleration(base: Scenario) -> None:
    c = fly_snatch(snatch_scenario(base))
    # Measured: about 6e-10 relative.
    assert c.t_ls_s == pytest.approx(c.t_ls_closed_s, rel=1e-6)
    # The event is named for the stage and logged as a line stretch.
    ls = c.traj.event("line_stretch:descent")
    assert ls.name == "line_stretch_descent"
    assert c.traj.event("deploy:descent").t_s == pytest.approx(0.5)


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.6])
def test_damping_lowers_the_peak_as_the_damped_oscillator(base: Scenario, zeta: float) -> None:
    c = fly_snatch(snatch_scenario(base, damping_ratio=zeta))
    assert c.force_n == pytest.approx(c.force_closed_n, rel=1e-4)
    undamped = damped_snatch_peak(c.delta_v_mps, 1.0, 1.0, 0.0)
    shape = damped_snatch_peak(c.delta_v_mps, 1.0, 1.0, zeta) / undamped
    # Light damping lowers the peak; from zeta = 1/2 on the damper's jump at stretch,
    # 2 zeta dV sqrt(k m), is the peak.
    assert (shape < 1.0) == (zeta < 0.5)


def test_damped_peak_closed_form_is_the_maximum_of_the_history() -> None:
    """The closed form's peak against a fine sampling of its own force history."""
    for zeta in (0.0, 0.05, 0.2, 0.45, 0.7):
        w = 1.0
        s = math.sqrt(1.0 - zeta * zeta) if zeta < 1 else 0.0
        t = np.linspace(0.0, math.pi / w, 200_001)
        x = np.exp(-zeta * w * t) * np.sin(s * w * t) / (s * w)
        xd = np.exp(-zeta * w * t) * (np.cos(s * w * t) - zeta / s * np.sin(s * w * t))
        f = x + 2.0 * zeta * xd
        assert damped_snatch_peak(1.0, 1.0, 1.0, zeta) == pytest.approx(f.max(), rel=1e-8)


def test_nine_dof_reports_the_spring_mass_estimate(base: Scenario) -> None:
    sc = snatch_scenario(base, damping_ratio=0.3)
    c9 = fly_snatch(sc, "9dof")
    assert c9.stage["snatch_is_estimate"] == 1.0
    # The undamped estimate dV sqrt(k m_red) whatever the damping, at the closed-form time.
    undamped = fly_snatch(snatch_scenario(base), "12dof").force_closed_n
    assert c9.force_n == pytest.approx(undamped, rel=1e-12)
    assert c9.t_ls_s == pytest.approx(c9.t_ls_closed_s, rel=1e-12)
    c3 = fly_snatch(sc, "3dof")
    assert c3.stage["snatch_is_estimate"] == 1.0
    assert c3.force_n == pytest.approx(undamped, rel=1e-12)


@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    speed=st.floats(20.0, 200.0),
    cds=st.floats(0.1, 3.0),
    ea=st.floats(1e5, 1e7),
    forebody_kg=st.floats(50.0, 1e6),
)
def test_flown_snatch_property(
    base: Scenario, speed: float, cds: float, ea: float, forebody_kg: float
) -> None:
    """With nothing acting on the forebody it keeps its velocity while the lines are slack,
    whatever its mass: the line stretch and the snatch are the closed forms' (m_red exact)."""
    sc = snatch_scenario(
        base, speed_mps=speed, pack_cds_m2=cds, lines_ea_n=ea, forebody_kg=forebody_kg
    )
    c = fly_snatch(sc)
    assert c.t_ls_s == pytest.approx(c.t_ls_closed_s, rel=1e-6)
    assert c.force_n == pytest.approx(c.force_closed_n, rel=1e-2)


def test_closed_form_stretch_solves_the_separation() -> None:
    v0, m, rho, cds, l_m = 70.0, 38.0, 1.1, 0.6, 13.0
    t, dv = pack_stretch_closed_form(v0, m, rho, cds, l_m)
    lb = 2 * m / (rho * cds)
    assert v0 * t - lb * math.log1p(v0 * t / lb) == pytest.approx(l_m, rel=1e-12)
    assert dv == pytest.approx(v0 - v0 / (1 + v0 * t / lb), rel=1e-12)


def test_default_scenario_has_no_deployment(base: Scenario) -> None:
    t = chutesim.simulate(base, summary_only=True)
    assert t.summary()["impact_speed_mps"] == 20.770091368013905
    for s in t.summary()["stages"]:
        for key in ("deploy_time_s", "peak_snatch_force_n", "snatch_is_estimate"):
            assert math.isnan(s[key])
        assert math.isnan(s["snatch_margin_of_safety"])


def test_snatch_margin_and_its_warning(base: Scenario) -> None:
    sc = snatch_scenario(base).with_values(
        {"stages.descent.rated_strength_n": 40e3, "stages.descent.design_factor": 1.5}
    )
    st0 = chutesim.simulate(sc, model="12dof", summary_only=True).summary()["stages"][0]
    want = 40e3 / (1.5 * st0["peak_snatch_force_n"]) - 1
    assert st0["snatch_margin_of_safety"] == pytest.approx(want, rel=1e-12)
    assert st0["snatch_margin_of_safety"] < 0
    t = chutesim.simulate(sc, model="12dof", summary_only=True)
    assert any(
        "negative_margin" in w and "snatch margin of safety" in w for w in t.summary()["warnings"]
    )


def test_deploy_needs_a_deployment(base: Scenario) -> None:
    events = (Event("d", Trigger.time(0.5), Action.deploy("descent")),)
    with pytest.raises(EventError, match=r"events\[0\]\.action\.stage.*no `deployment`"):
        base.replace(events=events)


@pytest.mark.parametrize(
    ("field", "value"),
    [("pack_cds_m2", 0.0), ("lines_ea_n", -1.0), ("lines_damping_ratio", -0.1)],
)
def test_bad_deployment_names_its_field(base: Scenario, field: str, value: float) -> None:
    sc = snatch_scenario(base)
    with pytest.raises(ScenarioError, match=rf"stages\[0\]\.deployment\.{field}"):
        sc.with_value(f"stages.descent.deployment.{field}", value)


def test_deployment_round_trips_through_toml(base: Scenario, tmp_path) -> None:  # type: ignore[no-untyped-def]
    sc = snatch_scenario(base, damping_ratio=0.15)
    path = sc.to_toml(tmp_path / "snatch.toml")
    back = Scenario.from_toml(path)
    assert back.stages[0].deployment == Deployment(0.5, 1.0e6, 0.15)
    assert back.events[0].action == Action.deploy("descent")


def test_a_dispersion_on_the_pack_drag_area(base: Scenario) -> None:
    sc = snatch_scenario(base).with_values(
        {"stages.descent.rated_strength_n": 45e3, "model": "12dof"}
    )
    path = "stages.descent.deployment.pack_cds_m2"
    disp = Dispersions([Dispersion(path, Uniform(0.2, 1.0), apply="absolute")])
    res = MonteCarlo(sc, disp, seed=3).run(16, threads=2)
    cds = res[path]
    force = res["descent.peak_snatch_force_n"]
    assert np.all(np.isfinite(force))
    # More pack drag: a larger closing speed at line stretch, a larger snatch.
    order = np.argsort(cds)
    assert np.all(np.diff(force[order]) > 0)
    out = res.margin_probability()
    k = int((res["descent.snatch_margin_of_safety"] < 0).sum())
    assert out["descent"]["snatch"]["k"] == k
    assert 0 < k < 16


def test_optimize_can_constrain_the_snatch_margin(base: Scenario) -> None:
    from chutesim.design._eval import parse_quantity

    sc = snatch_scenario(base).with_value("stages.descent.rated_strength_n", 150e3)
    q = parse_quantity("p99:descent.snatch_margin_of_safety", "constraints[0]", sc, True)
    assert (q.kind, q.output, q.q) == ("stat", "descent.snatch_margin_of_safety", 99.0)
    q = parse_quantity("p99:descent.peak_snatch_force_n", "constraints[0]", sc, True)
    assert q.output == "descent.peak_snatch_force_n"


def test_a_sweep_over_the_line_stiffness(base: Scenario) -> None:
    sc = snatch_scenario(base).with_value("model", "12dof")
    res = chutesim.sweep(sc, {"stages.descent.deployment.lines_ea_n": [2.5e5, 1.0e6]}, threads=1)
    f = res["descent.peak_snatch_force_n"]
    # F ~ sqrt(k): four times the stiffness, twice the snatch.
    assert f[1] / f[0] == pytest.approx(2.0, rel=1e-4)  # (default tolerances)


def test_the_snatch_can_break_the_riser(base: Scenario) -> None:
    """Failure mode `riser_break` watches the flown snatch like any riser force."""
    sc = snatch_scenario(base).with_values({"stages.descent.rated_strength_n": 20e3})
    sc = sc.replace(failures=(Failure("riser_break", stage="descent"),))
    t = chutesim.simulate(sc, model="12dof")
    brk = t.event("riser_break:descent")
    ls = t.event("line_stretch:descent")
    assert ls.t_s < brk.t_s < ls.t_s + 0.05
    assert t.summary()["stages"][0]["peak_snatch_force_n"] == pytest.approx(20e3, rel=1e-6)


@pytest.mark.parametrize("model", ["12dof", "9dof"])
def test_impact_before_the_line_stretch_is_early(base: Scenario, model: str) -> None:
    """A pack still deploying at the ground is an early impact."""
    sc = snatch_scenario(base, speed_mps=20.0).with_values(
        {"release.alt_m": 3.0, "environment.gravity": chutesim.Gravity.constant(9.80665)}
    )
    t = chutesim.simulate(sc, model=model, summary_only=True)
    assert t.status == "early_impact"
    assert "deploying" in t.message

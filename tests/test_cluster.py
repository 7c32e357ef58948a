"""Clusters of canopies (docs/systems.md "Clusters"): the composite reduces to the single
canopy it replaces in every model, the efficiency scales the drag area exactly, a lagging
canopy and a canopy skipping its reef or failing to inflate follow their closed forms, the
order of the canopies does not matter, per-canopy failures can be drawn by a study, and bad
input names its field."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from validation import cluster as c

from chutesim import Scenario, simulate
from chutesim.errors import ScenarioError
from chutesim.mc import MonteCarlo
from chutesim.mc.dispersions import Dispersions

#: Rounding only: the composite sums the canopies' drag areas in another order.
ROUNDING = 1e-9


def _close(a: np.ndarray, b: np.ndarray, tol: float) -> None:
    a, b = np.asarray(a), np.asarray(b)
    scale = max(float(np.max(np.abs(b))), 1e-30)
    assert a.shape == b.shape
    assert float(np.max(np.abs(a - b))) <= tol * scale


@pytest.mark.parametrize("model", ["9dof", "12dof", "3dof"])
def test_equal_cluster_flies_as_the_single_canopy(model: str) -> None:
    one = simulate(c.single(model), dt_out=0.01)
    three = simulate(c.equal_cluster(model), dt_out=0.01)
    s1, s3 = one.summary(), three.summary()
    assert s3["status"] == s1["status"] == "impact"
    for key in ("impact_speed_mps", "impact_time_s", "impact_downrange_m", "peak_axial_g"):
        assert s3[key] == pytest.approx(s1[key], rel=ROUNDING)
    st1, st3 = s1["stages"][1], s3["stages"][1]
    assert st3["peak_riser_force_n"] == pytest.approx(st1["peak_riser_force_n"], rel=ROUNDING)
    for name in ("alt_m", "speed_mps", "riser_force_n", "drag_area_m2", "theta_deg"):
        _close(three[name], one[name], ROUNDING)
    # Three equal canopies carry a third each; the single canopy is canopy 0, all of it.
    assert len(st3["canopies"]) == 3 and len(st1["canopies"]) == 1
    for k in range(3):
        assert st3["canopies"][k]["peak_riser_force_n"] == pytest.approx(
            st1["peak_riser_force_n"] / 3, rel=ROUNDING
        )
        on = np.asarray(one["stage"]) == 1
        _close(
            np.asarray(three[f"canopy{k}_drag_area_m2"])[on],
            np.asarray(one["drag_area_m2"])[on] / 3,
            ROUNDING,
        )
    _close(one["canopy0_riser_force_n"], one["riser_force_n"], 0.0)
    assert float(np.max(np.abs(np.asarray(one["canopy1_riser_force_n"])))) == 0.0


def test_default_scenario_unchanged() -> None:
    assert simulate(Scenario.default()).summary()["impact_speed_mps"] == 20.770091368013905


@pytest.mark.parametrize("eta", [0.85, 0.93])
def test_efficiency_scales_the_drag_area_exactly(eta: float) -> None:
    """A cluster of efficiency eta flies as the single canopy of eta times the reference
    area (its CT and CN scaled alike), and its drag area is eta times the sum of its canopies'."""
    area = c._doc()["stages"][1]["ref_area_m2"]
    ref = simulate(c.single(ref_area_m2=eta * area), dt_out=0.01)
    clu = simulate(c.equal_cluster(efficiency=eta), dt_out=0.01)
    assert clu.summary()["impact_speed_mps"] == pytest.approx(
        ref.summary()["impact_speed_mps"], rel=ROUNDING
    )
    _close(clu["drag_area_m2"], ref["drag_area_m2"], ROUNDING)
    total = sum(np.asarray(clu[f"canopy{k}_drag_area_m2"]) for k in range(3))
    _close(total, clu["drag_area_m2"], 1e-12)


def test_lagging_canopy_follows_its_closed_form() -> None:
    delay = 0.6  # after the lead canopies have filled (n D0 / V = 0.35 s)
    tr = c.fly(c.descent_cluster(lag=(1, delay)))
    d = c.lag_closed_form(tr, delay)
    assert len(d["t"]) > 100
    # Inside the window the lagging canopy passes from empty to fully reefed-open.
    assert d["closed_form"].min() < 0.05 and d["closed_form"][-1] == 1.0
    assert float(np.max(np.abs(d["ratio"] - d["closed_form"]))) < 1e-12


def test_skipped_reef_canopy_carries_the_full_fill() -> None:
    """The canopy whose reef fails fills to its full drag area while the others fill to the
    reefed fraction along the same shape: their drag areas' ratio is the reefed fraction
    exactly until the disreef; it takes the largest riser force."""
    nominal = c.fly(c.descent_cluster())
    skip = c.fly(c.descent_cluster(skip_reef=1))
    st = skip.summary()["stages"][1]
    t_ls = st["line_stretch_time_s"]
    t = np.asarray(skip.t)
    cds = c.canopy_channels(skip, "drag_area_m2")
    w = (t > t_ls + 0.05) & (t < t_ls + c.REEF_TIME_S - 1e-6)
    np.testing.assert_allclose(cds[0][w] / cds[1][w], c.REEF_FRACTION, rtol=1e-12)
    np.testing.assert_allclose(cds[2][w], cds[0][w], rtol=1e-14)
    after = t > t_ls + c.REEF_TIME_S + 2.0
    np.testing.assert_allclose(cds[0][after], cds[1][after], rtol=1e-12)
    peaks = [p["peak_riser_force_n"] for p in st["canopies"]]
    nominal_peak = nominal.summary()["stages"][1]["canopies"][0]["peak_riser_force_n"]
    assert peaks[1] > 2.0 * nominal_peak
    assert peaks[1] > 2.0 * max(peaks[0], peaks[2])
    # The per-canopy forces split the riser force.
    total = c.canopy_channels(skip, "riser_force_n").sum(axis=0)
    _close(total, skip["riser_force_n"], 1e-12)


def test_canopy_failing_to_inflate_stays_at_its_fraction() -> None:
    tr = c.fly(c.descent_cluster(fail_to_inflate=(2, 0.1)))
    t = np.asarray(tr.t)
    t_ls = tr.summary()["stages"][1]["line_stretch_time_s"]
    cds = c.canopy_channels(tr, "drag_area_m2")
    late = t > t_ls + c.REEF_TIME_S + 2.0
    np.testing.assert_allclose(cds[2][late] / cds[0][late], 0.1, rtol=1e-12)


@settings(max_examples=12, deadline=None)
@given(
    perm=st.permutations([0, 1, 2]),
    delays=st.lists(st.floats(0.0, 0.4), min_size=3, max_size=3),
    diameters=st.lists(st.floats(3.5, 5.5), min_size=3, max_size=3),
)
def test_permuting_the_canopies_changes_nothing(
    perm: list[int], delays: list[float], diameters: list[float]
) -> None:
    def scenario(order: list[int]) -> Scenario:
        d = c._doc()
        st_ = d["stages"][1]
        st_["canopies"] = [
            {
                "delay_s": delays[k],
                "diameter_m": diameters[k],
                "ref_area_m2": math.pi / 4 * diameters[k] ** 2,
                "mass_kg": 4.0 * diameters[k],
            }
            for k in order
        ]
        return Scenario.from_json(json.dumps(d))

    a = simulate(scenario([0, 1, 2]), dt_out=0.05)
    b = simulate(scenario(perm), dt_out=0.05)
    sa, sb = a.summary(), b.summary()
    assert sb["impact_speed_mps"] == pytest.approx(sa["impact_speed_mps"], rel=1e-9)
    _close(b["riser_force_n"], a["riser_force_n"], 1e-9)
    pa = [x["peak_riser_force_n"] for x in sa["stages"][1]["canopies"]]
    pb = [x["peak_riser_force_n"] for x in sb["stages"][1]["canopies"]]
    for i, k in enumerate(perm):
        assert pb[i] == pytest.approx(pa[k], rel=1e-7)


def test_energy_audit_is_quiet_for_a_cluster() -> None:
    for s in (c.descent_cluster(lag=(0, 0.2)), c.descent_cluster(skip_reef=2)):
        for model in ("9dof", "12dof"):
            sm = Scenario.from_json(json.dumps(dict(json.loads(s.to_json()), model=model)))
            summ = simulate(sm).summary()
            assert summ["status"] == "impact"
            assert not [w for w in summ["warnings"] if w.startswith("energy")], summ["warnings"]


def test_a_study_draws_one_canopy_skipping_its_reef() -> None:
    disp = Dispersions(
        failures=[{"mode": "skip_reef", "stage": "descent", "canopy": 1, "probability": 0.5}]
    )
    res = MonteCarlo(scenario=c.descent_cluster(), dispersions=disp, seed=3).run(16, threads=1)
    flew = np.asarray(res["failure.skip_reef.descent.canopy1"]) == 1.0
    peak = np.asarray(res["descent.peak_riser_force_n"])
    assert 0 < flew.sum() < 16
    assert peak[flew].min() > 1.3 * peak[~flew].max()


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"count": 5}, "stages[1].count"),
        ({"count": 0}, "stages[1].count"),
        ({"cluster_efficiency": 0.9}, "stages[1].cluster_efficiency"),
        ({"count": 2, "cluster_efficiency": 1.2}, "stages[1].cluster_efficiency"),
        ({"count": 2, "canopies": [{}, {}, {}]}, "stages[1].count"),
        ({"canopies": [{}, {"delay_s": -1.0}]}, "stages[1].canopies[1].delay_s"),
        ({"canopies": [{"diameter_m": -2.0}]}, "stages[1].canopies[0].diameter_m"),
    ],
)
def test_bad_cluster_names_its_field(change: dict[str, object], field: str) -> None:
    d = c._doc()
    d["stages"][1].update(change)
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        simulate(Scenario.from_json(json.dumps(d)))


@pytest.mark.parametrize(
    ("failure", "field"),
    [
        ({"mode": "skip_reef", "stage": "descent", "canopy": 3}, "failures[0].canopy"),
        ({"mode": "skip_reef", "stage": "lifting", "canopy": 0}, "failures[0].canopy"),
        ({"mode": "no_cut_away", "stage": "descent", "canopy": 0}, "failures[0].canopy"),
        ({"mode": "fail_to_inflate", "stage": "descent", "canopy": 0}, "failures[0].fraction"),
    ],
)
def test_bad_canopy_failure_names_its_field(failure: dict[str, object], field: str) -> None:
    d = json.loads(c.descent_cluster().to_json())
    d["failures"] = [failure]
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        simulate(Scenario.from_json(json.dumps(d)))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("aero_moment", {"alpha_deg": [0.0, 180.0], "cm": [0.0, 0.0], "cmq_per_rad": -0.5}),
        ("apparent_mass", {"axial_coeff": 1.0, "normal_coeff": 0.5, "rotational_coeff": 0.1}),
    ],
)
def test_a_cluster_refuses_one_canopys_moment_and_tensor(field: str, value: object) -> None:
    # The composite canopy has no moment about a CM of its own, and the tensor's volume is one
    # canopy's: a cluster refuses both (in the 12-DOF, the only model that flies them).
    d = c._doc()
    d["model"] = "12dof"
    d["stages"][1].update({"count": 3, "added_mass_coeff": 0.0, field: value})
    with pytest.raises(ScenarioError, match=rf"stages\[1\]\.{field}.*composite"):
        simulate(Scenario.from_json(json.dumps(d)), model="12dof")
    del d["stages"][1]["count"]
    assert simulate(Scenario.from_json(json.dumps(d)), model="12dof").status == "impact"

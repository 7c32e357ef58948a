"""The 12-DOF's independent cluster (``cluster_model = "independent"``, docs/systems.md
"Clusters"): identical canopies started coincident fly exactly as the equivalent composite; a
canopy that skips its reef shows in its own riser; permuting the canopies permutes their
outputs; a turned flight is the same flight turned; the state holds one body per canopy; the
other models and the composite refuse what is the independent model's only."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_heading_invariance import assert_turned
from validation import cluster as c
from validation import independent as ind

from chutesim import Scenario, Trajectory, simulate
from chutesim.errors import ScenarioError

#: The equivalence at rtol 1e-11: the two integrate the same equations summed in another order.
EQUIVALENT = 1e-9


def _rel(a: np.ndarray, b: np.ndarray, floor: float = 1e-300) -> float:
    """Largest difference over b's largest magnitude (at least ``floor``)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), floor))


def _assert_same_forebody(indep: Trajectory, comp: Trajectory) -> None:
    """Every forebody state to ``EQUIVALENT``, relative to its vector's largest component
    (position, velocity, quaternion, rates)."""
    for group in (range(0, 3), range(3, 6), range(6, 10), range(10, 13)):
        floor = float(np.max(np.abs(comp.states[:, list(group)])))
        for i in group:
            rel = _rel(indep.states[:, i], comp.states[:, i], floor)
            assert rel <= EQUIVALENT, (indep.state_names[i], rel)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_identical_canopies_fly_as_the_equivalent_composite(n: int) -> None:
    comp_s, ind_s = ind.equivalent_pair(n)
    comp, indep = ind.fly_tight(comp_s), ind.fly_tight(ind_s)
    assert indep.states.shape[1] == 13 + 13 * n
    assert comp.states.shape[1] == 26
    # The forebody's trajectory, component by component, and the stage's riser force.
    _assert_same_forebody(indep, comp)
    assert _rel(indep["riser_force_n"], comp["riser_force_n"]) <= EQUIVALENT
    assert _rel(indep["drag_area_m2"], comp["drag_area_m2"]) <= EQUIVALENT
    # Each canopy carries 1/n of it, as the composite's split says.
    on = np.asarray(indep["stage"]) == ind.STAGE
    for k in range(n):
        share = np.asarray(indep[f"canopy{k}_riser_force_n"])[on] * n
        assert _rel(share, np.asarray(indep["riser_force_n"])[on]) <= 1e-12
    s_c, s_i = comp.summary(), indep.summary()
    for key in ("impact_speed_mps", "impact_time_s", "impact_downrange_m"):
        assert s_i[key] == pytest.approx(s_c[key], rel=EQUIVALENT), key
    st_c, st_i = s_c["stages"][ind.STAGE], s_i["stages"][ind.STAGE]
    assert st_i["peak_riser_force_n"] == pytest.approx(st_c["peak_riser_force_n"], rel=EQUIVALENT)
    for k in range(n):
        assert st_i["canopies"][k]["peak_riser_force_n"] == pytest.approx(
            st_c["canopies"][k]["peak_riser_force_n"], rel=EQUIVALENT
        )
    # The equivalence needs the n-fold riser: on the stage's own riser the composite differs.
    plain = json.loads(ind_s.to_json())
    del plain["stages"][ind.STAGE]["cluster_model"]
    other = ind.fly_tight(Scenario.from_json(json.dumps(plain)))
    assert _rel(other["riser_force_n"], indep["riser_force_n"]) > 1e-3


def test_the_equivalence_holds_on_the_rotating_earth_in_a_wind() -> None:
    """The bodies' own air (wind at each canopy, the Earth's rotation on each) as the
    composite's: the same equivalence on WGS-84 with a crosswind."""
    values = {
        "environment.earth": {"kind": "wgs84"},
        "environment.wind_perturbation": {"speed_mps": 7.0, "toward_deg": 60.0},
    }
    comp, indep = (ind.fly_tight(s.with_values(values)) for s in ind.equivalent_pair(3))
    _assert_same_forebody(indep, comp)
    assert _rel(indep["riser_force_n"], comp["riser_force_n"]) <= EQUIVALENT
    assert indep.summary()["warnings"] == comp.summary()["warnings"] == []
    assert abs(comp.summary()["impact_crossrange_m"]) > 10.0


def test_a_canopy_skipping_its_reef_shows_in_its_own_riser() -> None:
    comp, indep = ind.skip_reef_pair(1)
    s_c, s_i = comp.summary(), indep.summary()
    assert s_i["status"] == s_c["status"] == "impact"
    assert s_i["warnings"] == []
    peaks = [x["peak_riser_force_n"] for x in s_i["stages"][ind.STAGE]["canopies"]]
    # The unreefed canopy's riser takes its full opening load, several times a reefed one's
    # (the composite's split puts its drag share there too); the two reefed ones are equal.
    assert peaks[1] > 3.0 * peaks[0]
    assert peaks[0] == pytest.approx(peaks[2], rel=1e-12)
    comp_peaks = [x["peak_riser_force_n"] for x in s_c["stages"][ind.STAGE]["canopies"]]
    for p_i, p_c in zip(peaks, comp_peaks, strict=True):
        assert 0.7 < p_i / p_c < 1.4
    total_i = s_i["stages"][ind.STAGE]["peak_riser_force_n"]
    total_c = s_c["stages"][ind.STAGE]["peak_riser_force_n"]
    assert 0.7 < total_i / total_c < 1.4
    # Its own riser peaks while the others are still reefed, at its own full opening.
    t1 = s_i["stages"][ind.STAGE]["canopies"][1]["peak_riser_force_time_s"]
    t_ls = s_i["stages"][ind.STAGE]["line_stretch_time_s"]
    assert t_ls < t1 < t_ls + c.REEF_TIME_S
    # The summary's peaks are the channels' (the 2 ms grid's, of the dense output): each
    # canopy's is its largest at the step ends and at the stage force's located peaks, not
    # located on its own, so it may be a little below the grid's.
    on = np.asarray(indep["stage"]) == ind.STAGE
    for k in range(3):
        ch = float(np.max(np.asarray(indep[f"canopy{k}_riser_force_n"])[on]))
        assert 0.99 * peaks[k] <= ch <= 1.002 * peaks[k]
    # The drag areas: the composite's split and the bodies' own agree on the sum.
    total = sum(np.asarray(indep[f"canopy{k}_drag_area_m2"]) for k in range(3))
    np.testing.assert_allclose(total, indep["drag_area_m2"], rtol=1e-12, atol=0.0)


def test_a_lagging_canopy_hangs_slack_until_it_inflates() -> None:
    """Canopy 1 lags 0.6 s: its body is on its riser from the stage's line stretch but has no
    drag until its own inflation starts, so it coasts on a slack riser while its neighbours'
    take the opening load, then snatches its riser taut as it opens (docs/systems.md: the
    independent model's lagging canopy)."""
    lag = 0.6
    tr = c.fly(ind.independent(ind.worked_example(lag=(1, lag))))
    s = tr.summary()
    assert s["status"] == "impact" and s["warnings"] == []
    t_ls = s["stages"][ind.STAGE]["line_stretch_time_s"]
    t = np.asarray(tr.t) - t_ls
    f = [np.asarray(tr[f"canopy{k}_riser_force_n"]) for k in range(3)]
    cds = [np.asarray(tr[f"canopy{k}_drag_area_m2"]) for k in range(3)]
    early = (t > 0.0) & (t < lag) & (np.asarray(tr["stage"]) == ind.STAGE)
    assert np.all(cds[1][early] == 0.0) and np.max(cds[0][early]) > 0.0
    assert np.max(f[1][early]) < 1e-3 * np.max(f[0][early])
    on = np.asarray(tr["stage"]) == ind.STAGE
    np.testing.assert_array_equal(f[0][on], f[2][on])
    peaks = [x["peak_riser_force_n"] for x in s["stages"][ind.STAGE]["canopies"]]
    t1 = s["stages"][ind.STAGE]["canopies"][1]["peak_riser_force_time_s"] - t_ls
    assert t1 > lag and peaks[1] > 1.5 * peaks[0]


_CANOPY = st.fixed_dictionaries(
    {
        "diameter_m": st.floats(3.5, 5.5),
        "mass_kg": st.floats(9.0, 16.0),
        "delay_s": st.floats(0.0, 0.4),
        "riser_length_m": st.floats(7.0, 10.0),
        "riser_ea_n": st.floats(1.0e6, 3.0e6),
    }
)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    canopies=st.lists(_CANOPY, min_size=3, max_size=3),
    order=st.permutations([0, 1, 2]),
    failure=st.one_of(st.none(), st.integers(0, 2)),
)
def test_permuting_the_canopies_permutes_their_outputs(
    canopies: list[dict[str, float]], order: list[int], failure: int | None
) -> None:
    for cp in canopies:
        cp["ref_area_m2"] = np.pi / 4 * cp["diameter_m"] ** 2
    # (The forebody sums the risers' forces in another order: rounding, kept small by a
    # tight tolerance.)
    base = simulate(ind.permuted(canopies, [0, 1, 2], failure), dt_out=0.05, rtol=1e-9)
    turned = simulate(ind.permuted(canopies, order, failure), dt_out=0.05, rtol=1e-9)
    s0, s1 = base.summary(), turned.summary()
    assert s0["status"] == s1["status"] == "impact"
    for key in ("impact_speed_mps", "impact_time_s", "impact_downrange_m"):
        assert s1[key] == pytest.approx(s0[key], rel=1e-8), key
    p0 = s0["stages"][ind.STAGE]["canopies"]
    p1 = s1["stages"][ind.STAGE]["canopies"]
    on = np.asarray(base["stage"]) == ind.STAGE
    assert np.array_equal(on, np.asarray(turned["stage"]) == ind.STAGE)
    for i, k in enumerate(order):
        # (Each canopy's peak is its largest at the step ends, which the permutation moves:
        # not located on its own, docs/systems.md. A lagging canopy's snatch is sharp and no
        # longer stepped across in tiny steps: 2.8e-4 apart in one generated case.)
        assert p1[i]["peak_riser_force_n"] == pytest.approx(p0[k]["peak_riser_force_n"], rel=2e-3)
        np.testing.assert_allclose(
            np.asarray(turned[f"canopy{i}_riser_force_n"])[on],
            np.asarray(base[f"canopy{k}_riser_force_n"])[on],
            rtol=0.0,
            # (A riser's force is its stiffness times a stretch the integrator holds to
            # about rtol of the ~1 km position.)
            atol=1e-5 * s0["stages"][ind.STAGE]["peak_riser_force_n"],
        )
        # Each body's own block follows it too.
        name = "canopy_x_m" if i == 0 else f"canopy{i}_x_m"
        name0 = "canopy_x_m" if k == 0 else f"canopy{k}_x_m"
        # (Each snatch restarts the integrator where it is located on the dense output, in
        # each flight's own rounding: 1.8e-6 m apart on a ~900 m position in one case.)
        np.testing.assert_allclose(
            turned.state(name)[on], base.state(name0)[on], rtol=0.0, atol=1e-5
        )


@pytest.mark.parametrize("heading_deg", [37.0, 210.0])
def test_a_turned_flight_is_the_same_flight_turned(heading_deg: float) -> None:
    """Rolled and yawing at release (not a planar flight), canopy 1 skipping its reef and
    canopy 2 lagging: the independent bodies turn with the flight."""
    d = json.loads(ind.independent(ind.worked_example(skip_reef=1)).to_json())
    st_ = d["stages"][ind.STAGE]
    del st_["count"]
    st_["canopies"] = [{}, {}, {"delay_s": 0.3, "riser_length_m": 8.0}]
    base = Scenario.from_json(json.dumps(d)).with_values(
        {"release.roll_deg": 25.0, "release.beta_deg": 2.0, "release.p_dps": 30.0}
    )
    s0 = simulate(base).summary()
    s = simulate(base.with_values({"release.heading_deg": heading_deg})).summary()
    assert_turned(s0, s, heading_deg)
    for a, b in zip(
        s0["stages"][ind.STAGE]["canopies"], s["stages"][ind.STAGE]["canopies"], strict=True
    ):
        assert b["peak_riser_force_n"] == pytest.approx(a["peak_riser_force_n"], rel=1e-9)


def test_state_names_and_summary_of_an_independent_flight() -> None:
    tr = simulate(ind.independent(ind.worked_example()), dt_out=0.1)
    assert len(tr.state_names) == 52 and tr.model == "12dof"
    assert tr.state_names[26:29] == ["canopy1_x_m", "canopy1_y_m", "canopy1_z_m"]
    assert tr.state_names[-1] == "canopy2_r_rps"
    # The drogue flies before, as the 12-DOF's single canopy: the further blocks rest at zero.
    drogue = np.asarray(tr["stage"]) == 0
    assert drogue.any() and not np.any(tr.states[drogue][:, 26:])
    canopies = tr.summary()["stages"][ind.STAGE]["canopies"]
    assert len(canopies) == 3 and all(x["peak_riser_force_n"] > 0 for x in canopies)


def test_the_default_stays_composite() -> None:
    s = ind.worked_example()
    assert "cluster_model" not in json.loads(s.to_json())["stages"][ind.STAGE]
    assert s.stages[ind.STAGE].cluster_model == "composite"
    assert simulate(Scenario.default()).summary()["impact_speed_mps"] == 20.770091368013905


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"model": "9dof"}, "stages[1].cluster_model"),
        ({"model": "3dof"}, "stages[1].cluster_model"),
        ({"cluster_model": "composite", "riser_ea_n": 1e6}, "stages[1].canopies[1].riser_ea_n"),
        (
            {"cluster_model": "composite", "riser_length_m": 8.0},
            "stages[1].canopies[1].riser_length_m",
        ),
        (
            {"cluster_model": "composite", "riser_damping_ratio": 0.1},
            "stages[1].canopies[1].riser_damping_ratio",
        ),
        ({"riser_ea_n": -1.0}, "stages[1].canopies[1].riser.ea_n"),
    ],
)
def test_bad_input_names_its_field(change: dict[str, object], field: str) -> None:
    d = json.loads(ind.independent(ind.worked_example()).to_json())
    st_ = d["stages"][ind.STAGE]
    del st_["count"]
    canopy: dict[str, object] = {}
    for k, v in change.items():
        if k == "model":
            d["model"] = v
        elif k == "cluster_model":
            st_["cluster_model"] = v
        else:
            canopy[k] = v
    st_["canopies"] = [{}, canopy, {}]
    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        Scenario.from_json(json.dumps(d))

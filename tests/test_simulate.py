"""chutesim.simulate() and the Trajectory it returns, on the embedded default scenario."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

import chutesim
from chutesim import Scenario, ScenarioError, Trajectory, simulate
from chutesim.flight.trajectory import STAGE_KEYS, SUMMARY_KEYS, FiredEvent

REQUIRED_KEYS = {
    "apex_alt_m",
    "apex_time_s",
    "impact_time_s",
    "impact_downrange_m",
    "impact_crossrange_m",
    "impact_speed_mps",
    "impact_path_angle_deg",
    "impact_theta_deg",
    "impact_psi_deg",
    "impact_phi_deg",
    "impact_alpha_total_deg",
    "peak_axial_g",
    "peak_q_pa",
    "status",
    "stages",
}


@pytest.fixture(scope="module")
def traj() -> Trajectory:
    return simulate(Scenario.default(), dt_out=0.01)


def test_default_flies_to_impact(default_scenario, traj: Trajectory) -> None:
    assert isinstance(traj, Trajectory)
    assert traj.ok and traj.status == "impact" and traj.message == ""
    assert traj.model == "9dof"
    assert traj.scenario == default_scenario
    assert "notional_laydown" in repr(traj)


def test_summary_keys_types_and_reference_bands(traj: Trajectory) -> None:
    s = traj.summary()
    assert REQUIRED_KEYS <= set(s)
    for k in SUMMARY_KEYS:
        assert type(s[k]) is float, k
    assert s["status"] == "impact"
    # Rough bands of docs/notional-laydown.md.
    assert 120.0 <= s["apex_alt_m"] <= 200.0
    assert 5.0 <= s["apex_time_s"] <= 7.0
    assert 13.0 <= s["impact_time_s"] <= 17.0
    assert 800.0 <= s["impact_downrange_m"] <= 1200.0
    assert abs(s["impact_crossrange_m"]) < 1.0
    assert 18.0 <= s["impact_speed_mps"] <= 24.0
    assert s["impact_path_angle_deg"] > 80.0  # near vertical
    assert s["impact_theta_deg"] < -75.0  # nose down
    assert 15.0 <= s["peak_axial_g"] <= 20.0
    assert s["peak_q_pa"] > 50_000.0
    assert s["impact_time_s"] == pytest.approx(traj.t[-1])
    # Stages.
    assert [st["name"] for st in s["stages"]] == ["lifting", "descent"]
    for st in s["stages"]:
        assert set(st) == {*STAGE_KEYS, "canopies"}
        assert all(type(st[k]) is float for k in STAGE_KEYS[1:])
        # A single canopy: one entry, the stage's peak.
        (canopy,) = st["canopies"]
        assert canopy["peak_riser_force_n"] == st["peak_riser_force_n"]
    lifting, descent = s["stages"]
    assert lifting["line_stretch_time_s"] == pytest.approx(0.7)
    assert descent["line_stretch_time_s"] == pytest.approx(5.1)
    assert lifting["peak_axial_g"] == pytest.approx(s["peak_axial_g"])
    assert lifting["peak_riser_force_n"] > descent["peak_riser_force_n"] > 0.0
    # Work counters: the peak search on the continuous solution is a small part of the RHS
    # evaluations (each accepted DOPRI5 step takes at least six).
    assert 0 < s["n_rhs_peaks"] < 0.05 * s["n_rhs"]
    assert s["n_rhs"] >= 6 * s["n_steps"]
    # Plain JSON.
    back = json.loads(traj.summary_json())
    assert back["impact_speed_mps"] == pytest.approx(s["impact_speed_mps"])
    json.dumps(s)


def test_channel_access(traj: Trajectory) -> None:
    names = [n for n, _ in chutesim._core.channels()]
    assert traj.channels == names
    assert traj["t_s"] is traj.t and traj["t"] is traj.t
    assert traj.units["t_s"] == "s" and traj.units["alt_m"] == "m"
    assert traj.units["q_pa"] == "Pa" and traj.units["axial_g"] == "g"
    n = len(traj.t)
    assert n == len(traj) and n > 100
    for name in names:
        assert traj[name].shape == (n,)
    assert traj["alt_m"][0] == pytest.approx(60.0)
    assert traj["mach"][0] == pytest.approx(0.95)
    assert "alt_m" in traj and "nope" not in traj
    with pytest.raises(KeyError, match="available: t_s, downrange_m"):
        traj["altitude"]
    with pytest.raises(ValueError):
        traj["alt_m"][0] = 1.0  # read-only
    # States.
    assert traj.states.shape == (n, len(traj.state_names)) == (n, 19)
    np.testing.assert_allclose(-traj.state("z_m"), traj["alt_m"], atol=1e-9)
    with pytest.raises(KeyError, match="states are"):
        traj.state("nope")
    # Interpolation.
    t_mid = 3.005
    assert traj.interp("alt_m", t_mid) == pytest.approx(np.interp(t_mid, traj.t, traj["alt_m"]))
    assert math.isnan(traj.interp("alt_m", 100.0))
    assert set(traj.at(1.0)) == set(names)


def test_events(traj: Trajectory) -> None:
    names = [e.name for e in traj.events]
    assert names == [
        "release",
        "stage1_line_stretch",
        "stage1_cut_away",
        "stage2_line_stretch",
        "impact",
    ]
    assert all(isinstance(e, FiredEvent) for e in traj.events)
    ls2 = traj.event("stage2_line_stretch")
    assert ls2.kind == "line_stretch:descent"
    assert ls2.t_s == pytest.approx(5.1)
    assert ls2["speed_mps"] == pytest.approx(traj.summary()["stages"][1]["line_stretch_speed_mps"])
    assert ls2.state.shape == (19,)
    assert traj.event("release:lifting").name == "stage1_cut_away"  # by kind
    imp = traj.event("impact")
    assert imp.t_s == pytest.approx(traj.summary()["impact_time_s"])
    assert imp.values["alt_m"] == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(KeyError, match="events are: release, stage1_line_stretch"):
        traj.event("deploy")
    with pytest.raises(KeyError, match="channels are"):
        ls2["nope"]


def test_dt_out_grid(default_scenario, traj: Trajectory) -> None:
    t = traj.t
    event_times = {e.t_s for e in traj.events}
    off_grid = [x for x in t if abs(x / 0.01 - round(x / 0.01)) > 1e-9]
    assert all(any(abs(x - te) < 1e-12 for te in event_times) for x in off_grid)
    assert np.all(np.diff(t) >= 0.0)
    coarse = simulate(default_scenario, dt_out=0.1)
    assert 150 <= len(coarse.t) <= 160
    assert coarse.summary()["impact_time_s"] == pytest.approx(traj.summary()["impact_time_s"])
    steps = simulate(default_scenario, dt_out=None)
    assert len(steps.t) < len(traj.t)
    assert len(steps.t) >= steps.summary()["n_steps"]
    assert steps.options["dt_out"] is None
    with pytest.raises(ScenarioError) as exc:
        simulate(default_scenario, dt_out=0.0)
    assert exc.value.field == "dt_out"


def test_rk4_agrees_with_dopri5(default_scenario, traj: Trajectory) -> None:
    rk = simulate(default_scenario, method="rk4", h=1e-3)
    assert rk.ok
    a, b = rk.summary(), traj.summary()
    assert a["impact_time_s"] == pytest.approx(b["impact_time_s"], abs=0.02)
    assert a["apex_alt_m"] == pytest.approx(b["apex_alt_m"], abs=0.5)
    assert a["impact_downrange_m"] == pytest.approx(b["impact_downrange_m"], abs=1.0)
    assert "rk4" in rk.report()
    with pytest.raises(ScenarioError, match="method"):
        simulate(default_scenario, method="euler")


def test_model_override(default_scenario) -> None:
    t12 = simulate(default_scenario, model="12dof")
    assert t12.ok and t12.model == "12dof" and t12.scenario.model == "12dof"
    assert len(t12.state_names) == 26
    with pytest.raises(ScenarioError) as exc:
        simulate(default_scenario, model="6dof")
    assert exc.value.field == "model"
    assert "6dof" in str(exc.value)


def test_path_loads_toml(tmp_path, traj: Trajectory) -> None:
    toml = Scenario.write_default(tmp_path)
    for arg in (toml, str(toml)):
        t = simulate(arg)
        assert t.summary()["impact_time_s"] == pytest.approx(traj.summary()["impact_time_s"])
    with pytest.raises(ScenarioError, match="cannot read"):
        simulate(tmp_path / "missing.toml")
    with pytest.raises(TypeError):
        simulate(42)  # type: ignore[arg-type]


def test_non_impact_status_returns(default_scenario) -> None:
    s = default_scenario.with_value("end.t_max_s", 1.0)
    t = simulate(s)
    assert not t.ok
    assert t.status == "time_limit"
    assert "t_max_s" in t.message
    assert t.t[-1] == pytest.approx(1.0)
    summ = t.summary()
    assert summ["status"] == "time_limit"
    assert math.isnan(summ["impact_time_s"])
    assert math.isnan(summ["stages"][1]["line_stretch_time_s"])
    doc = json.loads(t.summary_json())
    assert doc["impact_time_s"] is None and doc["stages"][1]["peak_axial_g"] is None
    text = str(t)
    assert "time_limit" in text and "impact time [s]" in text


def test_text_output(traj: Trajectory, capsys) -> None:
    traj.all_info()
    out = capsys.readouterr().out
    for piece in (
        "Events",
        "stage2_line_stretch",
        "t [s]",
        "apex altitude [m]",
        "peak axial",
        "Stages",
    ):
        assert piece in out
    assert "-0.0 " not in out
    traj.info()
    assert "impact speed [m/s]" in capsys.readouterr().out


def test_to_csv(tmp_path, traj: Trajectory) -> None:
    path = traj.to_csv(tmp_path / "run.csv")
    header = path.read_text().splitlines()[0].split(",")
    # The names carry their units: no "t_s [s]" repeating them.
    assert header == ["t_s", *traj.channels]
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (len(traj.t), 1 + len(traj.channels))
    np.testing.assert_allclose(data[:, header.index("alt_m")], traj["alt_m"], rtol=1e-10)
    sub = traj.to_csv(tmp_path / "sub.csv", channels=["alt_m", "speed_mps"])
    assert sub.read_text().splitlines()[0] == "t_s,alt_m,speed_mps"
    # Read back as measured data, every channel matches itself, in its unit.
    from chutesim.flight.compare import load_measured

    m = load_measured(path)
    assert m.mapping == {c: c for c in traj.channels}
    np.testing.assert_allclose(m.as_channels()["riser_force_n"], traj["riser_force_n"])
    with pytest.raises(KeyError):
        traj.to_csv(tmp_path / "bad.csv", channels=["nope"])


def test_to_pandas(traj: Trajectory) -> None:
    pytest.importorskip("pandas")
    df = traj.to_pandas()
    assert list(df.columns) == ["t_s", *traj.channels]
    assert len(df) == len(traj.t)
    assert df.attrs["units"]["alt_m"] == "m"
    np.testing.assert_array_equal(df["alt_m"].to_numpy(), traj["alt_m"])


def test_to_pandas_missing(traj: Trajectory, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        traj.to_pandas()


def test_to_dict(traj: Trajectory) -> None:
    d = traj.to_dict()
    assert d["status"] == "impact" and d["channels"]["alt_m"].shape == traj.t.shape
    d["channels"]["alt_m"][0] = -1.0  # a copy
    assert traj["alt_m"][0] == pytest.approx(60.0)
    text = json.dumps(traj.to_dict(lists=True), allow_nan=False)
    assert '"stage2_line_stretch"' in text


def test_release_from_a_full_body_state_matches_the_derived_release(default_scenario) -> None:
    """A release given as a full forebody state (velocity, quaternion, rates) flies the same
    trajectory as the Mach/attitude release it came from."""
    s = default_scenario
    base = chutesim.simulate(s, dt_out=None)
    body = [float(x) for x in base.states[0][3:13]]
    s2 = s.with_values({"release.mach": None, "release.body_state": body})
    other = chutesim.simulate(s2, dt_out=None)
    assert other.summary()["impact_downrange_m"] == base.summary()["impact_downrange_m"]
    with pytest.raises(chutesim.ScenarioError, match="body_state"):
        s.with_values({"release.body_state": body})  # mach still set


def test_default_tolerance_scales_atol_by_each_component_size(default_scenario) -> None:
    """atol=None means rtol x each component's characteristic size: fewer steps than the
    uniform atol=rtol, the same answer to well under a millimetre, and the scales follow the
    state layout (metres, m/s, unit quantities, rad/s)."""
    from chutesim import _core

    for model in ("9dof", "12dof"):
        names = _core.state_layout(model)
        scale = dict(zip(names, _core.state_scale(model), strict=True))
        assert len(scale) == len(names)
        assert scale["x_m"] == 1000.0 and scale["u_mps"] == 100.0
        assert scale["qw"] == 1.0 and scale["p_rps"] == 10.0
    sc = default_scenario
    scaled = simulate(sc, rtol=1e-6, dt_out=None)
    uniform = simulate(sc, rtol=1e-6, atol=1e-6, dt_out=None)
    tight = simulate(sc, rtol=1e-10, atol=1e-10, dt_out=None)
    assert scaled.summary()["n_rhs"] < 0.8 * uniform.summary()["n_rhs"]
    for key in ("impact_downrange_m", "impact_crossrange_m"):
        assert abs(scaled.summary()[key] - tight.summary()[key]) < 5e-3
    assert abs(scaled.summary()["impact_speed_mps"] - tight.summary()["impact_speed_mps"]) < 1e-4
    names = _core.state_layout("3dof")
    assert dict(zip(names, _core.state_scale("3dof"), strict=True)) == {
        "x_m": 1000.0,
        "y_m": 1000.0,
        "z_m": 1000.0,
        "vx_mps": 100.0,
        "vy_mps": 100.0,
        "vz_mps": 100.0,
    }
    with pytest.raises(ValueError, match="model"):
        _core.state_scale("6dof")


def _wind(east: float, north: float = 0.0) -> dict[str, list[float]]:
    return {"alt_m": [0.0, 1000.0], "north_mps": [north, north], "east_mps": [east, east]}


def test_wind_perturbation_adds_a_uniform_wind(default_scenario, traj: Trajectory) -> None:
    base = default_scenario
    assert base.environment.wind_perturbation.speed_mps == 0.0  # the default adds nothing
    east = simulate(base.with_value("environment.wind", _wind(10.0))).summary()
    assert east["impact_crossrange_m"] > 100.0  # a 10 m/s east wind drifts it well east
    # On calm air the perturbation is the whole wind: 10 m/s toward east (90 deg).
    calm = base.with_values(
        {
            "environment.wind_perturbation.speed_mps": 10.0,
            "environment.wind_perturbation.toward_deg": 90.0,
        }
    )
    got = simulate(calm).summary()
    for key in ("impact_downrange_m", "impact_crossrange_m", "impact_speed_mps"):
        assert got[key] == pytest.approx(east[key], rel=1e-9, abs=1e-6), key
    # On a profile it is added: 10 m/s toward west cancels the 10 m/s east profile.
    cancel = calm.with_values(
        {"environment.wind": _wind(10.0), "environment.wind_perturbation.toward_deg": 270.0}
    )
    back = simulate(cancel).summary()
    ref = traj.summary()
    for key in ("impact_downrange_m", "impact_speed_mps"):
        assert back[key] == pytest.approx(ref[key], rel=1e-9), key
    assert abs(back["impact_crossrange_m"]) < 1e-6
    # A zero perturbation of any direction changes nothing, bit for bit.
    zero = simulate(base.with_value("environment.wind_perturbation.toward_deg", 123.0)).summary()
    # (as JSON text: the summary holds NaN, e.g. a margin of safety without a rated strength)
    assert json.dumps(zero) == json.dumps(ref)


def test_bad_wind_perturbation_names_the_field(default_scenario) -> None:
    with pytest.raises(ScenarioError) as info:
        default_scenario.with_value("environment.wind_perturbation.speed_mps", -1.0)
    assert info.value.field == "environment.wind_perturbation.speed_mps"
    with pytest.raises(ScenarioError) as info:
        default_scenario.with_value("environment.wind_perturbation.toward_deg", math.inf)
    assert info.value.field == "environment.wind_perturbation.toward_deg"

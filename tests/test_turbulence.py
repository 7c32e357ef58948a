"""Turbulence: the gust field the core adds to the wind, against MIL-HDBK-1797's intensities
and spectra (implemented independently of the core in ``validation/turbulence.py``), over many
realisations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from validation.turbulence import (
    VERTICAL,
    gust_profiles,
    lateral_unit_spectrum,
    longitudinal_unit_spectrum,
    mil_sigma_and_scale,
    mil_sigma_w_and_scale,
)

from chutesim import _core, simulate
from chutesim.errors import ScenarioError


def band_fraction(kind: str) -> float:
    """The share of the unit spectrum the field carries (kappa in [1e-3, 1e2])."""
    k = np.logspace(-3, 2, 200_001)
    s = lateral_unit_spectrum(k, kind)
    return float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(k)))


def gusts(kind: str, severity: str, alts: list[float], n: int, release_m: float) -> np.ndarray:
    """The horizontal gusts, shape (n, 2, len(alts))."""
    return gust_profiles(kind, severity, alts, n, release_m=release_m, seed=77)


@pytest.mark.parametrize("kind", ["dryden", "von_karman"])
def test_gust_variance_is_the_models(kind: str):
    # 400 realisations (800 samples per altitude counting both components): the variance is
    # estimated to 5 % (1 sigma), checked to 15 %, at low, transition and high altitude.
    alts = [5.0, 60.0, 200.0, 450.0, 1500.0]
    g = gusts(kind, "moderate", alts, 400, release_m=1500.0)
    var = np.mean(g**2, axis=(0, 1))
    frac = band_fraction(kind)
    for j, h in enumerate(alts):
        sigma, _ = mil_sigma_and_scale(h, "moderate", kind)
        assert var[j] == pytest.approx(frac * sigma**2, rel=0.15), h
    # Zero mean, north and east uncorrelated.
    assert abs(np.mean(g[:, 0, 1] * g[:, 1, 1])) < 0.15 * var[1]


def test_gust_correlation_follows_the_scale_length():
    # Along the altitude, the Dryden lateral correlation at separation d is
    # rho(d) = exp(-d/L) (1 - d/(2 L)): 0 at d = 2 L, negative beyond. At 1500 m (L = 533 m).
    h0 = 1500.0
    _, L = mil_sigma_and_scale(h0, "light", "dryden")
    seps = [0.25 * L, 0.5 * L, 2.0 * L]
    g = gusts("dryden", "light", [h0, *(h0 + d for d in seps)], 500, release_m=3500.0)
    sig = [mil_sigma_and_scale(h, "light", "dryden")[0] for h in [h0, *(h0 + d for d in seps)]]
    x = g / np.array(sig)  # unit variance
    v0 = np.mean(x[:, :, 0] ** 2)
    for j, d in enumerate(seps, start=1):
        rho = np.mean(x[:, :, 0] * x[:, :, j]) / v0
        want = math.exp(-d / L) * (1 - d / (2 * L))
        assert rho == pytest.approx(want, abs=0.08), d


def test_turbulence_adds_to_the_wind_and_is_reproducible(default_scenario):
    wind = {"alt_m": [0.0, 100.0], "north_mps": [3.0, 5.0], "east_mps": [-1.0, 1.0]}
    sc = default_scenario.with_values(
        {"environment.wind": wind, "environment.turbulence": {"kind": "von_karman", "seed": 3}}
    )
    calm = default_scenario.with_values(
        {"environment.turbulence": {"kind": "von_karman", "seed": 3}}
    )
    alts = [0.0, 17.0, 50.0, 99.0]
    a = _core.environment_profile(sc.to_json(), alts)
    b = _core.environment_profile(calm.to_json(), alts)
    for j, h in enumerate(alts):
        assert a["wind_north_mps"][j] == pytest.approx(3.0 + 0.02 * h + b["wind_north_mps"][j])
        assert a["wind_east_mps"][j] == pytest.approx(-1.0 + 0.02 * h + b["wind_east_mps"][j])
    assert _core.environment_profile(sc.to_json(), alts) == a
    t1, t2 = simulate(sc), simulate(sc)
    assert t1.summary()["impact_crossrange_m"] == t2.summary()["impact_crossrange_m"]


def test_bad_turbulence_names_the_field(default_scenario):
    with pytest.raises(ScenarioError) as info:
        default_scenario.with_value("environment.turbulence", {"kind": "gusty"})
    assert info.value.field == "environment.turbulence.kind"
    with pytest.raises(ScenarioError) as info:
        default_scenario.with_value(
            "environment.turbulence", {"kind": "dryden", "wind_speed_20ft_mps": -1.0}
        )
    assert info.value.field == "environment.turbulence.wind_speed_20ft_mps"


# -- the vertical component ----------------------------------------------------------------


def vertical_band_fraction(kind: str) -> float:
    """The share of the longitudinal unit spectrum in kappa [1e-3, 1e2]."""
    if kind == "dryden":
        return 2.0 / math.pi * (math.atan(100.0) - math.atan(1e-3))
    k = np.logspace(-3, 2, 200_001)
    s = longitudinal_unit_spectrum(k, kind)
    return float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(k)))


def vertical_gusts(kind: str, severity: str, alts: list[float], n: int, release_m: float):
    """The vertical gusts, shape (n, len(alts))."""
    return gust_profiles(kind, severity, alts, n, release_m=release_m, seed=91, channels=VERTICAL)[
        :, 0
    ]


@pytest.mark.parametrize("kind", ["dryden", "von_karman"])
def test_vertical_gust_variance_is_sigma_w(kind: str):
    # n realisations of a Gaussian-like field: the variance estimate's relative standard
    # error is sqrt(2/n); checked to 3.5 of them, at low, transition and high altitude.
    n = 600
    alts = [3.0, 60.0, 200.0, 450.0, 1500.0]
    g = vertical_gusts(kind, "moderate", alts, n, release_m=1500.0)
    var = np.mean(g**2, axis=0)
    frac = vertical_band_fraction(kind)
    tol = 3.5 * math.sqrt(2.0 / n)
    for j, h in enumerate(alts):
        sigma, _ = mil_sigma_w_and_scale(h, "moderate", kind)
        assert var[j] == pytest.approx(frac * sigma**2, rel=tol), h
    assert abs(np.mean(g[:, 1])) < 3.5 * math.sqrt(var[1] / n)


def test_vertical_gust_correlation_is_the_longitudinal_form():
    # Along the altitude the vertical gust is longitudinal: Dryden rho(d) = exp(-d/L_w), not
    # the transverse exp(-d/L)(1 - d/(2L)) of the horizontal components (0 at 2L, against
    # exp(-2) = 0.135 here). At 1500 m (L_w = 533 m); the estimate's standard error is about
    # (1 - rho^2)/sqrt(n), checked to 3.5 of them plus the band's missing 0.7 %.
    h0 = 1500.0
    _, L = mil_sigma_w_and_scale(h0, "light", "dryden")
    seps = [0.25 * L, 0.5 * L, 1.0 * L, 2.0 * L]
    hs = [h0, *(h0 + d for d in seps)]
    n = 800
    g = vertical_gusts("dryden", "light", hs, n, release_m=3500.0)
    x = g / np.array([mil_sigma_w_and_scale(h, "light", "dryden")[0] for h in hs])
    v0 = np.mean(x[:, 0] ** 2)
    for j, d in enumerate(seps, start=1):
        rho = np.mean(x[:, 0] * x[:, j]) / v0
        want = math.exp(-d / L)
        assert rho == pytest.approx(want, abs=3.5 * (1 - want**2) / math.sqrt(n) + 0.01), d
    transverse_2l = 0.0
    rho_2l = np.mean(x[:, 0] * x[:, 4]) / v0
    assert abs(rho_2l - transverse_2l) > 0.05


def test_vertical_stream_leaves_the_horizontal_gusts_as_they_were(default_scenario):
    alts = [0.0, 7.5, 33.0, 59.0]
    turb = {"kind": "von_karman", "severity": "moderate", "seed": 3, "realization": 2}
    with_w = default_scenario.with_value("environment.turbulence", turb)
    without = default_scenario.with_value("environment.turbulence", {**turb, "vertical": False})
    a = _core.environment_profile(with_w.to_json(), alts)
    b = _core.environment_profile(without.to_json(), alts)
    # The horizontal-only field of before the vertical component (main at 46f61c8), bit for
    # bit without it and to rounding with it (the sum is tabulated on the union of grids).
    north = [-1.8618252939080715, 0.05468023775207925, -2.7615434378566643, -1.1029490532746338]
    east = [-0.6955227007768612, 0.04623747440150292, 3.0538914755346207, 0.18281878210157426]
    assert b["wind_north_mps"] == north and b["wind_east_mps"] == east
    assert b["wind_down_mps"] == [0.0] * 4
    assert a["wind_north_mps"] == pytest.approx(north, abs=1e-14)
    assert a["wind_east_mps"] == pytest.approx(east, abs=1e-14)
    assert all(abs(w) > 1e-3 for w in a["wind_down_mps"])
    assert _core.environment_profile(with_w.to_json(), alts) == a
    # Its own stream: another realisation changes it, as it changes the horizontal ones.
    other = default_scenario.with_value("environment.turbulence", {**turb, "realization": 3})
    c = _core.environment_profile(other.to_json(), alts)
    assert c["wind_down_mps"] != a["wind_down_mps"]


@pytest.mark.parametrize("model", ["9dof", "12dof"])
def test_both_models_fly_the_vertical_gust(default_scenario, model: str):
    base = default_scenario.with_value("model", model)
    shifts = []
    for seed in (0, 1):
        turb = {"kind": "von_karman", "severity": "moderate", "seed": seed}
        sc = base.with_value("environment.turbulence", turb)
        t = simulate(sc, dt_out=0.05)
        flat = simulate(base.with_value("environment.turbulence", {**turb, "vertical": False}))
        assert t.status == "impact" and t.summary()["energy_rise"] < 1e-6
        # The forebody's airspeed is its speed relative to the 3-D wind at its altitude.
        p = _core.environment_profile(sc.to_json(), list(t["alt_m"]))
        v = np.stack([t["vn_mps"], t["ve_mps"], t["vd_mps"]], axis=1)
        w = np.stack([p["wind_north_mps"], p["wind_east_mps"], p["wind_down_mps"]], axis=1)
        assert np.allclose(np.linalg.norm(v - w, axis=1), t["airspeed_mps"], atol=1e-9)
        shifts.append(t.summary()["impact_time_s"] - flat.summary()["impact_time_s"])
    # Measured: -1.108 / -0.244 s (9-DOF) and -1.107 / -0.244 s (12-DOF): the two models
    # agree to 0.5 %.
    assert shifts == pytest.approx([-1.108, -0.244], rel=0.02)


# -- the energy audit in turbulence ----------------------------------------------------------

# Nominal flights whose audit flagged a false energy_gain (rise 0.1-0.7 %) when it sampled the
# air's work at the step ends (seed 1, von Karman, severe; found on main at 46f61c8).
FALSE_ALARMS = [("9dof", 9), ("9dof", 24), ("9dof", 37), ("12dof", 23), ("12dof", 37)]


@pytest.mark.parametrize(("model", "realization"), FALSE_ALARMS)
@pytest.mark.parametrize("vertical", [False, True])
def test_audit_is_quiet_in_severe_turbulence(
    default_scenario, model: str, realization: int, vertical: bool
):
    turb = {"kind": "von_karman", "severity": "severe", "seed": 1}
    sc = default_scenario.with_values(
        {
            "model": model,
            "environment.turbulence": {**turb, "realization": realization, "vertical": vertical},
        }
    )
    t = simulate(sc)
    assert t.status == "impact", t.message
    assert t.summary()["energy_rise"] < 1e-5


@pytest.mark.parametrize("model", ["9dof", "12dof"])
def test_audit_still_catches_a_thrusting_table_in_turbulence(default_scenario, model: str):
    base = default_scenario
    ca = -np.asarray(base.forebody.aero.ca)
    turb = {"kind": "dryden", "severity": "severe", "seed": 1, "realization": 9}
    t = simulate(
        base.with_values({"model": model, "forebody.aero.ca": ca, "environment.turbulence": turb})
    )
    assert t.status == "energy_gain"
    assert "rose by" in t.message


@pytest.mark.parametrize("model", ["9dof", "12dof"])
def test_audit_is_quiet_in_turbulence_on_the_rotating_earth(default_scenario, model: str):
    # There the reference air also turns with the local axes and gravity is not quite normal
    # to the ellipsoid: the vertical gust's -m g_eff . W counts with its sign.
    sc = default_scenario.with_values(
        {
            "model": model,
            "environment.earth": {"kind": "wgs84"},
            "release.lat_deg": 45.0,
            "environment.turbulence": {"kind": "von_karman", "severity": "severe", "seed": 1},
        }
    )
    t = simulate(sc)
    assert t.status == "impact", t.message
    assert t.summary()["energy_rise"] < 1e-5


def test_the_gusts_a_flight_flew_are_its_wind_channels(default_scenario):
    """wind_n/e/d_mps are the air at the forebody as it flew: the environment's profile (wind
    plus turbulence, from _core.environment_profile, a separate path) at the flight's altitudes,
    and the ground velocity less them has the recorded airspeed."""
    wind = {"alt_m": [0.0, 100.0], "north_mps": [3.0, 5.0], "east_mps": [-1.0, 1.0]}
    sc = default_scenario.with_values(
        {"environment.wind": wind, "environment.turbulence": {"kind": "dryden", "seed": 5}}
    )
    traj = simulate(sc, dt_out=0.05)
    alt = np.asarray(traj["alt_m"])
    prof = _core.environment_profile(sc.to_json(), alt.tolist())
    wind_ned = np.column_stack([traj["wind_n_mps"], traj["wind_e_mps"], traj["wind_d_mps"]])
    np.testing.assert_allclose(wind_ned[:, 0], prof["wind_north_mps"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(wind_ned[:, 1], prof["wind_east_mps"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(wind_ned[:, 2], prof["wind_down_mps"], rtol=0, atol=1e-9)
    v = np.column_stack([traj["vn_mps"], traj["ve_mps"], traj["vd_mps"]])
    airspeed = np.linalg.norm(v - wind_ned, axis=1)
    np.testing.assert_allclose(airspeed, traj["airspeed_mps"], rtol=1e-9)
    assert np.std(wind_ned[:, 2]) > 0.01  # the vertical gust is there too
    calm = simulate(default_scenario, dt_out=0.05)
    assert not np.any(np.column_stack([calm[f"wind_{c}_mps"] for c in "ned"]))

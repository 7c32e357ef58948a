"""The release site and the Earth models through the Python API: ``release.lat_deg`` /
``release.lon_deg``, ``environment.earth``, the ``lat_deg`` / ``lon_deg`` channels and the
``impact_lat_deg`` / ``impact_lon_deg`` summary fields (docs/environment.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from chutesim import Earth, Gravity, Scenario, ScenarioError, simulate
from chutesim.flight.trajectory import SUMMARY_KEYS, channel_units
from chutesim.mc import MonteCarlo
from chutesim.mc.dispersions import Dispersions

A_M = 6_378_137.0
E2 = (1.0 / 298.257223563) * (2.0 - 1.0 / 298.257223563)


def meridian_radius_m(lat_deg: float) -> float:
    """WGS-84 meridian radius of curvature M = a (1 - e^2) / (1 - e^2 sin^2 lat)^1.5, m."""
    return A_M * (1.0 - E2) / (1.0 - E2 * math.sin(math.radians(lat_deg)) ** 2) ** 1.5


M_EQUATOR_M = meridian_radius_m(0.0)


def test_outputs_are_declared_by_the_core() -> None:
    units = channel_units()
    assert units["lat_deg"] == "deg" and units["lon_deg"] == "deg"
    assert "impact_lat_deg" in SUMMARY_KEYS and "impact_lon_deg" in SUMMARY_KEYS


def test_flat_default_is_unchanged_and_placed_at_0_0(default_scenario) -> None:
    traj = simulate(default_scenario)
    s = traj.summary()
    # The flat-Earth default, bit for bit.
    assert s["impact_speed_mps"] == 20.770091368013905
    # Latitude and longitude from the tangent plane: a distance north is that far along the
    # meridian.
    assert s["impact_lat_deg"] == pytest.approx(
        math.degrees(s["impact_downrange_m"] / M_EQUATOR_M), rel=1e-12
    )
    np.testing.assert_allclose(
        traj["lat_deg"], np.degrees(traj["downrange_m"] / M_EQUATOR_M), rtol=1e-12, atol=0.0
    )
    assert traj["lon_deg"][-1] == pytest.approx(s["impact_lon_deg"])


def test_a_site_moves_latitude_and_longitude_only(default_scenario) -> None:
    base = simulate(default_scenario)
    placed = simulate(
        default_scenario.with_values({"release.lat_deg": -33.9, "release.lon_deg": 151.2})
    )
    for name in base.channels:
        if name not in ("lat_deg", "lon_deg"):
            np.testing.assert_array_equal(base[name], placed[name], err_msg=name)
    s = placed.summary()
    assert -33.9 < s["impact_lat_deg"] < -33.8
    assert s["impact_lon_deg"] == pytest.approx(151.2, abs=1e-4)


def test_wgs84_earth_flies_and_deflects(default_scenario) -> None:
    sc = default_scenario.with_values({"release.lat_deg": 60.0, "release.lon_deg": 25.0})
    flat = simulate(sc).summary()
    rot = simulate(sc.with_value("environment.earth", Earth("wgs84")))
    assert rot.ok, rot.message
    s = rot.summary()
    # The Earth's rotation deflects the northward fall east (right, in the north).
    assert s["impact_crossrange_m"] - flat["impact_crossrange_m"] > 0.3
    assert abs(s["impact_downrange_m"] - flat["impact_downrange_m"]) < 5.0
    # Geodetic impact point consistent with the tangent-plane one.
    assert s["impact_lat_deg"] == pytest.approx(
        60.0 + math.degrees(s["impact_downrange_m"] / meridian_radius_m(60.0)), abs=1e-6
    )
    assert rot["alt_m"][0] == pytest.approx(sc.release.alt_m)


def test_earth_fields_and_their_errors(default_scenario) -> None:
    e = Earth("spherical")
    assert e.radius_m == pytest.approx(6_371_007.1809) and e.rotation_rps == 7.292115e-5
    with pytest.raises(ScenarioError) as err:
        Earth("flat", radius_m=1.0)
    assert "radius_m" in str(err.value)
    with pytest.raises(ScenarioError) as err:
        Earth("round")
    assert "kind" in str(err.value)
    # The core's rules, applied once when the scenario is built.
    with pytest.raises(ScenarioError) as err:
        default_scenario.with_value("release.lat_deg", 91.0)
    assert err.value.field == "release.lat_deg"
    with pytest.raises(ScenarioError) as err:
        default_scenario.with_values(
            {"environment.earth": Earth("wgs84"), "environment.gravity": Gravity.inverse_square()}
        )
    assert err.value.field == "environment.gravity"


def test_earth_round_trips_through_toml(default_scenario, tmp_path) -> None:
    sc = default_scenario.with_values(
        {"environment.earth": Earth("spherical", rotation_rps=0.0), "release.lat_deg": 12.5}
    )
    back = Scenario.from_toml(sc.to_toml(tmp_path / "sc" / "scenario.toml"))
    assert back == sc
    assert back.environment.earth.kind == "spherical" and back.release.lat_deg == 12.5


def test_monte_carlo_has_the_impact_coordinates(default_scenario) -> None:
    disp = Dispersions.default()
    res = MonteCarlo(default_scenario, disp, seed=3).run(4)
    for name in ("impact_lat_deg", "impact_lon_deg"):
        col = res[name]
        assert col.shape == (4,) and np.all(np.isfinite(col[res.ok]))
    ok = res.ok
    np.testing.assert_allclose(
        np.radians(res["impact_lat_deg"][ok]) * M_EQUATOR_M, res["impact_downrange_m"][ok]
    )

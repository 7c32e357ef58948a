"""Map exports: GeoJSON and KML of a run and of a Monte Carlo study, read back with
independent readers (the ``geojson`` package's validation, xml.etree with the KML 2.2
namespace), and the local-plane to latitude/longitude conversion."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import geojson
import numpy as np
import pytest

from chutesim import Scenario, simulate
from chutesim.cli.app import main
from chutesim.geo.coords import WGS84_A_M, WGS84_F, local_to_geodetic, radii_of_curvature_m
from chutesim.geo.export import KML_NAMESPACE, footprint_features, trajectory_features
from chutesim.mc.statistics import footprint_summary

NS = {"k": KML_NAMESPACE}
E2 = WGS84_F * (2 - WGS84_F)


def meridian_arc_m(lat0: float, lat1: float) -> float:
    """Length along the WGS-84 meridian between two latitudes (numerical quadrature of M)."""
    phi = np.radians(np.linspace(lat0, lat1, 2001))
    m = WGS84_A_M * (1 - E2) / (1 - E2 * np.sin(phi) ** 2) ** 1.5
    return float(np.sum(0.5 * (m[1:] + m[:-1]) * np.diff(phi)))


@pytest.mark.parametrize("lat0", [0.0, 35.0, -60.0, 80.0])
def test_local_plane_is_exact_to_first_order(lat0: float):
    lat, lon = local_to_geodetic(1014.0, 0.0, lat0, 10.0)
    assert meridian_arc_m(lat0, float(lat)) == pytest.approx(1014.0, abs=1e-3)
    assert float(lon) == 10.0
    # East: along the parallel, radius N cos(lat0).
    lat, lon = local_to_geodetic(0.0, 1014.0, lat0, 10.0)
    n = radii_of_curvature_m(lat0)[1]
    arc = math.radians(float(lon) - 10.0) * n * math.cos(math.radians(lat0))
    assert arc == pytest.approx(1014.0, rel=1e-12) and float(lat) == lat0
    # Longitudes wrap.
    assert -180.0 <= float(local_to_geodetic(0.0, 5e4, 0.0, 179.9)[1]) < -179.0


def _geojson_ok(path: Path) -> dict:
    text = path.read_text(encoding="utf-8")
    obj = geojson.loads(text)
    assert obj.is_valid, obj.errors()
    for f in obj["features"]:
        assert f.is_valid, f.errors()
    return json.loads(text)


def _kml_placemarks(path: Path) -> list[ET.Element]:
    root = ET.parse(path).getroot()
    assert root.tag == f"{{{KML_NAMESPACE}}}kml"
    return root.findall(".//k:Placemark", NS)


def _coords(pm: ET.Element) -> np.ndarray:
    text = pm.find(".//k:coordinates", NS).text  # type: ignore[union-attr]
    return np.array([[float(c) for c in p.split(",")] for p in text.split()])


def test_run_exports_the_trajectory_and_events(
    default_scenario, tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    gj, kml = tmp_path / "run.geojson", tmp_path / "run.kml"
    assert main(["run", "--geojson", str(gj), "--kml", str(kml)]) == 0
    fc = _geojson_ok(gj)
    traj = simulate(default_scenario, dt_out=0.01)  # the CLI's --dt-out default
    line = fc["features"][0]
    assert line["geometry"]["type"] == "LineString" and line["properties"]["kind"] == "trajectory"
    coords = np.array(line["geometry"]["coordinates"])
    assert coords.shape[1] == 3  # a 3-D line: lon, lat, height
    np.testing.assert_allclose(coords[:, 2], traj["alt_m"])
    lat, lon = local_to_geodetic(traj["downrange_m"], traj["crossrange_m"], 0.0, 0.0)
    np.testing.assert_allclose(coords[:, 0], lon)
    np.testing.assert_allclose(coords[:, 1], lat)
    events = [f for f in fc["features"] if f["properties"]["kind"] == "event"]
    assert [e["properties"]["name"] for e in events] == [e.name for e in traj.events]
    assert all(e["geometry"]["type"] == "Point" for e in events)
    pms = _kml_placemarks(kml)
    assert len(pms) == len(fc["features"])
    np.testing.assert_allclose(_coords(pms[0]), coords)
    assert pms[0].find(".//k:altitudeMode", NS).text == "absolute"  # type: ignore[union-attr]


def test_run_export_uses_the_release_point_and_ground_height(default_scenario, tmp_path: Path):
    sc = default_scenario.with_value("environment.ground_alt_msl_m", 1200.0)
    traj = simulate(sc)
    feats = trajectory_features(traj, sc)
    h = np.array(feats[0]["geometry"]["coordinates"])[:, 2]
    np.testing.assert_allclose(h, traj["alt_m"] + 1200.0)


def test_mc_exports_the_footprint(tmp_path: Path):
    gj, kml = tmp_path / "mc.geojson", tmp_path / "mc.kml"
    rc = main(
        ["mc", "-n", "40", "--seed", "2", "--no-progress", "--geojson", str(gj), "--kml", str(kml)]
    )
    assert rc == 0
    fc = _geojson_ok(gj)
    kinds = [f["properties"]["kind"] for f in fc["features"]]
    n_imp = kinds.count("impact")
    assert n_imp >= 38
    assert kinds.count("mean_impact") == 1 and kinds.count("ground_track") == 1
    ellipses = [f for f in fc["features"] if f["properties"]["kind"] == "ellipse"]
    ceps = [f for f in fc["features"] if f["properties"]["kind"] == "cep"]
    assert [e["properties"]["n_sigma"] for e in ellipses] == [1.0, 2.0, 3.0]
    assert [c["properties"]["name"] for c in ceps] == ["CEP50", "CEP90"]
    # The polygons are closed rings, counter-clockwise, around the mean impact.
    mean = next(f for f in fc["features"] if f["properties"]["kind"] == "mean_impact")
    mlon, mlat = mean["geometry"]["coordinates"]
    for poly in ellipses + ceps:
        ring = np.array(poly["geometry"]["coordinates"][0])
        assert (ring[0] == ring[-1]).all()
        x, y = ring[:, 0], ring[:, 1]
        assert np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) > 0  # CCW
        assert x.min() < mlon < x.max() and y.min() < mlat < y.max()
    # The CEP circles: radius about the mean, in metres, matching the statistics.
    pts = np.array(
        [
            f["geometry"]["coordinates"]
            for f in fc["features"]
            if f["properties"]["kind"] == "impact"
        ]
    )
    m_lat, n_lon = radii_of_curvature_m(0.0)
    north = np.radians(pts[:, 1]) * m_lat
    east = np.radians(pts[:, 0]) * n_lon
    fp = footprint_summary(north, east)
    assert ceps[0]["properties"]["radius_m"] == pytest.approx(fp["cep50_m"], rel=1e-9)
    # The mean impact: the mean of the impacts' latitudes and longitudes.
    assert (mlon, mlat) == pytest.approx((pts[:, 0].mean(), pts[:, 1].mean()), abs=1e-12)
    # The circle: radius CEP90 about the mean impact, in its own local plane.
    m_mean, n_mean = radii_of_curvature_m(mlat)
    ring = np.array(ceps[1]["geometry"]["coordinates"][0])
    r = np.hypot(
        np.radians(ring[:, 1] - mlat) * m_mean,
        np.radians(ring[:, 0] - mlon) * n_mean * math.cos(math.radians(mlat)),
    )
    np.testing.assert_allclose(r, fp["cep90_m"], rtol=1e-9)
    # KML: the same features, polygons as LinearRings.
    pms = _kml_placemarks(kml)
    assert len(pms) == len(fc["features"])
    polys = [pm for pm in pms if pm.find("k:Polygon", NS) is not None]
    assert len(polys) == 5
    for pm in polys:
        assert pm.find("k:Polygon/k:outerBoundaryIs/k:LinearRing/k:coordinates", NS) is not None


def test_footprint_features_skip_non_finite_and_keep_indices(default_scenario):
    sc = default_scenario
    x = np.array([100.0, np.nan, 120.0, 90.0])
    y = np.array([1.0, 2.0, np.nan, -3.0])
    feats = footprint_features(x, y, sc, index=[10, 11, 12, 13])
    imp = [f for f in feats if f["properties"]["kind"] == "impact"]
    assert [f["properties"]["index"] for f in imp] == [10, 13]
    assert sum(f["properties"]["kind"] == "ellipse" for f in feats) == 3


def test_bad_map_paths_fail_before_flying(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    missing = tmp_path / "no" / "x.geojson"
    assert main(["run", "--geojson", str(missing)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["mc", "-n", "3", "--no-progress", "--kml", str(missing)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "does not exist" in err[0]


def _wgs84_scenario() -> Scenario:
    from chutesim.scenario.model import Earth

    sc = Scenario.default().with_values({"release.lat_deg": 60.0, "release.lon_deg": 25.0})
    return sc.with_value("environment.earth", Earth("wgs84"))


def test_wgs84_track_is_the_cores_latitude_and_longitude(tmp_path: Path):
    """On the rotating WGS-84 Earth the exported track is the core's ``lat_deg`` /
    ``lon_deg``, exactly, not the local plane's approximation of it (which is off by
    centimetres here), in both files."""
    from chutesim.geo.export import export_trajectory

    sc = _wgs84_scenario()
    traj = simulate(sc)
    assert traj.ok, traj.message
    gj, kml = export_trajectory(traj, sc, geojson=tmp_path / "t.geojson", kml=tmp_path / "t.kml")
    fc = _geojson_ok(gj)
    coords = np.array(fc["features"][0]["geometry"]["coordinates"])
    np.testing.assert_array_equal(coords[:, 0], traj["lon_deg"])
    np.testing.assert_array_equal(coords[:, 1], traj["lat_deg"])
    plane_lat, _ = local_to_geodetic(traj["downrange_m"], traj["crossrange_m"], 60.0, 25.0)
    assert np.max(np.abs(plane_lat - traj["lat_deg"])) > 1e-8  # the plane would differ
    events = [f for f in fc["features"] if f["properties"]["kind"] == "event"]
    for f, ev in zip(events, traj.events):
        assert f["geometry"]["coordinates"][:2] == [ev.values["lon_deg"], ev.values["lat_deg"]]
    np.testing.assert_array_equal(_coords(_kml_placemarks(kml)[0]), coords)


def test_wgs84_footprint_places_impacts_at_the_cores_coordinates(tmp_path: Path):
    from chutesim.geo.export import export_footprint
    from chutesim.mc import MonteCarlo

    sc = _wgs84_scenario()
    mc = MonteCarlo(sc, seed=5)
    res = mc.run(12, threads=1)
    nominal = simulate(mc.scenario)
    gj, kml = export_footprint(
        res, mc.scenario, nominal, geojson=tmp_path / "f.geojson", kml=tmp_path / "f.kml"
    )
    fc = _geojson_ok(gj)
    imp = [f for f in fc["features"] if f["properties"]["kind"] == "impact"]
    ok = res.ok
    assert [f["properties"]["index"] for f in imp] == res["index"][ok].tolist()
    pts = np.array([f["geometry"]["coordinates"] for f in imp])
    np.testing.assert_array_equal(pts[:, 0], res["impact_lon_deg"][ok])
    np.testing.assert_array_equal(pts[:, 1], res["impact_lat_deg"][ok])
    track = next(f for f in fc["features"] if f["properties"]["kind"] == "ground_track")
    np.testing.assert_array_equal(
        np.array(track["geometry"]["coordinates"]),
        np.column_stack([nominal["lon_deg"], nominal["lat_deg"]]),
    )
    mean = next(f for f in fc["features"] if f["properties"]["kind"] == "mean_impact")
    mlon, mlat = mean["geometry"]["coordinates"]
    for poly in [f for f in fc["features"] if f["properties"]["kind"] in ("ellipse", "cep")]:
        ring = np.array(poly["geometry"]["coordinates"][0])
        assert ring[:, 0].min() < mlon < ring[:, 0].max()
        assert ring[:, 1].min() < mlat < ring[:, 1].max()
    assert len(_kml_placemarks(kml)) == len(fc["features"])


def test_mean_impact_across_the_antimeridian():
    lat = np.array([10.0, 10.001, 9.999])
    lon = np.array([179.9995, -179.9995, 179.9999])
    feats = footprint_features(
        np.zeros(3) + [0.0, 110.0, -110.0], [0.0, 110.0, 40.0], None, lat=lat, lon=lon
    )
    mean = next(f for f in feats if f["properties"]["kind"] == "mean_impact")
    mlon = mean["geometry"]["coordinates"][0]
    assert abs(abs(mlon) - 180.0) < 1e-3  # near the antimeridian, not near 0

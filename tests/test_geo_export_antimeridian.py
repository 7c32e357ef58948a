"""Maps across the antimeridian (issue 21 section 3): trajectories and Monte Carlo footprints
crossing +-180 deg are exported cut, as MultiLineStrings / MultiPolygons (KML: a
MultiGeometry), every longitude in [-180, 180]; checked with shapely, the geojson package
and RFC 7946's rules (``geo_checks``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import shapely
import shapely.geometry as sg
from geo_checks import check_geometry, geojson_file_ok, kml_file_ok, local_length_m
from hypothesis import given, settings
from hypothesis import strategies as st

from chutesim import Scenario, simulate
from chutesim.cli.app import main
from chutesim.geo.coords import local_to_geodetic
from chutesim.geo.export import (
    export_footprint,
    export_trajectory,
    footprint_features,
    trajectory_features,
)
from chutesim.mc import MonteCarlo
from chutesim.mc.dispersions import Dispersions


def _scenario(lon: float, heading: float, lat: float = 10.0) -> Scenario:
    return Scenario.default().with_values(
        {"release.lon_deg": lon, "release.lat_deg": lat, "release.heading_deg": heading}
    )


def test_trajectory_east_across_the_antimeridian(tmp_path: Path):
    """The issue's reproducer: released at 179.999 deg flying east, the run's track is two
    lines meeting at +180 / -180, in both files."""
    sc = _scenario(179.999, 90.0)
    traj = simulate(sc)
    assert traj.ok and traj["lon_deg"].min() < -179.99 and traj["lon_deg"].max() > 179.999
    gj, kml = export_trajectory(traj, sc, geojson=tmp_path / "t.geojson", kml=tmp_path / "t.kml")
    fc = geojson_file_ok(gj)
    line = fc["features"][0]["geometry"]
    assert line["type"] == "MultiLineString" and len(line["coordinates"]) == 2
    west, east = line["coordinates"]
    assert west[-1][0] == 180.0 and east[0][0] == -180.0  # east-bound: +180 first
    # Every sample of the core is there, in order, with its own numbers.
    samples = [p for p in west[:-1]] + [p for p in east[1:]]
    np.testing.assert_array_equal(
        np.array(samples), np.column_stack([traj["lon_deg"], traj["lat_deg"], traj["alt_m"]])
    )
    shapes = kml_file_ok(kml)
    assert shapes[0].geom_type == "MultiLineString"
    assert shapes[0].equals(sg.shape(line))


def test_trajectory_west_across_the_antimeridian(tmp_path: Path):
    sc = _scenario(-179.999, 270.0, lat=-35.0)
    traj = simulate(sc)
    (gj,) = export_trajectory(traj, sc, geojson=tmp_path / "t.geojson")
    line = geojson_file_ok(gj)["features"][0]["geometry"]
    assert line["type"] == "MultiLineString"
    assert line["coordinates"][0][-1][0] == -180.0 and line["coordinates"][1][0][0] == 180.0


def _kinds(fc: dict[str, Any], *kinds: str) -> list[dict[str, Any]]:
    return [f for f in fc["features"] if f["properties"]["kind"] in kinds]


def test_footprint_straddling_the_antimeridian(tmp_path: Path):
    """A Monte Carlo released at 179.99999 deg flying north: the impacts fall on both sides
    of the line; every ellipse and circle is a valid MultiPolygon of two pieces (before the
    cut each was one self-intersecting polygon spanning 360 deg)."""
    sc = _scenario(179.99999, 0.0)
    mc = MonteCarlo(sc, Dispersions.default(), seed=1)
    res = mc.run(30, threads=2)
    lon = res["impact_lon_deg"][res.ok]
    assert lon.min() < -179.9999 and lon.max() > 179.9999  # both sides
    gj, kml = export_footprint(
        res,
        mc.scenario,
        simulate(mc.scenario),
        geojson=tmp_path / "f.geojson",
        kml=tmp_path / "f.kml",
    )
    fc = geojson_file_ok(gj)
    polys = _kinds(fc, "ellipse", "cep")
    assert len(polys) == 5
    for f in polys:
        g = f["geometry"]
        assert g["type"] == "MultiPolygon" and len(g["coordinates"]) == 2
        pieces = [p[0] for p in g["coordinates"]]
        assert {max(abs(x) for x, _ in p) for p in pieces} == {180.0}
        # The two pieces share their edge on the line: the same latitudes at +180 and -180.
        on = [sorted(y for x, y in p if abs(x) == 180.0) for p in pieces]
        assert on[0][0] == on[1][0] and on[0][-1] == on[1][-1]
    imp = _kinds(fc, "impact")
    np.testing.assert_array_equal([f["geometry"]["coordinates"][0] for f in imp], lon)
    shapes = kml_file_ok(kml)
    assert sum(s.geom_type == "MultiPolygon" for s in shapes) == 5


def test_cli_writes_the_cut_map_files(tmp_path: Path):
    scen = _scenario(179.999, 90.0).to_toml(tmp_path / "s.toml")
    gj, kml = tmp_path / "r.geojson", tmp_path / "r.kml"
    assert main(["run", str(scen), "--geojson", str(gj), "--kml", str(kml)]) == 0
    assert geojson_file_ok(gj)["features"][0]["geometry"]["type"] == "MultiLineString"
    assert kml_file_ok(kml)[0].geom_type == "MultiLineString"


@settings(max_examples=150)
@given(
    lon=st.one_of(st.floats(-180.0, 180.0), st.floats(179.98, 180.0), st.floats(-180.0, -179.98)),
    heading=st.floats(0.0, 360.0),
    lat=st.floats(-80.0, 80.0),
)
def test_any_release_exports_a_valid_track_of_the_same_length(lon, heading, lat):
    """Any release longitude and heading: the track is valid, in range, its pieces meet on the
    antimeridian, it is cut exactly when the core's longitudes step across it, and its length
    in the local plane is the uncut track's (the cut points lie on the segments)."""
    sc = _scenario(lon, heading, lat)
    traj = simulate(sc, dt_out=0.05)
    assert traj.ok
    feats = trajectory_features(traj, sc)
    geom = feats[0]["geometry"]
    check_geometry(geom)
    for ev in feats[1:]:
        check_geometry(ev["geometry"])
    lon_c, lat_c = traj["lon_deg"], traj["lat_deg"]
    # It is cut exactly when the track has points strictly on both sides of +-180 (numpy's
    # unwrap: continuous longitudes); a track that only starts or ends on it is not.
    x = np.unwrap(lon_c, period=360.0)
    crosses = any(x.min() < b < x.max() for b in (-180.0, 180.0, 540.0))
    assert (geom["type"] == "MultiLineString") == crosses
    if not crosses:
        out = np.array(geom["coordinates"])[:, 0]
        same = np.abs(lon_c) != 180.0  # on the line: +180 or -180, as the side it is on
        np.testing.assert_array_equal(out[same], lon_c[same])
        np.testing.assert_array_equal(np.abs(out), np.abs(lon_c))
    parts = geom["coordinates"] if crosses else [geom["coordinates"]]
    uncut = local_length_m([np.column_stack([lon_c, lat_c]).tolist()], lat, lon)
    assert local_length_m(parts, lat, lon) == pytest.approx(uncut, rel=1e-9)


@settings(max_examples=100)
@given(
    lon=st.one_of(st.floats(-180.0, 180.0), st.floats(179.99, 180.0), st.floats(-180.0, -179.99)),
    lat=st.floats(-85.0, 85.0),
    seed=st.integers(0, 2**16),
    sx=st.floats(5.0, 300.0),
    sy=st.floats(5.0, 300.0),
)
def test_any_footprint_exports_valid_polygons(lon, lat, seed, sx, sy):
    """Impacts anywhere (about a release point at ``lon``, ``lat``): every polygon is valid,
    closed, counter-clockwise and in range, and its pieces together are the polygon."""
    rng = np.random.default_rng(seed)
    north, east = rng.normal(0.0, sx, 20), rng.normal(0.0, sy, 20)
    la, lo = local_to_geodetic(north, east, lat, lon)
    feats = footprint_features(north, east, None, lat=la, lon=lo)
    for f in feats:
        check_geometry(f["geometry"])
    mean = next(f for f in feats if f["properties"]["kind"] == "mean_impact")
    mlon = mean["geometry"]["coordinates"][0]
    for f in feats:
        g = f["geometry"]
        if g["type"] == "MultiPolygon":
            back = [
                sg.Polygon([(x + 360.0 * round((mlon - x) / 360.0), y) for x, y in p[0]])
                for p in g["coordinates"]
            ]
            assert shapely.union_all(back).is_valid


def test_near_a_pole_the_exports_stay_valid(tmp_path: Path):
    """Over (and next to) a pole: the track is valid and in range, no worse than before; a
    footprint shape reaching past the pole is refused loudly (the local plane cannot place
    it; before, it was written with latitudes beyond 90 deg)."""
    for lat, heading in ((89.9999, 0.0), (89.999, 90.0), (-89.9995, 180.0)):
        sc = _scenario(179.9, heading, lat)
        traj = simulate(sc)
        for f in trajectory_features(traj, sc):
            check_geometry(f["geometry"])
    with pytest.raises(ValueError, match="past the pole"):
        local_to_geodetic(np.array([0.0, 2000.0]), np.zeros(2), 89.99, 0.0)
    rng = np.random.default_rng(3)
    north, east = rng.normal(0.0, 100.0, 20), rng.normal(0.0, 100.0, 20)
    la, lo = local_to_geodetic(north, east, 89.997, 179.9)  # the impacts: this side (334 m)
    with pytest.raises(ValueError, match="past the pole"):
        footprint_features(north, east, None, lat=la, lon=lo)  # the 3-sigma ellipse: not

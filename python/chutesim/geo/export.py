"""Map exports: GeoJSON (RFC 7946) and KML 2.2 files of trajectories and impact footprints.

- :func:`trajectory_features` / ``chutesim run ... --geojson FILE --kml FILE``: the trajectory
  as a 3-D line (longitude, latitude, height) and each event as a point at its position.
- :func:`footprint_features` / ``chutesim mc ... --geojson FILE --kml FILE``: every impact
  point (with its sample index), the mean impact point, the 1, 2 and 3 sigma covariance
  ellipses and the CEP50 and CEP90 circles about the mean as polygons, and the nominal
  trajectory's ground track as a line.

Both formats are written from the same features (GeoJSON-like dicts), so they always agree.
Positions are the core's own latitude and longitude: a trajectory's ``lat_deg`` / ``lon_deg``
channels (its events' values at the event), a Monte Carlo result's ``impact_lat_deg`` /
``impact_lon_deg`` columns, exact on every Earth model, the rotating WGS-84 one included. Only
what the core does not give is converted from the local north/east plane with
:mod:`chutesim.geo.coords`: the ellipses and circles, as offsets about the mean impact point
(itself the mean of the impacts' latitudes and longitudes), and impact points given as bare
north/east arrays (about the release point). Heights are ``environment.ground_alt_msl_m`` plus the
altitude above ground: metres above mean sea level, written as GeoJSON's third coordinate and
as KML ``altitudeMode`` ``absolute`` (flat ground: the geoid's height above the ellipsoid is
not modelled). Polygons are closed rings wound counter-clockwise (the right-hand rule of
RFC 7946), sampled with :data:`POLYGON_POINTS` vertices.

Across the antimeridian (RFC 7946 section 3.1.9) every line and polygon is cut at +-180 deg
by :mod:`chutesim.geo.antimeridian`: a LineString that crosses is written as a
MultiLineString, a Polygon as a MultiPolygon (in KML, a MultiGeometry of LineStrings /
Polygons), each part in [-180, 180]; points are normalised into [-180, 180]. What does not
cross is written as before.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from chutesim.geo.antimeridian import cut_geometry
from chutesim.geo.coords import local_to_geodetic, release_origin
from chutesim.geo.longitude import wrap

__all__ = [
    "KML_NAMESPACE",
    "POLYGON_POINTS",
    "export_footprint",
    "export_trajectory",
    "feature_collection",
    "footprint_features",
    "to_kml",
    "trajectory_features",
    "write_geojson",
    "write_kml",
]

KML_NAMESPACE = "http://www.opengis.net/kml/2.2"
#: Vertices of an ellipse or circle polygon (the ring has one more: it closes).
POLYGON_POINTS = 128

Feature = dict[str, Any]


def _ground_msl(scenario: Any) -> float:
    env = getattr(scenario, "environment", None)
    return float(getattr(env, "ground_alt_msl_m", 0.0) or 0.0)


def _point(lon: float, lat: float, props: dict[str, Any], alt: float | None = None) -> Feature:
    coords = [float(wrap(lon)), float(lat)]
    if alt is not None:
        coords.append(float(alt))
    return {
        "type": "Feature",
        "geometry": {"type": "Point", "coordinates": coords},
        "properties": props,
    }


def _line(lon: Any, lat: Any, props: dict[str, Any], alt: Any = None) -> Feature:
    if alt is None:
        coords = [[float(a), float(b)] for a, b in zip(lon, lat)]
    else:
        coords = [[float(a), float(b), float(h)] for a, b, h in zip(lon, lat, np.asarray(alt))]
    return {
        "type": "Feature",
        "geometry": cut_geometry({"type": "LineString", "coordinates": coords}),
        "properties": props,
    }


def _ring(
    center: tuple[float, float], north: np.ndarray, east: np.ndarray, props: dict[str, Any]
) -> Feature:
    """A polygon of offsets ``north`` / ``east`` (m) about ``center`` = (lat_deg, lon_deg)."""
    lat, lon = local_to_geodetic(north, east, *center)
    ring = [[float(a), float(b)] for a, b in zip(lon, lat)]
    ring[-1] = ring[0]  # closed exactly
    # Shoelace area in the local (east, north) plane, which does not wrap at +-180 as the
    # longitudes do: negative = clockwise; RFC 7946 wants exterior rings CCW.
    e, n = np.asarray(east, dtype=float), np.asarray(north, dtype=float)
    if float(np.sum(e[:-1] * n[1:] - e[1:] * n[:-1])) < 0:
        ring.reverse()
    return {
        "type": "Feature",
        "geometry": cut_geometry({"type": "Polygon", "coordinates": [ring]}),
        "properties": props,
    }


def _finite(*arrays: np.ndarray) -> np.ndarray:
    ok = np.ones(len(arrays[0]), dtype=bool)
    for a in arrays:
        ok &= np.isfinite(a)
    return ok


def trajectory_features(traj: Any, scenario: Any) -> list[Feature]:
    """The trajectory as a 3-D LineString (``kind = "trajectory"``) and its events as Points
    (``kind = "event"``, with ``name``, ``event_kind`` and ``t_s``), at the core's
    ``lat_deg`` / ``lon_deg``."""
    lat = np.asarray(traj["lat_deg"], dtype=float)
    lon = np.asarray(traj["lon_deg"], dtype=float)
    h = np.asarray(traj["alt_m"], dtype=float) + _ground_msl(scenario)
    ok = _finite(lat, lon, h)
    feats = [
        _line(
            lon[ok],
            lat[ok],
            {
                "kind": "trajectory",
                "name": f"{traj.name} trajectory",
                "status": traj.status,
                "height": "m above mean sea level",
            },
            h[ok],
        )
    ]
    for ev in traj.events:
        vals = ev.values
        try:
            la, lo, a = float(vals["lat_deg"]), float(vals["lon_deg"]), float(vals["alt_m"])
        except KeyError:
            continue
        if not all(math.isfinite(v) for v in (la, lo, a)):
            continue
        props = {"kind": "event", "name": ev.name, "event_kind": ev.kind, "t_s": float(ev.t_s)}
        feats.append(_point(lo, la, props, a + _ground_msl(scenario)))
    return feats


def _circle(center: Sequence[float], radius: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 2.0 * np.pi, POLYGON_POINTS + 1)
    return center[0] + radius * np.cos(t), center[1] + radius * np.sin(t)


def footprint_features(
    north: Any,
    east: Any,
    scenario: Any,
    *,
    index: Any = None,
    nominal: Any = None,
    lat: Any = None,
    lon: Any = None,
) -> list[Feature]:
    """The footprint of impact points (``north``/``east`` m: downrange/crossrange, from which
    the statistics are made; ``lat``/``lon`` deg: where they are on the map, the core's
    ``impact_lat_deg`` / ``impact_lon_deg``; without them the local plane about the release
    point; non-finite points are left out): one Point per impact (``kind = "impact"``, its
    ``index``), the mean impact (``kind = "mean_impact"``), the 1/2/3 sigma ellipses (``kind
    = "ellipse"``, ``n_sigma``, ``probability``) and the CEP50/CEP90 circles about the mean
    (``kind = "cep"``, ``level``, ``radius_m``) as Polygons, and, given the ``nominal``
    trajectory, its ground track (``kind = "ground_track"``, its ``lat_deg`` / ``lon_deg``)."""
    from chutesim.mc.statistics import Ellipse, footprint_summary

    x = np.asarray(north, dtype=float)
    y = np.asarray(east, dtype=float)
    if lat is None or lon is None:
        la, lo = local_to_geodetic(x, y, *release_origin(scenario))
    else:
        la, lo = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
    idx = np.arange(len(x)) if index is None else np.asarray(index)
    ok = _finite(x, y, la, lo)
    x, y, la, lo, idx = x[ok], y[ok], la[ok], lo[ok], idx[ok]
    feats: list[Feature] = []
    for lon_i, lat_i, i in zip(lo, la, idx):
        feats.append(_point(lon_i, lat_i, {"kind": "impact", "index": int(i)}))
    if len(x) >= 2:
        fp = footprint_summary(x, y)
        mx, my = fp["mean_x_m"], fp["mean_y_m"]
        center = _mean_lat_lon(la, lo)
        feats.append(
            _point(
                center[1],
                center[0],
                {"kind": "mean_impact", "n": fp["n"], "downrange_m": mx, "crossrange_m": my},
            )
        )
        for key, d in fp["ellipses"].items():
            ell = Ellipse(**{**d, "center": (0.0, 0.0)})
            ex, ey = ell.points(POLYGON_POINTS + 1)
            props = {
                "kind": "ellipse",
                "name": key,
                "n_sigma": ell.n_sigma,
                "probability": ell.probability,
                "semi_major_m": ell.semi_major_m,
                "semi_minor_m": ell.semi_minor_m,
                "angle_deg": ell.angle_deg,
            }
            feats.append(_ring(center, ex, ey, props))
        for level in (50, 90):
            r = fp[f"cep{level}_m"]
            cx, cy = _circle((0.0, 0.0), r)
            props = {"kind": "cep", "name": f"CEP{level}", "level": level / 100, "radius_m": r}
            feats.append(_ring(center, cx, cy, props))
    if nominal is not None:
        n_lat = np.asarray(nominal["lat_deg"], dtype=float)
        n_lon = np.asarray(nominal["lon_deg"], dtype=float)
        good = _finite(n_lat, n_lon)
        props = {"kind": "ground_track", "name": "nominal ground track"}
        feats.append(_line(n_lon[good], n_lat[good], props))
    return feats


def _mean_lat_lon(lat: np.ndarray, lon: np.ndarray) -> tuple[float, float]:
    """The mean (lat_deg, lon_deg) of points of one footprint (longitudes taken about the
    first point, so that a footprint across the antimeridian averages right)."""
    rel = (lon - lon[0] + 180.0) % 360.0 - 180.0
    mean_lon = (float(lon[0] + np.mean(rel)) + 180.0) % 360.0 - 180.0
    return float(np.mean(lat)), mean_lon


def feature_collection(features: Iterable[Feature], name: str = "chutesim") -> dict[str, Any]:
    """A GeoJSON FeatureCollection of the features."""
    return {"type": "FeatureCollection", "name": name, "features": list(features)}


def write_geojson(path: str | Path, features: Iterable[Feature], name: str = "chutesim") -> Path:
    """Writes the features as a GeoJSON FeatureCollection (RFC 7946)."""
    p = Path(path)
    fc = feature_collection(features, name)
    p.write_text(json.dumps(fc, allow_nan=False, indent=1) + "\n", encoding="utf-8")
    return p


# ---------------------------------------------------------------------------------------------
# KML

_STYLES = {
    "trajectory": ("ff0000ff", None),
    "ground_track": ("ff00a5ff", None),
    "ellipse": ("ffff0000", "33ff0000"),
    "cep": ("ff00ff00", "2200ff00"),
}


def _coords(points: Iterable[Sequence[float]]) -> str:
    return " ".join(",".join(repr(float(c)) for c in p) for p in points)


def _kml_name(f: Feature) -> str:
    p = f["properties"]
    kind = p.get("kind", "")
    if kind == "impact":
        return f"impact {p['index']}"
    if kind == "mean_impact":
        return "mean impact"
    return str(p.get("name", kind))


def _kml_geometry(parent: ET.Element, geom: dict[str, Any], q: Any) -> None:
    """The KML of one GeoJSON geometry under ``parent``: a Point, LineString or Polygon, and
    a MultiLineString / MultiPolygon (a shape cut at the antimeridian) as a MultiGeometry of
    LineStrings / Polygons."""
    gtype, coords = geom["type"], geom["coordinates"]
    if gtype in ("MultiLineString", "MultiPolygon"):
        multi = ET.SubElement(parent, q("MultiGeometry"))
        single = gtype[len("Multi") :]
        for part in coords:
            _kml_geometry(multi, {"type": single, "coordinates": part}, q)
        return
    if gtype == "Point":
        pts = [coords]
    elif gtype == "LineString":
        pts = coords
    elif gtype == "Polygon":
        pts = coords[0]
    else:  # pragma: no cover - only these kinds are made here
        raise ValueError(f"unsupported geometry {gtype!r}")
    g = ET.SubElement(parent, q(gtype))
    three_d = len(pts[0]) == 3
    ET.SubElement(g, q("altitudeMode")).text = "absolute" if three_d else "clampToGround"
    if gtype == "Polygon":
        ring = ET.SubElement(ET.SubElement(g, q("outerBoundaryIs")), q("LinearRing"))
        ET.SubElement(ring, q("coordinates")).text = _coords(pts)
    else:
        ET.SubElement(g, q("coordinates")).text = _coords(pts)


def to_kml(features: Iterable[Feature], name: str = "chutesim") -> str:
    """The features as a KML 2.2 document: one Placemark each (Point, LineString or Polygon,
    or a MultiGeometry of LineStrings / Polygons for a shape cut at the antimeridian; 3-D
    coordinates with ``altitudeMode`` ``absolute``, 2-D ones clamped to the ground), its
    properties as ``ExtendedData``, in Folders by kind."""
    ET.register_namespace("", KML_NAMESPACE)

    def q(tag: str) -> str:
        return f"{{{KML_NAMESPACE}}}{tag}"

    root = ET.Element(q("kml"))
    doc = ET.SubElement(root, q("Document"))
    ET.SubElement(doc, q("name")).text = name
    for kind, (line, fill) in _STYLES.items():
        style = ET.SubElement(doc, q("Style"), id=kind)
        ls = ET.SubElement(style, q("LineStyle"))
        ET.SubElement(ls, q("color")).text = line
        ET.SubElement(ls, q("width")).text = "2"
        if fill is not None:
            ps = ET.SubElement(style, q("PolyStyle"))
            ET.SubElement(ps, q("color")).text = fill
    folders: dict[str, ET.Element] = {}
    for f in features:
        kind = str(f["properties"].get("kind", "feature"))
        if kind not in folders:
            folders[kind] = ET.SubElement(doc, q("Folder"))
            ET.SubElement(folders[kind], q("name")).text = kind
        pm = ET.SubElement(folders[kind], q("Placemark"))
        ET.SubElement(pm, q("name")).text = _kml_name(f)
        if kind in _STYLES:
            ET.SubElement(pm, q("styleUrl")).text = f"#{kind}"
        ext = ET.SubElement(pm, q("ExtendedData"))
        for k, v in f["properties"].items():
            data = ET.SubElement(ext, q("Data"), name=str(k))
            ET.SubElement(data, q("value")).text = str(v)
        _kml_geometry(pm, f["geometry"], q)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode")


def write_kml(path: str | Path, features: Iterable[Feature], name: str = "chutesim") -> Path:
    """Writes the features as a KML 2.2 file (:func:`to_kml`)."""
    p = Path(path)
    p.write_text(to_kml(features, name) + "\n", encoding="utf-8")
    return p


def _write(features: list[Feature], name: str, geojson: Any, kml: Any) -> list[Path]:
    out = []
    if geojson is not None:
        out.append(write_geojson(geojson, features, name))
    if kml is not None:
        out.append(write_kml(kml, features, name))
    return out


def export_trajectory(
    traj: Any, scenario: Any = None, *, geojson: Any = None, kml: Any = None
) -> list[Path]:
    """Writes a trajectory's map files (what ``chutesim run --geojson/--kml`` writes); the
    scenario defaults to the one the trajectory was flown from. Returns the paths written."""
    scenario = scenario if scenario is not None else traj.scenario
    return _write(trajectory_features(traj, scenario), traj.name, geojson, kml)


def export_footprint(
    result: Any,
    scenario: Any,
    nominal: Any = None,
    *,
    geojson: Any = None,
    kml: Any = None,
) -> list[Path]:
    """Writes a Monte Carlo result's map files (what ``chutesim mc --geojson/--kml`` writes):
    the successful samples' impacts (at their ``impact_lat_deg`` / ``impact_lon_deg``), their
    statistics and ``nominal``'s ground track."""
    ok = np.asarray(result.ok)
    feats = footprint_features(
        np.asarray(result.column("impact_downrange_m"))[ok],
        np.asarray(result.column("impact_crossrange_m"))[ok],
        scenario,
        index=np.asarray(result.column("index"))[ok],
        nominal=nominal,
        lat=np.asarray(result.column("impact_lat_deg"))[ok],
        lon=np.asarray(result.column("impact_lon_deg"))[ok],
    )
    return _write(feats, f"{getattr(scenario, 'name', 'chutesim')} Monte Carlo", geojson, kml)

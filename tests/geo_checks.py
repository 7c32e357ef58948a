"""Checks of exported map geometries against what chutesim did not write: shapely's
validity (GeoJSON read with ``shapely.geometry.shape``, KML parsed with xml.etree and rebuilt
with shapely), the ``geojson`` package's validation, and RFC 7946's rules (longitudes in
[-180, 180], closed counter-clockwise rings, pieces of a cut line meeting on the
antimeridian)."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import geojson
import numpy as np
import shapely
import shapely.geometry as sg

from chutesim.geo.coords import radii_of_curvature_m
from chutesim.geo.export import KML_NAMESPACE

NS = {"k": KML_NAMESPACE}


def positions(geom: dict[str, Any]) -> np.ndarray:
    return np.asarray(shapely.get_coordinates(sg.shape(geom), include_z=False))


def check_geometry(geom: dict[str, Any], ccw: bool = True) -> None:
    """Valid for shapely, every longitude in [-180, 180], latitudes in [-90, 90], rings
    closed (and counter-clockwise, if ``ccw``), and the pieces of a cut line meeting on the
    antimeridian."""
    shape = sg.shape(geom)
    assert shape.is_valid, shapely.is_valid_reason(shape)
    xy = positions(geom)
    assert np.all((xy[:, 0] >= -180.0) & (xy[:, 0] <= 180.0)), xy[:, 0].min()
    assert np.all(np.abs(xy[:, 1]) <= 90.0)
    if geom["type"] == "MultiLineString":
        parts = geom["coordinates"]
        assert len(parts) >= 2
        for a, b in zip(parts[:-1], parts[1:]):
            # Consecutive pieces: one ends on +-180, the next starts on -+180, same place.
            assert abs(a[-1][0]) == 180.0 and b[0][0] == -a[-1][0]
            assert a[-1][1:] == b[0][1:]
    if geom["type"] in ("Polygon", "MultiPolygon"):
        polys = [geom["coordinates"]] if geom["type"] == "Polygon" else geom["coordinates"]
        for rings in polys:
            for ring in rings:
                assert ring[0] == ring[-1] and len(ring) >= 4
                if ccw:  # RFC 7946 section 3.1.6
                    assert shapely.is_ccw(sg.LinearRing(ring))
            assert sg.Polygon(rings[0]).is_valid


def geojson_file_ok(path: Path) -> dict[str, Any]:
    text = path.read_text(encoding="utf-8")
    obj = geojson.loads(text)
    assert obj.is_valid, obj.errors()
    fc = json.loads(text)
    for f in fc["features"]:
        assert geojson.loads(json.dumps(f)).is_valid
        check_geometry(f["geometry"])
    return fc


def kml_shape(el: ET.Element) -> Any:
    """A shapely geometry rebuilt from a KML Point / LineString / Polygon / MultiGeometry."""
    tag = el.tag.split("}")[1]
    if tag == "MultiGeometry":
        parts = [kml_shape(c) for c in el]
        kinds = {p.geom_type for p in parts}
        assert len(kinds) == 1, kinds
        return (sg.MultiLineString if kinds == {"LineString"} else sg.MultiPolygon)(parts)
    pts = [
        tuple(float(c) for c in p.split(","))
        for p in el.find(".//k:coordinates", NS).text.split()  # type: ignore[union-attr]
    ]
    return {"Point": sg.Point, "LineString": sg.LineString, "Polygon": sg.Polygon}[tag](
        pts[0] if tag == "Point" else pts
    )


KML_GEOMETRIES = ("Point", "LineString", "Polygon", "MultiGeometry")


def kml_file_ok(path: Path) -> list[Any]:
    shapes = []
    for pm in ET.parse(path).getroot().findall(".//k:Placemark", NS):
        (geom,) = [c for c in pm if c.tag.split("}")[1] in KML_GEOMETRIES]
        shape = kml_shape(geom)
        assert shape.is_valid, shapely.is_valid_reason(shape)
        x = shapely.get_coordinates(shape)[:, 0]
        assert np.all((x >= -180.0) & (x <= 180.0))
        shapes.append(shape)
    return shapes


def local_length_m(parts: list[list[list[float]]], lat0: float, lon0: float) -> float:
    """Total length of lines in the local north/east plane about (lat0, lon0) (each
    longitude taken within 180 deg of lon0: the plane does not wrap)."""
    m, n = radii_of_curvature_m(lat0)
    total = 0.0
    for part in parts:
        a = np.asarray(part, dtype=float)
        lon = a[:, 0] + 360.0 * np.round((lon0 - a[:, 0]) / 360.0)
        north = np.radians(a[:, 1] - lat0) * m
        east = np.radians(lon - lon0) * n * math.cos(math.radians(lat0))
        total += float(np.sum(np.hypot(np.diff(north), np.diff(east))))
    return total

"""Cutting lines and rings at the antimeridian (RFC 7946 section 3.1.9;
:mod:`chutesim.geo.antimeridian`), judged by shapely: validity, lengths, areas and unions of
the pieces against the uncut shape in continuous longitudes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.geometry as sg
from geo_checks import check_geometry
from hypothesis import given, settings
from hypothesis import strategies as st

from chutesim.geo.antimeridian import cut_geometry, cut_line, cut_ring


def test_a_line_is_cut_at_the_crossing_latitude():
    # From 179.9 to -179.9 (0.2 deg east): the crossing is half way, linearly.
    assert cut_line([[179.9, 10.0, 100.0], [-179.9, 11.0, 50.0]]) == [
        [[179.9, 10.0, 100.0], [180.0, pytest.approx(10.5), pytest.approx(75.0)]],
        [[-180.0, pytest.approx(10.5), pytest.approx(75.0)], [-179.9, 11.0, 50.0]],
    ]
    # A vertex on the line is the cut itself, written on both sides; back and forth.
    assert cut_line([[-179.9, 0.0], [-180.0, 1.0], [179.9, 2.0], [-179.9, 3.0]]) == [
        [[-179.9, 0.0], [-180.0, 1.0]],
        [[180.0, 1.0], [179.9, 2.0], [180.0, pytest.approx(2.5)]],
        [[-180.0, pytest.approx(2.5)], [-179.9, 3.0]],
    ]


def test_a_line_next_to_the_line_is_cut_on_the_right_side():
    # 179.99999999999997 + 180 rounds to 360: the side must not be decided by that sum.
    eps = 179.99999999999997
    assert cut_line([[eps, 0.0], [-eps, 1.0]]) == [
        [[eps, 0.0], [180.0, 0.5]],
        [[-180.0, 0.5], [-eps, 1.0]],
    ]
    assert cut_line([[-eps, 0.0], [eps, 1.0]]) == [
        [[-eps, 0.0], [-180.0, 0.5]],
        [[180.0, 0.5], [eps, 1.0]],
    ]


@given(
    start=st.floats(170.0, 190.0),
    steps=st.lists(
        st.tuples(
            st.one_of(st.floats(-2.0, 2.0), st.sampled_from([0.0, 180.0])), st.floats(-1.0, 1.0)
        ),
        min_size=1,
        max_size=30,
    ),
)
def test_any_line_cut_is_valid_in_range_and_of_the_same_length(start, steps):
    """Random walks about the antimeridian (vertices exactly on it included): valid, in
    range, pieces meeting on it, one piece per crossing plus one, the same length."""
    x, y = [start], [0.0]
    for dx, dy in steps:
        # dx = 180 jumps onto the antimeridian: the next vertex lies exactly on it.
        x.append(180.0 if dx == 180.0 else x[-1] + dx)
        y.append(y[-1] + dy)
    if len({(a, b) for a, b in zip(x, y)}) < 2:
        return
    xa = np.array(x)
    if np.any(np.abs(np.diff(xa)) > 179.0):
        return  # not a walk of short steps
    wrapped = [[float((a + 180.0) % 360.0 - 180.0), b] for a, b in zip(x, y)]
    geom = cut_geometry({"type": "LineString", "coordinates": wrapped})
    check_geometry(geom)
    parts = geom["coordinates"] if geom["type"] == "MultiLineString" else [geom["coordinates"]]
    side = np.sign(xa - 180.0)
    side = side[side != 0]
    assert len(parts) == 1 + int(np.count_nonzero(np.diff(side)))
    length = sum(
        sg.LineString([(a + 360.0 * round((180 - a) / 360.0), b) for a, b in p]).length
        for p in parts
    )
    assert length == pytest.approx(sg.LineString(list(zip(x, y))).length, rel=1e-9)


def test_a_geometry_that_does_not_cross_is_untouched():
    line = {"type": "LineString", "coordinates": [[179.0, 1.0], [180.0, 2.0], [179.5, 3.0]]}
    assert cut_geometry(line) is line
    ring = [[10.0, 0.0], [11.0, 0.0], [11.0, 1.0], [10.0, 0.0]]
    poly = {"type": "Polygon", "coordinates": [ring]}
    assert cut_geometry(poly) is poly
    pt = {"type": "Point", "coordinates": [-180.0, 5.0]}
    assert cut_geometry(pt) is pt
    assert cut_geometry({"type": "Point", "coordinates": [190.0, 5.0]})["coordinates"] == [
        -170.0,
        5.0,
    ]


def test_a_ring_touching_the_line_is_one_polygon_on_one_side():
    # A vertex written as -180 on a ring otherwise west of the line: it is +180 here.
    ring = [[179.0, 0.0], [-180.0, 0.5], [179.0, 1.0], [178.0, 0.5], [179.0, 0.0]]
    out = cut_geometry({"type": "Polygon", "coordinates": [ring]})
    assert out["type"] == "Polygon"
    assert out["coordinates"][0][1] == [180.0, 0.5]
    check_geometry(out)


def test_a_ring_round_a_pole_is_refused():
    lon = np.linspace(-180.0, 180.0, 37)
    ring = [[float(x), 89.0] for x in (lon + 180.0) % 360.0 - 180.0]
    ring[-1] = ring[0]
    with pytest.raises(ValueError, match="pole"):
        cut_ring(ring)


def _star(cx: float, cy: float, radii: list[float], phase: float) -> list[list[float]]:
    """A simple (star-shaped about its centre) ring, counter-clockwise, in continuous
    longitudes about ``cx``."""
    t = phase + np.linspace(0.0, 2.0 * np.pi, len(radii), endpoint=False)
    ring = [[cx + r * math.cos(a), cy + r * math.sin(a)] for r, a in zip(radii, t)]
    return [*ring, ring[0]]


@settings(max_examples=300)
@given(
    cx=st.floats(178.0, 182.0),
    cy=st.floats(-60.0, 60.0),
    radii=st.lists(st.floats(0.2, 1.5), min_size=3, max_size=40),
    phase=st.floats(0.0, 6.3),
    clockwise=st.booleans(),
)
def test_cut_pieces_are_the_ring_itself(cx, cy, radii, phase, clockwise):
    """Any simple ring (convex or not) near the antimeridian: its pieces are valid, in
    range, counter-clockwise, and together exactly the ring (shapely's union and areas of the
    pieces moved back to continuous longitudes, against the uncut ring)."""
    cont = _star(cx, cy, radii, phase)
    if clockwise:
        cont = cont[::-1]
    uncut = sg.Polygon(cont)
    if not uncut.is_valid or uncut.area < 1e-9:
        return  # a star whose vertices nearly coincide: not a ring to cut
    wrapped = [[(x + 180.0) % 360.0 - 180.0, y] for x, y in cont]
    wrapped[-1] = wrapped[0]
    geom = cut_geometry({"type": "Polygon", "coordinates": [wrapped]})
    check_geometry(geom, ccw=not clockwise or geom["type"] == "MultiPolygon")
    polys = [geom["coordinates"]] if geom["type"] == "Polygon" else geom["coordinates"]
    # Back to continuous longitudes: every piece within 180 deg of the centre.
    back = [sg.Polygon([(x + 360.0 * round((cx - x) / 360.0), y) for x, y in p[0]]) for p in polys]
    assert sum(b.area for b in back) == pytest.approx(uncut.area, rel=1e-9)
    assert shapely.union_all(back).symmetric_difference(uncut).area <= 1e-9 * uncut.area
    crosses = min(x for x, _ in cont) < 180.0 < max(x for x, _ in cont)
    assert (geom["type"] == "MultiPolygon") == crosses

"""Geometries cut at the antimeridian (RFC 7946 section 3.1.9), for the map exports.

A line or ring whose longitudes step across +-180 deg is one continuous shape on the globe,
but written as it is it jumps across the whole map, and a ring becomes a self-intersecting,
invalid polygon. Here such a geometry is cut at the antimeridian into parts that each lie
in [-180, 180]: a LineString into a MultiLineString, a Polygon into a MultiPolygon. A
geometry that does not cross is returned exactly as it is (same type, same numbers).

Where a segment crosses, the cut point is interpolated *linearly in longitude and latitude*
(and height) on the segment, the longitudes taken continuously. That is the segment as
RFC 7946 section 3.1.1 defines it (a straight line in the coordinate reference system), so
the pieces are exactly the geometry that was meant, and, the local north/east plane being
an affine map of (lat, lon), their lengths add up to the uncut line's. A great circle would
differ from it by less than a micrometre on the metre-long segments written here (the
bulge of a great circle over a segment of length L is about L^2 tan(lat) / 8R).

Near the poles: longitudes there can legitimately change fast, but a segment is still read
the shorter way round (a step of more than 180 deg is a crossing); a ring that goes round a
pole (its longitudes wind once round the globe) cannot be cut into valid lon/lat polygons
and is refused with a ValueError, as is a ring spanning 360 deg or more of longitude.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from chutesim.geo.longitude import needs_unwrap, unwrap, wrap

__all__ = ["cut_geometry", "cut_line", "cut_ring"]

Position = list[float]


def _sheet(x: float) -> int:
    """k of the copy of the map [360k - 180, 360k + 180) that holds longitude ``x``
    (decided by exact comparisons: ``floor((x + 180) / 360)`` rounds 179.99999999999997
    into the next copy)."""
    k = round(x / 360.0)
    if x >= 360.0 * k + 180.0:
        return k + 1
    if x < 360.0 * k - 180.0:
        return k - 1
    return k


def _on_boundary(x: float) -> bool:
    return x == 360.0 * _sheet(x) - 180.0


def _first_sheet(x: np.ndarray) -> int:
    """The sheet of the first point that is not on an antimeridian (0 if all are)."""
    for xi in x:
        if not _on_boundary(float(xi)):
            return _sheet(float(xi))
    return 0


def _place(p: Position, x: float, k: int) -> Position:
    """Point ``p`` (continuous longitude ``x``) written in sheet ``k``: on the sheet's edges
    exactly +-180, elsewhere its own longitude normalised (which is ``x - 360 k``)."""
    if x == 360.0 * k + 180.0:
        lon = 180.0
    elif x == 360.0 * k - 180.0:
        lon = -180.0
    else:
        lon = float(wrap(p[0]))
    return [lon, *p[1:]]


def _crossing(p: Position, q: Position, xp: float, xq: float, b: float) -> Position:
    """The point of segment p-q at continuous longitude ``b``, interpolated linearly."""
    t = (b - xp) / (xq - xp)
    return [b, *(a + t * (c - a) for a, c in zip(p[1:], q[1:]))]


def _has_length(part: Sequence[Position]) -> bool:
    return any(p[:2] != part[0][:2] for p in part[1:])


def cut_line(coords: Sequence[Sequence[float]]) -> list[list[Position]]:
    """The parts of a line (positions ``[lon, lat(, height)]``) cut at the antimeridian:
    ``[coords]`` unchanged when no step crosses it and every longitude is in [-180, 180];
    else each part in [-180, 180], consecutive parts meeting at +180 / -180 at the same
    latitude (and height). Parts without length (a repeated position on the line) are
    left out."""
    pts = [[float(c) for c in p] for p in coords]
    lon = np.array([p[0] for p in pts])
    if not needs_unwrap(lon):
        return [pts]
    x = unwrap(lon)
    k = _first_sheet(x)
    parts: list[list[Position]] = []
    cur: list[Position] = []
    for i, p in enumerate(pts):
        if i > 0:
            lo, hi = 360.0 * k - 180.0, 360.0 * k + 180.0
            if x[i] > hi or x[i] < lo:  # a step crosses at most one antimeridian
                b, edge, step = (hi, 180.0, 1) if x[i] > hi else (lo, -180.0, -1)
                if x[i - 1] == b:  # the previous point is on it: it is the cut
                    at = pts[i - 1][1:]
                else:
                    at = _crossing(pts[i - 1], p, float(x[i - 1]), float(x[i]), b)[1:]
                    cur.append([edge, *at])
                parts.append(cur)
                k += step
                cur = [[-edge, *at]]
        cur.append(_place(p, float(x[i]), k))
    parts.append(cur)
    return [part for part in parts if _has_length(part)]


def _signed_area(x: np.ndarray, y: np.ndarray) -> float:
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def cut_ring(ring: Sequence[Sequence[float]]) -> list[list[Position]]:
    """The pieces of a closed ring (positions ``[lon, lat(, ...)]``, first = last) cut at the
    antimeridian: ``[ring]`` unchanged when no step crosses it and every longitude is in
    [-180, 180]; else closed rings in [-180, 180], wound counter-clockwise (RFC 7946's
    right-hand rule), their edges on the cut at exactly +180 / -180. Raises ValueError for
    a ring that is not closed, goes round a pole, or spans 360 deg of longitude."""
    pts = [[float(c) for c in p] for p in ring]
    if len(pts) < 4 or pts[0] != pts[-1]:
        raise ValueError("a polygon ring needs at least 4 positions, the last equal to the first")
    lon = np.array([p[0] for p in pts])
    if not needs_unwrap(lon):
        return [pts]
    x = unwrap(lon)
    if x[-1] != x[0]:
        raise ValueError(
            "the ring goes round a pole (its longitudes wind once round the globe): it "
            "cannot be written as longitude/latitude polygons"
        )
    if float(np.ptp(x)) >= 360.0:
        raise ValueError("the ring spans 360 deg of longitude or more: it cannot be cut")
    k = _first_sheet(x)
    lo, hi = 360.0 * k - 180.0, 360.0 * k + 180.0
    if x.min() >= lo and x.max() <= hi:  # touches the antimeridian at most: one piece
        return [[_place(p, float(xi), k) for p, xi in zip(pts, x)]]
    c = hi if x.max() > hi else lo
    y = np.array([p[1] for p in pts])
    if _signed_area(x, y) < 0.0:  # clockwise: the walk below needs the interior on the left
        pts, x = pts[::-1], x[::-1]
    west = _sheet(c) - 1  # the sheet whose east edge is c
    return [
        [_place(p, xi, west if side < 0 else west + 1) for p, xi in piece]
        for side, piece in _pieces(pts[:-1], x[:-1], c)
    ]


def _pieces(
    pts: list[Position], x: np.ndarray, c: float
) -> list[tuple[int, list[tuple[Position, float]]]]:
    """The closed pieces (side -1 west, +1 east of ``c``; points with their continuous
    longitude) of the open counter-clockwise ring ``pts`` that crosses ``c``.

    The ring is split at its points on ``c`` (its vertices there and the crossings of its
    edges) into chains, each on one side. A piece is a chain followed, along ``c``, by the
    chain that starts next in the direction that keeps the interior on the left: north for
    the west side, south for the east side (the classic polygon-clipping walk; it is exact
    for any simple ring, convex or not)."""
    aug: list[tuple[Position, float, int]] = []
    n = len(pts)
    for i in range(n):
        j = (i + 1) % n
        si, sj = int(np.sign(x[i] - c)), int(np.sign(x[j] - c))
        aug.append((pts[i], float(x[i]), si))
        if si * sj < 0:
            aug.append((_crossing(pts[i], pts[j], float(x[i]), float(x[j]), c), c, 0))
    start = next(i for i, a in enumerate(aug) if a[2] == 0)
    aug = aug[start:] + aug[:start] + [aug[start]]
    chains: list[tuple[int, list[tuple[Position, float]]]] = []
    cur = [(aug[0][0], aug[0][1])]
    side = 0
    for p, xi, s in aug[1:]:
        cur.append((p, xi))
        if s != 0:
            side = s
        else:
            if side != 0:  # an edge along the cut carries no area: the walk redraws it
                chains.append((side, cur))
            cur, side = [(p, xi)], 0
    out: list[tuple[int, list[tuple[Position, float]]]] = []
    for s in (-1, 1):
        mine = [ch for sd, ch in chains if sd == s]
        left = set(range(len(mine)))
        while left:
            first = min(left)
            left.remove(first)
            piece = list(mine[first])
            at = first
            while True:
                nxt = _next_chain(mine, mine[at][-1][0][1], s)
                if nxt == first:
                    break
                if nxt not in left:
                    raise ValueError("the ring intersects itself: it cannot be cut")
                left.remove(nxt)
                chain = mine[nxt]
                piece.extend(chain[1:] if chain[0][0][:2] == piece[-1][0][:2] else chain)
                at = nxt
            if piece[-1][0][:2] != piece[0][0][:2]:
                piece.append(piece[0])
            out.append((s, piece))
    return out


def _next_chain(chains: list[list[tuple[Position, float]]], lat_end: float, side: int) -> int:
    """The chain whose start on the cut is the first reached from latitude ``lat_end``,
    going north (``side`` -1) or south (+1)."""
    best, best_d = -1, math.inf
    for i, ch in enumerate(chains):
        d = (ch[0][0][1] - lat_end) * -side
        if 0.0 <= d < best_d:
            best, best_d = i, d
    if best < 0:
        raise ValueError("the ring intersects itself: it cannot be cut")
    return best


def _lons(positions: Sequence[Sequence[float]]) -> np.ndarray:
    return np.array([float(p[0]) for p in positions])


def cut_geometry(geometry: dict[str, Any]) -> dict[str, Any]:
    """A GeoJSON geometry cut at the antimeridian (the input is not modified). A geometry
    that needs nothing (no step across +-180, every longitude in [-180, 180]) is returned
    as it is. Otherwise: a Point's longitude is normalised; a LineString / Polygon becomes a
    MultiLineString / MultiPolygon of its parts (:func:`cut_line`, :func:`cut_ring`; the
    single type again if only one part remains, e.g. a ring that only touches the line);
    Multi* geometries are cut part by part. A polygon with holes that needs cutting is
    refused (ValueError): the exports make none."""
    gtype, coords = geometry["type"], geometry["coordinates"]
    if gtype == "Point":
        lon = float(coords[0])
        if -180.0 <= lon <= 180.0:
            return geometry
        return {**geometry, "coordinates": [float(wrap(lon)), *coords[1:]]}
    if gtype in ("LineString", "MultiLineString"):
        lines = [coords] if gtype == "LineString" else coords
        if not any(needs_unwrap(_lons(line)) for line in lines):
            return geometry
        parts = [part for line in lines for part in cut_line(line)]
        if len(parts) == 1:
            return {**geometry, "type": "LineString", "coordinates": parts[0]}
        return {**geometry, "type": "MultiLineString", "coordinates": parts}
    if gtype in ("Polygon", "MultiPolygon"):
        polys = [coords] if gtype == "Polygon" else coords
        if not any(needs_unwrap(_lons(ring)) for rings in polys for ring in rings):
            return geometry
        out: list[list[list[Position]]] = []
        for rings in polys:
            if not any(needs_unwrap(_lons(ring)) for ring in rings):
                out.append(rings)
            elif len(rings) > 1:
                raise ValueError("a polygon with holes across the antimeridian is not cut")
            else:
                out.extend([piece] for piece in cut_ring(rings[0]))
        if len(out) == 1:
            return {**geometry, "type": "Polygon", "coordinates": out[0]}
        return {**geometry, "type": "MultiPolygon", "coordinates": out}
    raise ValueError(f"unsupported geometry {gtype!r}")

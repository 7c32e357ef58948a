"""Longitude arithmetic across the antimeridian: normalising, unwrapping and averaging.

A longitude is an angle: 179.9 and -179.9 deg are 0.2 deg apart, not 359.8, and their mean
is 180, not 0. Everything here keeps longitudes that need no wrapping bit-for-bit as they
are, and shifts the others by whole turns (360 deg): near +-180 that shift is exact in
floating point (Sterbenz), so a point on the antimeridian stays exactly on it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "about",
    "circular_mean",
    "is_longitude",
    "needs_unwrap",
    "unwrap",
    "unwrap_about_mean",
    "wrap",
]


def is_longitude(name: str) -> bool:
    """Whether a channel / output name is a longitude in degrees (``lon_deg``,
    ``impact_lon_deg``, ...)."""
    return name == "lon_deg" or name.endswith("_lon_deg") or name.endswith(".lon_deg")


def wrap(lon: Any) -> np.ndarray:
    """Longitudes normalised into [-180, 180] deg: values already there are returned
    unchanged (+180 stays +180), the others shifted by whole turns (``x - 360 k``, exact
    near +-180; ``(x + 180) % 360 - 180`` would round 180.1 to -179.89999999999998); NaN
    stays NaN."""
    x = np.array(lon, dtype=float)
    out = (x < -180.0) | (x > 180.0)
    if out.any():
        x[out] -= 360.0 * np.round(x[out] / 360.0)
    return x


def unwrap(lon: Any) -> np.ndarray:
    """A sequence of longitudes made continuous: ``lon[i] + 360 n[i]`` with whole turns
    ``n[i]`` (``n[0] = 0``) so that no step between neighbours exceeds 180 deg (the shorter
    way round; a step of exactly 180 is left alone). Non-finite entries are kept and
    skipped: the step is taken between the finite neighbours."""
    x = np.array(lon, dtype=float)
    ok = np.flatnonzero(np.isfinite(x))
    if ok.size < 2:
        return x
    v = x[ok]
    turns = np.concatenate([[0.0], np.cumsum(-np.round(np.diff(v) / 360.0))])
    x[ok] = v + 360.0 * turns
    return x


def needs_unwrap(lon: Any) -> bool:
    """Whether a sequence of longitudes jumps by more than 180 deg between neighbours or
    leaves [-180, 180] (i.e. :func:`unwrap` / :func:`wrap` would change it)."""
    x = np.asarray(lon, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return False
    return bool(np.any(np.abs(np.diff(x)) > 180.0) or x.min() < -180.0 or x.max() > 180.0)


def circular_mean(lon: Any) -> float:
    """The mean direction of longitudes (deg, in (-180, 180]): the direction of the mean
    unit vector. NaN if there is none (no finite value, or the vectors cancel)."""
    x = np.radians(np.asarray(lon, dtype=float))
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan")
    s, c = float(np.mean(np.sin(x))), float(np.mean(np.cos(x)))
    if np.hypot(s, c) < 1e-12:
        return float("nan")
    return float(np.degrees(np.arctan2(s, c)))


def about(lon: Any, ref: float) -> np.ndarray:
    """Longitudes shifted by whole turns into [ref - 180, ref + 180]."""
    x = np.asarray(lon, dtype=float)
    return x + 360.0 * np.round((ref - x) / 360.0)  # type: ignore[no-any-return]


def unwrap_about_mean(lon: Any) -> np.ndarray:
    """A set of longitudes (a footprint, a Monte Carlo output) as one continuous range:
    unchanged when they already span at most 180 deg, else shifted by whole turns to within
    180 deg of their circular mean, so that their linear statistics (mean, spread,
    percentiles, ranks) are those of the points on the globe. Raises ValueError when the set
    has no mean direction (points spread evenly round the globe)."""
    x = np.asarray(lon, dtype=float)
    fin = x[np.isfinite(x)]
    if fin.size == 0 or float(np.ptp(fin)) <= 180.0:
        return x
    ref = circular_mean(fin)
    if not np.isfinite(ref):
        raise ValueError("longitudes spread evenly round the globe have no mean direction")
    return about(x, ref)

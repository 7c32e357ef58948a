"""Local north/east offsets as WGS-84 latitude and longitude, for what the core does not place.

The core gives the latitude and longitude of everything it flies (the ``lat_deg`` / ``lon_deg``
channels, the ``impact_lat_deg`` / ``impact_lon_deg`` summary values), exactly, on every Earth
model; the map exports (:mod:`chutesim.geo.export`) use those. This module places the rest:
shapes given in local metres (a footprint's ellipses and circles, about the mean impact point)
and bare north/east points (about the release point, :func:`release_origin`), with the WGS-84
meridian and prime-vertical radii of curvature at the centre's latitude:

    lat = lat0 + north / M(lat0),   lon = lon0 + east / (N(lat0) cos lat0)

(radians), M = a (1 - e^2) / (1 - e^2 sin^2 lat0)^1.5 and N = a / (1 - e^2 sin^2 lat0)^0.5.
Exact to first order in the distance: 1,014 m north is 1,014 m along the meridian; the
second-order error is below 1 mm at 1 km and 0.1 m at 10 km from the centre.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["WGS84_A_M", "WGS84_F", "local_to_geodetic", "radii_of_curvature_m", "release_origin"]

#: WGS-84 semi-major axis, m, and flattening.
WGS84_A_M = 6_378_137.0
WGS84_F = 1.0 / 298.257223563
_E2 = WGS84_F * (2.0 - WGS84_F)


def radii_of_curvature_m(lat_deg: float) -> tuple[float, float]:
    """(meridian M, prime vertical N) radii of curvature of WGS-84 at a latitude, m."""
    s = math.sin(math.radians(lat_deg))
    w2 = 1.0 - _E2 * s * s
    return WGS84_A_M * (1.0 - _E2) / w2**1.5, WGS84_A_M / math.sqrt(w2)


def release_origin(scenario: Any) -> tuple[float, float]:
    """The release point's (lat_deg, lon_deg): the scenario's ``release.lat_deg`` and
    ``release.lon_deg`` when it has them, else (0, 0)."""
    release = getattr(scenario, "release", None)
    lat = float(getattr(release, "lat_deg", 0.0) or 0.0)
    lon = float(getattr(release, "lon_deg", 0.0) or 0.0)
    return lat, lon


def local_to_geodetic(
    north_m: Any, east_m: Any, lat0_deg: float = 0.0, lon0_deg: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """(lat_deg, lon_deg) of points ``north_m`` / ``east_m`` from (lat0_deg, lon0_deg);
    longitudes wrapped into [-180, 180). Raises ValueError for a point past a pole (a
    latitude beyond +-90 deg: the plane about lat0 cannot place it)."""
    if not -90.0 < lat0_deg < 90.0:
        raise ValueError(f"the release latitude must be inside (-90, 90) deg, got {lat0_deg}")
    m, n = radii_of_curvature_m(lat0_deg)
    north = np.asarray(north_m, dtype=float)
    east = np.asarray(east_m, dtype=float)
    lat = lat0_deg + np.degrees(north / m)
    beyond = np.abs(lat[np.isfinite(lat)])
    if np.any(beyond > 90.0):  # written as is, that would be a latitude beyond the pole
        raise ValueError(
            f"points up to {np.nanmax(np.abs(north)):.6g} m north/south of latitude "
            f"{lat0_deg} deg reach past the pole (latitude {beyond.max():.9g}): the local "
            "plane cannot place them"
        )
    lon = lon0_deg + np.degrees(east / (n * math.cos(math.radians(lat0_deg))))
    return lat, (lon + 180.0) % 360.0 - 180.0

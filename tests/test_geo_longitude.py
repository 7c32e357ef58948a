"""Longitude arithmetic across +-180 deg (:mod:`chutesim.geo.longitude`): whole turns, exact
near the antimeridian."""

from __future__ import annotations

import numpy as np
import pytest

from chutesim.geo.longitude import is_longitude, unwrap, unwrap_about_mean, wrap


def test_longitude_helpers():
    assert wrap([190.0, -180.0, 180.0, -190.0, 540.0, 180.1]).tolist() == [
        -170.0,
        -180.0,
        180.0,
        170.0,
        -180.0,
        180.1 - 360.0,  # a whole turn off, exactly
    ]
    assert unwrap([179.0, -179.0, 179.0]).tolist() == [179.0, 181.0, 179.0]
    assert unwrap_about_mean(np.array([179.0, -179.0, 178.0])).tolist() == [179.0, 181.0, 178.0]
    x = np.array([10.0, -100.0])  # spans at most 180: left as it is
    assert unwrap_about_mean(x) is x
    with pytest.raises(ValueError, match="mean direction"):
        unwrap_about_mean(np.array([0.0, 90.0, 180.0, -90.0]))


def test_longitude_names():
    assert is_longitude("lon_deg") and is_longitude("impact_lon_deg")
    assert is_longitude("release.lon_deg") and not is_longitude("lat_deg")

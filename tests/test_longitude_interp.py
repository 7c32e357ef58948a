"""Longitude channels across +-180 deg: a trajectory's ``interp`` and the comparison with
measured data go the shorter way round (between 179.99 and -179.99 is 180, not 0)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from chutesim import Scenario, simulate
from chutesim.flight.compare import compare, load_measured


def _crossing(dt_out: float = 0.01):
    sc = Scenario.default().with_values(
        {"release.lon_deg": 179.999, "release.lat_deg": 10.0, "release.heading_deg": 90.0}
    )
    return simulate(sc, dt_out=dt_out)


def _circ_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)


def test_interp_of_longitude_across_the_antimeridian():
    traj = _crossing()
    lon, t = traj["lon_deg"], traj.t
    i = int(np.argmax(np.abs(np.diff(lon))))
    assert abs(lon[i + 1] - lon[i]) > 359.0  # the step across the line
    mid = 0.5 * (t[i] + t[i + 1])
    v = traj.interp("lon_deg", mid)
    assert _circ_diff(v, lon[i]) < 1e-4 and abs(v) > 179.999 and -180.0 <= v <= 180.0
    # Elsewhere, and for every other channel, exactly numpy's linear interpolation.
    ts = 0.5 * (t[1:] + t[:-1])
    away = np.abs(np.diff(lon)) < 180.0
    np.testing.assert_array_equal(traj.interp("lon_deg", ts)[away], np.interp(ts, t, lon)[away])
    np.testing.assert_array_equal(traj.interp("lat_deg", ts), np.interp(ts, t, traj["lat_deg"]))


def test_compare_longitude_across_the_antimeridian(tmp_path: Path):
    """'Measured' = the same flight sampled finer: every difference is interpolation error
    (micro-degrees), none the 360 deg of a wrapped longitude."""
    traj, fine = _crossing(0.01), _crossing(0.0025)
    path = tmp_path / "m.csv"
    rows = np.column_stack([fine.t, fine["lon_deg"], fine["lat_deg"]])
    np.savetxt(path, rows, delimiter=",", header="time_s,lon_deg,lat_deg", comments="", fmt="%.17g")
    report = compare(traj, load_measured(path))
    ch = report["lon_deg"]
    assert ch.n == len(fine.t) and ch.max_abs < 1e-6, ch.max_abs
    assert report["lat_deg"].max_abs < 1e-6
    for name, ev in ch.events.items():
        if np.isfinite(ev["diff"]):
            assert abs(ev["diff"]) < 1e-6, name
            assert ev["measured"] == pytest.approx(ev["simulated"], abs=1e-6)

"""Monte Carlo statistics of longitudes across the antimeridian: a footprint straddling +-180
deg has its mean impact longitude near 180, not 0; spreads, percentiles, rank correlations
and the convergence rule see one continuous range. Judged against scipy's circular mean and
against the crossrange, of which the longitude is a linear function on the flat Earth."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from chutesim import Scenario
from chutesim.geo.longitude import wrap
from chutesim.mc import MonteCarlo
from chutesim.mc import statistics as mcst
from chutesim.mc.dispersions import Dispersions


def _deg_diff(a: float, b: float) -> float:
    """|a - b| on the circle, deg."""
    return abs((a - b + 180.0) % 360.0 - 180.0)


def test_the_mean_of_179_9_and_minus_179_9_is_180():
    d = mcst.describe(np.array([179.9, -179.9]), longitude=True)
    assert abs(d["mean"]) == pytest.approx(180.0, abs=1e-12)
    assert d["min"] == 179.9 and d["max"] == -179.9  # westernmost, easternmost
    assert d["std"] == pytest.approx(np.std([179.9, 180.1], ddof=1), rel=1e-12)
    lo, hi = mcst.mean_ci(np.array([179.9, -179.9, 179.95, -179.95]), longitude=True)
    assert lo > 179.0 and hi < -179.0  # the interval runs east across the line
    assert mcst.describe(np.array([179.9, -179.9]))["mean"] == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=300)
@given(
    center=st.floats(-180.0, 180.0),
    offsets=st.lists(st.floats(-0.5, 0.5), min_size=2, max_size=50),
)
def test_longitude_statistics_anywhere(center, offsets):
    """Any small set anywhere on the globe: the mean is scipy's circular mean, the spread and
    percentiles those of the offsets; a set that needs no unwrapping is described exactly as
    plain numbers."""
    off = np.array(offsets)
    lon = wrap(center + off)
    d = mcst.describe(lon, percentiles=(5, 50, 95), longitude=True)
    circ = float(stats.circmean(lon, high=180.0, low=-180.0))
    assert _deg_diff(d["mean"], circ) < 1e-4  # the circular mean: equal to O(spread^3)
    assert _deg_diff(d["mean"], center + float(np.mean(off))) < 1e-9
    assert d["std"] == pytest.approx(float(np.std(off, ddof=1)), rel=1e-6, abs=1e-9)
    for q in (5, 50, 95):
        assert _deg_diff(d[f"p{q}"], center + float(np.percentile(off, q))) < 1e-9
    assert _deg_diff(d["min"], center + off.min()) < 1e-9
    assert _deg_diff(d["max"], center + off.max()) < 1e-9
    for k in ("mean", "min", "max", "p5", "p50", "p95"):
        assert -180.0 <= d[k] <= 180.0
    if np.ptp(lon) <= 180.0:
        assert d == mcst.describe(lon, percentiles=(5, 50, 95))


@pytest.fixture(scope="module")
def straddling():
    """A Monte Carlo released at 179.99999 deg flying north: impacts on both sides of +-180."""
    sc = Scenario.default().with_values({"release.lon_deg": 179.99999, "release.lat_deg": 10.0})
    mc = MonteCarlo(sc, Dispersions.default(), seed=1)
    res = mc.run(40, threads=2)
    lon = res["impact_lon_deg"][res.ok]
    assert lon.min() < -179.9999 and lon.max() > 179.9999
    return mc, res


def test_mc_statistics_of_impact_longitude_across_the_line(straddling):
    mc, res = straddling
    ok = res.ok
    s = res.statistics(ci=("impact_lon_deg",))["impact_lon_deg"]
    lon = res["impact_lon_deg"][ok]
    circ = float(stats.circmean(lon, high=180.0, low=-180.0))
    assert _deg_diff(s["mean"], circ) < 1e-9 and abs(s["mean"]) > 179.999
    # East of the release is crossrange on a northward flight: lon = lon0 + y / (N cos lat0).
    y = res["impact_crossrange_m"][ok]
    assert s["std"] == pytest.approx(
        np.degrees(np.std(y, ddof=1) / 6_378_137.0 / np.cos(np.radians(10.0))), rel=2e-3
    )
    lo, hi = s["mean_ci"]
    assert _deg_diff(lo, s["mean"]) < 1e-3 and _deg_diff(hi, s["mean"]) < 1e-3 and lo > 0 > hi


def test_mc_rank_correlation_of_impact_longitude_is_that_of_the_crossrange(straddling):
    """Longitude increases with crossrange (east) here: its ranks, and so its Spearman
    correlations with every input, are the crossrange's."""
    _, res = straddling
    sens = res.sensitivity(outputs=["impact_lon_deg", "impact_crossrange_m"])
    for inp, row in sens.items():
        assert row["impact_lon_deg"] == pytest.approx(row["impact_crossrange_m"], abs=1e-12), inp


def test_convergence_on_impact_longitude(straddling):
    mc, _ = straddling
    res = mc.run_until_converged("impact_lon_deg", tol=1.0, min_n=40, max_n=40, threads=2)
    value = res.convergence["history"][-1]["value"]
    assert abs(value) > 179.999


def test_histogram_of_impact_longitude_is_one_clump(straddling):
    _, res = straddling
    fig = res.plot_histograms(["impact_lon_deg"])
    ax = fig.axes[0]
    lo, hi = ax.get_xlim()
    assert hi - lo < 0.01 and "continuous" in ax.get_xlabel()

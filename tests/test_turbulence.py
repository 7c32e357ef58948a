"""Turbulence: the gust field the core adds to the wind, against MIL-HDBK-1797's intensities
and spectra (an independent implementation of the formulas here), over many realisations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from chutesim import Scenario, _core, simulate
from chutesim.errors import ScenarioError

FT = 0.3048
KT = 1852.0 / 3600.0
# MIL-F-8785C fig. 7 / MIL-HDBK-1797 fig. 266 (ft/s) at these altitudes (ft): the light
# (1e-2) and moderate (1e-3) curves.
POE_ALT = [500, 1750, 3750, 7500, 15000, 25000]
POE = {"light": [6.6, 6.9, 7.4, 6.7, 4.6, 2.7], "moderate": [8.6, 9.6, 10.6, 10.1, 8.0, 6.6]}
W20 = {"light": 15.0, "moderate": 30.0, "severe": 45.0}


def mil_sigma_and_scale(h_m: float, severity: str, kind: str) -> tuple[float, float]:
    """sigma_u (m/s) and L_u (m) of MIL-HDBK-1797 at h above ground."""
    h = max(h_m / FT, 10.0)
    high_l = 1750.0 if kind == "dryden" else 2500.0

    def low(h: float) -> tuple[float, float]:
        f = 0.177 + 0.000823 * h
        return 0.1 * W20[severity] * KT / f**0.4, h / f**1.2 * FT

    def high(h: float) -> tuple[float, float]:
        return float(np.interp(h, POE_ALT, POE[severity])) * FT, high_l * FT

    if h <= 1000:
        return low(h)
    if h >= 2000:
        return high(h)
    (s0, l0), (s1, l1) = low(1000.0), high(2000.0)
    t = (h - 1000.0) / 1000.0
    return s0 + t * (s1 - s0), l0 + t * (l1 - l0)


def band_fraction(kind: str) -> float:
    """The share of the unit spectrum the field carries (kappa in [1e-3, 1e2])."""
    k = np.logspace(-3, 2, 200_001)
    if kind == "dryden":
        s = (1 + 3 * k**2) / (math.pi * (1 + k**2) ** 2)
    else:
        x2 = (1.339 * k) ** 2
        s = (1 + 8 / 3 * x2) / (math.pi * (1 + x2) ** (11 / 6))
    return float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(k)))


def gusts(kind: str, severity: str, alts: list[float], n: int, release_m: float = 60.0):
    base = Scenario.default().with_value("release.alt_m", release_m)
    out = np.empty((n, 2, len(alts)))
    for r in range(n):
        sc = base.with_value(
            "environment.turbulence",
            {"kind": kind, "severity": severity, "seed": 77, "realization": r},
        )
        p = _core.environment_profile(sc.to_json(), alts)
        out[r, 0], out[r, 1] = p["wind_north_mps"], p["wind_east_mps"]
    return out


@pytest.mark.parametrize("kind", ["dryden", "von_karman"])
def test_gust_variance_is_the_models(kind: str):
    # 400 realisations (800 samples per altitude counting both components): the variance is
    # estimated to 5 % (1 sigma), checked to 15 %, at low, transition and high altitude.
    alts = [5.0, 60.0, 200.0, 450.0, 1500.0]
    g = gusts(kind, "moderate", alts, 400, release_m=1500.0)
    var = np.mean(g**2, axis=(0, 1))
    frac = band_fraction(kind)
    for j, h in enumerate(alts):
        sigma, _ = mil_sigma_and_scale(h, "moderate", kind)
        assert var[j] == pytest.approx(frac * sigma**2, rel=0.15), h
    # Zero mean, north and east uncorrelated.
    assert abs(np.mean(g[:, 0, 1] * g[:, 1, 1])) < 0.15 * var[1]


def test_gust_correlation_follows_the_scale_length():
    # Along the altitude, the Dryden lateral correlation at separation d is
    # rho(d) = exp(-d/L) (1 - d/(2 L)): 0 at d = 2 L, negative beyond. At 1500 m (L = 533 m).
    h0 = 1500.0
    _, L = mil_sigma_and_scale(h0, "light", "dryden")
    seps = [0.25 * L, 0.5 * L, 2.0 * L]
    g = gusts("dryden", "light", [h0, *(h0 + d for d in seps)], 500, release_m=3500.0)
    sig = [mil_sigma_and_scale(h, "light", "dryden")[0] for h in [h0, *(h0 + d for d in seps)]]
    x = g / np.array(sig)  # unit variance
    v0 = np.mean(x[:, :, 0] ** 2)
    for j, d in enumerate(seps, start=1):
        rho = np.mean(x[:, :, 0] * x[:, :, j]) / v0
        want = math.exp(-d / L) * (1 - d / (2 * L))
        assert rho == pytest.approx(want, abs=0.08), d


def test_turbulence_adds_to_the_wind_and_is_reproducible():
    wind = {"alt_m": [0.0, 100.0], "north_mps": [3.0, 5.0], "east_mps": [-1.0, 1.0]}
    sc = Scenario.default().with_values(
        {"environment.wind": wind, "environment.turbulence": {"kind": "von_karman", "seed": 3}}
    )
    calm = Scenario.default().with_values(
        {"environment.turbulence": {"kind": "von_karman", "seed": 3}}
    )
    alts = [0.0, 17.0, 50.0, 99.0]
    a = _core.environment_profile(sc.to_json(), alts)
    b = _core.environment_profile(calm.to_json(), alts)
    for j, h in enumerate(alts):
        assert a["wind_north_mps"][j] == pytest.approx(3.0 + 0.02 * h + b["wind_north_mps"][j])
        assert a["wind_east_mps"][j] == pytest.approx(-1.0 + 0.02 * h + b["wind_east_mps"][j])
    assert _core.environment_profile(sc.to_json(), alts) == a
    t1, t2 = simulate(sc), simulate(sc)
    assert t1.summary()["impact_crossrange_m"] == t2.summary()["impact_crossrange_m"]


def test_bad_turbulence_names_the_field():
    with pytest.raises(ScenarioError) as info:
        Scenario.default().with_value("environment.turbulence", {"kind": "gusty"})
    assert info.value.field == "environment.turbulence.kind"
    with pytest.raises(ScenarioError) as info:
        Scenario.default().with_value(
            "environment.turbulence", {"kind": "dryden", "wind_speed_20ft_mps": -1.0}
        )
    assert info.value.field == "environment.turbulence.wind_speed_20ft_mps"

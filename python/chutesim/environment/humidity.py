"""Moist air from a sounding's humidity: the vapour pressure of a dew point, a relative humidity
or a mixing ratio, and the virtual temperature the core's density takes.

- Saturation vapour pressure over liquid water: Bolton (1980, Mon. Wea. Rev. 108, eq. 10),
  e_s(T) = 611.2 Pa exp(17.67 (T - 273.15 K) / (T - 29.65 K)), MetPy's formula up to 1.5
  (MetPy 1.7 uses Ambaum's (2020) integral of Clausius-Clapeyron instead: within 0.3 % of
  Bolton from -40 C to +30 C, which moves a virtual temperature by less than 5e-5).
- A dew point T_d gives e = e_s(T_d); a relative humidity RH (a fraction, over water) gives
  e = RH e_s(T); a mixing ratio w (kg/kg) gives e = p w / (eps + w).
- The virtual temperature: T_v = T / (1 - (e / p) (1 - eps)) (MetPy's
  ``virtual_temperature`` of the mixing ratio eps e / (p - e), the same expression), with
  eps = M_w / M_d = 18.015268 / 28.96546, MetPy's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "EPSILON",
    "saturation_vapour_pressure_pa",
    "vapour_pressure_pa",
    "virtual_temperature_k",
]

FloatArray = npt.NDArray[np.float64]

#: Molar mass of water over that of dry air (MetPy's ``epsilon``).
EPSILON = 18.015268 / 28.96546


def saturation_vapour_pressure_pa(t_k: Any) -> FloatArray:
    """Bolton's (1980) saturation vapour pressure over liquid water at ``t_k`` (K), Pa."""
    t = np.asarray(t_k, dtype=float)
    return 611.2 * np.exp(17.67 * (t - 273.15) / (t - 29.65))


def vapour_pressure_pa(
    pressure_pa: Any,
    temperature_k: Any,
    *,
    dew_point_k: Any = None,
    relative_humidity: Any = None,
    mixing_ratio: Any = None,
) -> FloatArray:
    """The water vapour pressure per level (Pa; NaN where no humidity is given) from the first
    humidity given at the level, in the order dew point (K), mixing ratio (kg/kg), relative
    humidity (a fraction)."""
    p = np.asarray(pressure_pa, dtype=float)
    t = np.asarray(temperature_k, dtype=float)
    e = np.full(np.shape(p), np.nan)
    with np.errstate(invalid="ignore", over="ignore"):
        if relative_humidity is not None:
            e = np.asarray(relative_humidity, dtype=float) * saturation_vapour_pressure_pa(t)
        if mixing_ratio is not None:
            w = np.asarray(mixing_ratio, dtype=float)
            e = np.where(np.isfinite(w), p * w / (EPSILON + w), e)
        if dew_point_k is not None:
            td = np.asarray(dew_point_k, dtype=float)
            e = np.where(np.isfinite(td), saturation_vapour_pressure_pa(td), e)
    return np.asarray(e, dtype=float)


def virtual_temperature_k(temperature_k: Any, pressure_pa: Any, vapour_pa: Any) -> FloatArray:
    """Moist air's virtual temperature, K: T / (1 - (e/p) (1 - eps))."""
    t = np.asarray(temperature_k, dtype=float)
    x = np.asarray(vapour_pa, dtype=float) / np.asarray(pressure_pa, dtype=float)
    return np.asarray(t / (1.0 - x * (1.0 - EPSILON)), dtype=float)

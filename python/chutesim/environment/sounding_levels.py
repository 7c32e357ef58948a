"""From a file's levels, as read, to the profile the core flies (:class:`Sounding`).

Every reader hands over one entry per level of the file (NaN where the file gives no value),
with the level's line number, and :func:`build_profile` decides, the same way for every format:

- Thermodynamic levels are those with height, pressure and temperature. Ordered by height (a
  height given twice keeps its first level), their pressure must not rise with height; two
  levels may share a pressure (a listing rounds to 0.1 hPa, so levels a few metres apart can):
  the heights decide. A rise is an error naming the file and both lines.
- The wind of the thermodynamic levels that have one is put on all of them (linear in altitude,
  the end values held).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from chutesim.environment.sounding_origin import Origin
from chutesim.environment.sounding_profile import Sounding, wind_components

__all__ = ["Levels", "build_profile"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def _nan(n: int) -> FloatArray:
    return np.full(n, np.nan)


@dataclass
class Levels:
    """A file's levels as read (one entry per level, NaN where not given): ``line`` (1-based
    line of the level in the file; 0 if unknown), geometric altitude above MSL, pressure,
    temperature, and the wind toward which the air moves (north, east)."""

    line: IntArray
    alt_msl_m: FloatArray
    pressure_pa: FloatArray
    temperature_k: FloatArray
    wind_north_mps: FloatArray = field(default_factory=lambda: _nan(0))
    wind_east_mps: FloatArray = field(default_factory=lambda: _nan(0))

    @classmethod
    def of(
        cls,
        line: Any,
        alt_msl_m: Any,
        pressure_pa: Any,
        temperature_k: Any,
        *,
        from_deg: Any = None,
        speed_mps: Any = None,
        north: Any = None,
        east: Any = None,
    ) -> Levels:
        """Levels from columns (``None``: the file has no such column); the wind either
        meteorological (``from_deg`` and ``speed_mps``) or as components."""
        z = np.asarray(alt_msl_m, dtype=float)
        n = z.size

        def col(v: Any) -> FloatArray:
            return _nan(n) if v is None else np.asarray(v, dtype=float)

        if from_deg is not None and speed_mps is not None:
            north, east = wind_components(from_deg, speed_mps)
        lines = np.zeros(n, dtype=np.int64) if line is None else np.asarray(line, dtype=np.int64)
        return cls(lines, z, col(pressure_pa), col(temperature_k), col(north), col(east))


def build_profile(lv: Levels, origin: Origin) -> Sounding:
    """The profile of ``lv`` (see the module docs); errors name ``origin``'s file and line."""
    z, p, t = lv.alt_msl_m, lv.pressure_pa, lv.temperature_k
    thermo = _ordered(z, np.isfinite(z) & np.isfinite(p) & np.isfinite(t))
    if thermo.size < 2:
        raise origin.error("fewer than two levels with height, pressure and temperature")
    _check_pressure(thermo, z, p, lv.line, origin)
    cold = thermo[t[thermo] <= 0]
    if cold.size:
        raise origin.error("a temperature is at or below 0 K", int(lv.line[cold[0]]) or None)
    wn, we = _wind(lv, thermo)
    return Sounding(
        z[thermo].copy(), t[thermo].copy(), p[thermo].copy(), wn, we, origin.tag or origin.file
    )


def _ordered(z: FloatArray, mask: Any) -> IntArray:
    """Indices of the levels in ``mask`` ordered by height; a repeated height keeps its first
    level (in file order)."""
    idx = np.flatnonzero(mask)
    idx = idx[np.argsort(z[idx], kind="stable")]
    keep = np.concatenate([[True], np.diff(z[idx]) > 0]) if idx.size else np.zeros(0, bool)
    return np.asarray(idx[keep], dtype=np.int64)


def _check_pressure(
    idx: IntArray, z: FloatArray, p: FloatArray, line: IntArray, origin: Origin
) -> None:
    rise = np.flatnonzero(np.diff(p[idx]) > 0)
    if rise.size:
        lo, hi = idx[rise[0]], idx[rise[0] + 1]
        below = f" (line {line[lo]})" if line[lo] else ""
        raise origin.error(
            f"the pressure rises with height: {p[hi] / 100:.6g} hPa at {z[hi]:.1f} m, above "
            f"{p[lo] / 100:.6g} hPa at {z[lo]:.1f} m{below}",
            int(line[hi]) or None,
        )


def _wind(lv: Levels, thermo: IntArray) -> tuple[FloatArray | None, FloatArray | None]:
    if lv.wind_north_mps.size == 0:
        return None, None
    n, e = lv.wind_north_mps[thermo], lv.wind_east_mps[thermo]
    has = np.isfinite(n) & np.isfinite(e)
    if not has.any():
        return None, None
    zt = lv.alt_msl_m[thermo]
    return np.interp(zt, zt[has], n[has]), np.interp(zt, zt[has], e[has])

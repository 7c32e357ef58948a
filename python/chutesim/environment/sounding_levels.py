"""From a file's levels, as read, to the profile the core flies (:class:`Sounding`).

Every reader hands over one entry per level of the file (NaN where the file gives no value),
with the level's line number, and :func:`build_profile` decides, the same way for every format:

- Thermodynamic levels are those with height, pressure and temperature. Ordered by height (a
  height given twice keeps its first level), their pressure must not rise with height; two
  levels may share a pressure (a listing rounds to 0.1 hPa, so levels a few metres apart can):
  the heights decide. A rise is an error naming the file and both lines.
- A level with a pressure but no height (a wind level reported by pressure alone, a
  thermodynamic level without its height) gets its height from the thermodynamic levels
  around it, by the hypsometric equation (:func:`_heights_from_pressure`: the virtual
  temperature linear in ln p between the two neighbours, the layer's residual shared so that
  both neighbours' heights are met). Outside their pressures it has no height and is left out.
- The wind is kept on its own levels (every level with a height and a wind, thermodynamic or
  not): when some of them are not thermodynamic levels (IGRA 2's wind-only records), the
  profile carries the wind's own grid (``wind_alt_msl_m``) and the core interpolates the wind
  on it. When they all are, the wind goes onto the thermodynamic grid (linear, the end values
  held) as before.
- Humidity (a vapour pressure per level, from the file's dew point, relative humidity or mixing
  ratio) gives the virtual temperature (:mod:`chutesim.environment.humidity`); a level without
  humidity is taken as dry (T_v = T), and a profile without any humidity is dry air.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from chutesim.environment.humidity import virtual_temperature_k
from chutesim.environment.sounding_origin import Origin
from chutesim.environment.sounding_profile import (
    G0_MPS2,
    R_AIR,
    Sounding,
    geometric_from_geopotential_m,
    geopotential_from_geometric_m,
    wind_components,
)

__all__ = ["Levels", "build_profile"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def _nan(n: int) -> FloatArray:
    return np.full(n, np.nan)


@dataclass
class Levels:
    """A file's levels as read (one entry per level, NaN where not given): ``line`` (1-based
    line of the level in the file; 0 if unknown), geometric altitude above MSL, pressure,
    temperature, water vapour pressure, a virtual temperature given as such, and the wind toward
    which the air moves (north, east)."""

    line: IntArray
    alt_msl_m: FloatArray
    pressure_pa: FloatArray
    temperature_k: FloatArray
    vapour_pa: FloatArray = field(default_factory=lambda: _nan(0))
    virtual_k: FloatArray = field(default_factory=lambda: _nan(0))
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
        vapour_pa: Any = None,
        virtual_k: Any = None,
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
        return cls(
            lines,
            z,
            col(pressure_pa),
            col(temperature_k),
            col(vapour_pa),
            col(virtual_k),
            col(north),
            col(east),
        )


def build_profile(lv: Levels, origin: Origin) -> Sounding:
    """The profile of ``lv`` (see the module docs); errors name ``origin``'s file and line."""
    z = lv.alt_msl_m.copy()
    p, t = lv.pressure_pa, lv.temperature_k
    anchors = _ordered(z, np.isfinite(z) & np.isfinite(p) & np.isfinite(t))
    _check_pressure(anchors, z, p, lv.line, origin)
    _heights_from_pressure(z, p, _level_virtual_temperature(lv), anchors)
    thermo = _ordered(z, np.isfinite(z) & np.isfinite(p) & np.isfinite(t))
    if thermo.size < 2:
        raise origin.error("fewer than two levels with height, pressure and temperature")
    _check_pressure(thermo, z, p, lv.line, origin)
    cold = thermo[t[thermo] <= 0]
    if cold.size:
        raise origin.error("a temperature is at or below 0 K", int(lv.line[cold[0]]) or None)
    zt = z[thermo]
    tv = _virtual_temperature(lv, thermo, origin)
    wn, we, wind_alt = _wind(lv, z, zt)
    return Sounding(
        zt, t[thermo].copy(), p[thermo].copy(), wn, we, origin.tag or origin.file, tv, wind_alt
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


def _heights_from_pressure(z: FloatArray, p: FloatArray, tv: FloatArray, anchors: IntArray) -> None:
    """Fills in (in place) the height of each level with a pressure and no height that lies
    between the pressures of the ``anchors`` (height-ordered thermodynamic levels), from the
    hypsometric equation between its two neighbours i (below) and j (above), in geopotential
    height H: H = H_i + (R/g0) int T_v dln p from p_i, T_v linear in ln p (through the level's
    own T_v if it has a temperature), plus the share ln(p_i/p)/ln(p_i/p_j) of the layer's
    residual (H_j minus the same integral to p_j), so that the relation meets both neighbours'
    reported heights."""
    need = np.flatnonzero(~np.isfinite(z) & np.isfinite(p) & (p > 0))
    if need.size == 0 or anchors.size < 2:
        return
    x = -np.log(p[anchors])  # non-decreasing with height
    # Of levels sharing a pressure the lowest is the neighbour (x strictly increasing).
    first = np.concatenate([[True], np.diff(x) > 0])
    x, a = x[first], anchors[first]
    if x.size < 2:
        return
    h = geopotential_from_geometric_m(z[a])
    ta = tv[a]
    q = -np.log(p[need])
    inside = (q >= x[0]) & (q <= x[-1])
    need, q = need[inside], q[inside]
    i = np.clip(np.searchsorted(x, q, side="right") - 1, 0, x.size - 2)
    span, part = x[i + 1] - x[i], q - x[i]
    t_level = np.where(np.isfinite(tv[need]), tv[need], ta[i] + (ta[i + 1] - ta[i]) * part / span)
    rg = R_AIR / G0_MPS2
    below = rg * 0.5 * (ta[i] + t_level) * part
    layer = below + rg * 0.5 * (t_level + ta[i + 1]) * (span - part)
    z[need] = geometric_from_geopotential_m(h[i] + below + part / span * (h[i + 1] - h[i] - layer))


def _level_virtual_temperature(lv: Levels) -> FloatArray:
    """Each level's virtual temperature (its temperature without humidity; NaN without
    temperature), for the heights from pressure."""
    t, p = lv.temperature_k, lv.pressure_pa
    if lv.virtual_k.size and np.isfinite(lv.virtual_k).any():
        return np.where(np.isfinite(lv.virtual_k), lv.virtual_k, t)
    if not lv.vapour_pa.size:
        return t
    with np.errstate(invalid="ignore", divide="ignore"):
        wet = np.isfinite(lv.vapour_pa) & (lv.vapour_pa >= 0) & (lv.vapour_pa < p)
        return np.where(wet, virtual_temperature_k(t, p, np.where(wet, lv.vapour_pa, 0.0)), t)


def _virtual_temperature(lv: Levels, thermo: IntArray, origin: Origin) -> FloatArray | None:
    t, p = lv.temperature_k[thermo], lv.pressure_pa[thermo]
    given = lv.virtual_k[thermo] if lv.virtual_k.size else _nan(thermo.size)
    if np.isfinite(given).any():
        return np.where(np.isfinite(given), given, t)
    e = lv.vapour_pa[thermo] if lv.vapour_pa.size else _nan(thermo.size)
    has = np.isfinite(e)
    if not has.any():
        return None
    bad = np.flatnonzero(has & ((e < 0) | (e >= p)))
    if bad.size:
        k = bad[0]
        raise origin.error(
            f"the humidity gives a water vapour pressure of {e[k]:.6g} Pa, not between 0 and "
            f"the pressure {p[k]:.6g} Pa",
            int(lv.line[thermo[k]]) or None,
        )
    return np.where(has, virtual_temperature_k(t, p, np.where(has, e, 0.0)), t)


def _wind(
    lv: Levels, z: FloatArray, zt: FloatArray
) -> tuple[FloatArray | None, FloatArray | None, FloatArray | None]:
    n, e = lv.wind_north_mps, lv.wind_east_mps
    if n.size == 0:
        return None, None, None
    idx = _ordered(z, np.isfinite(z) & np.isfinite(n) & np.isfinite(e))
    if idx.size == 0:
        return None, None, None
    zw, nw, ew = z[idx], n[idx], e[idx]
    if np.isin(zw, zt).all():
        return np.interp(zt, zw, nw), np.interp(zt, zw, ew), None
    return nw.copy(), ew.copy(), zw.copy()

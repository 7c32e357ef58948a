"""A sounding's profile as the core receives it, and the conversions every reader shares:
geopotential to geometric height, the meteorological wind to (north, east) components, and the
core's interpolation between levels (for resampling a profile onto another grid)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from chutesim.constants import G0_MPS2, R0_M, R_AIR_J_KG_K

__all__ = [
    "G0_MPS2",
    "R0_M",
    "Sounding",
    "geometric_from_geopotential_m",
    "geopotential_from_geometric_m",
    "wind_components",
    "wind_from_components",
]

FloatArray = npt.NDArray[np.float64]

#: The core's gas constant of dry air (US76's R* / M0), J/(kg K).
R_AIR = R_AIR_J_KG_K


@dataclass(frozen=True, eq=False)
class Sounding:
    """A profile as the core receives it: levels ordered by increasing ``alt_msl_m``
    (geometric, m above MSL), ``temperature_k``, ``pressure_pa`` and the wind toward which the
    air moves (``wind_north_mps``, ``wind_east_mps``; both ``None`` if the file has none).

    ``virtual_temperature_k`` (one per level, or ``None``: dry air) is moist air's virtual
    temperature, which the core's density, speed of sound and hydrostatic layers use.
    ``wind_alt_msl_m`` is the wind's own grid when it was measured at other levels than the
    temperature (``None``: the wind is on ``alt_msl_m``)."""

    alt_msl_m: FloatArray
    temperature_k: FloatArray
    pressure_pa: FloatArray
    wind_north_mps: FloatArray | None = None
    wind_east_mps: FloatArray | None = None
    source: str = ""
    virtual_temperature_k: FloatArray | None = None
    wind_alt_msl_m: FloatArray | None = None

    @property
    def wind_grid_m(self) -> FloatArray:
        """The altitudes (m above MSL) of the wind's values."""
        return self.alt_msl_m if self.wind_alt_msl_m is None else self.wind_alt_msl_m

    def atmosphere_dict(self, blend_depth_m: float | None = None) -> dict[str, Any]:
        """The scenario's ``environment.atmosphere`` table of this profile."""
        out: dict[str, Any] = {
            "kind": "sounding",
            "alt_m": self.alt_msl_m.tolist(),
            "temperature_k": self.temperature_k.tolist(),
            "pressure_pa": self.pressure_pa.tolist(),
        }
        if self.virtual_temperature_k is not None:
            out["virtual_temperature_k"] = self.virtual_temperature_k.tolist()
        if self.wind_north_mps is not None and self.wind_east_mps is not None:
            if self.wind_alt_msl_m is not None:
                out["wind_alt_m"] = self.wind_alt_msl_m.tolist()
            out["wind_north_mps"] = self.wind_north_mps.tolist()
            out["wind_east_mps"] = self.wind_east_mps.tolist()
        if blend_depth_m is not None:
            out["blend_depth_m"] = float(blend_depth_m)
        if self.source:
            out["source"] = self.source
        return out

    def on_grid(self, alt_msl_m: Any) -> Sounding:
        """This profile at other altitudes (inside its range): temperature, virtual temperature
        and wind linear (the wind from its own levels, its ends held), pressure hydrostatic
        through the linear (virtual) temperature as the core interpolates it (corrected to each
        layer's measured pressures), so the resampled profile is what the core would fly."""
        z = np.asarray(alt_msl_m, dtype=float)
        lo, hi = self.alt_msl_m[0], self.alt_msl_m[-1]
        if z.size == 0 or z.min() < lo - 1e-9 or z.max() > hi + 1e-9:
            raise ValueError(f"grid must lie within the sounding's levels [{lo}, {hi}] m")
        t = np.interp(z, self.alt_msl_m, self.temperature_k)
        tv = None
        if self.virtual_temperature_k is not None:
            tv = np.interp(z, self.alt_msl_m, self.virtual_temperature_k)
        hydro_t = self.temperature_k if tv is None else self.virtual_temperature_k
        assert hydro_t is not None
        p = _hydrostatic_interp(z, self.alt_msl_m, hydro_t, self.pressure_pa)
        wn = we = None
        if self.wind_north_mps is not None and self.wind_east_mps is not None:
            wn = np.interp(z, self.wind_grid_m, self.wind_north_mps)
            we = np.interp(z, self.wind_grid_m, self.wind_east_mps)
        return Sounding(z.copy(), t, p, wn, we, self.source, tv)


def _hydrostatic_interp(z: FloatArray, zk: FloatArray, tk: FloatArray, pk: FloatArray) -> Any:
    """The core's pressure interpolation (``physics::sounding``) at ``z`` inside the levels
    ``zk`` of (virtual) temperature ``tk`` and pressure ``pk``."""
    i = np.clip(np.searchsorted(zk, z, side="right") - 1, 0, len(zk) - 2)
    dz = zk[i + 1] - zk[i]
    t = (z - zk[i]) / dz
    t0, dt = tk[i], tk[i + 1] - tk[i]
    lp0, lp1 = np.log(pk[i]), np.log(pk[i + 1])

    def ratio(frac: Any) -> Any:
        with np.errstate(divide="ignore", invalid="ignore"):
            k = -G0_MPS2 * dz / (R_AIR * dt)
            grad = k * np.log1p(frac * dt / t0)
        iso = -G0_MPS2 * frac * dz / (R_AIR * t0)
        return np.where(dt == 0.0, iso, grad)

    residual = lp1 - lp0 - ratio(1.0)
    return np.exp(lp0 + ratio(t) + t * residual)


def wind_components(from_deg: Any, speed: Any) -> tuple[FloatArray, FloatArray]:
    """(north, east) components TOWARD which the air moves, of a meteorological wind blowing
    FROM ``from_deg`` (clockwise from north) at ``speed`` (any unit; the result has it)."""
    d = np.radians(np.asarray(from_deg, dtype=float))
    v = np.asarray(speed, dtype=float)
    return -v * np.cos(d), -v * np.sin(d)


def wind_from_components(north: Any, east: Any) -> tuple[FloatArray, FloatArray]:
    """The meteorological (from-direction in [0, 360) deg, speed) of (north, east) components
    toward which the air moves; the inverse of :func:`wind_components` (a calm wind is from 0)."""
    n, e = np.asarray(north, dtype=float), np.asarray(east, dtype=float)
    speed = np.hypot(n, e)
    from_deg = np.mod(np.degrees(np.arctan2(-e, -n)), 360.0)
    return np.where(speed > 0, from_deg, 0.0), speed


def geometric_from_geopotential_m(h_m: Any) -> FloatArray:
    """Geometric altitude of a geopotential height, m: Z = r0 H / (r0 - H) (US76)."""
    h = np.asarray(h_m, dtype=float)
    return R0_M * h / (R0_M - h)


def geopotential_from_geometric_m(z_m: Any) -> FloatArray:
    """Geopotential height of a geometric altitude, m: H = r0 Z / (r0 + Z) (US76)."""
    z = np.asarray(z_m, dtype=float)
    return R0_M * z / (R0_M + z)

"""Reanalysis and forecast profiles (NetCDF, or GRIB through cfgrib) read with xarray.

An optional extra: ``pip install "chutesim[netcdf]"`` (xarray and h5netcdf; GRIB files also
need ``cfgrib``). :func:`read_netcdf` opens a file with :func:`xarray.open_dataset`,
:func:`profiles_from_dataset` takes any :class:`xarray.Dataset` (one opened from GRIB by
cfgrib, a THREDDS/OPeNDAP subset, ...). The column nearest to a latitude/longitude (default
the scenario's release point, :func:`chutesim.geo.coords.release_origin`) at the time nearest to
``time`` (default the first) becomes one :class:`chutesim.environment.soundings.Sounding` per
ensemble member (a single one without a member dimension).

Variables are recognised by their CF ``standard_name`` or the usual short names (ERA5, GFS,
CMIP):

- temperature: ``air_temperature`` / ``t``, ``ta``, ``temperature`` (K, or C by ``units``);
- wind: ``eastward_wind`` / ``u``, ``ua`` and ``northward_wind`` / ``v``, ``va`` (m/s): the
  components of the velocity of the air, so north = v and east = u;
- height: ``geopotential`` / ``z`` (m^2/s^2, divided by g0 = 9.80665), ``geopotential_height``
  / ``zg``, ``gh`` (m), both converted to geometric altitude as soundings are; or a geometric
  ``altitude`` / ``height`` above MSL;
- pressure: the vertical coordinate of pressure levels (``level``, ``isobaricInhPa``,
  ``plev``, ``pressure_level``, ``pressure``; hPa or Pa by its ``units``), or a pressure
  variable (``air_pressure`` / ``pres``, ``p``) on model levels;
- ensemble members: a dimension ``number``, ``member``, ``realization`` or ``ensemble``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from chutesim.constants import G0_MPS2
from chutesim.environment.soundings import (
    Sounding,
    geometric_from_geopotential_m,
    profile_from_columns,
)
from chutesim.errors import ScenarioError

__all__ = ["MEMBER_DIMS", "profiles_from_dataset", "read_netcdf"]

MEMBER_DIMS = ("number", "member", "realization", "ensemble", "ens")
_LEVEL_DIMS = ("level", "isobaricInhPa", "plev", "pressure_level", "pressure", "lev")
_LAT = ("latitude", "lat")
_LON = ("longitude", "lon")
_TIME = ("time", "valid_time")


def _need_xarray() -> Any:
    try:
        import xarray as xr
    except ImportError as exc:
        raise ImportError(
            "reading NetCDF/GRIB profiles needs xarray: pip install 'chutesim[netcdf]'"
        ) from exc
    return xr


def _find(ds: Any, standard: Sequence[str], names: Sequence[str]) -> Any:
    for v in ds.data_vars.values():
        if v.attrs.get("standard_name") in standard:
            return v
    for n in names:
        if n in ds.variables:
            return ds[n]
    return None


def _err(source: str, reason: str) -> ScenarioError:
    return ScenarioError.invalid("environment.atmosphere.file", source, reason)


def _pressure_pa(values: Any, units: str) -> np.ndarray:
    u = units.strip().lower()
    v = np.asarray(values, dtype=float)
    if u in ("hpa", "mbar", "millibar", "mb"):
        return v * 100.0
    if u in ("pa", "pascal"):
        return v
    if u == "kpa":
        return v * 1000.0
    # No units: pressure levels are hPa when the largest is below 1100.
    return v * 100.0 if np.nanmax(v) < 1100.0 else v


def _temperature_k(values: Any, units: str) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    return v + 273.15 if units.strip().lower() in ("c", "degc", "celsius", "deg_c") else v


def _select_column(ds: Any, lat_deg: float | None, lon_deg: float | None, time: Any) -> Any:
    for names, target in ((_LAT, lat_deg), (_LON, lon_deg)):
        name = next((n for n in names if n in ds.dims or n in ds.coords), None)
        if name is None or name not in ds.dims:
            continue
        coord = np.asarray(ds[name].values, dtype=float)
        want = 0.0 if target is None else float(target)
        if names is _LON:
            d = np.abs((coord - want + 180.0) % 360.0 - 180.0)
        else:
            d = np.abs(coord - want)
        ds = ds.isel({name: int(np.argmin(d))})
    tname = next((n for n in _TIME if n in ds.dims), None)
    if tname is not None:
        if time is None:
            ds = ds.isel({tname: 0})
        else:
            ds = ds.sel({tname: np.datetime64(time)}, method="nearest")
    return ds


def profiles_from_dataset(
    ds: Any,
    *,
    lat_deg: float | None = None,
    lon_deg: float | None = None,
    time: Any = None,
    source: str = "netcdf",
) -> list[Sounding]:
    """The column of ``ds`` nearest (``lat_deg``, ``lon_deg``) at the time nearest ``time``, as
    one :class:`Sounding` per ensemble member (see the module docs)."""
    col = _select_column(ds, lat_deg, lon_deg, time)
    t = _find(col, ("air_temperature",), ("t", "ta", "temperature", "T"))
    if t is None:
        raise _err(source, "no temperature variable (air_temperature, t, ta)")
    u = _find(col, ("eastward_wind",), ("u", "ua", "U"))
    v = _find(col, ("northward_wind",), ("v", "va", "V"))
    geo = _find(col, ("geopotential",), ("z",))
    gph = _find(col, ("geopotential_height",), ("zg", "gh", "gph"))
    alt = _find(col, ("altitude", "height"), ("altitude", "height", "alt"))
    pvar = _find(col, ("air_pressure",), ("pres", "p"))
    level = next((n for n in _LEVEL_DIMS if n in col.dims), None)
    member = next((n for n in MEMBER_DIMS if n in col.dims), None)
    members = range(col.sizes[member]) if member is not None else [None]
    out = []
    for m in members:

        def take(var: Any, m: Any = m) -> np.ndarray:
            if member is not None and member in var.dims:
                var = var.isel({member: m})
            arr = np.asarray(var.values, dtype=float)
            if arr.ndim != 1:
                raise _err(
                    source,
                    f"`{var.name}` is not one profile after selecting the column "
                    f"(dimensions {var.dims}); select a point and time first",
                )
            return arr

        if geo is not None:
            z = geometric_from_geopotential_m(take(geo) / G0_MPS2)
        elif gph is not None:
            z = geometric_from_geopotential_m(take(gph))
        elif alt is not None:
            z = take(alt)
        else:
            raise _err(source, "no height variable (geopotential z, zg/gh, or altitude)")
        if pvar is not None:
            p = _pressure_pa(take(pvar), str(pvar.attrs.get("units", "Pa")))
        elif level is not None:
            p = _pressure_pa(col[level].values, str(col[level].attrs.get("units", "")))
        else:
            raise _err(source, "no pressure: neither pressure levels nor a pressure variable")
        temp = _temperature_k(take(t), str(t.attrs.get("units", "K")))
        north = take(v) if v is not None and u is not None else None
        east = take(u) if v is not None and u is not None else None
        label = source if m is None else f"{source}:{member}={m}"
        out.append(profile_from_columns(label, z, temp, p, north=north, east=east))
    return out


def read_netcdf(
    path: str | Path,
    *,
    lat_deg: float | None = None,
    lon_deg: float | None = None,
    time: Any = None,
    engine: str | None = None,
) -> list[Sounding]:
    """The profiles of a NetCDF (or, with ``engine="cfgrib"``, GRIB) file: one per ensemble
    member (see :func:`profiles_from_dataset`)."""
    xr = _need_xarray()
    p = Path(path)
    try:
        ds = xr.open_dataset(p, engine=engine)
    except (OSError, ValueError) as exc:
        raise _err(str(p), f"cannot open the file with xarray: {exc}") from None
    with ds:
        return profiles_from_dataset(
            ds, lat_deg=lat_deg, lon_deg=lon_deg, time=time, source=f"netcdf:{p.name}"
        )

"""CSV soundings with their units in the header, and the University of Wyoming's CSV download.

A header names each column with its unit, as ``name [unit]``, ``name (unit)`` or ``name_unit``:

- a height: ``alt_msl`` (geometric) or ``gph`` (geopotential), above mean sea level (m, km,
  ft);
- ``pressure`` (Pa, hPa, mbar, kPa, psi, ...) and ``temperature`` (K, C, F, degR);
- optionally the humidity: ``dew_point`` (K, C, F), ``relative_humidity`` (%, or 1 for a
  fraction; over water), ``mixing_ratio`` (g/kg, kg/kg) or ``virtual_temperature`` (K, C, F;
  as :func:`chutesim.environment.soundings.write_sounding_csv` writes it); a level's first
  given of dew point, mixing ratio and relative humidity is used;
- optionally the wind, either meteorological (``wind_from`` in deg with ``wind_speed`` in m/s,
  kt, km/h, ft/s) or as the components toward which the air moves (``wind_north`` and
  ``wind_east``).

A level may leave cells blank: a level without temperature can still give the wind (a
wind-only level), one with a pressure and no height gets its height from the pressure
(:mod:`chutesim.environment.sounding_levels`). Every cell must be blank or a number, and every
line must have as many cells as the header: anything else is an error naming the file, the line
and the column.

Wyoming's CSV (``type=TEXT:CSV`` of weather.uwyo.edu's sounding service) is read too: its
columns ``pressure_hPa``, ``geopotential height_m``, ``temperature_C``, ``dew point
temperature_C``, ``relative humidity_%``, ``mixing ratio_g/kg``, ``wind direction_degree``
and ``wind speed_m/s`` are those quantities; ``time``, ``longitude``, ``latitude``, ``ice point
temperature_C`` and ``humidity wrt ice_%`` are not used. Its cells are of fixed width, each
column's with one number of decimals, so a cell of another width or form than the rest of its
column (a value cut short) is an error too.
"""

from __future__ import annotations

import csv
import math
import re
from collections import Counter
from collections.abc import Sequence

import numpy as np

from chutesim.environment.sounding_levels import Levels, build_profile
from chutesim.environment.sounding_origin import Origin
from chutesim.environment.sounding_profile import Sounding, geometric_from_geopotential_m
from chutesim.units import unit_info

__all__ = ["is_wyoming_csv", "parse_sounding_csv"]

#: Quantity -> the kind of its unit.
_QUANTITIES = {
    "alt_msl": "length",
    "gph": "length",
    "pressure": "pressure",
    "temperature": "temperature",
    "dew_point": "temperature",
    "virtual_temperature": "temperature",
    "relative_humidity": "fraction",
    "mixing_ratio": "mixing_ratio",
    "wind_from": "angle",
    "wind_speed": "speed",
    "wind_north": "speed",
    "wind_east": "speed",
}
#: Wyoming's CSV names of those quantities.
_WYOMING_NAMES = {
    "geopotential height": "gph",
    "dew point temperature": "dew_point",
    "relative humidity": "relative_humidity",
    "mixing ratio": "mixing_ratio",
    "wind direction": "wind_from",
    "wind speed": "wind_speed",
}
#: Wyoming's CSV columns that are not used.
_NOT_USED = ("time", "longitude", "latitude", "ice point temperature", "humidity wrt ice")
_NAMES = sorted([*_QUANTITIES, *_WYOMING_NAMES, *_NOT_USED], key=len, reverse=True)

_TEMPERATURE_UNITS = {
    "k": (1.0, 0.0),
    "c": (1.0, 273.15),
    "degc": (1.0, 273.15),
    "f": (5.0 / 9.0, 459.67 * 5.0 / 9.0),
    "degf": (5.0 / 9.0, 459.67 * 5.0 / 9.0),
    "degr": (5.0 / 9.0, 0.0),
}
_OWN_UNITS = {
    "fraction": {"%": 0.01, "1": 1.0, "fraction": 1.0},
    "mixing_ratio": {"g/kg": 1e-3, "kg/kg": 1.0},
}
_BRACKET = re.compile(r"^(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def is_wyoming_csv(text: str) -> bool:
    """Whether ``text`` starts with the header of Wyoming's CSV download."""
    first = next((ln for ln in text.splitlines() if ln.strip()), "")
    names = {c.strip().lower() for c in first.split(",")}
    return {"pressure_hpa", "geopotential height_m", "temperature_c"} <= names


def _split(header: str) -> tuple[str, str | None]:
    """(name, unit as written or None) of a header."""
    text = header.strip()
    m = _BRACKET.match(text)
    if m and m.group(1):
        return m.group(1).strip().lower(), m.group(2).strip()
    low = text.lower()
    for name in _NAMES:
        if low == name:
            return name, None
        if low.startswith(name + "_"):
            return name, text[len(name) + 1 :]
    return low, None


def _column(header: str, origin: Origin) -> tuple[str, float, float] | None:
    """(quantity, factor, offset) of a header, SI value = factor * value + offset; None for a
    column that is not used."""
    name, unit = _split(header)
    if name in _NOT_USED:
        return None
    q = _WYOMING_NAMES.get(name, name)
    if q not in _QUANTITIES:
        raise origin.error(
            f"CSV column {header!r}: unknown quantity; expected one of {sorted(_QUANTITIES)} "
            "with a unit (name [unit] or name_unit)",
            1,
        )
    kind = _QUANTITIES[q]
    if unit is None:
        raise origin.error(f"CSV column {header!r}: no unit (write e.g. '{q} [unit]')", 1)
    if kind == "temperature":
        scale = _TEMPERATURE_UNITS.get(unit.lower())
        if scale is None:
            raise origin.error(f"CSV column {header!r}: {unit!r} is not a unit of temperature", 1)
        return q, scale[0], scale[1]
    if kind in _OWN_UNITS:
        factor = _OWN_UNITS[kind].get(unit.lower())
        if factor is None:
            known = ", ".join(_OWN_UNITS[kind])
            raise origin.error(f"CSV column {header!r}: {unit!r} is not one of {known}", 1)
        return q, factor, 0.0
    info = unit_info(unit)
    if info is None or info[0] != kind:
        raise origin.error(f"CSV column {header!r}: {unit!r} is not a unit of {kind}", 1)
    factor = info[1]
    if q == "wind_from":
        factor = math.degrees(factor)  # keep degrees
    return q, factor, 0.0


def parse_sounding_csv(text: str, origin: Origin) -> Sounding:
    """A CSV sounding (see the module docs)."""
    lines = [
        (k + 1, ln)
        for k, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if len(lines) < 3:
        raise origin.error("a CSV sounding needs a header and at least two levels")
    (head_no, head), rows = lines[0], lines[1:]
    header = next(csv.reader([head]))
    cells = []
    for lineno, ln in rows:
        row = next(csv.reader([ln]))
        if len(row) != len(header):
            raise origin.error(
                f"{len(row)} values where the header (line {head_no}) names {len(header)} "
                "columns: a cut or joined line",
                lineno,
            )
        cells.append(row)
    numbers = [r[0] for r in rows]
    wyoming = is_wyoming_csv(head)
    cols: dict[str, np.ndarray] = {}
    for j, h in enumerate(header):
        column = [r[j] for r in cells]
        if wyoming:
            _check_fixed_width(h, column, numbers, origin)
        spec = _column(h, origin)
        if spec is None:
            continue
        q, f, off = spec
        if q in cols:
            raise origin.error(f"CSV column {h!r}: {q} given twice", head_no)
        cols[q] = f * _values(h, column, numbers, origin) + off
    return build_profile(_levels(cols, numbers, origin), origin)


def _values(header: str, column: Sequence[str], lines: Sequence[int], origin: Origin) -> np.ndarray:
    out = np.empty(len(column))
    for k, cell in enumerate(column):
        v = cell.strip()
        if not v:
            out[k] = math.nan
        elif _NUMBER.fullmatch(v):
            out[k] = float(v)
        else:
            raise origin.error(f"column {header!r}: {cell!r} is not a number", lines[k])
    return out


def _check_fixed_width(
    header: str, column: Sequence[str], lines: Sequence[int], origin: Origin
) -> None:
    """Wyoming's CSV cells have one width per column, and one number of decimals."""
    width = Counter(len(c) for c in column).most_common(1)[0][0]
    decimals = Counter(_decimals(c) for c in column if c.strip()).most_common(1)
    for k, cell in enumerate(column):
        if len(cell) != width or (cell.strip() and decimals and _decimals(cell) != decimals[0][0]):
            raise origin.error(
                f"column {header!r}: {cell!r} is not of the column's fixed form ({width} "
                f"characters{_form(decimals)}): a cut or damaged value",
                lines[k],
            )


def _decimals(cell: str) -> int:
    v = cell.strip()
    return len(v) - v.index(".") - 1 if "." in v else 0


def _form(decimals: list[tuple[int, int]]) -> str:
    if not decimals:
        return ""
    return f", {decimals[0][0]} decimals" if decimals[0][0] != 1 else ", 1 decimal"


def _levels(cols: dict[str, np.ndarray], lines: Sequence[int], origin: Origin) -> Levels:
    from chutesim.environment.humidity import vapour_pressure_pa

    if ("alt_msl" in cols) == ("gph" in cols):
        raise origin.error("give exactly one height column: alt_msl (geometric) or gph")
    for need in ("pressure", "temperature"):
        if need not in cols:
            raise origin.error(f"the CSV sounding has no {need} column")
    met = {"wind_from", "wind_speed"} & set(cols)
    comp = {"wind_north", "wind_east"} & set(cols)
    if met and comp:
        raise origin.error("give the wind as wind_from + wind_speed or wind_north + wind_east")
    if len(met) == 1 or len(comp) == 1:
        raise origin.error(f"incomplete wind: only {sorted(met | comp)[0]}")
    humid = {"dew_point", "relative_humidity", "mixing_ratio"} & set(cols)
    if humid and "virtual_temperature" in cols:
        raise origin.error(
            f"give the humidity or the virtual temperature, not both ({sorted(humid)[0]} and "
            "virtual_temperature)"
        )
    z = cols["alt_msl"] if "alt_msl" in cols else geometric_from_geopotential_m(cols["gph"])
    p, t = cols["pressure"], cols["temperature"]
    vapour = None
    if humid:
        vapour = vapour_pressure_pa(
            p,
            t,
            dew_point_k=cols.get("dew_point"),
            relative_humidity=cols.get("relative_humidity"),
            mixing_ratio=cols.get("mixing_ratio"),
        )
    return Levels.of(
        lines,
        z,
        p,
        t,
        vapour_pa=vapour,
        virtual_k=cols.get("virtual_temperature"),
        from_deg=cols.get("wind_from"),
        speed_mps=cols.get("wind_speed"),
        north=cols.get("wind_north"),
        east=cols.get("wind_east"),
    )

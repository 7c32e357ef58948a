"""The unit registry: the spellings of units, their physical dimension and factor to SI, and
the reading of a unit from a column name. Measured data (:mod:`chutesim.flight.compare`) and
soundings (:mod:`chutesim.environment.soundings`) read their columns' units with it, and the
presentation layer (:mod:`chutesim.presentation`) checks its display scales against it::

    convert(1.0, "ft", "m")              # 0.3048
    unit_info("kt")                      # ('speed', 0.5144...)
    parse_column_name("alt_ft")          # ('alt_ft', 'alt', 'ft')
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from chutesim.constants import G0_MPS2
from chutesim.errors import ChutesimError

__all__ = ["UNITS", "UnitError", "convert", "parse_column_name", "unit_info"]

_FT = 0.3048
_LBF = 4.4482216152605
_G0 = G0_MPS2
_DEG = math.pi / 180.0

# By dimension: each unit's factor to SI and its spellings.
_SPELLINGS: dict[str, tuple[tuple[float, tuple[str, ...]], ...]] = {
    "1": ((1.0, ("-", "1", "nd")),),  # dimensionless
    "time": ((1.0, ("s", "sec")), (1e-3, ("ms",)), (60.0, ("min",))),
    "length": (
        (1.0, ("m",)),
        (1000.0, ("km",)),
        (_FT, ("ft",)),
        (1000.0 * _FT, ("kft",)),
        (0.0254, ("in",)),
        (1852.0, ("nmi",)),
    ),
    "speed": (
        (1.0, ("m/s", "m_s", "mps")),
        (_FT, ("ft/s", "ft_s", "fps")),
        (_FT / 60.0, ("ft/min", "ft_min", "fpm")),
        (1.0 / 3.6, ("km/h", "km_h", "kph")),
        (1852.0 / 3600.0, ("kt", "kts", "knots", "kn", "nmi/h", "nmi_h")),
    ),
    "acceleration": (
        (1.0, ("m/s^2", "m/s2", "m/s**2", "m_s2", "mps2")),
        (_FT, ("ft/s^2", "ft/s2", "ft/s**2", "ft_s2", "fps2")),
        (_G0, ("g", "gee")),
    ),
    "angle": ((_DEG, ("deg", "degree", "degrees")), (1.0, ("rad",))),
    "angular_rate": ((_DEG, ("deg/s", "deg_s", "dps")), (1.0, ("rad/s", "rad_s", "rps"))),
    "force": (
        (1.0, ("N",)),
        (1000.0, ("kN",)),
        (_LBF, ("lbf",)),
        (1000.0 * _LBF, ("klbf",)),
        (_G0, ("kgf",)),
    ),
    "moment": ((1.0, ("N*m", "N_m", "Nm")), (_FT * _LBF, ("ft*lbf", "ftlbf", "ft_lbf"))),
    "pressure": (
        (1.0, ("Pa",)),
        (1000.0, ("kPa",)),
        (100.0, ("hPa", "mbar")),
        (1e5, ("bar",)),
        (_LBF / _FT**2, ("psf", "lbf/ft^2", "lbf/ft2", "lbf_ft2")),
        (_LBF / 0.0254**2, ("psi", "lbf/in^2", "lbf_in2")),
    ),
    "mass": ((1.0, ("kg",)), (0.45359237, ("lb", "lbm")), (_LBF / _FT, ("slug",))),
    "area": ((1.0, ("m^2", "m2")), (_FT**2, ("ft^2", "ft2"))),
    "density": ((1.0, ("kg/m^3", "kg_m3")), (_LBF / _FT / _FT**3, ("slug/ft^3", "slug_ft3"))),
    "temperature": ((1.0, ("K",)), (5.0 / 9.0, ("degR", "dgR"))),  # absolute scales only
}

#: Known units: spelling -> (dimension, factor to SI). Looked up exactly first, then ignoring
#: case where that is unambiguous.
UNITS: dict[str, tuple[str, float]] = {
    name: (dim, factor)
    for dim, units in _SPELLINGS.items()
    for factor, names in units
    for name in names
}

_UNITS_CI: dict[str, str] = {}
for _u in UNITS:
    _UNITS_CI.setdefault(_u.lower(), _u)
for _u in UNITS:  # spellings that differ only in case (kN, kn) are looked up exactly only
    if sum(1 for v in UNITS if v.lower() == _u.lower()) > 1:
        _UNITS_CI.pop(_u.lower(), None)

#: Trailing component names allowed after a unit suffix (``eiVelocity_ft_s_X``).
_COMPONENTS = {
    "X", "Y", "Z", "x", "y", "z", "Roll", "Pitch", "Yaw", "L", "M", "N", "North", "East", "Down",
}  # fmt: skip


class UnitError(ChutesimError, ValueError):
    """An unknown unit, or a conversion between different dimensions."""


def unit_info(unit: str) -> tuple[str, float] | None:
    """(dimension, factor to SI) of a unit spelling, or None if unknown."""
    u = unit.strip()
    if u in UNITS:
        return UNITS[u]
    key = _UNITS_CI.get(u.lower())
    return UNITS[key] if key is not None else None


def convert(values: Any, from_unit: str, to_unit: str) -> np.ndarray:
    """``values`` converted from ``from_unit`` to ``to_unit`` (same dimension)."""
    a, b = unit_info(from_unit), unit_info(to_unit)
    if a is None or b is None:
        unknown = from_unit if a is None else to_unit
        raise UnitError(f"unknown unit {unknown!r}; known units: {', '.join(UNITS)}")
    if a[0] != b[0]:
        raise UnitError(
            f"cannot convert {from_unit!r} ({a[0]}) to {to_unit!r} ({b[0]}): different dimensions"
        )
    return np.asarray(values, dtype=float) * (a[1] / b[1])


_BRACKET = re.compile(r"^(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")


def parse_column_name(header: str) -> tuple[str, str, str | None]:
    """Splits a header into (name, base name, unit): ``"alt [ft]"`` → ``("alt", "alt", "ft")``;
    ``"alt_ft"`` → ``("alt_ft", "alt", "ft")``; ``"eiVelocity_ft_s_X"`` → ``(...,
    "eiVelocity_X", "ft_s")``; ``"mach"`` → ``("mach", "mach", None)``."""
    text = header.strip()
    m = _BRACKET.match(text)
    if m and m.group(1):
        name, unit = m.group(1).strip(), m.group(2).strip()
        return name, name, unit
    tokens = text.split("_")
    ends = [len(tokens)]
    if len(tokens) > 2 and tokens[-1] in _COMPONENTS:
        ends.insert(0, len(tokens) - 1)
    for end in ends:
        for start in range(1, end):
            cand = "_".join(tokens[start:end])
            if unit_info(cand) is not None:
                base = "_".join(tokens[:start] + tokens[end:])
                return text, base, cand
    return text, text, None

"""Radiosonde soundings: temperature, pressure, humidity and wind profiles read from files.

A scenario takes its atmosphere from a sounding with::

    [environment]
    atmosphere = { kind = "sounding", file = "72520_2023060112.txt", format = "wyoming" }

The file is read here (relative to the scenario's folder, like its CSV tables) into the profile
arrays the core receives (:class:`Sounding`: geometric altitude above mean sea level,
temperature, pressure, the virtual temperature of moist air, and the wind toward which the air
moves as north/east components, on its own levels where it was measured elsewhere). The core
interpolates them (``rust/core/src/physics/sounding.rs``; see ``docs/environment.md``).

Formats (``format =``):

- ``"wyoming"``: the University of Wyoming's text listing (weather.uwyo.edu, "Text: List"; the
  HTML page itself may be given) or its newer CSV download
  (:mod:`chutesim.environment.sounding_wyoming`).
- ``"igra2"``: NOAA's IGRA 2 sounding-data format; a file with several soundings gives the
  first, :func:`read_igra2_all` all (:mod:`chutesim.environment.sounding_igra2`).
- ``"csv"``: a plain CSV with its units in the header, Wyoming's CSV download included
  (:mod:`chutesim.environment.sounding_csv`); :func:`write_sounding_csv` writes it.

Damaged input is an error, never another number: a field that is not a well-formed number in
its columns, a line cut short, an IGRA 2 sounding with more or fewer records than its header
says, a pressure rising with height: each raises :class:`~chutesim.errors.ScenarioError`
naming the field that named the file (``environment.atmosphere.file``, or a dispersion file's
``weather.ensemble[i]``), and in its reason ``file:line:`` and the column.

Heights. Wyoming's HGHT and IGRA 2's GPH are geopotential heights above mean sea level; they
are converted to geometric altitude with US76's relation Z = r0 H / (r0 - H), r0 = 6 356 766 m
(0.14 % at 30 km, 1 m at 2.5 km). Altitudes in a scenario are above ground; the sounding's are
above MSL, and ``environment.ground_alt_msl_m`` places the ground in them.

Wind. A sounding's wind is meteorological: DRCT/WDIR is the direction the wind blows FROM,
clockwise from true north, and SKNT (knots) or WSPD (m/s) its speed. The core's wind is the
velocity of the air, (north, east) components TOWARD which it moves:
``north = -speed cos(from)``, ``east = -speed sin(from)`` (:func:`wind_components`): a wind
from 270 deg (westerly) blows toward the east, ``east = +speed``.

Levels (:mod:`chutesim.environment.sounding_levels`): those with height, pressure and
temperature are the profile's; a level with a pressure and no height gets its height from the
pressure; the wind keeps its own levels; humidity gives the virtual temperature
(:mod:`chutesim.environment.humidity`). A sounding without any wind has none (the scenario's
``environment.wind``, if any, then applies without a warning).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from chutesim.environment.sounding_csv import parse_sounding_csv
from chutesim.environment.sounding_igra2 import igra2_profile, parse_igra2, split_soundings
from chutesim.environment.sounding_levels import Levels, build_profile
from chutesim.environment.sounding_origin import SCENARIO_FIELD, Origin
from chutesim.environment.sounding_profile import (
    G0_MPS2,
    R0_M,
    Sounding,
    geometric_from_geopotential_m,
    wind_components,
    wind_from_components,
)
from chutesim.environment.sounding_wyoming import parse_wyoming
from chutesim.errors import ScenarioError

__all__ = [
    "FORMATS",
    "G0_MPS2",
    "R0_M",
    "Sounding",
    "geometric_from_geopotential_m",
    "parse_sounding",
    "read_igra2_all",
    "read_sounding",
    "wind_components",
    "wind_from_components",
    "write_sounding_csv",
]

#: The ``format`` values of a sounding file.
FORMATS = ("wyoming", "igra2", "csv")

_PARSERS = {"wyoming": parse_wyoming, "igra2": parse_igra2, "csv": parse_sounding_csv}


def parse_sounding(
    text: str, fmt: str, source: str = "", *, file: str | None = None, field: str | None = None
) -> Sounding:
    """Parses sounding text of format ``fmt`` (one of :data:`FORMATS`). ``source`` is the
    profile's informational tag; ``file`` names the text in errors (default ``source``) and
    ``field`` the input field that named it (default ``environment.atmosphere.file``)."""
    parser = _PARSERS.get(fmt)
    if parser is None:
        raise ScenarioError.invalid(
            "environment.atmosphere.format",
            fmt,
            f"unknown sounding format; expected one of {FORMATS}",
        )
    tag = source or fmt
    return parser(text, Origin(file or tag, field or SCENARIO_FIELD, tag))


def _read_text(path: Path, origin: Origin) -> str:
    from chutesim.files import InputFileError, read_input_text

    try:
        return read_input_text(path)
    except InputFileError as exc:
        raise origin.error(f"cannot read the sounding file: {exc}") from None


def read_sounding(path: str | Path, fmt: str, *, field: str | None = None) -> Sounding:
    """Reads a sounding file (UTF-8 text; at most 64 MiB, like every input file). ``field``
    names the input field that named the file in errors (default
    ``environment.atmosphere.file``)."""
    p = Path(path)
    origin = Origin(str(p), field or SCENARIO_FIELD, f"{fmt}:{p.name}")
    return parse_sounding(_read_text(p, origin), fmt, origin.tag, file=str(p), field=field)


def read_igra2_all(path: str | Path, *, field: str | None = None) -> list[Sounding]:
    """Every sounding of an IGRA 2 data file (a station's period of record), in file order.
    Errors name ``field`` (default ``environment.atmosphere.file``); given a ``field``, a
    damaged sounding is named by its index in the file, ``field[i]``."""
    p = Path(path)
    origin = Origin(str(p), field or SCENARIO_FIELD, f"igra2:{p.name}")
    out = []
    for i, s in enumerate(split_soundings(_read_text(p, origin), origin)):
        member = Origin(str(p), f"{field}[{i}]" if field else SCENARIO_FIELD, origin.tag)
        out.append(igra2_profile(s, member))
    return out


def profile_from_columns(
    source: str,
    alt_msl_m: Any,
    temperature_k: Any,
    pressure_pa: Any,
    from_deg: Any = None,
    speed_mps: Any = None,
    north: Any = None,
    east: Any = None,
) -> Sounding:
    """A :class:`Sounding` from level columns without line numbers (a NetCDF column)."""
    levels = Levels.of(
        None,
        alt_msl_m,
        pressure_pa,
        temperature_k,
        from_deg=from_deg,
        speed_mps=speed_mps,
        north=north,
        east=east,
    )
    return build_profile(levels, Origin(source, SCENARIO_FIELD, source))


def write_sounding_csv(path: str | Path, s: Sounding, comment: str = "") -> Path:
    """Writes a profile as a CSV sounding that :func:`read_sounding` reads back exactly:
    geometric altitude MSL, K, Pa, the virtual temperature of moist air, and the wind
    components toward which the air moves (m/s). A wind on its own levels is written on the
    union of both grids, each level's cells of the other grid left blank."""
    p = Path(path)
    has_wind = s.wind_north_mps is not None and s.wind_east_mps is not None
    z = s.alt_msl_m if not has_wind else np.union1d(s.alt_msl_m, s.wind_grid_m)
    head = ["alt_msl [m]", "temperature [K]", "pressure [Pa]"]
    cols = [_on(z, s.alt_msl_m, s.temperature_k), _on(z, s.alt_msl_m, s.pressure_pa)]
    if s.virtual_temperature_k is not None:
        head.append("virtual_temperature [K]")
        cols.append(_on(z, s.alt_msl_m, s.virtual_temperature_k))
    if has_wind:
        assert s.wind_north_mps is not None and s.wind_east_mps is not None
        head += ["wind_north [m/s]", "wind_east [m/s]"]
        cols += [_on(z, s.wind_grid_m, s.wind_north_mps), _on(z, s.wind_grid_m, s.wind_east_mps)]
    lines = [f"# {ln}" for ln in comment.splitlines()] if comment else []
    lines.append(",".join(head))
    for k, zk in enumerate(z):
        lines.append(",".join([repr(float(zk)), *(_cell(c[k]) for c in cols)]))
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return p


def _on(z: Any, grid: Any, values: Any) -> Any:
    """``values`` (on ``grid``) at the altitudes ``z`` that are in ``grid``, NaN elsewhere."""
    out = np.full(len(z), np.nan)
    out[np.isin(z, grid)] = np.asarray(values)[np.isin(grid, z)]
    return out


def _cell(v: float) -> str:
    return "" if np.isnan(v) else repr(float(v))


# ---------------------------------------------------------------------------------------------
# The scenario's reference to a sounding file


def sounding_reference(raw: Any, path: str, ctx: Any) -> Any:
    """``environment.atmosphere`` as a scenario file writes it: ``{kind = "sounding", file =
    "...", format = "..."}`` (plus ``blend_depth_m``) becomes the profile's arrays, the file
    read through ``ctx`` (a :class:`chutesim.scenario.toml_io.CsvResolver`: relative to the
    scenario's folder). Anything else is returned unchanged."""
    from collections.abc import Mapping

    if not isinstance(raw, Mapping) or not ({"file", "format"} & set(raw)):
        return raw
    field = f"{path}.file" if path else "file"
    kind = raw.get("kind", "sounding")
    if kind != "sounding":
        raise ScenarioError.invalid(
            f"{path}.kind", kind, "`file` and `format` go with kind = 'sounding'"
        )
    allowed = {"kind", "file", "format", "blend_depth_m"}
    extra = sorted(set(raw) - allowed)
    if extra:
        raise ScenarioError.invalid(
            f"{path}.{extra[0]}",
            raw[extra[0]],
            "a sounding read from a file takes only kind, file, format and blend_depth_m "
            "(its arrays come from the file)",
        )
    name, fmt = raw.get("file"), raw.get("format")
    if not isinstance(name, str) or not name:
        raise ScenarioError.invalid(field, name, "must be the name of a sounding file")
    if fmt not in FORMATS:
        raise ScenarioError.invalid(
            f"{path}.format", fmt, f"unknown sounding format; expected one of {FORMATS}"
        )
    try:
        text = ctx.read_text(name, field)
    except ScenarioError as exc:
        raise ScenarioError.invalid(field, name, exc.reason or exc.message) from None
    s = parse_sounding(text, str(fmt), f"{fmt}:{Path(name).name}", file=name, field=field)
    out = s.atmosphere_dict(raw.get("blend_depth_m"))
    return out

"""The University of Wyoming's soundings (weather.uwyo.edu): the "Text: List" page and the
newer service's CSV download.

The text listing is a table of 7-character, right-aligned columns under a header line
(``PRES HGHT TEMP DWPT ... DRCT SKNT ...``; hPa, m geopotential, C, C, %, g/kg, deg, knot; the
newer listing's ``SPED`` in m/s is read too). The HTML page itself may be given: the table
starts after the dashes under the header and ends at the line that closes it (``</PRE>``, a
blank line, or a line of words). Each field is read from its column's characters and must be a
number of the column's form there, or blank (:mod:`chutesim.environment.fixed_width`); a line
that ends inside a value, or (where the page pads its lines to the header's width, as
weather.uwyo.edu does) any line shorter than the header, is cut. A direction without a speed
(or a speed without a direction) is an error too: the listing gives both or neither.

The CSV download (``type=TEXT:CSV``) is recognised by its header
(``time,longitude,latitude,pressure_hPa,geopotential height_m,...``) and read by
:mod:`chutesim.environment.sounding_csv`. A page saying that there is no sounding ("Can't get
...", "Unable to retrieve ...") is refused with the page's own words.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from chutesim.environment.fixed_width import Column, read_field
from chutesim.environment.humidity import vapour_pressure_pa
from chutesim.environment.sounding_levels import Levels, build_profile
from chutesim.environment.sounding_origin import Origin
from chutesim.environment.sounding_profile import Sounding, geometric_from_geopotential_m

__all__ = ["parse_wyoming"]

_KT = 1852.0 / 3600.0

#: Decimals of the listing's columns (others: any well-formed number).
_DECIMALS = {
    "PRES": 1, "HGHT": 0, "TEMP": 1, "DWPT": 1, "FRPT": 1, "RELH": 0, "RELI": 0, "MIXR": 2,
    "DRCT": 0, "SKNT": 0, "THTA": 1, "THTE": 1, "THTV": 1,
}  # fmt: skip

_NO_DATA = re.compile(r"(Can't get .*|Unable to retrieve .*)")


def parse_wyoming(text: str, origin: Origin) -> Sounding:
    """A University of Wyoming listing or CSV download (see the module docs)."""
    from chutesim.environment.sounding_csv import is_wyoming_csv, parse_sounding_csv

    lines = text.splitlines()
    head = next(
        (i for i, ln in enumerate(lines) if {"PRES", "HGHT", "TEMP"} <= set(ln.split())), None
    )
    if head is None:
        if is_wyoming_csv(text):
            return parse_sounding_csv(text, origin)
        said = next((m.group(1) for ln in lines if (m := _NO_DATA.search(ln))), None)
        if said:
            raise origin.error(f"the page holds no sounding: it says {said.strip()!r}")
        raise origin.error(
            "not a Wyoming listing: no header line with PRES HGHT TEMP, and not its CSV "
            "download (time,longitude,latitude,pressure_hPa,...)"
        )
    columns = _columns(lines[head])
    first = _first_data_line(lines, head, origin)
    rows = _table(lines, first, origin)
    if not rows:
        raise origin.error("a Wyoming listing without data lines", first + 1)
    width = len(lines[head].rstrip())
    padded = any(len(lines[i]) >= width and lines[i][width - 1 : width] == " " for i in rows)
    values = {c.name: np.empty(len(rows)) for c in columns}
    for k, i in enumerate(rows):
        ln = lines[i]
        _check_length(ln, width, padded, columns, origin, i + 1)
        for c in columns:
            values[c.name][k] = read_field(ln, c, origin, i + 1)
    return build_profile(_levels(values, [i + 1 for i in rows], origin), origin)


def _columns(header: str) -> list[Column]:
    # Column k spans from the end of header token k-1 to the end of token k (right-aligned).
    out, prev = [], 0
    for m in re.finditer(r"\S+", header):
        out.append(Column(m.group(), prev, m.end(), _DECIMALS.get(m.group())))
        prev = m.end()
    return out


def _first_data_line(lines: Sequence[str], head: int, origin: Origin) -> int:
    """The line after the dashes under the header (and its units line)."""
    for i in range(head + 1, min(head + 4, len(lines))):
        if lines[i].strip() and set(lines[i].strip()) == {"-"}:
            return i + 1
    raise origin.error("no line of dashes under the Wyoming listing's header", head + 1)


def _table(lines: Sequence[str], first: int, origin: Origin) -> list[int]:
    """The table's lines: up to a line starting with '<' (``</PRE>``), a line without digits
    (a heading), or a blank line not followed by more of the table (an emptied line inside it
    is an error: the levels after it would vanish)."""
    rows = []
    for i in range(first, len(lines)):
        ln = lines[i]
        if not ln.strip():
            more = next((j for j in range(i + 1, len(lines)) if lines[j].strip()), None)
            if more is not None and _DATA_LINE.match(lines[more]):
                raise origin.error("a blank line inside the listing's table", i + 1)
            break
        if ln.lstrip().startswith("<") or not re.search(r"\d", ln):
            break
        rows.append(i)
    return rows


_DATA_LINE = re.compile(r"^\s*-?\d+\.\d\s")


def _check_length(
    ln: str, width: int, padded: bool, columns: Sequence[Column], origin: Origin, lineno: int
) -> None:
    if len(ln.rstrip()) > width:
        raise origin.error(
            f"text beyond the listing's last column (chars {width + 1}-): {ln[width:].strip()!r}",
            lineno,
        )
    if padded and len(ln) < width:
        inside = next((c for c in columns if c.end > len(ln)), columns[-1])
        raise origin.error(
            f"the line is cut: it ends at char {len(ln)}, in column {inside.name} "
            f"({inside.chars}), where the listing's lines are {width} characters long",
            lineno,
        )


def _levels(values: dict[str, np.ndarray], lines: list[int], origin: Origin) -> Levels:
    p = values["PRES"] * 100.0
    t = values["TEMP"] + 273.15
    dwpt, relh, mixr = values.get("DWPT"), values.get("RELH"), values.get("MIXR")
    vapour = vapour_pressure_pa(
        p,
        t,
        dew_point_k=None if dwpt is None else dwpt + 273.15,
        relative_humidity=None if relh is None else relh / 100.0,
        mixing_ratio=None if mixr is None else mixr / 1000.0,
    )
    # The speed in knots (SKNT, the classic listing) or m/s (SPED, the newer one).
    drct, speed, speed_name = values.get("DRCT"), None, ""
    for name, factor in (("SKNT", _KT), ("SPED", 1.0)):
        if name in values:
            speed, speed_name = values[name] * factor, name
            break
    if drct is None or speed is None:
        drct = speed = None
    else:
        half = np.flatnonzero(np.isfinite(drct) != np.isfinite(speed))
        if half.size:
            k = int(half[0])
            given, other = ("DRCT", speed_name) if np.isfinite(drct[k]) else (speed_name, "DRCT")
            raise origin.error(
                f"the wind is half given: column {given} has a value, {other} has none",
                lines[k],
            )
    return Levels.of(
        lines,
        geometric_from_geopotential_m(values["HGHT"]),
        p,
        t,
        vapour_pa=vapour,
        from_deg=drct,
        speed_mps=speed,
    )

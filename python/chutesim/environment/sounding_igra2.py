"""NOAA's Integrated Global Radiosonde Archive, version 2: sounding-data files
(``igra2-data-format.txt``).

A sounding is a header record (``#``, the station, the date and ``NUMLEV`` in characters
33-36: the number of data records that follow) and its data records, fixed width:

========  =====  ========================================================
field     chars  content
========  =====  ========================================================
LVLTYP1   1      1 standard pressure level, 2 other pressure level, 3 no pressure (wind)
LVLTYP2   2      0 not the surface or the tropopause, 1 surface, 2 tropopause
ETIME     4-8    time since launch, MMMSS
PRESS     10-15  pressure, Pa; PFLAG (16): blank, A or B
GPH       17-21  geopotential height, m; ZFLAG (22): blank, A or B
TEMP      23-27  temperature, tenths of C; TFLAG (28): blank, A or B
RH        29-33  relative humidity, tenths of %
DPDP      35-39  dew point depression, tenths of C
WDIR      41-45  wind direction (from), deg
WSPD      47-51  wind speed, tenths of m/s
========  =====  ========================================================

-9999 is missing and -8888 removed by NOAA's quality control. Every field must be a whole
number right-aligned in its characters, the flags and the separating blanks what the format
says, and the record 51 characters long: anything else is an error naming the file, the line
and the field. So is a sounding with fewer or more records than its header's NUMLEV.

The levels: wind-only records (LVLTYP1 3) are kept on the wind's own grid; a record with a
pressure and no height gets its height from the thermodynamic levels around it
(:mod:`chutesim.environment.sounding_levels`). The humidity is the dew point T - DPDP, else RH.
A level with a direction but no speed (or a speed but no direction) has no wind: the archive's
quality control removes elements one by one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from chutesim.environment.fixed_width import Column, read_field
from chutesim.environment.humidity import vapour_pressure_pa
from chutesim.environment.sounding_levels import Levels, build_profile
from chutesim.environment.sounding_origin import Origin
from chutesim.environment.sounding_profile import Sounding, geometric_from_geopotential_m

__all__ = ["IgraSounding", "igra2_profile", "parse_igra2", "split_soundings"]

_MISSING = ("-9999", "-8888")
_FIELDS = (
    Column("LVLTYP1", 0, 1, 0),
    Column("LVLTYP2", 1, 2, 0),
    Column("ETIME", 3, 8, 0, _MISSING),
    Column("PRESS", 9, 15, 0, _MISSING),
    Column("GPH", 16, 21, 0, _MISSING),
    Column("TEMP", 22, 27, 0, _MISSING),
    Column("RH", 28, 33, 0, _MISSING),
    Column("DPDP", 34, 39, 0, _MISSING),
    Column("WDIR", 40, 45, 0, _MISSING),
    Column("WSPD", 46, 51, 0, _MISSING),
)
_FLAGS = {15: "PFLAG", 21: "ZFLAG", 27: "TFLAG"}
_BLANKS = (2, 8, 33, 39, 45)
_RECORD_LENGTH = 51
_NUMLEV = Column("NUMLEV", 32, 36, 0)


@dataclass(frozen=True)
class IgraSounding:
    """One sounding of a file: its header record, the header's line number and the data
    records (with their line numbers)."""

    header: str
    header_line: int
    records: list[tuple[int, str]]

    @property
    def label(self) -> str:
        """``USM00070026 2010 06 01 12``: the station and the nominal date and hour."""
        return f"{self.header[1:12].strip()} {self.header[13:26]}"


def split_soundings(text: str, origin: Origin) -> list[IgraSounding]:
    """The soundings of an IGRA 2 file, each checked to have its header's NUMLEV records."""
    lines = text.splitlines()
    out = [_sounding_at(lines, 0, origin)]
    while (i := out[-1].header_line + len(out[-1].records)) < len(lines):
        out.append(_sounding_at(lines, i, origin, after=out[-1]))
    return out


def parse_igra2(text: str, origin: Origin) -> Sounding:
    """The first sounding of an IGRA 2 data file (the records of the others are not read)."""
    lines = text.splitlines()
    first = _sounding_at(lines, 0, origin)
    end = first.header_line + len(first.records)
    if end < len(lines):
        _sounding_at(lines, end, origin, after=first)  # the next header, or a stray record
    return igra2_profile(first, origin)


def _sounding_at(
    lines: Sequence[str], i: int, origin: Origin, after: IgraSounding | None = None
) -> IgraSounding:
    """The sounding whose header record is line ``i`` (0-based), the one after ``after``."""
    if i >= len(lines) or not lines[i].startswith("#"):
        if after is None:
            raise origin.error("not an IGRA 2 file: it does not start with a '#' header record")
        n = len(after.records)
        raise origin.error(
            f"a record beyond the {n} (NUMLEV) of the sounding whose header is line "
            f"{after.header_line}: {lines[i][:24]!r}",
            i + 1,
        )
    header = lines[i]
    numlev = read_field(header, _NUMLEV, origin, i + 1)
    if not numlev >= 0:
        raise origin.error(f"header record without NUMLEV ({_NUMLEV.chars})", i + 1)
    n = int(numlev)
    records = [(j + 1, lines[j]) for j in range(i + 1, min(i + 1 + n, len(lines)))]
    cut = next((k for k, (_, r) in enumerate(records) if r.startswith("#")), None)
    if cut is not None or len(records) < n:
        got = len(records) if cut is None else cut
        then = "the file ends" if cut is None else "the next header record comes"
        raise origin.error(
            f"the sounding's header says {n} records (NUMLEV, {_NUMLEV.chars}), but {then} "
            f"after {got}",
            i + 1,
        )
    return IgraSounding(header, i + 1, records)


def igra2_profile(s: IgraSounding, origin: Origin) -> Sounding:
    """The profile of one sounding of a file; its ``source`` is ``origin``'s tag with the
    sounding's station and date (``igra2:file.txt:USM00070026 2010 06 01 12``)."""
    origin = Origin(origin.file, origin.field, f"{origin.tag or origin.file}:{s.label}")
    values = np.empty((len(s.records), len(_FIELDS)))
    for k, (lineno, rec) in enumerate(s.records):
        _check_record(rec, origin, lineno)
        values[k] = [read_field(rec, c, origin, lineno) for c in _FIELDS]
    cols = {c.name: values[:, j] for j, c in enumerate(_FIELDS)}
    _check_level_types(cols, [n for n, _ in s.records], origin)
    t = cols["TEMP"] * 0.1 + 273.15  # tenths scaled as the reader always has (bit for bit)
    p = cols["PRESS"]
    vapour = vapour_pressure_pa(
        p, t, dew_point_k=t - cols["DPDP"] * 0.1, relative_humidity=cols["RH"] * 0.001
    )
    return build_profile(
        Levels.of(
            [n for n, _ in s.records],
            geometric_from_geopotential_m(cols["GPH"]),
            p,
            t,
            vapour_pa=vapour,
            from_deg=cols["WDIR"],
            speed_mps=cols["WSPD"] * 0.1,
        ),
        origin,
    )


def _check_record(rec: str, origin: Origin, lineno: int) -> None:
    body = rec.rstrip()
    if len(body) < _RECORD_LENGTH:
        inside = next((c for c in _FIELDS if c.end > len(body)), _FIELDS[-1])
        raise origin.error(
            f"the record is cut: it ends at char {len(body)}, in column {inside.name} "
            f"({inside.chars}); IGRA 2 records are {_RECORD_LENGTH} characters long",
            lineno,
        )
    if len(body) > _RECORD_LENGTH:
        raise origin.error(
            f"text beyond char {_RECORD_LENGTH}, the record's end: {body[_RECORD_LENGTH:]!r}",
            lineno,
        )
    for k in _BLANKS:
        if rec[k] != " ":
            raise origin.error(
                f"char {k + 1} separates two fields: {rec[k]!r} is not blank", lineno
            )
    for k, name in _FLAGS.items():
        if rec[k] not in " AB":
            raise origin.error(
                f"column {name} (char {k + 1}): {rec[k]!r} is not a flag (blank, A or B)", lineno
            )


def _check_level_types(cols: dict[str, np.ndarray], lines: Sequence[int], origin: Origin) -> None:
    for name, allowed in (("LVLTYP1", (1, 2, 3)), ("LVLTYP2", (0, 1, 2))):
        bad = np.flatnonzero(~np.isin(cols[name], allowed))
        if bad.size:
            k = int(bad[0])
            raise origin.error(
                f"column {name} (char {1 if name == 'LVLTYP1' else 2}): {cols[name][k]:g} is not "
                f"a level type ({', '.join(map(str, allowed))})",
                lines[k],
            )

"""Fields of fixed-width text records (the Wyoming listing's 7-character columns, IGRA 2's
records): each field is read from its own columns and must be a well-formed number there, or
blank. Anything else (a letter, a stray space or point, a value cut off by the end of the line)
is an error naming the file, the line and the column: a damaged field never becomes another
number."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from chutesim.environment.sounding_origin import Origin

__all__ = ["Column", "read_field"]


@dataclass(frozen=True)
class Column:
    """A field of ``name`` in the characters ``start`` .. ``end - 1`` (0-based; messages
    count from 1), right-aligned; ``decimals`` digits after the point (``None``: any number
    of them, or none); ``missing``: the codes that mean "not given" (IGRA 2's -9999)."""

    name: str
    start: int
    end: int
    decimals: int | None = None
    missing: tuple[str, ...] = ()

    @property
    def chars(self) -> str:
        return f"chars {self.start + 1}-{self.end}"

    def pattern(self) -> re.Pattern[str]:
        return _pattern(self.decimals)


def _pattern(decimals: int | None) -> re.Pattern[str]:
    if decimals is None:
        return re.compile(r"-?\d+(?:\.\d+)?")
    if decimals == 0:
        return re.compile(r"-?\d+")
    return re.compile(rf"-?\d+\.\d{{{decimals}}}")


def read_field(line: str, col: Column, origin: Origin, lineno: int) -> float:
    """The value of ``col`` in ``line`` (line ``lineno`` of ``origin``'s file): NaN if the
    field is blank (or a "missing" code); a :class:`~chutesim.errors.ScenarioError` if it is
    cut by the end of the line, not right-aligned, or not a number of the column's form."""
    text = line[col.start : col.end]
    value = text.strip()
    if not value:
        return math.nan
    if len(line) < col.end:
        raise origin.error(
            f"the line ends inside column {col.name} ({col.chars}): {text!r} is cut off", lineno
        )
    if value in col.missing:
        return math.nan
    if text != text.rstrip() or not col.pattern().fullmatch(value):
        raise origin.error(
            f"column {col.name} ({col.chars}): {text!r} is not a number (the column holds "
            f"{_FORMS.get(col.decimals, f'numbers with {col.decimals} decimals')}, "
            "right-aligned)",
            lineno,
        )
    return float(value)


_FORMS = {None: "numbers", 0: "whole numbers", 1: "numbers with 1 decimal"}

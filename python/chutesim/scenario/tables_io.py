"""CSV tables beside a scenario TOML file.

A table file is plain CSV with optional ``#`` comment lines (anywhere; blank lines are skipped
too), then one header line, then rows of numbers:

- **1-D tables** (``parachute_CT.csv``, ``inflation_shape.csv``, a wind profile): the first
  column is the grid (its header names it: ``mach``, ``tau``, ``t_s``, ``alt_m``); every further
  column is one table on that grid, selected by its header (``stage1_lifting``)::

      # parachute tangential force coefficient on S0 vs Mach
      mach,stage1_lifting,stage2_descent
      0,0.600,0.840
      0.95,0.510,0.680

- **2-D tables** (``forebody_CA.csv``, ``_CN``, ``_Cm``): rows are total angle of attack, the
  first column is the row grid (``alpha_deg``), and the other column headers encode Mach after
  an ``M``: ``M0``, ``M0.4``, ``M0.95``, ``M1.2``::

      alpha_deg,M0,M0.4,M0.95
      0,0.280,0.280,0.380
      2,0.279,0.279,0.379

Errors name the field, the file and the line, and show at most a short escaped excerpt of a
line (never a whole line of an arbitrary file).

Numbers are written with Python's shortest round-trip form (``repr``), so a table written and read
back is bit-identical. Grids must be strictly increasing (checked where the table is used).
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from chutesim.errors import TableError
from chutesim.files import excerpt

__all__ = [
    "CsvTable",
    "format_csv",
    "format_number",
    "mach_header",
    "parse_csv",
    "parse_mach_header",
    "unreadable",
]

FloatArray = npt.NDArray[np.float64]


@dataclass
class CsvTable:
    """A parsed CSV table: the grid (first column) and the named data columns."""

    source: str
    grid_name: str
    grid: FloatArray
    columns: dict[str, FloatArray]
    comments: list[str] = field(default_factory=list)

    def column(self, name: str, field_path: str) -> FloatArray:
        """One data column by its header; a :class:`TableError` naming ``field_path`` if absent."""
        if name == self.grid_name:
            return self.grid
        try:
            return self.columns[name]
        except KeyError:
            known = _names([self.grid_name, *self.columns])
            raise TableError.invalid(
                field_path, name, f"no column {excerpt(name)} in {self.source}; columns are {known}"
            ) from None

    def as_2d(self, field_path: str) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Reads the table as 2-D: (row grid, column grid from the ``M<mach>`` headers, values)."""
        col_grid = np.array(
            [parse_mach_header(name, self.source, field_path) for name in self.columns],
            dtype=float,
        )
        if not self.columns:
            raise TableError.invalid(field_path, self.source, "a 2-D table needs data columns")
        values = np.column_stack([self.columns[name] for name in self.columns])
        return self.grid, col_grid, values


def unreadable(field_path: str, name: str, target: object, reason: object) -> TableError:
    """The error for a table file that cannot be read: it names the file as the scenario
    gives it and the absolute path tried (``name`` is relative to the scenario's folder,
    which the reader may not know)."""
    tried = os.path.abspath(target) if isinstance(target, os.PathLike) else str(target)
    return TableError.invalid(field_path, name, f"cannot read the CSV file {tried}: {reason}")


def parse_mach_header(name: str, source: str, field_path: str) -> float:
    """``"M0.95"`` -> 0.95; a :class:`TableError` for anything else."""
    text = name.strip()
    if len(text) >= 2 and text[0] in "Mm":
        try:
            return float(text[1:])
        except ValueError:
            pass
    raise TableError.invalid(
        field_path,
        _short(name),
        f"column header in {source} must encode Mach as 'M<number>' (e.g. 'M0.95')",
    )


def _short(text: str) -> str:
    """The value an error shows for a piece of a file: at most a short excerpt of it."""
    return text if len(text) <= 40 else text[:40] + "..."


def _names(names: Sequence[str], limit: int = 12) -> str:
    """Column names for a message: short excerpts, at most ``limit`` of them."""
    shown = ", ".join(excerpt(n) for n in names[:limit])
    return shown + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def format_number(x: float) -> str:
    """Shortest text that reads back as the same float (``1.0`` -> ``1``, ``0.4`` -> ``0.4``)."""
    text = repr(float(x))
    if text.endswith(".0"):
        text = text[:-2]
    return text


def mach_header(mach: float) -> str:
    """The column header of a Mach column of a 2-D table: 0.95 -> ``"M0.95"``."""
    return "M" + format_number(mach)


def parse_csv(text: str, source: str, field_path: str) -> CsvTable:
    """Parses a CSV table (see the module docstring); errors name ``field_path`` and the line."""
    comments: list[str] = []
    header: list[str] | None = None
    rows: list[list[float]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            comments.append(stripped[1:].strip())
            continue
        try:
            cells = next(csv.reader([stripped]))
        except csv.Error as exc:
            raise TableError.invalid(
                field_path, _short(stripped), f"{source}:{lineno}: not CSV ({exc})"
            ) from None
        cells = [c.strip() for c in cells]
        if header is None:
            header = cells
            if len(header) < 2:
                raise TableError.invalid(
                    field_path,
                    _short(stripped),
                    f"{source}:{lineno}: the header needs at least 2 columns",
                )
            if len(set(header)) != len(header):
                raise TableError.invalid(
                    field_path, _short(stripped), f"{source}:{lineno}: duplicate column names"
                )
            continue
        if len(cells) != len(header):
            raise TableError.invalid(
                field_path,
                _short(stripped),
                f"{source}:{lineno}: {len(cells)} cells, the header has {len(header)}",
            )
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise TableError.invalid(
                field_path, _short(stripped), f"{source}:{lineno}: a cell is not a number"
            ) from None
    if header is None or not rows:
        raise TableError.invalid(field_path, source, "the CSV file has no header or no rows")
    data = np.array(rows, dtype=float)
    columns = {name: data[:, j].copy() for j, name in enumerate(header[1:], start=1)}
    return CsvTable(source, header[0], data[:, 0].copy(), columns, comments)


def format_csv(
    grid_name: str,
    grid: Sequence[float] | FloatArray,
    columns: dict[str, FloatArray],
    comments: Sequence[str] = (),
) -> str:
    """Writes a table as CSV text: comment lines, header ``grid_name,<columns>``, rows."""
    out = io.StringIO()
    for comment in comments:
        for line in comment.splitlines():
            out.write(f"# {line}\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([grid_name, *columns])
    grid_arr = np.asarray(grid, dtype=float)
    cols = [np.asarray(c, dtype=float) for c in columns.values()]
    for i, g in enumerate(grid_arr):
        writer.writerow([format_number(g), *(format_number(c[i]) for c in cols)])
    return out.getvalue()

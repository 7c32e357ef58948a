"""Scenario files: TOML, with tables inline or in CSV files beside it.

The format (keys, tables, CSV references, events) is documented in ``docs/scenario-format.md``;
this module reads and writes it.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from chutesim.errors import ScenarioError, TableError
from chutesim.files import InputFileError, read_input_text
from chutesim.scenario.tables_io import (
    CsvTable,
    format_csv,
    mach_header,
    parse_csv,
    unreadable,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python < 3.11 only
    import tomli as tomllib

__all__ = ["CsvSpec", "CsvWriter", "CsvResolver", "read_toml_document", "write_toml_document"]

FloatArray = npt.NDArray[np.float64]


class _Readable(Protocol):
    """A directory-like object: :class:`pathlib.Path` or an ``importlib.resources`` Traversable."""

    def joinpath(self, *descendants: str) -> Any: ...


@dataclass(frozen=True)
class CsvSpec:
    """Where a table goes when a scenario is written with CSV tables.

    ``group`` is the file stem, ``grid_header`` the header of the grid column, ``by`` how the data
    column is named (``"label"``: after the owning stage; ``"field"``: after the field), and
    ``description`` the comment written at the top of the file.
    """

    group: str
    grid_header: str
    by: str | None
    description: str


def read_toml_document(path: str | Path) -> dict[str, Any]:
    """Reads a TOML file into a dict; an unreadable file (missing, not a regular file, over
    64 MiB, not UTF-8) and syntax errors become :class:`ScenarioError` naming the file."""
    p = Path(path)
    try:
        text = read_input_text(p)
    except InputFileError as exc:
        raise ScenarioError.invalid(str(p), None, f"cannot read the scenario file: {exc}") from None
    return parse_toml_text(text, str(p))


def parse_toml_text(text: str, source: str) -> dict[str, Any]:
    """Parses TOML text; syntax errors (and nesting too deep for the parser) become
    :class:`ScenarioError` naming ``source``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError.invalid(source, None, f"TOML syntax error: {exc}") from None
    except RecursionError:
        raise ScenarioError.invalid(
            source, None, "TOML syntax error: arrays or inline tables nested too deeply"
        ) from None


def write_toml_document(path: str | Path, doc: Mapping[str, Any], header: str = "") -> None:
    """Writes a dict as TOML with ``tomli_w``; ``header`` lines are written as comments first."""
    try:
        import tomli_w
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("writing TOML needs the 'tomli-w' package: pip install tomli-w") from exc
    text = tomli_w.dumps(dict(doc))
    lines = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    Path(path).write_text(lines + ("\n" if lines else "") + text, encoding="utf-8")


class CsvResolver:
    """Resolves ``{ csv = ..., column = ... }`` table references relative to a directory."""

    def __init__(self, base: _Readable | None) -> None:
        self.base: _Readable = base if base is not None else Path.cwd()
        self._cache: dict[str, CsvTable] = {}

    def _read(self, name: str, field_path: str) -> str:
        """The text of the CSV file ``name``: an absolute path as given, a relative one inside
        the base directory (leaving it with ``..`` is an error)."""
        if os.path.isabs(name):
            target: Any = Path(name)
        else:
            norm = os.path.normpath(name)
            if norm == os.pardir or norm.startswith(os.pardir + os.sep):
                raise TableError.invalid(
                    f"{field_path}.csv",
                    name,
                    "a relative CSV path must stay inside the scenario's folder (it leaves it "
                    "with '..'); give an absolute path to read a table from elsewhere",
                )
            target = self.base.joinpath(name)
        try:
            if isinstance(target, Path):
                return read_input_text(target)
            # A packaged resource (the embedded default): trusted, read as it is.
            return target.read_text(encoding="utf-8")  # type: ignore[no-any-return]
        except (InputFileError, OSError, UnicodeDecodeError) as exc:
            raise unreadable(field_path, name, target, exc) from None

    def read_text(self, name: str, field_path: str) -> str:
        """The text of a file referenced by the scenario (a sounding, ...): the same path
        rules as a CSV table (relative inside the base directory, or absolute)."""
        return self._read(name, field_path)

    def _table(self, name: str, field_path: str) -> CsvTable:
        if name not in self._cache:
            self._cache[name] = parse_csv(self._read(name, field_path), name, field_path)
        return self._cache[name]

    def grid_header(self, ref: Mapping[str, Any], field_path: str) -> str:
        """The header of the grid column of a resolved reference's CSV file."""
        return self._table(str(ref.get("csv")), field_path).grid_name

    def resolve(
        self, ref: Mapping[str, Any], ndim: int, field_path: str
    ) -> tuple[FloatArray, list[FloatArray], str]:
        """Loads a reference: (table, [its grids, row grid first], source file name)."""
        allowed = {"csv"} if ndim == 2 else {"csv", "column"}
        for key in ref:
            if key not in allowed:
                raise TableError.invalid(
                    f"{field_path}.{key}",
                    ref[key],
                    f"unknown key in a CSV reference; expected {sorted(allowed)}",
                )
        name = ref.get("csv")
        if not isinstance(name, str) or not name:
            raise TableError.invalid(
                f"{field_path}.csv", name, "must be the name of a CSV file beside the TOML file"
            )
        table = self._table(name, field_path)
        if ndim == 2:
            rows, cols, values = table.as_2d(field_path)
            return values, [rows, cols], name
        column = ref.get("column")
        if not isinstance(column, str):
            raise TableError.invalid(
                f"{field_path}.column",
                column,
                f"a 1-D table needs `column` (one of {[table.grid_name, *table.columns]})",
            )
        return table.column(column, field_path), [table.grid], name


@dataclass
class _Column:
    grid: FloatArray
    label: str
    values: FloatArray
    ref: dict[str, Any]


@dataclass
class CsvWriter:
    """Collects the tables of a scenario being written and lays them out in CSV files."""

    groups: dict[str, tuple[CsvSpec, list[_Column]]] = field(default_factory=dict)
    files: dict[str, str] = field(default_factory=dict)

    def add_1d(
        self, spec: CsvSpec, grid: FloatArray, label: str, values: FloatArray
    ) -> dict[str, Any]:
        """Registers a 1-D table; returns its (to be completed) reference for the TOML."""
        if label == spec.grid_header:
            label += "_"  # the header names the grid column
        ref: dict[str, Any] = {"csv": "", "column": label}
        self.groups.setdefault(spec.group, (spec, []))[1].append(
            _Column(np.asarray(grid), label, np.asarray(values), ref)
        )
        return ref

    def add_2d(
        self, spec: CsvSpec, rows: FloatArray, cols: FloatArray, values: FloatArray
    ) -> dict[str, Any]:
        """Writes a 2-D table (rows x Mach columns) to its own file; returns its reference."""
        name = self._unique(f"{spec.group}.csv")
        columns = {mach_header(m): np.asarray(values)[:, j] for j, m in enumerate(cols)}
        comments = [spec.description, f"rows: {spec.grid_header}; columns: Mach (header M<mach>)"]
        self.files[name] = format_csv(spec.grid_header, rows, columns, comments)
        return {"csv": name}

    def _unique(self, name: str) -> str:
        stem, suffix = name[: -len(".csv")], ".csv"
        k = 1
        while name in self.files:
            k += 1
            name = f"{stem}_{k}{suffix}"
        return name

    def finish(self) -> dict[str, str]:
        """Lays out the 1-D groups (columns on the same grid share a file); file name -> text."""
        for group, (spec, columns) in self.groups.items():
            partitions: list[list[_Column]] = []
            for col in columns:
                for part in partitions:
                    if np.array_equal(part[0].grid, col.grid) and all(
                        c.label != col.label for c in part
                    ):
                        part.append(col)
                        break
                else:
                    partitions.append([col])
            for part in partitions:
                name = self._unique(f"{group}.csv")
                for col in part:
                    col.ref["csv"] = name
                self.files[name] = format_csv(
                    spec.grid_header,
                    part[0].grid,
                    {c.label: c.values for c in part},
                    [spec.description],
                )
        self.groups = {}
        return dict(self.files)

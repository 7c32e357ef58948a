"""The chunk work of a Monte Carlo study: :func:`run_chunk` flies a range of samples in the core
and returns their columns. Module level, with picklable arguments (JSON strings and ints), so
that any :class:`concurrent.futures.Executor` (threads, processes, Dask) can run it.

Columns, one row per sample: ``index``, ``status`` (code; names in :data:`STATUS_NAMES`),
``message`` ("" when it reached the ground), ``n_steps``, ``warning_flags`` (bits of
:data:`WARNING_CODES`), every dispersed input (named by its path) and the summary outputs."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from chutesim import _core

__all__ = [
    "META_COLUMNS",
    "STATUS_NAMES",
    "WARNING_CODES",
    "columns_from_raw",
    "data_columns",
    "run_chunk",
]

#: Trajectory status names by code (``status`` column).
STATUS_NAMES: tuple[str, ...] = tuple(_core.status_names())
#: Warning codes by flag bit of the ``warning_flags`` column.
WARNING_CODES: tuple[str, ...] = tuple(_core.warning_names())
#: The codes whose samples a study keeps out of its statistics (the warning puts the result
#: in doubt; declared by the core, ``WarningCode::keeps_out_of_statistics``), and their bits.
WARNINGS_KEPT_OUT: tuple[str, ...] = tuple(_core.warnings_kept_out())
KEPT_OUT_FLAGS: int = sum(1 << WARNING_CODES.index(code) for code in WARNINGS_KEPT_OUT)


def doubtful(status: Any, flags: Any) -> np.ndarray:
    """Mask of the flights that reached the ground (status 0) with a warning that puts the
    result in doubt (a bit of ``KEPT_OUT_FLAGS``)."""
    bits = np.asarray(flags).astype(np.int64)
    return (np.asarray(status) == 0) & ((bits & KEPT_OUT_FLAGS) != 0)


def count_by_code(flags: Any, bits: int = -1) -> dict[str, int]:
    """Flights with each warning code among ``bits`` (default every code), by name, in bit
    order; codes no flight has are left out."""
    f = np.asarray(flags).astype(np.int64)
    counts = {
        code: int(np.count_nonzero(f & (1 << bit)))
        for bit, code in enumerate(WARNING_CODES)
        if (bits >> bit) & 1
    }
    return {code: k for code, k in counts.items() if k}


#: The columns every row has before its inputs and outputs.
META_COLUMNS = ("index", "status", "message", "n_steps", "warning_flags")


def run_chunk(
    scenario_json: str,
    dispersions_json: str,
    seed: int,
    start: int,
    count: int,
    threads: int | None = None,
    integrator: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Flies samples ``[start, start + count)`` and returns their columns (a dict of numpy
    arrays: ``index``, ``status``, ``message`` (object array of str), ``n_steps``, inputs,
    outputs, plus ``__inputs__`` / ``__outputs__`` name lists). Runs in Rust on ``threads``
    rayon threads with the GIL released; usable on any executor's worker."""
    from chutesim import _core as core

    raw = core.run_batch(
        scenario_json,
        dispersions_json,
        int(seed),
        int(start),
        int(count),
        threads=threads,
        solver=dict(integrator or {}),
    )
    return columns_from_raw(raw)


def columns_from_raw(raw: Mapping[str, Any]) -> dict[str, Any]:
    cols: dict[str, Any] = {
        "index": np.asarray(raw["index"], dtype=np.int64),
        "status": np.asarray(raw["status"], dtype=np.uint8),
        "message": np.array(raw["message"], dtype=object),
        "n_steps": np.asarray(raw["n_steps"]).astype(np.int64),
        "warning_flags": np.asarray(raw["warning_flags"]).astype(np.int64),
    }
    if cols["message"].shape != cols["index"].shape:  # an empty list gives shape (0,) anyway
        cols["message"] = np.empty(len(cols["index"]), dtype=object)
        cols["message"][:] = list(raw["message"])
    for name in raw["input_names"]:
        cols[name] = np.asarray(raw["inputs"][name], dtype=np.float64)
    for name in raw["output_names"]:
        cols[name] = np.asarray(raw["outputs"][name], dtype=np.float64)
    cols["__inputs__"] = list(raw["input_names"])
    cols["__outputs__"] = list(raw["output_names"])
    return cols


def data_columns(cols: Mapping[str, Any]) -> dict[str, Any]:
    """The columns without the ``__inputs__`` / ``__outputs__`` name lists."""
    return {k: v for k, v in cols.items() if not k.startswith("__")}


# ---------------------------------------------------------------------------------------------

"""The rows of a batch as columns: :class:`ResultTable`, the part that Monte Carlo results
(:class:`~chutesim.mc.result.MonteCarloResult`) and sweep results
(:class:`~chutesim.design.sweep.SweepResult`) share: columns read on demand from memory or a
results store (read-only, cached), the masks of the flights that reached the ground and of
those the statistics use (:attr:`ResultTable.ok`: no warning that puts the result in doubt),
and the counts of statuses and warnings."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from chutesim.mc.worker import KEPT_OUT_FLAGS, STATUS_NAMES, count_by_code, doubtful

__all__ = ["KEY_OUTPUTS", "ResultTable"]

#: Outputs shown by the histograms and the summaries of a batch (those it has).
KEY_OUTPUTS = (
    "impact_downrange_m",
    "impact_crossrange_m",
    "impact_speed_mps",
    "impact_path_angle_deg",
    "impact_time_s",
    "apex_alt_m",
    "peak_axial_g",
    "descent.peak_riser_force_n",
    "lifting.peak_riser_force_n",
)


class ResultTable:
    """Rows of a batch, one per flight, as columns (``reader.column(name)``, ``reader.n``)
    described by ``manifest`` (``output_names``). A subclass names its :attr:`columns` and
    may derive some of them (:meth:`_load`)."""

    #: The column holding the status codes (0: reached the ground).
    status_code_column = "status"
    #: Whether :attr:`ok` leaves out the flights :attr:`kept_out` by a warning: a Monte Carlo
    #: study's statistics do; a sweep shows every design point (its ``warnings`` column names
    #: each point's).
    keeps_doubtful_out = True

    def __init__(
        self,
        reader: Any,
        manifest: Mapping[str, Any],
        *,
        wall_time_s: float | None = None,
        n_run: int | None = None,
        path: Path | None = None,
    ) -> None:
        self._reader = reader
        self.manifest = dict(manifest)
        self.n: int = int(reader.n)
        self.output_names: list[str] = list(manifest["output_names"])
        self.wall_time_s = wall_time_s
        self.n_run = n_run
        self.path = path
        self._cache: dict[str, np.ndarray] = {}

    # -- columns ----------------------------------------------------------------------------

    @property
    def columns(self) -> list[str]:
        raise NotImplementedError

    def _load(self, name: str) -> np.ndarray:
        """Column ``name`` as stored (a subclass derives its computed columns here)."""
        return np.asarray(self._reader.column(name))

    def _peek(self, name: str) -> np.ndarray:
        """One column without adding it to the cache (the cached array if there is one): for
        passes over many columns that need each only once, so that memory holds one column at
        a time instead of all of them (26 outputs are 208 MB at n = 10^6)."""
        if name in self._cache:
            return self._cache[name]
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns are {self.columns}")
        col = self._load(name)
        col.setflags(write=False)
        return col

    def column(self, name: str) -> np.ndarray:
        """One column (read-only; cached)."""
        if name not in self._cache:
            self._cache[name] = self._peek(name)
        return self._cache[name]

    __getitem__ = column

    @property
    def table(self) -> dict[str, np.ndarray]:
        """Every column, by name."""
        return {name: self.column(name) for name in self.columns}

    # -- counts -----------------------------------------------------------------------------

    @property
    def reached_ground(self) -> np.ndarray:
        """Mask of the flights that reached the ground (status ``impact``)."""
        return np.asarray(self.column(self.status_code_column) == 0)

    @property
    def kept_out(self) -> np.ndarray:
        """Mask of the flights that reached the ground with a warning that puts the result in
        doubt (``WARNINGS_KEPT_OUT``: a table or sounding used beyond its data, contradictory
        fields, ...): counted, and kept out of the statistics."""
        return doubtful(self.column(self.status_code_column), self._peek("warning_flags"))

    @property
    def ok(self) -> np.ndarray:
        """Mask of the flights the statistics use: they reached the ground (status
        ``impact``), with no warning that keeps them out (:attr:`kept_out`) where the table
        :attr:`keeps_doubtful_out`."""
        if not self.keeps_doubtful_out:
            return self.reached_ground
        return self.reached_ground & ~self.kept_out

    @property
    def n_failed(self) -> int:
        """Flights that did not reach the ground (a status other than ``impact``)."""
        return int(self.n - np.count_nonzero(self.reached_ground))

    @property
    def n_kept_out(self) -> int:
        """Flights that reached the ground but are kept out of the statistics by a warning."""
        return int(np.count_nonzero(self.kept_out))

    def kept_out_by_warning(self) -> dict[str, int]:
        """The flights kept out of the statistics (:attr:`kept_out`) with each warning code
        that keeps them out (a flight with two such codes counts under both)."""
        return count_by_code(self._peek("warning_flags")[self.kept_out], KEPT_OUT_FLAGS)

    @property
    def samples_per_s(self) -> float | None:
        if not self.wall_time_s or not self.n_run:
            return None
        return self.n_run / self.wall_time_s

    def status_counts(self) -> dict[str, int]:
        """Flights per status name (every status that occurs, in the order of the codes)."""
        codes, counts = np.unique(self.column(self.status_code_column), return_counts=True)
        return {STATUS_NAMES[int(c)]: int(k) for c, k in zip(codes, counts)}

    def failed_by_status(self) -> dict[str, int]:
        """Failed flights per status name (statuses other than ``impact``)."""
        return {k: v for k, v in self.status_counts().items() if k != "impact"}

    def warnings_by_code(self) -> dict[str, int]:
        """Flights (of all, ok or not) with each warning code (``WARNING_CODES``; codes no
        flight had are left out). A warning does not make a flight fail; one that puts the
        result in doubt (``table_clamped``, ...) keeps it out of the statistics
        (:meth:`kept_out_by_warning`), one that is a finding (``negative_margin``) does not."""
        # Read, not cached: the statistics pass holds one column at a time.
        return count_by_code(self._peek("warning_flags"))

    def failures(self, limit: int | None = 20) -> list[tuple[int, str, str]]:
        """(index, status, message) of the flights that did not reach the ground (the first
        ``limit``)."""
        bad = np.flatnonzero(~self.reached_ground)
        if limit is not None:
            bad = bad[:limit]
        idx = self.column("index")
        codes, msg = self.column(self.status_code_column), self.column("message")
        return [(int(idx[i]), STATUS_NAMES[int(codes[i])], str(msg[i])) for i in bad]

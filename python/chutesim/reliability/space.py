"""A dispersion study's standard-normal space, flown: points ``u`` (one coordinate per
continuous dispersion) with the levels of its discrete inputs, mapped to the sample's inputs
by the core's own inverse-CDF transform and correlations, and flown as one batch on the
Monte Carlo engine (``chutesim._core.run_normal_points``)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from chutesim import _core
from chutesim.errors import DesignError
from chutesim.mc.study import MonteCarlo
from chutesim.mc.worker import KEPT_OUT_FLAGS, columns_from_raw, count_by_code, doubtful
from chutesim.reliability.failure import Failure

Array = npt.NDArray[np.float64]

#: Status code of a flight that reached the ground.
IMPACT = 0


class FlightSpace:
    """The standard-normal space of ``MonteCarlo(scenario, dispersions, solver=...)``.

    ``coordinates``: the continuous dispersions (column names); ``factors``: the discrete
    inputs as ``(names, levels)`` (each level equally likely); :meth:`combinations` lists every
    combination of factor levels with its probability."""

    def __init__(
        self,
        scenario: Any,
        dispersions: Any,
        *,
        threads: int | None = None,
        solver: Mapping[str, Any] | None = None,
    ) -> None:
        self.mc = MonteCarlo(scenario, dispersions, solver=solver)
        info = _core.normal_space(self.mc.scenario_json, self.mc.dispersions_json)
        self.coordinates: list[str] = list(info["coordinates"])
        self.factors: list[tuple[list[str], int]] = [(list(n), int(k)) for n, k in info["factors"]]
        self.output_names: list[str] = list(info["output_names"])
        self.threads = threads
        self.n_flights = 0
        #: Flights that reached the ground with a warning that puts their result in doubt
        #: (``WARNINGS_KEPT_OUT``), by code: a Monte Carlo study keeps such flights out of its
        #: statistics; an estimator's chain cannot drop them, so they are counted and shown.
        self.doubtful_by_warning: dict[str, int] = {}

    @property
    def dim(self) -> int:
        return len(self.coordinates)

    def combinations(self) -> list[tuple[tuple[int, ...], float]]:
        """Every combination of the factors' levels with its probability (one, of
        probability 1, without discrete inputs)."""
        levels = [range(k) for _, k in self.factors]
        n = math.prod(k for _, k in self.factors)
        return [(tuple(c), 1.0 / n) for c in itertools.product(*levels)]

    def fly(self, u: Array, levels: tuple[int, ...]) -> dict[str, Any]:
        """Flies the points ``u`` (``(n, dim)``) at factor levels ``levels``; the batch's
        columns (status, inputs, outputs)."""
        u = np.ascontiguousarray(np.atleast_2d(u), dtype=np.float64).reshape(-1, self.dim)
        lv = np.tile(np.asarray(levels, dtype=np.uint64), (len(u), 1)).reshape(
            len(u), len(self.factors)
        )
        raw = _core.run_normal_points(
            self.mc.scenario_json,
            self.mc.dispersions_json,
            u,
            np.ascontiguousarray(lv),
            self.n_flights,
            threads=self.threads,
            solver=dict(self.mc.integrator),
        )
        self.n_flights += len(u)
        cols = columns_from_raw(raw)
        self._count_doubtful(cols)
        return cols

    def _count_doubtful(self, cols: Mapping[str, Any]) -> None:
        flags = np.asarray(cols["warning_flags"])
        in_doubt = doubtful(cols["status"], flags)
        for code, k in count_by_code(flags[in_doubt], KEPT_OUT_FLAGS).items():
            self.doubtful_by_warning[code] = self.doubtful_by_warning.get(code, 0) + k

    def limit_state(self, failure: Failure, levels: tuple[int, ...], status_fails: bool) -> Any:
        """``g(u)`` of the flights at ``levels``: ``failure.margin`` of the output; a flight
        that did not reach the ground is ``-inf`` (a failure) with ``status_fails``, else
        ``+inf``."""
        if failure.output not in self.output_names:
            raise DesignError.invalid(
                "failure",
                failure.output,
                "no such output; outputs are " + ", ".join(self.output_names),
            )

        def g(u: Array) -> Array:
            cols = self.fly(u, levels)
            gv = failure.margin(cols[failure.output])
            bad = (cols["status"] != IMPACT) | ~np.isfinite(gv)
            return np.where(bad, -np.inf if status_fails else np.inf, gv)

        return g

    def scenario_json(self, u: Array, levels: tuple[int, ...]) -> str:
        """The scenario (core JSON) of the point ``u`` at ``levels``: what its flight flew."""
        return _core.normal_point_scenario(
            self.mc.scenario_json,
            self.mc.dispersions_json,
            [float(x) for x in np.asarray(u, dtype=np.float64).ravel()],
            [int(x) for x in levels],
        )

"""The result of a probability estimate: the estimate and its interval, the levels of a
subset simulation, the failure samples (each can be re-flown) and the convergence history."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from chutesim.reliability import samplers
from chutesim.reliability.failure import Failure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from chutesim.reliability.space import FlightSpace
    from chutesim.scenario.model import Scenario

Part = tuple[float, tuple[int, ...], list[samplers.Estimate]]


@dataclass(frozen=True)
class FailureSample:
    """A failed sample: its standard-normal point ``u``, the levels of the discrete inputs,
    and its limit-state value ``g`` (<= 0; ``-inf``: the flight did not reach the ground)."""

    u: npt.NDArray[np.float64]
    levels: tuple[int, ...]
    g: float


def lognormal_ci(p: float, cov: float) -> tuple[float, float]:
    """The 95 % interval of a positive estimate with coefficient of variation ``cov`` in the
    lognormal approximation: p·exp(∓1.96 s), s² = ln(1 + cov²)."""
    if p <= 0.0 or not math.isfinite(cov):
        return (0.0, math.inf if p <= 0.0 else p * math.inf)
    s = math.sqrt(math.log1p(cov * cov))
    return (p * math.exp(-samplers.Z95 * s), p * math.exp(samplers.Z95 * s))


class ProbabilityResult:
    """``p`` (the estimate), ``ci95``, ``cov`` (coefficient of variation), ``n_flights``
    (limit-state evaluations), ``method``, ``ci_method`` (``"clopper-pearson"`` for plain Monte
    Carlo without discrete inputs, else ``"lognormal"``: p·exp(∓1.96 s), s² = ln(1 + cov²)),
    ``levels`` (subset simulation: the first run's :class:`~chutesim.reliability.samplers.Level`
    list, thresholds and conditional probabilities), ``failures`` (:class:`FailureSample`),
    ``history`` (rows: flights, p, cov) and ``parts`` (per combination of discrete levels:
    weight, levels, runs); ``cov_runs``: with three or more subset runs, the coefficient of
    variation from their spread (None otherwise); ``doubtful_by_warning``: the flights that
    reached the ground with a warning that puts their result in doubt (``table_clamped``, ...),
    by code — a Monte Carlo study keeps such flights out of its statistics, an estimator's
    chains cannot, so a non-empty count says the estimate rests partly on them."""

    def __init__(
        self,
        method: str,
        parts: list[Part],
        space: FlightSpace | None,
        failure: Failure | None,
    ) -> None:
        self.method = method
        self.parts = parts
        self.space = space
        self.failure = failure
        p = var = 0.0
        n = 0
        for weight, _, runs in parts:
            pc, cc = samplers.combine_runs(runs)
            p += weight * pc
            var += (weight * pc * cc) ** 2 if math.isfinite(cc) else math.inf
            n += sum(r.n for r in runs)
        self.p = p
        self.cov = math.sqrt(var) / p if p > 0 else math.inf
        self.n_flights = n
        self.doubtful_by_warning: dict[str, int] = (
            dict(space.doubtful_by_warning) if space is not None else {}
        )
        only = parts[0][2][0]
        if method == "mc" and len(parts) == 1 and only.k is not None:
            self.ci_method = "clopper-pearson"
            self.ci95 = samplers.clopper_pearson(only.k, only.n)
        else:
            self.ci_method = "lognormal"
            self.ci95 = lognormal_ci(p, self.cov)
        #: subset simulation with one combination and >= 3 runs: the coefficient of
        #: variation of their mean from the runs' own spread (an empirical check of ``cov``,
        #: which is Au & Beck's estimate and can be optimistic); else None
        self.cov_runs: float | None = None
        runs0 = parts[0][2]
        if method == "subset" and len(parts) == 1 and len(runs0) >= 3 and p > 0:
            ps = np.array([r.p for r in runs0])
            self.cov_runs = float(ps.std(ddof=1) / math.sqrt(len(ps)) / ps.mean())
        self.levels: list[samplers.Level] = list(only.levels)
        self.design_point = only.design_point
        self.history = self._history()
        self.failures: list[FailureSample] = []
        for _, lv, runs in parts:
            for r in runs:
                if not len(r.u):
                    continue
                # A chain that rejects repeats its state: each failure point once.
                _, keep = np.unique(r.u, axis=0, return_index=True)
                for i in np.sort(keep):
                    self.failures.append(FailureSample(r.u[i], lv, float(r.g[i])))

    @classmethod
    def from_runs(
        cls,
        method: str,
        parts: list[Part],
        space: FlightSpace | None,
        failure: Failure | None,
    ) -> ProbabilityResult:
        return cls(method, parts, space, failure)

    def _history(self) -> list[tuple[int, float, float]]:
        """The running estimate (flights, p, cov): for subset simulation after each complete
        run (their mean), else after each batch; with discrete inputs only the final one."""
        runs = self.parts[0][2]
        if len(self.parts) > 1:
            return [(self.n_flights, self.p, self.cov)]
        if self.method != "subset":
            return list(runs[0].history)
        rows = []
        spent = 0
        for k in range(1, len(runs) + 1):
            spent += runs[k - 1].n
            p, c = samplers.combine_runs(runs[:k])
            rows.append((spent, p, c))
        return rows

    def __repr__(self) -> str:
        lo, hi = self.ci95
        return (
            f"ProbabilityResult({self.method}: p = {self.p:.3g}, 95 % [{lo:.3g}, {hi:.3g}], "
            f"cov {self.cov:.3f}, {self.n_flights} flights)"
        )

    def to_dict(self) -> dict[str, Any]:
        """The result as plain data (the CLI's ``--json``)."""

        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "method": self.method,
            "failure": None if self.failure is None else str(self.failure),
            "p": self.p,
            "ci95": [num(self.ci95[0]), num(self.ci95[1])],
            "ci_method": self.ci_method,
            "cov": num(self.cov),
            "cov_runs": self.cov_runs,
            "n_runs": len(self.parts[0][2]),
            "n_flights": self.n_flights,
            "n_failures": len(self.failures),
            "doubtful_by_warning": dict(self.doubtful_by_warning),
            "levels": [
                {"threshold": lv.threshold, "p_cond": lv.p_cond, "cov": lv.cov, "gamma": lv.gamma}
                for lv in self.levels
            ],
            "design_point_beta": None
            if self.design_point is None
            else float(np.linalg.norm(self.design_point)),
        }

    # -- failure samples --------------------------------------------------------------------

    def scenario(self, k: int) -> Scenario:
        """The scenario of failure sample ``k`` (its dispersed inputs): what it flew."""
        from chutesim.scenario.model import Scenario

        if self.space is None:
            raise ValueError("a probability of a plain limit state has no scenarios")
        s = self.failures[k]
        return Scenario.from_json(self.space.scenario_json(s.u, s.levels))

    def rerun(self, k: int, **kwargs: Any) -> Any:
        """Re-flies failure sample ``k`` with :func:`chutesim.simulate` at the estimate's
        integrator settings (keywords such as ``dt_out`` go to ``simulate``); its summary
        equals the flight the estimate counted."""
        from chutesim.flight.simulate import simulate

        assert self.space is not None
        return simulate(self.scenario(k), **{**self.space.mc.integrator, **kwargs})

    # -- figure -----------------------------------------------------------------------------

    def plot(self, path: str | Path | None = None) -> Figure:
        """The levels (each level's samples and threshold), the samples in the two
        coordinates along the failure samples' mean direction, and the estimate's
        convergence with its 95 % band; saved to ``path`` when given."""
        from chutesim.reliability.plots import probability_figure

        fig = probability_figure(self)
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig

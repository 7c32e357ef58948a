"""chutesim's subset simulation against an implementation it did not write: OpenTURNS'
``SubsetSampling`` (Au & Beck 2001 in OpenTURNS 1.28, conditional probability 0.1, 1000
samples per level), on limit states with no closed form, whose truth is a seeded brute-force
Monte Carlo: the four-branch series system (Waarts 2000; Schueremans & Van Gemert 2005; Echard
et al. 2011 give P = 2.233e-3 for k = 7), and a saddle in ten dimensions. Used by
tests/test_probability_openturns.py and the validation report (§7)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from chutesim.reliability import estimate

Limit = Callable[[np.ndarray], np.ndarray]
S2 = math.sqrt(2.0)


def four_branch(u: np.ndarray) -> np.ndarray:
    """The four-branch series system with k = 7: failure where any branch is <= 0."""
    x1, x2 = u[:, 0], u[:, 1]
    a = 3.0 + 0.1 * (x1 - x2) ** 2
    return np.minimum.reduce(
        [a - (x1 + x2) / S2, a + (x1 + x2) / S2, (x1 - x2) + 7.0 / S2, (x2 - x1) + 7.0 / S2]
    )


def saddle(u: np.ndarray) -> np.ndarray:
    """A curved (saddle-shaped) limit state over ten inputs, all of which matter."""
    return 3.6 - u[:, 0] - 0.25 * u[:, 1] ** 2 + 0.25 * u[:, 2] ** 2 - 0.1 * u[:, 3:].sum(axis=1)


@dataclass(frozen=True)
class Case:
    name: str
    d: int
    g: Limit


CASES = (Case("four-branch series system (k = 7)", 2, four_branch), Case("saddle", 10, saddle))


def brute_force(case: Case, n: int, seed: int = 2026, chunk: int = 1_000_000) -> tuple[float, int]:
    """Plain Monte Carlo P[g(U) <= 0] from ``n`` seeded standard-normal samples: (p, failures)."""
    rng = np.random.default_rng(seed)
    k = 0
    for start in range(0, n, chunk):
        m = min(chunk, n - start)
        k += int(np.count_nonzero(case.g(rng.standard_normal((m, case.d))) <= 0.0))
    return k / n, k


def openturns_subset(case: Case, seed: int) -> tuple[float, float, int]:
    """One OpenTURNS subset simulation: (p, its reported cov, evaluations)."""
    import openturns as ot

    ot.RandomGenerator.SetSeed(seed)
    f = ot.PythonFunction(
        case.d, 1, func_sample=lambda x: case.g(np.asarray(x)).reshape(-1, 1).tolist()
    )
    out = ot.CompositeRandomVector(f, ot.RandomVector(ot.Normal(case.d)))
    algo = ot.SubsetSampling(ot.ThresholdEvent(out, ot.LessOrEqual(), 0.0))
    algo.setMaximumOuterSampling(1000)
    algo.setBlockSize(1)
    algo.setConditionalProbability(0.1)
    algo.run()
    r = algo.getResult()
    return (
        float(r.getProbabilityEstimate()),
        float(r.getCoefficientOfVariation()),
        int(f.getEvaluationCallsNumber()),
    )


@dataclass(frozen=True)
class Comparison:
    case: Case
    truth: float
    truth_n: int
    ours: np.ndarray
    ours_flights: float
    theirs: np.ndarray
    theirs_evals: float

    @staticmethod
    def _mean_se(p: np.ndarray) -> tuple[float, float]:
        return float(p.mean()), float(p.std(ddof=1) / math.sqrt(p.size))

    @property
    def ours_mean_se(self) -> tuple[float, float]:
        return self._mean_se(self.ours)

    @property
    def theirs_mean_se(self) -> tuple[float, float]:
        return self._mean_se(self.theirs)

    @property
    def truth_se(self) -> float:
        return math.sqrt(self.truth * (1.0 - self.truth) / self.truth_n)

    def z(self, a: tuple[float, float], b: tuple[float, float]) -> float:
        """The difference of two estimates over their combined standard error."""
        return abs(a[0] - b[0]) / math.hypot(a[1], b[1])


def compare(case: Case, runs: int = 50, truth_n: int = 10_000_000) -> Comparison:
    """``runs`` seeded runs (seeds 0..runs-1) of each implementation, and the brute force."""
    truth, _ = brute_force(case, truth_n)
    ours = [estimate(case.g, case.d, method="subset", seed=s, target_cov=1.0) for s in range(runs)]
    theirs = [openturns_subset(case, s) for s in range(runs)]
    return Comparison(
        case,
        truth,
        truth_n,
        np.array([r.p for r in ours]),
        float(np.mean([r.n_flights for r in ours])),
        np.array([t[0] for t in theirs]),
        float(np.mean([t[2] for t in theirs])),
    )

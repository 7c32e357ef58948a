"""Variance-based (Sobol') sensitivity indices, first and total order, with bootstrap intervals.

::

    res = chutesim.sobol(chutesim.Scenario.default(),
                         bounds={"stages.descent.ct_scale": (0.8, 1.2),
                                 "release.mach": (0.85, 0.95)},
                         n=256, outputs=["impact_speed_mps", "impact_downrange_m"])
    res["impact_speed_mps"]["stages.descent.ct_scale"]   # {"S1", "S1_ci", "ST", "ST_ci"}
    res.to_pandas(); res.plot()

Each parameter is uniform on its bounds, independently. ``S1_i`` is the share of the output's
variance explained by parameter ``i`` alone, ``ST_i`` the share it takes part in, interactions
included (``ST_i >= S1_i``; ``sum S1 <= 1``; ``ST_i = 0`` means it can be fixed anywhere in its
range).

Design: a Saltelli design of ``n`` base points (:func:`chutesim.design.points.saltelli_points`:
matrices ``A`` and ``B`` from one scrambled Sobol' sequence of dimension ``2d`` of
``scipy.stats.qmc``, and ``AB_i`` = ``A`` with column ``i`` from ``B``), ``n (d + 2)`` flights
in one sweep through the batch engine (so it is parallel, deterministic, and resumable with
``out``). Estimators, as ``scipy.stats.sobol_indices``: Saltelli et al. (2010) for the first
order, ``S1_i = mean(f_B (f_ABi - f_A)) / V``, and Jansen (1999) for the total,
``ST_i = mean((f_A - f_ABi)^2) / (2 V)``, with ``V`` the variance of ``f_A`` and ``f_B``
together and every output first centred on their mean. Intervals: percentile bootstrap over
the base points (``n_resamples``, seeded).

Why not SALib: it implements the same design and estimators, but it would be a dependency
(with its own pandas/multiprocess requirements) for some forty lines of numpy, and its sampler
drives its own evaluation loop where chutesim needs one batch. scipy (already required) gives
the Sobol' sequence; the tests check these estimators on the Ishigami function, whose indices
are known in closed form, and against ``scipy.stats.sobol_indices``.

A base point whose flights do not all reach the ground (or give a non-finite output) is left
out of that output's indices (``n_used`` says how many were used; a warning names the count).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from chutesim.design import points as dp
from chutesim.design.sweep import Sweep
from chutesim.errors import ScenarioError
from chutesim.flight.simulate import ScenarioLike, load_scenario
from chutesim.flight.solver import SolverOptions
from chutesim.scenario.model import Scenario

__all__ = ["SobolResult", "sobol", "sobol_function", "sobol_indices"]

#: Outputs analysed when none are named.
DEFAULT_OUTPUTS = ("impact_speed_mps", "impact_downrange_m", "apex_alt_m", "impact_time_s")


def _first_total(fa: np.ndarray, fb: np.ndarray, fab: np.ndarray) -> tuple[Any, Any]:
    """S1 and ST along the last axis (base points): ``fa``, ``fb`` ``(..., n)``, ``fab``
    ``(d, ..., n)``. The outputs are centred on the mean of ``fa`` and ``fb`` first (Sobol' and
    Levitan 1999: the first-order estimator's variance grows with the mean), as scipy does."""
    both = np.concatenate([fa, fb], axis=-1)
    mean = np.mean(both, axis=-1, keepdims=True)
    fa, fb, fab = fa - mean, fb - mean, fab - mean
    var = np.var(both, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        s1 = np.mean(fb * (fab - fa), axis=-1) / var
        st = 0.5 * np.mean((fa - fab) ** 2, axis=-1) / var
    return s1, st


def sobol_indices(
    f_a: Any,
    f_b: Any,
    f_ab: Any,
    *,
    level: float = 0.95,
    n_resamples: int = 1000,
    seed: int = 0,
) -> dict[str, np.ndarray]:
    """First- and total-order indices from the outputs of a Saltelli design: ``f_a``, ``f_b``
    (``(n,)``) and ``f_ab`` (``(d, n)``; row ``i`` from ``AB_i``). Returns ``S1``, ``ST``
    (``(d,)``), their ``level`` percentile-bootstrap intervals ``S1_ci``, ``ST_ci``
    (``(d, 2)``, ``n_resamples`` resamples of the base points, generator seeded by ``seed``)
    and ``variance``. Every value must be finite."""
    fa = np.asarray(f_a, dtype=float)
    fb = np.asarray(f_b, dtype=float)
    fab = np.asarray(f_ab, dtype=float)
    if fa.ndim != 1 or fb.shape != fa.shape or fab.ndim != 2 or fab.shape[1] != fa.size:
        raise ValueError("f_a, f_b must be (n,) and f_ab (d, n)")
    if fa.size < 2:
        raise ValueError("need at least 2 base points")
    if not (np.isfinite(fa).all() and np.isfinite(fb).all() and np.isfinite(fab).all()):
        raise ValueError("every output of the design must be finite")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level}")
    d, n = fab.shape
    variance = float(np.var(np.concatenate([fa, fb])))
    if not variance > 0.0:
        # A constant output: no variance to apportion.
        nan1, nan2 = np.full(d, np.nan), np.full((d, 2), np.nan)
        return {
            "S1": nan1,
            "ST": nan1.copy(),
            "S1_ci": nan2,
            "ST_ci": nan2.copy(),
            "variance": np.asarray(variance),
        }
    s1, st = _first_total(fa, fb, fab)
    out: dict[str, np.ndarray] = {
        "S1": np.asarray(s1),
        "ST": np.asarray(st),
        "variance": np.asarray(variance),
    }
    rng = np.random.default_rng(seed)
    lo_q, hi_q = 100 * (1 - level) / 2, 100 * (1 + level) / 2
    s1_b = np.empty((n_resamples, d))
    st_b = np.empty((n_resamples, d))
    # In blocks of resamples, so that memory stays at a few MB for any n.
    block = max(1, min(n_resamples, 2_000_000 // max(n * (d + 2), 1)))
    for k0 in range(0, n_resamples, block):
        k1 = min(n_resamples, k0 + block)
        idx = rng.integers(0, n, size=(k1 - k0, n))
        a, b = fa[idx], fb[idx]
        ab = fab[:, idx]
        s1_k, st_k = _first_total(a, b, ab)
        s1_b[k0:k1] = np.asarray(s1_k).T
        st_b[k0:k1] = np.asarray(st_k).T
    out["S1_ci"] = np.nanpercentile(s1_b, [lo_q, hi_q], axis=0).T
    out["ST_ci"] = np.nanpercentile(st_b, [lo_q, hi_q], axis=0).T
    return out


def _short_list(names: Sequence[str], limit: int = 3) -> str:
    """``['a', 'b', 'c', ... (12 in all)]``: a list a repr can show on one line."""
    shown = ", ".join(repr(n) for n in names[:limit])
    more = f", ... ({len(names)} in all)" if len(names) > limit else ""
    return f"[{shown}{more}]"


@dataclass(repr=False)
class SobolResult:
    """Sobol' indices of each output for each parameter.

    ``res[output][param]`` is ``{"S1", "S1_ci", "ST", "ST_ci"}`` (intervals as (lo, hi));
    :attr:`first`, :attr:`total`, :attr:`first_ci`, :attr:`total_ci` hold the same by output
    then parameter; :attr:`variance` and :attr:`n_used` (base points used) per output;
    :attr:`sweep` is the :class:`~chutesim.design.sweep.SweepResult` of the design's flights
    (None for :func:`sobol_function`)."""

    params: list[str]
    outputs: list[str]
    n: int
    level: float
    bounds: dict[str, tuple[float, float]]
    first: dict[str, dict[str, float]] = field(default_factory=dict)
    total: dict[str, dict[str, float]] = field(default_factory=dict)
    first_ci: dict[str, dict[str, tuple[float, float]]] = field(default_factory=dict)
    total_ci: dict[str, dict[str, tuple[float, float]]] = field(default_factory=dict)
    variance: dict[str, float] = field(default_factory=dict)
    n_used: dict[str, int] = field(default_factory=dict)
    sweep: Any = None

    def __repr__(self) -> str:
        # Short, as pandas' is: the indices are in table() / to_pandas(), not here.
        return (
            f"SobolResult(n={self.n}, level={self.level:g}, params={_short_list(self.params)}, "
            f"outputs={_short_list(self.outputs)})"
        )

    def __getitem__(self, output: str) -> dict[str, dict[str, Any]]:
        if output not in self.first:
            raise KeyError(f"no indices for {output!r}; outputs are {self.outputs}")
        return {
            p: {
                "S1": self.first[output][p],
                "S1_ci": self.first_ci[output][p],
                "ST": self.total[output][p],
                "ST_ci": self.total_ci[output][p],
            }
            for p in self.params
        }

    def to_pandas(self) -> Any:
        """One row per (output, parameter): S1, S1_lo, S1_hi, ST, ST_lo, ST_hi."""
        try:
            import pandas as pd  # type: ignore[import-untyped,unused-ignore]
        except ImportError as exc:
            raise ImportError(
                "SobolResult.to_pandas() needs pandas, which is not installed: pip install pandas"
            ) from exc

        rows = []
        for o in self.first:
            for p in self.params:
                rows.append(
                    {
                        "output": o,
                        "param": p,
                        "S1": self.first[o][p],
                        "S1_lo": self.first_ci[o][p][0],
                        "S1_hi": self.first_ci[o][p][1],
                        "ST": self.total[o][p],
                        "ST_lo": self.total_ci[o][p][0],
                        "ST_hi": self.total_ci[o][p][1],
                    }
                )
        return pd.DataFrame(rows)

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready dict of everything but the sweep."""
        return {
            "params": self.params,
            "outputs": self.outputs,
            "n": self.n,
            "level": self.level,
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "n_used": self.n_used,
            "variance": self.variance,
            "indices": {
                o: {
                    p: {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}
                    for p, d in self[o].items()
                }
                for o in self.first
            },
        }

    def table(self) -> str:
        """A plain-text table of the indices with their intervals."""
        pct = round(self.level * 100)
        width = max(len(p) for p in self.params)
        lines = []
        for o in self.first:
            lines.append(f"{o}  (n = {self.n_used[o]} base points, {pct}% bootstrap intervals)")
            for p in self.params:
                a, b = self.first_ci[o][p]
                c, e = self.total_ci[o][p]
                lines.append(
                    f"  {p:<{width}}  S1 {self.first[o][p]:7.3f} [{a:6.3f}, {b:6.3f}]"
                    f"   ST {self.total[o][p]:7.3f} [{c:6.3f}, {e:6.3f}]"
                )
        return "\n".join(lines)

    def plot(self, outputs: Sequence[str] | None = None, **kwargs: Any) -> Any:
        """Bar chart of S1 and ST with their intervals, one panel per output
        (:func:`chutesim.design.plots.plot_sobol`)."""
        from chutesim.design.plots import plot_sobol

        return plot_sobol(self, outputs, **kwargs)


def _analyse(
    params: list[str],
    bounds: dict[str, tuple[float, float]],
    n: int,
    outputs: dict[str, np.ndarray],
    *,
    level: float,
    n_resamples: int,
    seed: int,
) -> SobolResult:
    """Indices from the stacked outputs ``[f_A; f_B; f_AB_1; ...; f_AB_d]`` of each output
    (``(n (d + 2),)``, NaN where a flight failed)."""
    d = len(params)
    res = SobolResult(params=params, outputs=list(outputs), n=n, level=level, bounds=bounds)
    for name, y in outputs.items():
        blocks = np.asarray(y, dtype=float).reshape(d + 2, n)
        good = np.isfinite(blocks).all(axis=0)
        used = int(good.sum())
        res.n_used[name] = used
        if used < n:
            warnings.warn(
                f"Sobol indices of {name}: {n - used} of {n} base points left out (a flight of "
                "theirs did not reach the ground or gave no value)",
                stacklevel=3,
            )
        if used < 2:
            nan = math.nan
            res.first[name] = {p: nan for p in params}
            res.total[name] = {p: nan for p in params}
            res.first_ci[name] = {p: (nan, nan) for p in params}
            res.total_ci[name] = {p: (nan, nan) for p in params}
            res.variance[name] = nan
            continue
        b = blocks[:, good]
        r = sobol_indices(b[0], b[1], b[2:], level=level, n_resamples=n_resamples, seed=seed)
        res.first[name] = {p: float(v) for p, v in zip(params, r["S1"])}
        res.total[name] = {p: float(v) for p, v in zip(params, r["ST"])}
        res.first_ci[name] = {p: (float(a), float(c)) for p, (a, c) in zip(params, r["S1_ci"])}
        res.total_ci[name] = {p: (float(a), float(c)) for p, (a, c) in zip(params, r["ST_ci"])}
        res.variance[name] = float(r["variance"])
    return res


def _design(
    bounds: Mapping[str, Any], n: int, seed: int
) -> tuple[list[str], dict[str, tuple[float, float]], np.ndarray]:
    paths, lo, hi = dp.check_bounds(bounds)
    a, b, ab = dp.saltelli_points(lo, hi, n, seed)
    stacked = np.vstack([a, b, *ab])
    return paths, {p: (float(x), float(y)) for p, x, y in zip(paths, lo, hi)}, stacked


def sobol_function(
    func: Callable[[np.ndarray], Any],
    bounds: Mapping[str, tuple[float, float]],
    n: int = 1024,
    *,
    seed: int = 0,
    level: float = 0.95,
    n_resamples: int = 1000,
) -> SobolResult:
    """Sobol' indices of a vectorised function ``func(x)`` of ``x`` ``(m, d)`` (columns in
    the order of ``bounds``) returning ``(m,)`` values, or a dict of such outputs, with each
    parameter uniform on its bounds (the same design and estimators as :func:`sobol`)."""
    paths, bnds, x = _design(bounds, n, seed)
    y = func(x)
    outs = (
        {k: np.asarray(v, dtype=float) for k, v in y.items()}
        if isinstance(y, Mapping)
        else {"f": np.asarray(y, dtype=float)}
    )
    return _analyse(paths, bnds, n, outs, level=level, n_resamples=n_resamples, seed=seed)


def sobol(
    scenario: ScenarioLike | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    n: int = 256,
    outputs: Sequence[str] | None = None,
    *,
    seed: int = 0,
    level: float = 0.95,
    n_resamples: int = 1000,
    threads: int | None = None,
    out: str | Path | None = None,
    resume: bool = True,
    progress: bool = False,
    solver: SolverOptions | Mapping[str, Any] | None = None,
    method: str | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    h_max: float | None = None,
    h: float | None = None,
) -> SobolResult:
    """Sobol' indices (first and total order, ``level`` bootstrap intervals) of ``outputs``
    (summary output names; default :data:`DEFAULT_OUTPUTS`) of ``scenario`` (default: the
    notional laydown) for parameters uniform on ``bounds`` = ``{path: (lo, hi)}``, from a
    Saltelli design of ``n`` base points (``n (d + 2)`` flights; a power of two keeps the
    Sobol' sequence balanced), flown as one sweep (``threads``, ``out``, ``resume`` and the
    integrator settings as :func:`chutesim.sweep`). ``seed`` fixes the design and the
    bootstrap."""
    if not bounds:
        raise ScenarioError.invalid("bounds", bounds, "give {path: (low, high), ...}")
    sc = Scenario.default() if scenario is None else load_scenario(scenario)
    paths, bnds, x = _design(bounds, n, seed)
    design = {
        "mode": "saltelli",
        "n": int(n),
        "seed": int(seed),
        "bounds": {p: list(b) for p, b in bnds.items()},
    }
    options = SolverOptions.of(solver, method=method, rtol=rtol, atol=atol, h_max=h_max, h=h)
    study = Sweep(sc, paths, x, design=design, solver=options)
    names = (
        list(outputs)
        if outputs is not None
        else [o for o in DEFAULT_OUTPUTS if o in study.output_names]
    )
    unknown = [o for o in names if o not in study.output_names]
    if unknown:
        raise ScenarioError.invalid(
            "outputs", unknown[0], f"not a summary output; outputs are {study.output_names}"
        )
    run = study.run(threads=threads, out=out, resume=resume, progress=progress)
    # The indices are statistics: a point whose warning puts it in doubt stays out, as in a
    # Monte Carlo study (the sweep itself shows every point).
    ok = run.reached_ground & ~run.kept_out
    ys = {o: np.where(ok, run[o], np.nan) for o in names}
    res = _analyse(paths, bnds, int(n), ys, level=level, n_resamples=n_resamples, seed=seed)
    res.sweep = run
    return res

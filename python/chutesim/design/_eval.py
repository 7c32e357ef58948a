"""One design point: the scenario with some values set, flown once (or as a dispersion study
with common random numbers), and the quantities a study asks for, by name.

A quantity is named by

- a summary output (``impact_speed_mps``, ``apex_alt_m``, ``descent.peak_riser_force_n``: the
  Monte Carlo output names, :func:`output_names`),
- a scenario path (``stages.descent.ct_scale``: the value itself, no flight needed), or
- a statistic of a summary output over a dispersion study: ``mean:``, ``std:``, ``min:``,
  ``max:``, ``median:`` or ``pNN:`` (a percentile, ``p99``, ``p2.5``) before the output name
  (``p99:impact_speed_mps``), or
- the probability of a failure over the dispersion study, ``P:`` before the failure
  (``P:impact_speed_mps>30``): one subset simulation (:func:`chutesim.probability`) with ``n``
  flights per level at the study's seed, so the same design point always gives the same value.

:func:`evaluate` is the one function that flies: a faster single-call path changes only it.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from chutesim import _core
from chutesim.design.points import check_pair
from chutesim.errors import ChutesimError, DesignError, ScenarioError
from chutesim.flight.solver import SolverOptions
from chutesim.flight.trajectory import STAGE_UNITS, SUMMARY_KEYS, Trajectory
from chutesim.presentation import CANOPY_UNITS
from chutesim.scenario.model import Scenario

__all__ = [
    "Evaluation",
    "INTEGRATOR_DEFAULTS",
    "Quantity",
    "evaluate",
    "fly",
    "flat_summary",
    "integrator_settings",
    "output_names",
    "parse_quantity",
    "varied_values",
]


#: The integrator settings' defaults (the core's, through :class:`~chutesim.SolverOptions`).
INTEGRATOR_DEFAULTS: dict[str, Any] = SolverOptions().as_dict()

_STATS = ("mean", "std", "min", "max", "median")
_PERCENTILE = re.compile(r"^p(\d+(?:\.\d+)?)$")


def integrator_settings(overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    """The integrator settings (:class:`~chutesim.SolverOptions`, the core's defaults) with
    ``overrides``; an unknown or bad setting is a DesignError naming ``integrator``."""
    try:
        return SolverOptions.of(overrides).as_dict()
    except ScenarioError as exc:
        raise DesignError.invalid("integrator", exc.value, exc.reason or str(exc)) from None


def output_names(scenario: Scenario) -> list[str]:
    """The summary outputs of ``scenario``'s flights, as the core lays out the Monte Carlo
    output columns: the scalar summary keys, then ``<stage>.<field>`` per stage and, for a
    cluster of two or more canopies, ``<stage>.canopy<i>.<field>`` per canopy."""
    return _core.output_names(json.dumps(scenario.to_core_dict()))


def flat_summary(summary: Mapping[str, Any]) -> dict[str, float]:
    """A trajectory summary as ``{output name: value}`` (NaN where not reached), with the
    names of :func:`output_names`."""
    out = {k: float(summary[k]) for k in SUMMARY_KEYS}
    for st in summary.get("stages", []):
        for f in STAGE_UNITS:
            out[f"{st['name']}.{f}"] = float(st[f])
        canopies = st.get("canopies", [])
        if len(canopies) >= 2:
            for i, c in enumerate(canopies):
                for f in CANOPY_UNITS:
                    out[f"{st['name']}.canopy{i}.{f}"] = float(c[f])
    return out


@dataclass(frozen=True)
class Quantity:
    """A named quantity: ``kind`` ``"output"`` (of the nominal flight), ``"path"`` (a scenario
    value) or ``"stat"`` (``stat`` of ``output`` over the dispersion study; ``q`` the
    percentile for ``pNN``)."""

    name: str
    kind: str
    output: str = ""
    stat: str = ""
    q: float = math.nan


def parse_quantity(name: Any, where: str, scenario: Scenario, robust: bool) -> Quantity:
    """Resolves ``name`` (see the module docstring); ``where`` names the input in errors
    (``objective``, ``constraints[0]``); ``robust``: a dispersion study is declared."""
    if not isinstance(name, str) or not name.strip():
        raise DesignError.invalid(where, name, "a quantity is named by a non-empty string")
    name = name.strip()
    outputs = output_names(scenario)
    if name.startswith("P:"):
        from chutesim.reliability.failure import Failure

        fail = Failure.of(name[2:].strip(), where)
        if fail.output not in outputs:
            raise DesignError.invalid(
                where, name, f"unknown output {fail.output!r}; outputs are {', '.join(outputs)}"
            )
        if not robust:
            raise DesignError.invalid(
                where, name, "a probability needs a dispersion study: give dispersions= and n="
            )
        return Quantity(name, "prob", fail.output, name[2:].strip())
    if ":" in name:
        stat, _, out = name.partition(":")
        stat, out = stat.strip(), out.strip()
        m = _PERCENTILE.match(stat)
        if stat not in _STATS and m is None:
            raise DesignError.invalid(
                where,
                name,
                f"unknown statistic {stat!r}; statistics are {', '.join(_STATS)} and pNN "
                "(a percentile, e.g. p99)",
            )
        q = float(m.group(1)) if m else math.nan
        if m and not 0.0 <= q <= 100.0:
            raise DesignError.invalid(where, name, "a percentile is between p0 and p100")
        if out not in outputs:
            raise DesignError.invalid(
                where, name, f"unknown output {out!r}; outputs are {', '.join(outputs)}"
            )
        if not robust:
            raise DesignError.invalid(
                where,
                name,
                "a statistic needs a dispersion study: give dispersions= and n=",
            )
        return Quantity(name, "stat", out, stat, q)
    if name in outputs:
        return Quantity(name, "output", name)
    try:
        value = scenario.get(name)
    except ChutesimError:
        value = None
        known = False
    else:
        known = True
    if known and isinstance(value, (int, float)) and not isinstance(value, bool):
        return Quantity(name, "path", name)
    raise DesignError.invalid(
        where,
        name,
        f"neither a summary output nor a numeric scenario path; outputs are {', '.join(outputs)}",
    )


def statistic(values: np.ndarray, q: Quantity) -> float:
    """``q.stat`` of the finite ``values`` (NaN if there are none)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan
    if q.stat == "mean":
        return float(np.mean(v))
    if q.stat == "std":
        return float(np.std(v, ddof=1)) if v.size > 1 else math.nan
    if q.stat == "min":
        return float(np.min(v))
    if q.stat == "max":
        return float(np.max(v))
    if q.stat == "median":
        return float(np.median(v))
    # Linear interpolation between order statistics: continuous in the samples, so with common
    # random numbers a smooth function of the design variables where the ranking is fixed.
    return float(np.percentile(v, q.q))


def varied_values(
    scenario: Scenario, vary: Any, where: str = "vary"
) -> dict[str, tuple[float, float]]:
    """Checks ``vary`` (``{path: (lo, hi)}``): numeric scenario paths, finite ``lo < hi``."""
    if not isinstance(vary, Mapping) or not vary:
        raise DesignError.invalid(where, vary, "give {path: (lo, hi), ...} with at least one path")
    out: dict[str, tuple[float, float]] = {}
    for path, bounds in vary.items():
        f = f"{where}.{path}"
        if not isinstance(path, str):
            raise DesignError.invalid(where, path, "a varied value is named by its dotted path")
        try:
            value = scenario.get(path)
        except ChutesimError as exc:
            raise DesignError.invalid(f, None, f"not a scenario path: {exc}") from None
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise DesignError.invalid(
                f, value, "the value there is not a number: only numbers can be varied"
            )
        out[path] = check_pair(f, bounds, DesignError.invalid)
    return out


def fly(
    scenario: Scenario, integrator: Mapping[str, Any], dt_out: float | None = None
) -> Trajectory:
    """One flight with :func:`chutesim.simulate` at ``integrator`` settings, recorded every
    ``dt_out`` seconds; ``dt_out=None`` records as little as possible (the events and the end:
    the summary does not depend on the recording, and recording is most of a call's cost)."""
    from chutesim.flight.simulate import simulate

    if dt_out is None:
        dt_out = float(scenario.end.t_max_s)
    return simulate(scenario, dt_out=dt_out, **integrator)


@dataclass
class Evaluation:
    """One design point's ``values`` by quantity name (NaN where not available), whether its
    flight(s) ``ok`` (the nominal reached the ground; the study has successful samples),
    the nominal's ``status`` / ``message``, and the dispersion samples that failed."""

    x: dict[str, float]
    values: dict[str, float]
    ok: bool
    status: str = "impact"
    message: str = ""
    n_failed_samples: int = 0
    summary: dict[str, float] = field(default_factory=dict)


def evaluate(
    scenario: Scenario,
    x: Mapping[str, float],
    quantities: Sequence[Quantity],
    *,
    integrator: Mapping[str, Any],
    dispersions: Any = None,
    n: int | None = None,
    seed: int = 0,
    threads: int | None = None,
) -> Evaluation:
    """The ``quantities`` at design point ``x`` (``{path: value}`` set on ``scenario``).

    The nominal flight is flown if an output is asked for; the dispersion study (``n``
    samples of ``dispersions`` with ``seed``: the same draws at every design point, so
    statistics are smooth in ``x``) if a statistic is. A design point the scenario rejects
    (e.g. a negative mass) is not ok, status ``invalid_input``."""
    xd = {k: float(v) for k, v in x.items()}
    values = {q.name: math.nan for q in quantities}
    try:
        sc = scenario.with_values(xd)
    except ScenarioError as exc:
        return Evaluation(xd, values, False, "invalid_input", str(exc))
    ok, status, message, flat = True, "impact", "", {}
    for q in quantities:
        if q.kind == "path":
            values[q.name] = float(sc.get(q.name))
    if any(q.kind == "output" for q in quantities):
        traj = fly(sc, integrator)
        flat = flat_summary(traj.summary())
        ok, status, message = traj.ok, traj.status, traj.message
        for q in quantities:
            if q.kind == "output":
                values[q.name] = flat[q.output]
    n_failed = 0
    stats = [q for q in quantities if q.kind == "stat"]
    if stats:
        from chutesim.mc.study import MonteCarlo

        try:
            mc = MonteCarlo(sc, dispersions, seed, **integrator)
        except ScenarioError as exc:
            return Evaluation(xd, values, False, "invalid_input", str(exc))
        res = mc.run(int(n or 0), threads=threads)
        n_failed = int(res.n_failed)
        good = res.ok
        if not good.any():
            ok, status = False, "all_samples_failed"
            message = f"all {res.n} dispersion samples failed"
        for q in stats:
            values[q.name] = statistic(res[q.output][good], q)
    for q in quantities:
        if q.kind == "prob":
            values[q.name] = failure_probability(sc, q, integrator, dispersions, n, seed, threads)
    if any(not math.isfinite(v) for v in values.values()) and ok:
        ok, status = False, "not_reached"
        missing = [k for k, v in values.items() if not math.isfinite(v)]
        message = f"no value for {', '.join(missing)} (the flight never got there)"
    return Evaluation(xd, values, ok, status, message, n_failed, flat)


def failure_probability(
    scenario: Scenario,
    q: Quantity,
    integrator: Mapping[str, Any],
    dispersions: Any,
    n: int | None,
    seed: int,
    threads: int | None,
) -> float:
    """The probability quantity ``q`` (``P:...``): one subset simulation with ``n`` flights per
    level (rounded up to a multiple of 10) at ``seed``; a deterministic function of the design
    point."""
    from chutesim.reliability import probability

    per_level = max(10, 10 * math.ceil(int(n or 0) / 10))
    res = probability(
        scenario,
        dispersions,
        q.stat,
        method="subset",
        target_cov=math.inf,
        seed=seed,
        threads=threads,
        n_per_level=per_level,
        solver=integrator,
    )
    return float(res.p)

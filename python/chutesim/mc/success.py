"""Probabilities of a Monte Carlo study's samples, with exact intervals: the probability of
success against requirements (:func:`success_probability`), by failure mode, and the
probability of a negative structural margin per stage (:func:`margin_probability`).

A sample's failure mode is read from the study's failure columns (``failure.<mode>`` or
``failure.<mode>.<stage>``, 1 where the sample flew that failure; the dispersion file's
``[[failures]]``): the column name without ``failure.``, several joined by ``+``, ``none``
for a nominal sample (:func:`failure_modes`).

Intervals are Clopper–Pearson's exact (central) binomial intervals: for k successes of n,
``[B(a/2; k, n-k+1), B(1-a/2; k+1, n-k)]`` with B the beta quantile (0 and 1 at the ends),
which cover p with probability at least ``level`` for every p.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from scipy import stats

__all__ = [
    "FAILURE_PREFIX",
    "Requirement",
    "clopper_pearson",
    "failure_modes",
    "margin_probability",
    "parse_requirement",
    "success_probability",
]

#: The prefix of a failure's input column.
FAILURE_PREFIX = "failure."

#: A requirement: (output name, ``"<="`` / ``">="`` / ``"<"`` / ``">"``, value).
Requirement = tuple[str, str, float]

_OPS = ("<=", ">=", "<", ">")


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """The exact ``level`` interval of a binomial probability from k successes in n trials
    (NaN, NaN for n = 0)."""
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be within (0, 1), got {level}")
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k = {k}, n = {n}")
    if n == 0:
        return (float("nan"), float("nan"))
    a = 1.0 - level
    lo = 0.0 if k == 0 else float(stats.beta.ppf(0.5 * a, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1.0 - 0.5 * a, k + 1, n - k))
    return (lo, hi)


def parse_requirement(text: str) -> Requirement:
    """``"impact_speed_mps<=25"`` -> ``("impact_speed_mps", "<=", 25.0)`` (blanks allowed)."""
    m = re.fullmatch(r"\s*([^<>=\s]+)\s*(<=|>=|<|>)\s*(\S+)\s*", text)
    if m is None:
        raise ValueError(f"requirement {text!r}: give NAME<=VALUE or NAME>=VALUE")
    try:
        value = float(m.group(3))
    except ValueError:
        raise ValueError(f"requirement {text!r}: {m.group(3)!r} is not a number") from None
    return (m.group(1), m.group(2), value)


def _requirement(r: Requirement | str) -> Requirement:
    if isinstance(r, str):
        return parse_requirement(r)
    name, op, value = r
    if op not in _OPS:
        raise ValueError(f"requirement {r!r}: the comparison is one of {', '.join(_OPS)}")
    return (str(name), op, float(value))


def _meets(values: np.ndarray, op: str, value: float) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        out = {
            "<=": values <= value,
            ">=": values >= value,
            "<": values < value,
            ">": values > value,
        }[op]
    return np.asarray(out)


def failure_modes(input_names: Sequence[str], column: Any, n: int) -> np.ndarray:
    """Each sample's failure mode (``none``, ``skip_reef.descent``, ``a+b``), from the failure
    columns among ``input_names`` read by ``column(name)``."""
    names = [c for c in input_names if c.startswith(FAILURE_PREFIX)]
    out = np.full(n, "none", dtype=object)
    for name in names:
        on = np.asarray(column(name)) > 0.5
        label = name[len(FAILURE_PREFIX) :]
        for i in np.flatnonzero(on):
            out[i] = label if out[i] == "none" else f"{out[i]}+{label}"
    return out


def _entry(ok: np.ndarray, level: float) -> dict[str, Any]:
    n, k = int(ok.size), int(np.count_nonzero(ok))
    return {
        "n": n,
        "k": k,
        "p": k / n if n else float("nan"),
        "ci95" if level == 0.95 else "ci": list(clopper_pearson(k, n, level)),
    }


def success_probability(
    result: Any,
    requirements: Iterable[Requirement | str],
    *,
    statuses_fail: bool = True,
    level: float = 0.95,
) -> dict[str, Any]:
    """P(success) of a study's samples: a sample succeeds when every requirement holds (a
    NaN output fails it) and, with ``statuses_fail`` (default), it ended in status
    ``impact`` (any other status is a failure; ``statuses_fail=False`` judges the other
    samples by their outputs alone). A sample that reached the ground with a warning that puts
    its result in doubt (``result.kept_out``) is judged neither way: it is left out of ``n``
    and counted in ``n_kept_out``. Returns ``{"p", "ci95", "n", "k", "n_kept_out",
    "by_failure_mode": {mode: {"n", "k", "p", "ci95"}}}`` (``ci`` instead of ``ci95`` at
    another ``level``)."""
    reqs = [_requirement(r) for r in requirements]
    n = int(result.n)
    ok = np.asarray(result.reached_ground) if statuses_fail else np.ones(n, dtype=bool)
    ok = ok.copy()
    judged = ~np.asarray(result.kept_out)
    for name, op, value in reqs:
        if name not in result.output_names and name not in result.input_names:
            raise ValueError(f"requirement on {name!r}: not a column of this study")
        ok &= _meets(np.asarray(result.column(name), dtype=float), op, value)
    out = _entry(ok[judged], level)
    out["n_kept_out"] = int(n - np.count_nonzero(judged))
    modes = np.asarray(result.column("failure_mode"))
    by: dict[str, Any] = {}
    for mode in sorted(set(modes[judged].tolist()), key=lambda m: (m != "none", m)):
        by[mode] = _entry(ok[judged & (modes == mode)], level)
    out["by_failure_mode"] = by
    out["requirements"] = [list(r) for r in reqs]
    out["statuses_fail"] = statuses_fail
    return out


def margin_probability(result: Any, *, level: float = 0.95) -> dict[str, Any]:
    """P(margin of safety < 0) per stage with a rated strength (its
    ``<stage>.margin_of_safety`` column finite somewhere), over the samples where that stage
    flew (finite margin): ``{stage: {"n", "k", "p", "ci95"}}``. A stage with a modelled
    deployment (its ``<stage>.snatch_margin_of_safety`` finite somewhere) adds the same for
    its snatch load under ``"snatch"``: ``{stage: {..., "snatch": {"n", "k", "p", "ci95"}}}``."""
    out: dict[str, Any] = {}
    suffix = ".margin_of_safety"
    names = set(result.output_names)
    for name in result.output_names:
        if not name.endswith(suffix):  # (not `<stage>.snatch_margin_of_safety`)
            continue
        m = np.asarray(result.column(name), dtype=float)
        flew = np.isfinite(m)
        if not flew.any():
            continue
        stage = name[: -len(suffix)]
        out[stage] = _entry(m[flew] < 0.0, level)
        snatch_name = f"{stage}.snatch_margin_of_safety"
        if snatch_name in names:
            s = np.asarray(result.column(snatch_name), dtype=float)
            if np.isfinite(s).any():
                out[stage]["snatch"] = _entry(s[np.isfinite(s)] < 0.0, level)
    return out

"""The optimisation spec file of ``chutesim optimize SPEC.toml``.

::

    # Smallest descent canopy that lands below 22 m/s in 99 % of flights.
    scenario = "scenario.toml"     # optional, relative to this file (default: the embedded
                                   # notional laydown scenario)
    seed = 0                       # optional: exploration points and dispersion samples
    n_start = 16                   # optional: exploration points
    maxiter = 200                  # optional: COBYLA evaluation budget
    polish = true                  # optional: SLSQP polish
    constraint_tol = 0.0           # optional: how far below 0 a margin may be for success, in
                                   # the constraint's unit (one number, or one per constraint)

    [vary]                         # design variables: path = [lo, hi]
    "stages.descent.ct_scale" = [0.5, 1.5]

    [objective]                    # exactly one of min / max
    min = "stages.descent.ct_scale"

    [[constraints]]                # any number
    name = "p99:impact_speed_mps"  # a summary output, a scenario path, or a statistic
    op = "<="                      # "<=" or ">="  (a statistic needs [robust])
    value = 22.0

    [robust]                       # optional: the dispersion study of statistics (p99:...);
                                   # without one in [objective] or [[constraints]] it is not
                                   # flown, and the result warns (robust_unused)
    dispersions = "default"        # "default" or a dispersion TOML file (relative to this file)
    n = 200                        # samples (the same at every design point)
    threads = 2                    # optional

    [integrator]                   # optional: method, rtol, atol, h_max, h (as chutesim run)
    rtol = 1e-6

Every key is checked; errors are :class:`~chutesim.errors.DesignError` naming the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from chutesim.errors import DesignError, ScenarioError

__all__ = ["load_spec", "spec_to_kwargs"]

_TOP = {
    "scenario",
    "seed",
    "n_start",
    "maxiter",
    "polish",
    "tol",
    "fd_step",
    "constraint_tol",
    "vary",
    "objective",
    "constraints",
    "robust",
    "integrator",
}
_ROBUST = {"dispersions", "n", "threads"}
_CONSTRAINT = {"name", "op", "value"}


def _table(doc: Mapping[str, Any], key: str, required: bool) -> Mapping[str, Any]:
    v = doc.get(key)
    if v is None:
        if required:
            raise DesignError.invalid(key, None, f"the spec needs a [{key}] table")
        return {}
    if not isinstance(v, Mapping):
        raise DesignError.invalid(key, v, "must be a table")
    return v


def _int(doc: Mapping[str, Any], key: str, low: int, where: str | None = None) -> int | None:
    v = doc.get(key)
    if v is None:
        return None
    if not isinstance(v, int) or isinstance(v, bool) or v < low:
        raise DesignError.invalid(where or key, v, f"must be an integer >= {low}")
    return v


def _float(doc: Mapping[str, Any], key: str) -> float | None:
    v = doc.get(key)
    if v is None:
        return None
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
        raise DesignError.invalid(key, v, "must be a finite number")
    return float(v)


def _file(base: Path, value: Any, where: str) -> Path:
    if not isinstance(value, str) or not value:
        raise DesignError.invalid(where, value, "must be a file name")
    p = Path(value)
    p = p if p.is_absolute() else base / p
    if not p.is_file():
        raise DesignError.invalid(where, value, f"no such file: {p}")
    return p


def spec_to_kwargs(doc: Mapping[str, Any], base: Path) -> dict[str, Any]:
    """The :func:`chutesim.optimize` arguments of a parsed spec (files relative to ``base``)."""
    from chutesim.mc.dispersions import Dispersions
    from chutesim.scenario.model import Scenario

    unknown = sorted(set(doc) - _TOP)
    if unknown:
        raise DesignError.invalid(
            unknown[0], None, f"unknown key; the spec's keys are {', '.join(sorted(_TOP))}"
        )
    kw: dict[str, Any] = {}
    if "scenario" in doc:
        kw["scenario"] = Scenario.from_toml(_file(base, doc["scenario"], "scenario"))
    else:
        kw["scenario"] = Scenario.default()
    vary = _table(doc, "vary", True)
    if not vary:
        raise DesignError.invalid("vary", None, "give at least one path = [lo, hi]")
    for path, b in vary.items():
        if not (isinstance(b, list) and len(b) == 2):
            raise DesignError.invalid(f"vary.{path}", b, "must be [lo, hi]")
    kw["vary"] = {p: tuple(b) for p, b in vary.items()}
    obj = _table(doc, "objective", True)
    senses = [k for k in obj if k in ("min", "max")]
    extra = sorted(set(obj) - {"min", "max"})
    if extra:
        raise DesignError.invalid(f"objective.{extra[0]}", None, "the keys are min or max")
    if len(senses) != 1:
        raise DesignError.invalid("objective", dict(obj), "give exactly one of min and max")
    kw["objective"] = (senses[0], obj[senses[0]])
    cons = doc.get("constraints", [])
    if not isinstance(cons, list):
        raise DesignError.invalid("constraints", cons, "must be an array of tables [[constraints]]")
    out = []
    for i, c in enumerate(cons):
        where = f"constraints[{i}]"
        if not isinstance(c, Mapping):
            raise DesignError.invalid(where, c, "must be a table {name, op, value}")
        bad = sorted(set(c) - _CONSTRAINT)
        if bad:
            raise DesignError.invalid(f"{where}.{bad[0]}", None, "the keys are name, op, value")
        for k in sorted(_CONSTRAINT):
            if k not in c:
                raise DesignError.invalid(f"{where}.{k}", None, "required")
        out.append((c["name"], c["op"], c["value"]))
    kw["constraints"] = out
    for key in ("seed", "n_start", "maxiter"):
        v = _int(doc, key, 0 if key == "seed" else 1)
        if v is not None:
            kw[key] = v
    for key in ("tol", "fd_step"):
        f = _float(doc, key)
        if f is not None:
            kw[key] = f
    if "constraint_tol" in doc:
        ct = doc["constraint_tol"]
        kw["constraint_tol"] = list(ct) if isinstance(ct, list) else ct  # checked by optimize
    if "polish" in doc:
        if not isinstance(doc["polish"], bool):
            raise DesignError.invalid("polish", doc["polish"], "must be true or false")
        kw["polish"] = doc["polish"]
    robust = _table(doc, "robust", False)
    if robust:
        bad = sorted(set(robust) - _ROBUST)
        if bad:
            raise DesignError.invalid(
                f"robust.{bad[0]}", None, f"unknown key; keys are {', '.join(sorted(_ROBUST))}"
            )
        d = robust.get("dispersions")
        if d is None:
            raise DesignError.invalid("robust.dispersions", None, 'required (a file or "default")')
        if d == "default":
            kw["dispersions"] = Dispersions.default()
        else:
            kw["dispersions"] = Dispersions.from_toml(_file(base, d, "robust.dispersions"))
        n = _int(robust, "n", 2, "robust.n")
        if n is None:
            raise DesignError.invalid("robust.n", None, "required: the number of samples")
        kw["n"] = n
        t = _int(robust, "threads", 1, "robust.threads")
        if t is not None:
            kw["threads"] = t
    integ = _table(doc, "integrator", False)
    if integ:
        kw["integrator"] = dict(integ)
    return kw


def load_spec(path: str | Path) -> dict[str, Any]:
    """Reads and checks a spec file; returns the :func:`chutesim.optimize` arguments."""
    from chutesim.scenario.toml_io import read_toml_document

    p = Path(path)
    try:
        doc = read_toml_document(p)
    except ScenarioError as exc:
        raise DesignError.invalid(str(p), None, exc.reason or str(exc)) from None
    return spec_to_kwargs(doc, p.parent)

"""The distributions a dispersion draws from: thin, typed, immutable holders of one kind of
the core's dispersion document (``dist = "normal"`` and its parameters, ``DistDoc`` in
``rust/core/src/mc/dist.rs``).

The core owns the document and every rule. Its JSON Schema (``chutesim schema dispersions``)
gives the kinds, their parameters and the apply modes: the classes here are checked against it
at import (a class whose kind or parameters are not the core's raises ``TypeError``), and each
object is checked by the core when it is built (``_core.check_distribution``:
:class:`~chutesim.errors.DispersionError` naming the parameter, ``Normal(std=-1)`` names
``std``). Python only turns values into the document's JSON types (finite numbers, a list of
rows) and says so in the same words when it cannot.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from chutesim import _core
from chutesim.errors import DispersionError

__all__ = [
    "APPLY_MODES",
    "KINDS",
    "TARGET_KEYS",
    "Distribution",
    "LogNormal",
    "Normal",
    "Samples",
    "Triangular",
    "TruncatedNormal",
    "Uniform",
    "core_json",
    "core_schema",
    "plain",
]

# ---------------------------------------------------------------------------------------------
# The core's document


@functools.lru_cache(maxsize=1)
def core_schema() -> dict[str, Any]:
    """The core's JSON Schema of the dispersion document (``chutesim schema dispersions``)."""
    schema: dict[str, Any] = json.loads(_core.json_schema("dispersions"))
    return schema


#: The keys of a dispersion entry that say where and how it acts (the rest are ``dist`` and
#: its parameters).
TARGET_KEYS = ("path", "paths", "name", "apply")


def _consts(definition: Mapping[str, Any]) -> tuple[str, ...]:
    """The string values of a schema enum (``enum``, or ``oneOf`` of ``const``)."""
    if "enum" in definition:
        return tuple(definition["enum"])
    return tuple(v["const"] for v in definition["oneOf"])


def _core_kinds() -> dict[str, tuple[set[str], set[str]]]:
    """Each distribution kind of the core's entry: (its parameters, the required ones)."""
    out = {}
    for variant in core_schema()["$defs"]["DispersionDoc"]["oneOf"]:
        props = variant["properties"]
        params = set(props) - {"dist", *TARGET_KEYS}
        out[props["dist"]["const"]] = (params, set(variant.get("required", ())) & params)
    return out


#: How a draw combines with the nominal value (the core's ``Apply``).
APPLY_MODES: tuple[str, ...] = _consts(core_schema()["$defs"]["Apply"])


def core_json(doc: Any) -> str | None:
    """``doc`` as the core's JSON text, or None when it holds what JSON cannot (NaN, objects):
    the classes then say so in their own words."""
    try:
        return json.dumps(plain(doc), allow_nan=False)
    except (TypeError, ValueError):
        return None


def _num(name: str, value: Any, *, optional: bool = False) -> float | None:
    """``value`` as a JSON number (a finite float), or DispersionError naming ``name``."""
    if value is None:
        if optional:
            return None
        raise DispersionError.invalid(name, None, f"`{name}` is required")
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)):
        raise DispersionError.invalid(name, value, f"`{name}` must be a number")
    try:
        x = float(value)
    except OverflowError:
        raise DispersionError.invalid(
            name, value, f"`{name}` is too large for a float: magnitude over 1.8e308"
        ) from None
    except (TypeError, ValueError):
        raise DispersionError.invalid(name, value, f"`{name}` must be a number") from None
    if not math.isfinite(x):
        raise DispersionError.invalid(name, x, f"`{name}` must be finite")
    return x


# ---------------------------------------------------------------------------------------------
# Distributions


class Distribution:
    """Base class of the distributions: small immutable value objects holding one kind of the
    core's document (``dist = kind`` and its parameters). The kinds and their parameters are
    the core's (checked at import); so are the rules on the values, checked when the object is
    built (:class:`~chutesim.errors.DispersionError` naming the parameter, e.g. ``std``)."""

    kind: ClassVar[str] = ""
    _params: ClassVar[tuple[str, ...]] = ()
    #: Keys of the file form that its reader turns into parameters (Samples: ``csv``).
    _file_params: ClassVar[tuple[str, ...]] = ()

    def _set_params(self, *values: Any, optional: tuple[str, ...] = ()) -> None:
        """Sets each of :attr:`_params`, in order, to its value as a JSON number (``None``
        allowed for the ``optional`` ones), makes the object immutable and has the core check
        it."""
        for param, value in zip(self._params, values, strict=True):
            setattr(self, param, _num(param, value, optional=param in optional))
        self._freeze()

    def _freeze(self) -> None:
        object.__setattr__(self, "_frozen", True)
        text = core_json(self.to_doc())
        if text is None:
            raise DispersionError.invalid(self.kind, None, "values must be finite numbers")
        _core.check_distribution(text)

    def to_doc(self) -> dict[str, Any]:
        """The core's document of this distribution: ``{"dist": kind, <parameters>}`` (a
        left-out optional parameter is absent)."""
        out: dict[str, Any] = {"dist": self.kind}
        for name, value in self.params().items():
            if value is not None:
                out[name] = value.tolist() if isinstance(value, np.ndarray) else value
        return out

    def params(self) -> dict[str, Any]:
        """The parameters as given (``None`` for a left-out optional one)."""
        return {name: getattr(self, name) for name in self._params}

    def resolved(self, apply: str = "delta") -> dict[str, Any]:
        """The parameters as a dispersion applied as ``apply`` uses them (the core fills a
        left-out mean: 0 for delta, 1 for scale)."""
        entry = {"path": self.kind, "apply": apply, **self.to_doc()}
        resolved: dict[str, Any] = json.loads(_core.check_dispersion(json.dumps(entry)))
        return resolved

    def describe(self, apply: str = "delta") -> str:
        """Short human text, e.g. ``N(0, 0.01)``."""
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in self.params().items())})"

    def _shown(self, apply: str) -> dict[str, Any]:
        try:
            return self.resolved(apply)
        except DispersionError:  # e.g. no mean for absolute: shown as given
            return self.params()

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params().items() if v is not None)
        return f"{type(self).__name__}({args})"

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._key() == other._key()  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((type(self).__name__, self._key()))

    def _key(self) -> Any:
        return tuple(getattr(self, n) for n in self._params)

    def __setattr__(self, name: str, value: Any) -> None:
        if getattr(self, "_frozen", False):
            raise AttributeError(f"{type(self).__name__} is immutable")
        object.__setattr__(self, name, value)


def _fmt(x: float | None) -> str:
    return "?" if x is None else f"{x:.6g}"


class Normal(Distribution):
    """Normal distribution N(mean, std). ``mean=None``: 0 for delta, 1 for scale."""

    kind = "normal"
    _params = ("mean", "std")
    mean: float | None
    std: float

    def __init__(self, mean: float | None = None, std: float | None = None) -> None:
        self._set_params(mean, std, optional=("mean",))

    def describe(self, apply: str = "delta") -> str:
        p = self._shown(apply)
        return f"N({_fmt(p['mean'])}, {_fmt(p['std'])})"


class TruncatedNormal(Distribution):
    """Normal N(mean, std) restricted to ``[low, high]`` (``None``: unbounded on that side).
    ``mean=None``: 0 for delta, 1 for scale. ``TruncatedNormal(0, 3, low=0)`` is the
    half-normal."""

    kind = "truncated_normal"
    _params = ("mean", "std", "low", "high")
    mean: float | None
    std: float
    low: float | None
    high: float | None

    def __init__(
        self,
        mean: float | None = None,
        std: float | None = None,
        low: float | None = None,
        high: float | None = None,
    ) -> None:
        self._set_params(mean, std, low, high, optional=("mean", "low", "high"))

    def describe(self, apply: str = "delta") -> str:
        p = self._shown(apply)
        lo = "-inf" if self.low is None else _fmt(self.low)
        hi = "inf" if self.high is None else _fmt(self.high)
        return f"N({_fmt(p['mean'])}, {_fmt(self.std)}) on [{lo}, {hi}]"


class Uniform(Distribution):
    """Uniform on ``[low, high)``."""

    kind = "uniform"
    _params = ("low", "high")
    low: float
    high: float

    def __init__(self, low: float, high: float) -> None:
        self._set_params(low, high)

    def describe(self, apply: str = "delta") -> str:
        return f"U({_fmt(self.low)}, {_fmt(self.high)})"


class LogNormal(Distribution):
    """Log-normal: ``exp(N(mu, sigma))`` (median ``exp(mu)``). For a positive scale factor
    with median 1 and about ``sigma`` relative spread use ``LogNormal(sigma=0.1)`` with
    ``apply="scale"``."""

    kind = "log_normal"
    _params = ("mu", "sigma")
    mu: float
    sigma: float

    def __init__(self, mu: float = 0.0, sigma: float | None = None) -> None:
        self._set_params(mu, sigma)

    @classmethod
    def from_median(cls, median: float, sigma: float) -> LogNormal:
        """The log-normal with this median and log-space standard deviation."""
        m = _num("median", median)
        if m is None or m <= 0.0:
            raise DispersionError.invalid("median", median, "`median` must be > 0")
        return cls(math.log(m), sigma)

    @classmethod
    def from_mean_std(cls, mean: float, std: float) -> LogNormal:
        """The log-normal with this mean and standard deviation (of the variable itself)."""
        m = _num("mean", mean)
        s = _num("std", std)
        if m is None or m <= 0.0 or s is None or s < 0.0:
            raise DispersionError.invalid("mean", (mean, std), "needs mean > 0, std >= 0")
        sigma2 = math.log1p((s / m) ** 2)
        return cls(math.log(m) - 0.5 * sigma2, math.sqrt(sigma2))

    def describe(self, apply: str = "delta") -> str:
        return f"LogN(mu={_fmt(self.mu)}, sigma={_fmt(self.sigma)})"


class Triangular(Distribution):
    """Triangular on ``[low, high]`` with its peak at ``mode``."""

    kind = "triangular"
    _params = ("low", "mode", "high")
    low: float
    mode: float
    high: float

    def __init__(self, low: float, mode: float, high: float) -> None:
        self._set_params(low, mode, high)

    def describe(self, apply: str = "delta") -> str:
        return f"Tri({_fmt(self.low)}, {_fmt(self.mode)}, {_fmt(self.high)})"


class Samples(Distribution):
    """User-supplied values: a 1-D array (one number per row) or an array whose rows have the
    shape of the target (e.g. whole wind profiles). ``pick="index"`` gives sample i row i
    (runs may then not exceed the number of rows); ``"random"`` a uniformly random row.
    Dispersions with the same ``group`` take the same row (joint draws)."""

    kind = "samples"
    _params = ("values", "pick", "group")
    _file_params = ("csv", "column")
    values: np.ndarray
    pick: str
    group: str | None

    def __init__(self, values: Any, pick: str = "index", group: str | None = None) -> None:
        try:
            arr = np.array(values, dtype=float)
        except OverflowError:
            raise DispersionError.invalid(
                "values", None, "a value is too large for a float: magnitude over 1.8e308"
            ) from None
        except (TypeError, ValueError):
            raise DispersionError.invalid(
                "values", None, "values must be numbers or equal-shape arrays of numbers"
            ) from None
        # The document's types (a list of finite JSON numbers); the rules are the core's.
        if arr.ndim == 0:
            raise DispersionError.invalid(
                "values", None, "needs at least one value: a list, not a single number"
            )
        if not np.isfinite(arr).all():
            raise DispersionError.invalid("values", None, "values must be finite")
        arr.setflags(write=False)
        self.values = arr
        self.pick = pick
        self.group = group
        self._freeze()

    def _key(self) -> Any:
        return (self.values.shape, self.values.tobytes(), self.pick, self.group)

    def __repr__(self) -> str:
        extra = f", group={self.group!r}" if self.group else ""
        return f"Samples(<{self.values.shape[0]} rows>, pick={self.pick!r}{extra})"

    def describe(self, apply: str = "delta") -> str:
        shape = "" if self.values.ndim == 1 else f" of shape {self.values.shape[1:]}"
        return f"{self.values.shape[0]} samples{shape} ({self.pick})"


_CLASSES: tuple[type[Distribution], ...] = (
    Normal,
    TruncatedNormal,
    Uniform,
    LogNormal,
    Triangular,
    Samples,
)


def _check_against_core() -> dict[str, type[Distribution]]:
    """The classes by kind, checked against the core's schema: the same kinds, each with the
    core's parameters (the file-only ones included). Raises ``TypeError`` at import if not."""
    core = _core_kinds()
    ours: dict[str, type[Distribution]] = {cls.kind: cls for cls in _CLASSES}
    if set(ours) != set(core):
        raise TypeError(f"distribution kinds {sorted(ours)} are not the core's {sorted(core)}")
    for kind, cls in ours.items():
        params, _ = core[kind]
        if set(cls._params) | set(cls._file_params) != params:
            raise TypeError(
                f"{cls.__name__}: parameters {sorted(cls._params + cls._file_params)} are not "
                f"the core's {sorted(params)} for dist = {kind!r}"
            )
    return ours


#: The distribution classes by the core's kind names (checked against its schema at import).
KINDS: dict[str, type[Distribution]] = _check_against_core()


def plain(x: Any) -> Any:
    """``x`` with mappings, tuples and arrays as plain dicts and lists (what JSON and TOML take)."""
    if isinstance(x, Mapping):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    to_dict = getattr(x, "to_dict", None)
    if callable(to_dict):
        return to_dict()
    return x

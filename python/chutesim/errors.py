"""The chutesim exception tree.

Every error chutesim raises on purpose is a :class:`ChutesimError`::

    ChutesimError(Exception)
    ├── ScenarioError(ChutesimError, ValueError)      bad scenario input: .field, .value
    │   ├── TableError(ScenarioError)                 bad table (grid, shape, entries)
    │   └── EventError(ScenarioError)                 bad event sequence
    ├── DispersionError(ChutesimError, ValueError)    bad dispersion declaration: .field, .value
    ├── DesignError(ChutesimError, ValueError)        bad optimisation / calibration input
    │                                                 (vary, objective, params...): .field
    ├── IntegrationError(ChutesimError, RuntimeError) the integrator could not continue: .t_s
    ├── DamagedResultsError(ChutesimError)            Monte Carlo results that cannot be
    │                                                 repaired by re-running them: .path
    └── OutputInUseError(ChutesimError)               a Monte Carlo output folder is locked by
                                                      another run: .path, .pid, .host

and three warnings, :class:`DamagedResultsWarning` (a damaged Monte Carlo chunk found, deleted
and run again), :class:`IdentifiabilityWarning` (a calibration whose parameters cannot be told
apart) and :class:`DesignWarning` (a design study's input that would mislead, its text starting
with a stable code such as ``robust_unused:``).

The field errors (:class:`ScenarioError` and its subclasses, :class:`DispersionError`,
:class:`DesignError`) carry

- ``field``: the dotted path of the offending input, e.g. ``stages[1].riser_length_m`` or
  ``forebody.aero.ca`` (``None`` if unknown, e.g. for a parse error of the core);
- ``value``: the offending value (``None`` if there is none to show);
- ``reason``: why it was rejected (``None`` if the message is all there is).

They are built either from a ready message, ``ScenarioError(message, field, value, reason)``
(the form the Rust binding uses: ``(message,)`` or ``(message, field, value)``), or from the
parts with :meth:`ScenarioError.invalid` (``invalid(field, value, reason)``), which writes a
message naming the field and the value. If a message is given together with a field that it
does not mention, the field and value are appended so that the message always names both.

All of them pickle (Monte Carlo workers send them between processes).
"""

from __future__ import annotations

import math
import reprlib
from typing import Any, ClassVar, TypeVar

import numpy as np

__all__ = [
    "ChutesimError",
    "DamagedResultsError",
    "DamagedResultsWarning",
    "DesignError",
    "DesignWarning",
    "DispersionError",
    "EventError",
    "IdentifiabilityWarning",
    "IntegrationError",
    "OutputInUseError",
    "ScenarioError",
    "TableError",
]

_E = TypeVar("_E", bound="_FieldError")

_NO_VALUE: Any = None


_REPR = reprlib.Repr()
_REPR.maxlevel = 4
_REPR.maxstring = 60
_REPR.maxother = 60
_REPR.maxlong = 60
for _attr in ("maxlist", "maxtuple", "maxdict", "maxset", "maxfrozenset", "maxdeque"):
    setattr(_REPR, _attr, 8)


def _format_value(value: Any) -> str:
    """Short, unambiguous text of an offending value for a message (also for values that
    are huge, deeply nested, or whose repr fails)."""
    try:
        if isinstance(value, np.ndarray) and value.ndim == 0:
            return f"array({_format_value(value.item())})"
        if isinstance(value, np.ndarray):
            return np.array2string(value, threshold=12, edgeitems=3, separator=", ")
        if isinstance(value, (float, np.floating)):
            return repr(float(value))
        if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 200:
            digits = int(value.bit_length() * math.log10(2)) + 1
            return f"{'-' if value < 0 else ''}<integer of about {digits} digits>"
        text = _REPR.repr(value)
    except Exception:  # a repr that fails (or recurses too deeply) must not hide the error
        text = f"<{type(value).__name__} object>"
    if len(text) > 200:
        text = text[:197] + "..."
    return text


def join_path(prefix: str, field: str) -> str:
    """Joins a dotted-path prefix and a field: ``join_path("stages[1]", "mass_kg")``."""
    if not prefix:
        return field
    if not field:
        return prefix
    if field.startswith("["):
        return prefix + field
    return f"{prefix}.{field}"


class ChutesimError(Exception):
    """Base class of every error chutesim raises on purpose."""


class _Reported(ChutesimError):
    """An error whose text is its ``message`` and that pickles as ``type(self)(message,
    *attributes)``: the attributes named by ``_pickled``, in the order ``__init__`` takes them
    after the message."""

    _pickled: ClassVar[tuple[str, ...]] = ()

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message

    def __str__(self) -> str:
        return self.message

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.message, *(getattr(self, name) for name in self._pickled)))


class _FieldError(_Reported):
    """An error about one input field: carries ``field``, ``value`` and ``reason``."""

    _pickled = ("field", "value", "reason")

    #: First words of a message built by :meth:`invalid`.
    _lead = "invalid value for"

    def __init__(
        self,
        message: str = "",
        field: str | None = None,
        value: Any = _NO_VALUE,
        reason: str | None = None,
    ) -> None:
        message = str(message)
        if field is not None and not str(field):
            field = "(unnamed field)"  # a field name in an error is never empty
        if field is not None and field not in message:
            extra = f"field `{field}`"
            if value is not None:
                extra += f", value {_format_value(value)}"
            message = f"{message} ({extra})" if message else extra
        elif field is not None and value is not None and message and reason is None:
            shown = _format_value(value)
            if shown not in message and str(value) not in message:
                message = f"{message} (value {shown})"
        super().__init__(message)
        self.field = field
        self.value = value
        self.reason = reason

    @classmethod
    def invalid(cls: type[_E], field: str, value: Any, reason: str) -> _E:
        """Builds the error from its parts, with a message naming the field and the value."""
        if value is None:
            message = f"{cls._lead} `{field}`: {reason}"
        else:
            message = f"{cls._lead} `{field}`: {_format_value(value)} ({reason})"
        return cls(message, field, value, reason)

    def prefixed(self: _E, prefix: str) -> _E:
        """The same error with ``prefix`` put in front of its field (a parent's dotted path)."""
        if not prefix:
            return self
        field = join_path(prefix, self.field or "")
        if self.reason is not None and self.field is not None:
            return type(self).invalid(field, self.value, self.reason)
        if self.field:
            message = self.message.replace(f"`{self.field}`", f"`{field}`")
        else:
            message = self.message
        return type(self)(message, field, self.value, self.reason)


class ScenarioError(_FieldError, ValueError):
    """A scenario input is invalid: names the field (dotted path) and the value."""


class TableError(ScenarioError):
    """A table is invalid: non-increasing grid, wrong shape, non-finite entry, bad CSV."""

    _lead = "invalid table"


class EventError(ScenarioError):
    """The event sequence cannot be executed: unknown stage or event, wrong order, cycle."""

    _lead = "invalid event sequence at"


class DispersionError(_FieldError, ValueError):
    """A dispersion declaration does not apply: unknown path, bad distribution parameters."""

    _lead = "invalid dispersion"


class DesignError(_FieldError, ValueError):
    """A design-study input is invalid: a varied path or its bounds, an objective, a
    constraint, a fitted parameter, an optimisation spec file. ``field`` names it (``vary``,
    ``objective``, ``constraints[1]``, ``params[0]``, ``robust.n``, ...)."""

    _lead = "invalid design input"


class IntegrationError(_Reported, RuntimeError):
    """The integrator could not continue (step size underflow, too many steps)."""

    _pickled = ("t_s",)

    def __init__(self, message: str = "", t_s: float | None = None) -> None:
        message = str(message)
        if t_s is not None and "t =" not in message:
            message = f"integration failed at t = {t_s} s: {message}"
        super().__init__(message)
        self.t_s = t_s


class DamagedResultsError(_Reported):
    """Monte Carlo results on disk that cannot be verified or repaired by re-running them (a
    damaged manifest, chunks without one, a chunk damaged again after being re-run). The
    message names the file (``path``) and how to repair it."""

    _pickled = ("path",)

    def __init__(self, message: str = "", path: str | None = None) -> None:
        super().__init__(str(message))
        self.path = path


class OutputInUseError(_Reported):
    """A Monte Carlo output folder is locked by another run (``pid`` on ``host``, when known):
    two writers would overwrite each other's chunks."""

    _pickled = ("path", "pid", "host")

    def __init__(
        self,
        message: str = "",
        path: str | None = None,
        pid: int | None = None,
        host: str | None = None,
    ) -> None:
        super().__init__(str(message))
        self.path = path
        self.pid = pid
        self.host = host


class DamagedResultsWarning(UserWarning):
    """A damaged Monte Carlo chunk (checksum mismatch, unreadable, wrong index range, not
    recorded in the manifest) was found, deleted and is run again; the message names it."""


class IdentifiabilityWarning(UserWarning):
    """A calibration (:func:`chutesim.fit`) whose parameters cannot be told apart from the data:
    two of them correlated to nearly +-1, or one without effect. The message names them."""


class DesignWarning(UserWarning):
    """A design study (:func:`chutesim.optimize`) given an input it does not use, or whose
    answer needs a caveat. The text starts with a stable code (``robust_unused: ...``), and the
    result's ``warnings`` list holds the same text."""

"""What a scenario field holds: the field types (``FloatT``, ``ArrayT``, ``NodeT``, ...) that
turn a Python value into the JSON type the core expects (a number, a read-only numpy table, a
node) and say so in the core's words when they cannot, and :func:`typed_field`, the dataclass
field that carries one. The rules on the values are the core's (see
:mod:`chutesim.scenario.fields`)."""

from __future__ import annotations

import copy
import math
import numbers
from collections.abc import Callable, Mapping
from dataclasses import Field, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from chutesim.errors import ScenarioError, TableError
from chutesim.scenario.toml_io import CsvResolver, CsvSpec

if TYPE_CHECKING:  # pragma: no cover
    from chutesim.scenario.node import Node


FloatArray = npt.NDArray[np.float64]


class _Required:
    """Marker default of a field that must be given (dataclass field order needs a default)."""

    def __repr__(self) -> str:
        return "<required>"


REQUIRED: Any = _Required()


class _FromCore:
    """Marker default of a field whose default the core's schema gives (see core_document)."""

    def __repr__(self) -> str:
        return "<core default>"


CORE: Any = _FromCore()

# ---------------------------------------------------------------------------------------------
# Field types


def scalar(value: Any) -> Any:
    """A 0-d numpy array as its element (a numpy scalar), anything else unchanged: where a
    scalar is expected, ``np.array(1.0)`` is taken as ``1.0``."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value[()]
    return value


def to_float(value: Any, name: str, err: type[ScenarioError], *, finite: bool = True) -> float:
    """``value`` as a float (a 0-d array as its scalar), or ``err`` naming the field: not a
    number (a bool is not one), too large for a float, or (with ``finite``) NaN or infinite."""
    value = scalar(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise err.invalid(name, value, "must be a number")
    try:
        v = float(value)
    except OverflowError:
        raise err.invalid(name, value, "too large for a float: magnitude over 1.8e308") from None
    if finite and not math.isfinite(v):
        raise err.invalid(name, v, "must be finite")
    return v


def key_label(key: Any) -> str:
    """A dict key as a field name for an error: never empty (``'' (empty key)``)."""
    if isinstance(key, str):
        return key if key else "'' (empty key)"
    return repr(key)


def _huge_int_index(value: Any, depth: int) -> list[int] | None:
    """The index of the first Python int in ``value`` (nested lists) that no float holds."""
    if isinstance(value, int) and not isinstance(value, bool):
        try:
            float(value)
        except OverflowError:
            return []
        return None
    if depth > 0 and isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            sub = _huge_int_index(item, depth - 1)
            if sub is not None:
                return [i, *sub]
    return None


class FieldType:
    """How one field is coerced, checked, built from a dict and emitted."""

    optional = False

    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> Any:
        return value

    def build(self, raw: Any, path: str, ctx: CsvResolver) -> Any:
        return raw

    def emit(self, value: Any) -> Any:
        return value


class Direction:
    """Declares a number a compass direction, degrees clockwise from north (90 = east): a
    value on a circle, where 359 and 1 are 2 apart, so that rank and linear measures take it
    through its north and east components (:mod:`chutesim.mc.circular`). ``magnitude``: the
    sibling field that is the length of the vector it points (a wind's speed), if any."""

    __slots__ = ("magnitude",)

    def __init__(self, magnitude: str | None = None) -> None:
        self.magnitude = magnitude

    def __repr__(self) -> str:
        return f"Direction(magnitude={self.magnitude!r})"


class FloatT(FieldType):
    """A JSON number: finite (JSON has no NaN); its range is the core's rule. ``direction``:
    a :class:`Direction` when the number is a compass direction."""

    def __init__(self, optional: bool = False, direction: Direction | None = None) -> None:
        self.optional = optional
        self.direction = direction

    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> float | None:
        value = scalar(value)
        if value is None:
            if self.optional:
                return None
            raise err.invalid(name, None, "required field is missing")
        return to_float(value, name, err)


class StrT(FieldType):
    """A JSON string (which strings the field accepts is the core's rule)."""

    def __init__(self, optional: bool = False) -> None:
        self.optional = optional

    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> str | None:
        value = scalar(value)
        if value is None and self.optional:
            return None
        if not isinstance(value, str):
            raise err.invalid(name, value, "must be a string")
        return str(value)  # a numpy str_ as a plain str


class BoolT(FieldType):
    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> bool:
        value = scalar(value)
        if not isinstance(value, (bool, np.bool_)):
            raise err.invalid(name, value, "must be true or false")
        return bool(value)


class IntT(FieldType):
    """A whole JSON number that fits the core's u64 (floats with an integral value are
    accepted); its range is the core's rule."""

    def __init__(self, optional: bool = False) -> None:
        self.optional = optional

    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> int | None:
        if value is None and self.optional:
            return None
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise err.invalid(name, value, "must be a whole number")
        if isinstance(value, numbers.Integral):
            v = int(value)
        elif math.isfinite(float(value)) and float(value).is_integer():
            v = int(float(value))
        else:
            raise err.invalid(name, value, "must be a whole number")
        if v < 0 or v >= 2**64:
            raise err.invalid(name, v, "must be a whole number in [0, 2^64)")
        return v


class ArrayT(FieldType):
    """A float table (numpy, read-only) of ``ndim`` dimensions, finite (JSON has no NaN); its
    grids, shapes and ranges are the core's rules. ``grid`` names the field(s) a CSV reference
    supplies (row grid first), per ``kind`` for tagged classes; ``csv`` where it goes when
    written (both are about files, not the document)."""

    def __init__(
        self,
        ndim: int,
        optional: bool = False,
        grid: str | tuple[str, ...] | dict[str, str] | None = None,
        csv: CsvSpec | dict[str, CsvSpec] | None = None,
        own_grid: tuple[str, CsvSpec] | None = None,
        ndim_by_kind: dict[str, int] | None = None,
    ) -> None:
        self.ndim = ndim
        # Dimensions of a tagged class's kinds that differ from `ndim` (a table [alpha][mach]
        # of one kind, [alpha][beta][mach] of another).
        self._ndim_by_kind = ndim_by_kind or {}
        self.optional = optional
        self._grid = grid
        self._csv = csv
        # (field, CSV file) of a grid of its own this 1-D table may have instead of `grid`
        # (a sounding's wind on its own levels): written when the field is set, read when the
        # CSV's grid column is named after it.
        self.own_grid = own_grid

    def for_kind(self, kind: Any) -> ArrayT:
        """This field type as the kind ``kind`` has it (its own ``ndim``)."""
        ndim = self._ndim_by_kind.get(kind) if isinstance(kind, str) else None
        if ndim is None or ndim == self.ndim:
            return self
        other = copy.copy(self)
        other.ndim = ndim
        return other

    def grid_names(self, kind: str | None) -> tuple[str, ...]:
        g = self._grid
        if isinstance(g, dict):
            g = g.get(kind or "")
        if g is None:
            return ()
        return (g,) if isinstance(g, str) else tuple(g)

    def csv_spec(self, kind: str | None) -> CsvSpec | None:
        c = self._csv
        if isinstance(c, dict):
            return c.get(kind or "")
        return c

    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> FloatArray | None:
        if value is None:
            if self.optional:
                return None
            raise TableError.invalid(name, None, "required field is missing")
        if isinstance(value, Mapping):
            raise TableError.invalid(
                name,
                value,
                "CSV references are resolved only when loading (Scenario.from_toml/from_dict)",
            )
        if isinstance(value, (str, bytes)):
            raise TableError.invalid(name, value, f"must be a {self.ndim}-D array of numbers")
        if (
            isinstance(value, np.ndarray)
            and value.dtype == np.float64
            and not value.flags.writeable
            and value.flags.owndata
        ):
            return self._checked(value, name)  # one of ours: immutable, share it
        try:
            arr = np.array(value, dtype=float)
        except OverflowError:
            idx = _huge_int_index(value, self.ndim)
            where = f"entry {idx}" if idx else "an entry"
            raise TableError.invalid(
                name, None, f"{where} is too large for a float: magnitude over 1.8e308"
            ) from None
        except (TypeError, ValueError):
            raise TableError.invalid(
                name, value, f"must be a {self.ndim}-D array of numbers (rectangular)"
            ) from None
        arr = self._checked(arr, name)
        arr.flags.writeable = False
        return arr

    def _checked(self, arr: FloatArray, name: str) -> FloatArray:
        if arr.ndim != self.ndim:
            raise TableError.invalid(
                name, arr.shape, f"must be a {self.ndim}-D table, got shape {arr.shape}"
            )
        bad = ~np.isfinite(arr)
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            raise TableError.invalid(name, float(arr[idx]), f"entry {list(idx)} is not finite")
        return arr

    def emit(self, value: Any) -> Any:
        return None if value is None else value.tolist()


class NodeT(FieldType):
    def __init__(self, cls: type[Node], optional: bool = False) -> None:
        self.cls = cls
        self.optional = optional

    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> Any:
        value = scalar(value)
        if value is None and self.optional:
            return None
        if not isinstance(value, self.cls):
            raise err.invalid(name, value, f"must be a {self.cls.__name__}")
        return value

    def build(self, raw: Any, path: str, ctx: CsvResolver) -> Any:
        if raw is None and self.optional:
            return None
        return self.cls._build(raw, path, ctx)

    def emit(self, value: Any) -> Any:
        return None if value is None else value.to_dict()


class SeqT(FieldType):
    def __init__(self, cls: type[Node], optional: bool = False) -> None:
        self.cls = cls
        self.optional = optional

    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> tuple[Any, ...] | None:
        if value is None and self.optional:
            return None
        expected = f"must be a sequence of {self.cls.__name__}"
        if isinstance(value, np.ndarray) and value.ndim == 0:
            raise err.invalid(name, value, f"{expected}, not a 0-d array")
        if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
            raise err.invalid(name, value, expected)
        try:
            items = tuple(value)
        except TypeError:
            raise err.invalid(name, value, expected) from None
        for i, item in enumerate(items):
            if not isinstance(item, self.cls):
                raise err.invalid(f"{name}[{i}]", item, f"must be a {self.cls.__name__}")
        return items

    def build(self, raw: Any, path: str, ctx: CsvResolver) -> Any:
        if raw is None and self.optional:
            return None
        if not isinstance(raw, (list, tuple)):
            raise self.cls._err.invalid(path, raw, f"must be a list of {self.cls.__name__} tables")
        return tuple(self.cls._build(item, f"{path}[{i}]", ctx) for i, item in enumerate(raw))

    def emit(self, value: Any) -> Any:
        if value is None:
            return None
        return [item.to_dict() for item in value]


def typed_field(
    ftype: FieldType, default: Any = CORE, factory: Callable[[], Any] | None = None
) -> Any:
    """A dataclass field with its field type in the metadata; its default is the core's
    (filled in by :func:`core_document`) unless given."""
    if factory is not None:
        return field(default_factory=factory, metadata={"type": ftype})
    return field(default=default, metadata={"type": ftype})


def _type_of(f: Field[Any]) -> FieldType:
    t = f.metadata["type"]
    assert isinstance(t, FieldType)
    return t

"""Machinery behind the scenario dataclasses: typed fields, dict/TOML building and emission,
dotted paths. The classes themselves are in :mod:`chutesim.scenario.model`.

The core owns the scenario document: its serde types (``rust/core/src/config/``) declare the
fields and defaults, and its compiler (``rust/core/src/compile/``) holds every rule (ranges,
grids, shapes, the event sequence). The Python classes are thin typed containers over that document:

- each dataclass field carries a field type (``FloatT``, ``ArrayT``, ``NodeT``, ...) in its
  metadata, which only turns a Python value into the JSON type the core expects (a number, a
  read-only numpy table, a node) and says so in the core's words when it cannot;
- :func:`core_document` fills the defaults, and a tagged class's kinds, from the core's JSON
  Schema (``_core.json_schema("scenario")``), and refuses at import a class whose fields are
  not exactly the core's: the two cannot drift;
- the scenario as a whole is validated once, by the core, when a :class:`~chutesim.scenario.model.
  Scenario` is built; its errors name the field by its dotted path.

Building from a dict checks keys (unknown keys are errors) and prefixes every error with the
dotted path of where it happened.
"""

from __future__ import annotations

import difflib
import functools
import json
import math
import numbers
import re
from collections.abc import Callable, Mapping
from dataclasses import MISSING, Field, field, fields
from typing import Any, ClassVar, TypeVar

import numpy as np
import numpy.typing as npt

from chutesim.errors import ScenarioError, TableError, join_path
from chutesim.scenario.toml_io import CsvResolver, CsvSpec, CsvWriter

FloatArray = npt.NDArray[np.float64]
_N = TypeVar("_N", bound="Node")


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

    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> int:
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
    ) -> None:
        self.ndim = ndim
        self.optional = optional
        self._grid = grid
        self._csv = csv
        # (field, CSV file) of a grid of its own this 1-D table may have instead of `grid`
        # (a sounding's wind on its own levels): written when the field is set, read when the
        # CSV's grid column is named after it.
        self.own_grid = own_grid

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
    def __init__(self, cls: type[Node]) -> None:
        self.cls = cls

    def coerce(self, value: Any, name: str, err: type[ScenarioError]) -> tuple[Any, ...]:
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
        if not isinstance(raw, (list, tuple)):
            raise self.cls._err.invalid(path, raw, f"must be a list of {self.cls.__name__} tables")
        return tuple(self.cls._build(item, f"{path}[{i}]", ctx) for i, item in enumerate(raw))

    def emit(self, value: Any) -> Any:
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


# ---------------------------------------------------------------------------------------------
# The core's schema: defaults, kinds, and the check that the classes name the core's fields


@functools.lru_cache(maxsize=1)
def core_schema() -> dict[str, Any]:
    """The core's JSON Schema of the scenario document (generated from its serde types)."""
    from chutesim import _core

    schema: dict[str, Any] = json.loads(_core.json_schema("scenario"))
    return schema


def _definition(name: str | None) -> dict[str, Any]:
    schema = core_schema()
    if name is None:
        return schema
    definition: dict[str, Any] = schema["$defs"][name]
    return definition


def _schema_default(prop: Mapping[str, Any], required: bool) -> Any:
    if required:
        return REQUIRED
    default = prop.get("default")
    if isinstance(default, list):
        if default:
            raise TypeError(f"a non-empty list default ({default!r}) needs a factory")
        return ()
    if isinstance(default, dict):
        raise TypeError(f"a table default ({default!r}) needs a factory")
    return default


_C = TypeVar("_C", bound=type)


def core_document(definition: str | None) -> Callable[[_C], _C]:
    """Class decorator, applied under ``@dataclass``: ties the class to the core's schema
    definition ``definition`` (``None``: the document's root). Fields left at :data:`CORE`
    take the core's default (or become required); a :class:`Tagged` class gets its kinds,
    each with its fields and defaults. A class whose fields are not exactly the core's raises
    ``TypeError`` at import."""

    def apply(cls: _C) -> _C:
        d = _definition(definition)
        declared = {name: value for name, value in vars(cls).items() if isinstance(value, Field)}
        where = f"{cls.__name__} (core schema {definition or 'root'})"
        if "oneOf" in d:
            kinds: dict[str, dict[str, Any]] = {}
            used: set[str] = {"kind"}
            for variant in d["oneOf"]:
                props = variant["properties"]
                required = set(variant.get("required", ()))
                extra = set(props) - set(declared)
                if extra:
                    raise TypeError(f"{where}: the core has fields {sorted(extra)} not declared")
                kinds[props["kind"]["const"]] = {
                    name: _schema_default(props[name], name in required)
                    for name in declared
                    if name in props and name != "kind"
                }
                used.update(props)
            unused = set(declared) - used
            if unused:
                raise TypeError(f"{where}: fields {sorted(unused)} are not the core's")
            cls._KINDS = kinds  # type: ignore[attr-defined]
            for f in declared.values():
                if f.default is CORE:  # the tag itself: required unless the class names one
                    f.default = REQUIRED
        else:
            props = d["properties"]
            required = set(d.get("required", ()))
            if set(props) != set(declared):
                raise TypeError(
                    f"{where}: fields differ from the core's: "
                    f"missing {sorted(set(props) - set(declared))}, "
                    f"not the core's {sorted(set(declared) - set(props))}"
                )
            for name, f in declared.items():
                if f.default is CORE:
                    f.default = _schema_default(props[name], name in required)
                elif f.default is MISSING and f.default_factory is MISSING:
                    raise TypeError(f"{where}: field {name} needs a default")
        return cls

    return apply


# ---------------------------------------------------------------------------------------------
# Equality and hashing with numpy arrays


def _val_eq(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray)
            and isinstance(b, np.ndarray)
            and a.shape == b.shape
            and bool(np.array_equal(a, b))
        )
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_val_eq(x, y) for x, y in zip(a, b))
    return bool(a == b)


def _val_hash(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return (v.shape, tuple(v.ravel().tolist()))
    if isinstance(v, tuple):
        return tuple(_val_hash(x) for x in v)
    return v


# ---------------------------------------------------------------------------------------------
# Base node


class Node:
    """Base of the scenario dataclasses (frozen; validated on construction)."""

    _err: ClassVar[type[ScenarioError]] = ScenarioError
    #: The field whose value names CSV columns of tables below this node (a stage's ``name``).
    _label_field: ClassVar[str | None] = None

    # -- construction --------------------------------------------------------------------------

    def __post_init__(self) -> None:
        self._prepare()
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if value is REQUIRED:
                raise self._err.invalid(f.name, None, "required field is missing")
            object.__setattr__(self, f.name, _type_of(f).coerce(value, f.name, self._err))
        self._check()

    def _prepare(self) -> None:
        """Hook before the fields are coerced (tagged classes fill their kind's defaults)."""

    def _check(self) -> None:
        """Hook after the fields are coerced: checks between fields."""

    @classmethod
    def _field_types(cls) -> dict[str, FieldType]:
        return {f.name: _type_of(f) for f in fields(cls)}  # type: ignore[arg-type]

    @classmethod
    def _allowed_keys(cls, raw: Mapping[str, Any], path: str) -> list[str]:
        return list(cls._field_types())

    @classmethod
    def _build(cls: type[_N], raw: Any, path: str, ctx: CsvResolver) -> _N:
        """Builds from a (TOML/JSON) dict; every error names its full dotted path."""
        if isinstance(raw, cls):
            return raw
        err = cls._err
        if not isinstance(raw, Mapping):
            raise err.invalid(path or cls.__name__, raw, f"must be a table of {cls.__name__}")
        allowed = cls._allowed_keys(raw, path)
        for key in raw:
            if key not in allowed:
                # A table's or an array's value is not shown: a mistyped [[stages]] would
                # be a page of it.
                value = raw[key]
                shown = None if isinstance(value, (Mapping, list, tuple)) else value
                near = difflib.get_close_matches(str(key), allowed, n=1)
                hint = f" (did you mean `{near[0]}`?)" if near else ""
                raise err.invalid(
                    join_path(path, key_label(key)),
                    shown,
                    f"unknown field{hint}; expected one of: " + ", ".join(allowed),
                )
        types = cls._field_types()
        kind = raw.get("kind") if "kind" in types else None
        kwargs: dict[str, Any] = {}
        grids: dict[str, tuple[FloatArray, str]] = {}
        for name, value in raw.items():
            ftype = types[name]
            fpath = join_path(path, name)
            if isinstance(ftype, ArrayT) and isinstance(value, Mapping):
                arr, grid_values, source = ctx.resolve(value, ftype.ndim, fpath)
                kwargs[name] = arr
                gnames = ftype.grid_names(kind)
                if ftype.own_grid and ctx.grid_header(value, fpath) == ftype.own_grid[0]:
                    gnames = (ftype.own_grid[0],)
                for gname, gvals in zip(gnames, grid_values):
                    if gname in grids:
                        _check_same_grid(join_path(path, gname), grids[gname], (gvals, source))
                    else:
                        grids[gname] = (gvals, source)
            else:
                kwargs[name] = ftype.build(value, fpath, ctx)
        for gname, (gvals, source) in grids.items():
            if gname in kwargs:
                try:
                    given = np.array(kwargs[gname], dtype=float)
                except (TypeError, ValueError):
                    continue  # the field's own check reports it
                _check_same_grid(join_path(path, gname), (given, "the TOML"), (gvals, source))
            else:
                kwargs[gname] = gvals
        try:
            return cls(**kwargs)
        except ScenarioError as exc:
            raise exc.prefixed(path) from None

    @classmethod
    def from_dict(cls: type[_N], data: Mapping[str, Any], base_dir: Any = None) -> _N:
        """Builds from a dict with the core's structure (as :meth:`to_dict` returns, or a TOML
        document); ``{csv = ...}`` table references are resolved relative to ``base_dir``
        (default: the working directory). Unknown keys raise :class:`ScenarioError`."""
        return cls._build(data, "", CsvResolver(base_dir))

    # -- emission ------------------------------------------------------------------------------

    def _emit_names(self) -> list[str]:
        return [f.name for f in fields(self)]  # type: ignore[arg-type]

    def to_dict(self) -> dict[str, Any]:
        """Plain dict with exactly the core's structure (lists for tables, ``None`` for unset
        options), ready for ``json.dumps``."""
        types = self._field_types()
        return {name: types[name].emit(getattr(self, name)) for name in self._emit_names()}

    def _toml(self, csv: CsvWriter | None, label: str | None) -> dict[str, Any]:
        """Dict for a TOML file: ``None`` left out; tables inline or as CSV references."""
        types = self._field_types()
        kind = getattr(self, "kind", None) if "kind" in types else None
        if self._label_field is not None:
            label = getattr(self, self._label_field)
        out: dict[str, Any] = {}
        provided: set[str] = set()
        for name in self._emit_names():
            value = getattr(self, name)
            if value is None:
                continue
            ftype = types[name]
            if isinstance(ftype, NodeT):
                out[name] = value._toml(csv, label)
            elif isinstance(ftype, SeqT):
                out[name] = [item._toml(csv, label) for item in value]
            elif isinstance(ftype, ArrayT):
                spec = ftype.csv_spec(kind)
                gnames = ftype.grid_names(kind)
                if ftype.own_grid and getattr(self, ftype.own_grid[0]) is not None:
                    gnames, spec = (ftype.own_grid[0],), ftype.own_grid[1]
                if csv is not None and spec is not None and gnames:
                    if ftype.ndim == 2:
                        out[name] = csv.add_2d(
                            spec, getattr(self, gnames[0]), getattr(self, gnames[1]), value
                        )
                    else:
                        column = label if (spec.by == "label" and label) else name
                        out[name] = csv.add_1d(spec, getattr(self, gnames[0]), column, value)
                    provided.update(gnames)
                else:
                    out[name] = value.tolist()
            else:
                out[name] = value
        for gname in provided:
            out.pop(gname, None)
        return out

    # -- equality ------------------------------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(
            _val_eq(getattr(self, f.name), getattr(other, f.name))
            for f in fields(self)  # type: ignore[arg-type]
        )

    def __ne__(self, other: object) -> bool:
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    def __hash__(self) -> int:
        return hash(
            (type(self).__name__,) + tuple(_val_hash(getattr(self, f.name)) for f in fields(self))  # type: ignore[arg-type]
        )

    # -- dotted paths --------------------------------------------------------------------------

    def get(self, path: str) -> Any:
        """The value at a dotted path: ``release.mach``, ``stages[0].mass_kg``,
        ``stages.descent.ct_scale`` (a stage or event by name), ``forebody.aero.ca[3][2]``."""
        obj: Any = self
        walked = ""
        for tok in parse_path(path):
            obj = _step(obj, tok, walked, path)
            walked = _join_tok(walked, tok)
        if isinstance(obj, np.generic):
            return obj.item()
        return obj

    def with_value(self: _N, path: str, value: Any) -> _N:
        """A copy with the value at ``path`` replaced (validated; errors name the path)."""
        return self.with_values({path: value})

    def with_values(self: _N, changes: Mapping[str, Any]) -> _N:
        """A copy with several values replaced at once, validated once at the end (so e.g.
        ``{"release.mach": None, "release.speed_mps": 300.0}`` works)."""
        root = _EditedNode(self)
        for path, value in changes.items():
            _assign(root, parse_path(path), value, path)
        out = _finish(root, "", None)
        assert isinstance(out, type(self))
        return out

    def replace(self: _N, **changes: Any) -> _N:
        """``dataclasses.replace`` (top-level fields), validated."""
        import dataclasses

        return dataclasses.replace(self, **changes)  # type: ignore[type-var]


def _check_same_grid(field_path: str, a: tuple[FloatArray, str], b: tuple[FloatArray, str]) -> None:
    if a[0].shape != b[0].shape or not np.array_equal(a[0], b[0]):
        raise TableError.invalid(
            field_path, b[0], f"the grid from {b[1]} disagrees with the one from {a[1]}: {a[0]}"
        )


class Tagged(Node):
    """A serde enum tagged by ``kind``: ``_KINDS[kind]`` lists the kind's fields (in the core's
    order) with their defaults (``REQUIRED`` if none); the other fields must stay ``None``."""

    _KINDS: ClassVar[dict[str, dict[str, Any]]] = {}
    kind: str  # declared (as a field) by each subclass

    def _prepare(self) -> None:
        err = self._err
        kind = scalar(self.kind)
        if isinstance(kind, str):
            kind = str(kind)
            object.__setattr__(self, "kind", kind)
        expected = ", ".join(repr(k) for k in self._KINDS)
        if kind is REQUIRED:
            raise err.invalid("kind", None, f"required; expected one of {expected}")
        if not isinstance(kind, str) or kind not in self._KINDS:
            raise err.invalid("kind", kind, f"unknown kind; expected one of: {expected}")
        applicable = self._KINDS[kind]
        for f in fields(self):  # type: ignore[arg-type]
            if f.name == "kind":
                continue
            value = getattr(self, f.name)
            if f.name in applicable:
                if value is None:
                    default = applicable[f.name]
                    if default is REQUIRED:
                        raise err.invalid(f.name, None, f"required for kind {kind!r}")
                    object.__setattr__(self, f.name, default)
            elif value is not None:
                takes = ", ".join(applicable) or "no other fields"
                raise err.invalid(
                    f.name, value, f"does not apply to kind {kind!r} (which takes {takes})"
                )

    @classmethod
    def _allowed_keys(cls, raw: Mapping[str, Any], path: str) -> list[str]:
        kind = scalar(raw.get("kind"))
        if kind is None:
            default = next(f.default for f in fields(cls) if f.name == "kind")  # type: ignore[arg-type]
            if default is REQUIRED:
                expected = ", ".join(repr(k) for k in cls._KINDS)
                raise cls._err.invalid(
                    join_path(path, "kind"), None, f"required; expected one of {expected}"
                )
            kind = default
        if not isinstance(kind, str) or kind not in cls._KINDS:
            expected = ", ".join(repr(k) for k in cls._KINDS)
            raise cls._err.invalid(
                join_path(path, "kind"), kind, f"unknown kind; expected one of: {expected}"
            )
        return ["kind", *cls._KINDS[kind]]

    def _emit_names(self) -> list[str]:
        return ["kind", *self._KINDS[self.kind]]


# ---------------------------------------------------------------------------------------------
# Dotted paths


def field_type_at(node: Node, path: str) -> FieldType | None:
    """The field type of the field that ``path`` names in ``node`` (a field of a node, not an
    entry of a table: ``forebody.aero.ca[3][2]`` gives None), or None where the path leads
    nowhere (an unset option, an unknown name)."""
    try:
        tokens = parse_path(path)
    except ScenarioError:
        return None
    leaf = tokens[-1]
    if not isinstance(leaf, str):
        return None
    obj: Any = node
    walked = ""
    try:
        for tok in tokens[:-1]:
            obj = _step(obj, tok, walked, path)
            walked = _join_tok(walked, tok)
    except ScenarioError:
        return None
    return obj._field_types().get(leaf) if isinstance(obj, Node) else None


_SEGMENT = re.compile(r"^([^\[\]]*)((?:\[\d+\])*)$")


def parse_path(path: str) -> list[str | int]:
    """``"stages[0].inflation.tau[2]"`` -> ``["stages", 0, "inflation", "tau", 2]``."""
    if not isinstance(path, str) or not path:
        raise ScenarioError.invalid("path", path, "a path must be a non-empty string")
    tokens: list[str | int] = []
    for seg in path.split("."):
        m = _SEGMENT.match(seg)
        if m is None or (not m.group(1) and not m.group(2)):
            raise ScenarioError.invalid(path, None, f"malformed path (segment {seg!r})")
        if m.group(1):
            tokens.append(m.group(1))
        tokens.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return tokens


def _join_tok(walked: str, tok: str | int) -> str:
    return f"{walked}[{tok}]" if isinstance(tok, int) else join_path(walked, tok)


def _unknown(path: str, walked: str, what: str) -> ScenarioError:
    where = f" in `{walked}`" if walked else ""
    return ScenarioError.invalid(path, None, f"unknown path: {what}{where}")


def _named_index(items: Any, tok: str) -> int:
    for i, item in enumerate(items):
        name = (
            item.values.get("name")
            if isinstance(item, _EditedNode)
            else getattr(item, "name", None)
        )
        if name == tok:
            return i
    return -1


def _step(obj: Any, tok: str | int, walked: str, path: str) -> Any:
    """One step of :meth:`Node.get`."""
    if isinstance(tok, int):
        if isinstance(obj, (tuple, np.ndarray)) and getattr(obj, "ndim", 1) >= 1:
            if 0 <= tok < len(obj):
                return obj[tok]
            raise _unknown(path, walked, f"index {tok} out of range (length {len(obj)})")
        raise _unknown(path, walked, f"cannot index a {type(obj).__name__}")
    if isinstance(obj, Node):
        types = obj._field_types()
        if tok not in types:
            raise _unknown(path, walked, f"no field {tok!r} of {type(obj).__name__}")
        if isinstance(obj, Tagged) and tok != "kind" and tok not in obj._emit_names():
            raise ScenarioError.invalid(
                path, None, f"field {tok!r} does not apply to kind {obj.kind!r}"
            )
        value = getattr(obj, tok)
        return value
    if isinstance(obj, tuple):
        i = _named_index(obj, tok)
        if i < 0:
            raise _unknown(path, walked, f"no item named {tok!r}")
        return obj[i]
    if obj is None:
        raise ScenarioError.invalid(path, None, f"`{walked}` is not set")
    raise _unknown(path, walked, f"{type(obj).__name__} has no field {tok!r}")


class _EditedNode:
    """A node being edited by :meth:`Node.with_values`: its field values, expanded lazily."""

    def __init__(self, obj: Node) -> None:
        self.obj = obj
        self.values: dict[str, Any] = {
            f.name: getattr(obj, f.name)
            for f in fields(obj)  # type: ignore[arg-type]
        }
        self.dirty = False


def _assign(root: _EditedNode, tokens: list[str | int], value: Any, path: str) -> None:
    cur: Any = root
    walked = ""
    for depth, tok in enumerate(tokens):
        holder: Any
        key: Any
        if isinstance(cur, _EditedNode):
            cur.dirty = True
            if isinstance(tok, int):
                raise _unknown(path, walked, f"cannot index a {type(cur.obj).__name__}")
            if tok not in cur.values:
                raise _unknown(path, walked, f"no field {tok!r} of {type(cur.obj).__name__}")
            holder, key = cur.values, tok
        elif isinstance(cur, list):
            if isinstance(tok, int):
                if not 0 <= tok < len(cur):
                    raise _unknown(path, walked, f"index {tok} out of range (length {len(cur)})")
                key = tok
            else:
                key = _named_index(cur, tok)
                if key < 0:
                    raise _unknown(path, walked, f"no item named {tok!r}")
            holder = cur
        elif isinstance(cur, np.ndarray) and cur.ndim >= 1:
            if not isinstance(tok, int) or not 0 <= tok < len(cur):
                raise _unknown(path, walked, f"bad index {tok!r} (length {len(cur)})")
            holder, key = cur, tok
        elif cur is None:
            raise ScenarioError.invalid(path, None, f"`{walked}` is not set")
        else:
            raise _unknown(path, walked, f"{type(cur).__name__} has no field {tok!r}")
        walked = _join_tok(walked, tok)
        if depth == len(tokens) - 1:
            if isinstance(holder, np.ndarray):
                value = scalar(value)
            try:
                holder[key] = value
            except OverflowError:
                raise ScenarioError.invalid(
                    path, value, "too large for a float: magnitude over 1.8e308"
                ) from None
            except (TypeError, ValueError):
                raise ScenarioError.invalid(path, value, "must be a number") from None
            return
        child = holder[key]
        if isinstance(child, Node):
            child = _EditedNode(child)
            holder[key] = child
        elif isinstance(child, tuple):
            child = list(child)
            holder[key] = child
        elif isinstance(child, np.ndarray) and not child.flags.writeable:
            child = child.copy()
            holder[key] = child
        cur = child


def _finish(x: Any, path: str, ftype: FieldType | None) -> Any:
    if isinstance(x, _EditedNode):
        if not x.dirty:
            return x.obj
        cls = type(x.obj)
        types = cls._field_types()
        kwargs = {
            name: _finish(v, join_path(path, name), types[name]) for name, v in x.values.items()
        }
        try:
            return cls(**kwargs)
        except ScenarioError as exc:
            raise exc.prefixed(path) from None
    if isinstance(x, Mapping) and isinstance(ftype, NodeT):
        return ftype.cls._build(x, path, CsvResolver(None))
    if isinstance(x, list) and isinstance(ftype, SeqT):
        return tuple(_finish(v, f"{path}[{i}]", NodeT(ftype.cls)) for i, v in enumerate(x))
    return x

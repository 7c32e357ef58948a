"""Directions among a study's inputs, and the north/east components that rank them.

A direction (the wind's ``toward_deg``, a heading) is a value on a circle: 359 and 1 degrees
are 2 degrees apart, and where the circle is cut (0/360) is arbitrary. A rank or linear
measure of association (Spearman's rank correlation, a tornado chart) of an output with the
angle itself measures nothing physical: with the default set's wind blowing toward any
direction, the crossrange drift is ``speed * sin(toward)``, whose rank correlation with
``toward`` on [0, 360) is about -0.75 only because of where the cut is, while the speed's is
about 0 (it pushes east as often as west).

So a direction is ranked through its components: ``<name>:north`` = ``m cos(theta)`` and
``<name>:east`` = ``m sin(theta)``, with ``m`` the vector's length (a wind's speed) where the
study disperses it too (its components are then the wind's north and east components in
m/s), else 1 (unit components). The length keeps its own entry: an output that depends on the
speed alone is ranked by it.

Which inputs are directions is declared, not guessed from names: the scenario model marks a
compass-direction field with :class:`chutesim.scenario.fields.Direction` (and names its
length's sibling field). A dispersion is a direction when its column is one: a single path to
such a field, or several paths to such fields taking one angle offset (not a scale factor).

Variance-based indices (:func:`chutesim.sobol`) need none of this: S1 and ST are defined for
inputs of any distribution, a direction uniform on [0, 360) included, and do not depend on how
its values are ordered.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["DirectionInput", "direction_inputs", "with_components"]

#: The component suffixes, in order: cos (north), sin (east) of a direction clockwise from north.
AXES = ("north", "east")


@dataclass(frozen=True)
class DirectionInput:
    """An input column that is a direction (degrees clockwise from north), and the input column
    of its vector's length when the study disperses that too (else None)."""

    name: str
    magnitude: str | None = None

    @property
    def components(self) -> tuple[str, str]:
        """The names of its north and east components: ``<name>:north``, ``<name>:east``."""
        return (f"{self.name}:{AXES[0]}", f"{self.name}:{AXES[1]}")

    def describe(self) -> str:
        """What its components are, in words."""
        n, e = self.components
        if self.magnitude is None:
            return f"{n} = cos({self.name}), {e} = sin({self.name})"
        return (
            f"{n} = {self.magnitude} * cos({self.name}), {e} = {self.magnitude} * sin({self.name})"
        )


def _direction_of(scenario: Any, path: str) -> Any:
    """The :class:`~chutesim.scenario.fields.Direction` declared for ``path``, or None."""
    from chutesim.scenario.fields import field_type_at

    return getattr(field_type_at(scenario, path), "direction", None)


def _paths(d: Mapping[str, Any]) -> list[str]:
    p = d.get("path", d.get("paths"))
    return [p] if isinstance(p, str) else [str(x) for x in (p or [])]


def direction_inputs(
    scenario: Any, dispersions: Sequence[Mapping[str, Any]]
) -> list[DirectionInput]:
    """The inputs of a dispersion set that are directions, in declared order.

    ``scenario``: the study's (prepared) scenario; ``dispersions``: the set's dispersions in the
    core's dict form (``name``, ``path`` or ``paths``, ``apply``: ``Dispersions.to_core_dict()
    ["dispersions"]``, as a study's manifest records them)."""
    # The input column of each singly dispersed path (its column holds the value).
    single = {}
    for d in dispersions:
        ps = _paths(d)
        if len(ps) == 1:
            single[ps[0]] = str(d.get("name") or ps[0])
    out = []
    for d in dispersions:
        paths = _paths(d)
        marks = [_direction_of(scenario, p) for p in paths]
        if not paths or any(m is None for m in marks):
            continue
        if len(paths) > 1 and d.get("apply") == "scale":
            continue  # the column is a scale factor, not an angle
        magnitude = None
        if len(paths) == 1 and marks[0].magnitude:
            parent = paths[0].rpartition(".")[0]
            sibling = f"{parent}.{marks[0].magnitude}" if parent else marks[0].magnitude
            magnitude = single.get(sibling)
        out.append(DirectionInput(str(d.get("name") or "+".join(paths)), magnitude))
    return out


def with_components(
    inputs: Mapping[str, np.ndarray],
    directions: Sequence[DirectionInput],
    column: Callable[[str], np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """``inputs`` with each direction among them replaced, in place, by its north and east
    components. ``column(name)`` gives the values of a direction's length that is not among
    ``inputs`` (same samples, same order); without it such a direction gets unit components."""
    by_name = {d.name: d for d in directions}
    out: dict[str, np.ndarray] = {}
    for name, values in inputs.items():
        d = by_name.get(name)
        if d is None:
            out[name] = values
            continue
        theta = np.radians(np.asarray(values, dtype=float))
        m: Any = 1.0
        if d.magnitude is not None:
            if d.magnitude in inputs:
                m = np.asarray(inputs[d.magnitude], dtype=float)
            elif column is not None:
                m = np.asarray(column(d.magnitude), dtype=float)
        north, east = d.components
        out[north] = m * np.cos(theta)
        out[east] = m * np.sin(theta)
    return out

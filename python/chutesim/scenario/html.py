"""A scenario's compact HTML (its notebook view, ``Scenario._repr_html_``): release, stages,
events."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from chutesim.html_tables import escape as _e
from chutesim.html_tables import number as _num
from chutesim.html_tables import table as _table

if TYPE_CHECKING:  # pragma: no cover - annotations only: the model imports this module
    from chutesim.scenario.model import Scenario

__all__ = ["compact", "scenario_html"]


def scenario_html(scenario: Scenario) -> str:
    """Compact HTML of a scenario (its notebook view): release, stages, events."""
    r = scenario.release
    speed = f"Mach {_num(r.mach)}" if r.mach is not None else f"{_num(r.speed_mps)} m/s"
    head = (
        f"<p><b>Scenario {_e(scenario.name)}</b> ({_e(scenario.model)}): release at "
        f"{_num(r.alt_m)} m above ground, {_e(speed)}, flight path {_num(r.flight_path_deg)}°, "
        f"heading {_num(r.heading_deg)}°</p>"
    )
    stages = _table(
        ("stage", "diameter [m]", "reference area [m^2]", "mass [kg]", "riser length [m]"),
        [
            (
                st.name,
                _num(st.diameter_m),
                _num(st.ref_area_m2),
                _num(st.mass_kg),
                _num(st.riser_length_m),
            )
            for st in scenario.stages
        ],
        [False, True, True, True, True],
    )
    events = _table(
        ("event", "trigger", "action"),
        [
            (ev.name, compact(ev.trigger.to_dict()), compact(ev.action.to_dict()))
            for ev in scenario.events
        ],
    )
    return f"<div>{head}{stages}{events}</div>"


def compact(d: Mapping[str, Any]) -> str:
    """A tagged table (``{kind = ..., ...}``) on one line: ``kind (key = value, ...)``."""
    kind = d.get("kind", "")
    rest = ", ".join(f"{k} = {v}" for k, v in d.items() if k != "kind")
    return f"{kind} ({rest})" if rest else str(kind)

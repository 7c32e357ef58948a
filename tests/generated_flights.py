"""Flying a generated edit of a scenario both ways the generated-input suites use (a test
helper): through the public API (``Scenario.with_values`` + ``chutesim.simulate``) and as raw
JSON straight to the core (``_core.simulate``, no Python validation). A refusal must be a
typed error naming what the edit touched (:func:`flight_bounds.refusal_problem`)."""

from __future__ import annotations

import json
import warnings
from collections.abc import Mapping
from typing import Any

from flight_bounds import impact_problems, refusal_problem, set_path, stage_values
from hypothesis import event

import chutesim
from chutesim import _core
from chutesim.errors import ChutesimError
from chutesim.mc import STATUS_NAMES

#: What a flown edit gives: the core document flown, its status and its summary.
Flown = tuple[dict[str, Any], str, dict[str, Any]]


def _refused(exc: ChutesimError, edits: Mapping[str, Any], event_names: list[str]) -> None:
    event(f"refused: {type(exc).__name__}")
    problem = refusal_problem(exc, edits, event_names)
    assert not problem, problem


def fly_public(
    base: chutesim.Scenario, edits: Mapping[str, Any], event_names: list[str]
) -> Flown | None:
    """``edits`` applied by ``with_values`` and flown; None if refused (checked)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a warning is information, not a failure, here
        try:
            sc = base.with_values(dict(edits))
            traj = chutesim.simulate(sc, dt_out=None)
        except ChutesimError as exc:
            _refused(exc, edits, event_names)
            return None
    return sc.to_core_dict(), traj.status, traj.summary()


def fly_core_json(
    base: chutesim.Scenario, edits: Mapping[str, Any], event_names: list[str]
) -> Flown | None:
    """``edits`` written into the core's document and flown by the core; None if refused
    (checked): the core must refuse with a ChutesimError, never a panic or a RuntimeError."""
    doc = base.to_core_dict()
    for path, value in edits.items():
        set_path(doc, path, value)
    text = json.dumps(doc)  # NaN and inf become the non-JSON tokens NaN / Infinity
    try:
        result = _core.simulate(text, record=False)
    except ChutesimError as exc:
        _refused(exc, edits, event_names)
        return None
    return doc, result["status"], result["summary"]


def check_bounded(doc: dict[str, Any], status: str, summary: dict[str, Any]) -> bool:
    """A flown edit ends in a known status (read at run time: new statuses count as known)
    and, if that is ``impact``, within the bounds of :mod:`flight_bounds`; True if it landed."""
    event(f"status {status}")
    assert status in STATUS_NAMES, f"unknown status {status!r}"
    if status != "impact":
        return False
    problems = impact_problems(doc, summary, stage_values(summary))
    assert not problems, problems
    return True

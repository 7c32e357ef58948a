"""The fixed corpus of property reproducers (tests/data/property_reproducers.json).

Each case is a set of edits of ``Scenario.default()`` and the property it must satisfy:

- ``energy_bounded``: the flight is refused with a :class:`chutesim.errors.ChutesimError`, or
  ends with a known status, and if that status is ``impact`` its summary is finite and within
  the energy bounds of :mod:`flight_bounds` (no energy from nowhere);
- ``flagged``: as ``energy_bounded``, and the flight must not pass for a plain, unremarked
  ``impact``: it ends with another status (e.g. ``early_impact``) or carries a warning (a
  Python warning from ``chutesim.simulate``, or a non-empty ``warnings`` entry of the
  trajectory or its summary, whichever the API grows).

Cases that fail on main are ``xfail(strict=True)`` with the reason recorded in the file: they
turn into failures (XPASS) once fixed, which is the signal to drop the mark.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import pytest
from flight_bounds import impact_problems, refusal_problem, stage_values

import chutesim
from chutesim.errors import ChutesimError
from chutesim.mc import STATUS_NAMES

_HERE = Path(__file__).resolve().parent

CORPUS = _HERE / "data" / "property_reproducers.json"
PROPERTIES = ("energy_bounded", "flagged")


def _cases() -> list[Any]:
    doc = json.loads(CORPUS.read_text(encoding="utf-8"))
    out = []
    for case in doc["cases"]:
        marks = []
        if case.get("xfail"):
            marks.append(
                pytest.mark.xfail(strict=True, raises=AssertionError, reason=case["xfail"])
            )
        out.append(pytest.param(case, id=case["id"], marks=marks))
    return out


def _warnings_of(traj: chutesim.Trajectory, caught: list[warnings.WarningMessage]) -> list[str]:
    found = [str(w.message) for w in caught]
    for source in (getattr(traj, "warnings", None), traj.summary().get("warnings")):
        if source:
            found += [str(w) for w in source]
    return found


def test_corpus_is_well_formed(default_scenario) -> None:
    doc = json.loads(CORPUS.read_text(encoding="utf-8"))
    ids = [c["id"] for c in doc["cases"]]
    assert len(ids) == len(set(ids)), "duplicate ids"
    for case in doc["cases"]:
        assert case["property"] in PROPERTIES, case
        assert isinstance(case["edits"], dict) and case["edits"], case
        default_scenario.with_values(case["edits"])  # every path resolves


@pytest.mark.parametrize("case", _cases())
def test_reproducer(default_scenario, case: dict[str, Any]) -> None:
    try:
        sc = default_scenario.with_values(case["edits"])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            traj = chutesim.simulate(sc, dt_out=None)
    except ChutesimError as exc:
        # Refused before flying: the refusal must name what the case edited.
        names = [ev.name for ev in default_scenario.events]
        problem = refusal_problem(exc, case["edits"], names)
        assert not problem, f"{case['id']}: {problem}"
        return
    assert traj.status in STATUS_NAMES, traj.status
    summary = traj.summary()
    if traj.status == "impact":
        problems = impact_problems(sc.to_core_dict(), summary, stage_values(summary))
        assert not problems, f"{case['id']}: {problems}"
    if case["property"] == "flagged":
        flags = _warnings_of(traj, caught)
        assert traj.status != "impact" or flags, (
            f"{case['id']}: plain 'impact' (t = {summary['impact_time_s']:.3f} s, "
            f"{summary['impact_speed_mps']:.1f} m/s) without a warning"
        )

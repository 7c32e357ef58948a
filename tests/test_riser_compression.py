"""The rigid riser of the 9-DOF and 3-DOF cannot go slack: when it pushes on the forebody
after line stretch (a canopy that failed to inflate pulls less than its own inertia and weight
ask) the flight says so with a `riser_compression` warning, and a study keeps it out of its
statistics. The line-stretch instant itself, where every canopy starts with no drag
(docs/model.md §4.7), does not count; the 12-DOF's elastic riser goes slack instead."""

from __future__ import annotations

import numpy as np
import pytest

from chutesim import Scenario, _core, simulate


def _flight(model: str, fraction: float | None) -> dict:
    e: dict = {"model": model}
    if model == "3dof":
        e["release.alt_m"] = 1000.0  # the drag-only 3-DOF lands before the descent stage at 60 m
    if fraction is not None:
        e["failures"] = [{"mode": "fail_to_inflate", "stage": "descent", "fraction": fraction}]
    return simulate(Scenario.default().with_values(e), dt_out=None)


def _codes(traj) -> list[str]:
    return [w.split(":", 1)[0] for w in traj.summary()["warnings"]]


@pytest.mark.parametrize("model", ["9dof", "3dof"])
def test_a_canopy_that_never_opens_makes_the_rigid_riser_push(model: str) -> None:
    traj = _flight(model, 0.0)
    assert "riser_compression" in _codes(traj)
    rf = np.asarray(traj["riser_force_n"])
    on = np.asarray(traj["stage"]) == 1
    # Pushing at more than the line-stretch instant: the warning reports a real compression.
    assert int((rf[on] < 0).sum()) > 5
    text = next(w for w in traj.summary()["warnings"] if w.startswith("riser_compression"))
    assert "stage `descent`" in text and f"{rf[on].min():.1f} N" in text


@pytest.mark.parametrize("model", ["9dof", "3dof", "12dof"])
def test_a_nominal_or_streamer_flight_does_not_warn(model: str) -> None:
    for fraction in (None, 0.1):
        traj = _flight(model, fraction)
        assert "riser_compression" not in _codes(traj), traj.summary()["warnings"]
        # The line-stretch instant does push (no drag yet), in the rigid models only.
        rf = np.asarray(traj["riser_force_n"])
        assert (rf.min() < 0) == (model != "12dof")


def test_the_elastic_riser_goes_slack_instead() -> None:
    traj = _flight("12dof", 0.0)
    assert "riser_compression" not in _codes(traj)
    assert float(np.min(traj["riser_force_n"])) >= 0.0


def test_a_study_keeps_the_pushing_flights_out() -> None:
    assert "riser_compression" in _core.warnings_kept_out()

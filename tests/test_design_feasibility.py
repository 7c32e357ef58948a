"""chutesim.design.feasibility.feasible_step: the point it returns is feasible whatever the
margin does between the bracket's ends (smooth, noisy, jumping, unflyable), and on a smooth
margin it lands close to the boundary in a few evaluations."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

from chutesim.design.feasibility import feasible_step


def _noise(t: float, amplitude: float) -> float:
    """Deterministic, discontinuous noise of the given amplitude (an integrator's error)."""
    return amplitude * math.sin(1e7 * t + 0.3) * math.cos(3.7e5 * t)


@settings(max_examples=200, deadline=None)
@given(
    root=hs.floats(1e-12, 1.0, exclude_max=True),
    curvature=hs.floats(-0.9, 0.9),
    noise=hs.sampled_from([0.0, 1e-12, 1e-9, 1e-6]),
    fail_below=hs.floats(0.0, 1.0),
)
def test_the_returned_point_is_feasible(
    root: float, curvature: float, noise: float, fail_below: float
) -> None:
    calls: list[float] = []

    def slack(t: float) -> float:
        calls.append(t)
        if t < fail_below * root:  # a point that cannot be flown
            return -math.inf
        return (t - root) * (1.0 + curvature * t) + _noise(t, noise)

    s0, s1 = slack(0.0), slack(1.0)
    if not s0 < 0.0 <= s1:
        return
    calls.clear()
    t = feasible_step(slack, s0, s1, target=1e-6, max_evaluations=12)
    assert 0.0 < t <= 1.0
    assert t == 1.0 or slack(t) >= 0.0
    assert len(calls) <= 13


@settings(max_examples=100, deadline=None)
@given(root=hs.floats(1e-9, 0.99), slope=hs.floats(1e-3, 1e3))
def test_a_smooth_margin_is_met_just_inside_in_few_evaluations(root: float, slope: float) -> None:
    n = 0

    def slack(t: float) -> float:
        nonlocal n
        n += 1
        return slope * (t - root) * (1.0 + 0.2 * t)

    t = feasible_step(slack, slack(0.0), slack(1.0), target=1e-6)
    n_calls = n - 2
    s = slack(t)
    assert 0.0 <= s <= 1e-6
    assert n_calls <= 8


def test_a_tiny_violation_next_to_the_boundary_costs_one_flight() -> None:
    # The docs' 2-D example: -1.1e-7 of the constraint's range, a feasible point far away.
    calls = []

    def slack(t: float) -> float:
        calls.append(t)
        return -1.1e-7 + 0.3 * t

    t = feasible_step(slack, -1.1e-7, 0.3 - 1.1e-7, target=1e-6)
    assert len(calls) == 1 and 0.0 <= slack(t) <= 1e-6 and t < 1e-5


def test_the_bracket_must_straddle_the_boundary() -> None:
    with pytest.raises(ValueError, match="slack"):
        feasible_step(lambda t: 1.0, 0.5, 1.0, target=1e-6)

"""Generated inputs for the fielded systems and the aerodynamics beyond the seed (0.3.0):
clusters (composite and, in the 12-DOF, independent), per-canopy overrides and failures,
deployment and snatch, the CPAS inflation law, the forebody's wake, the 12-DOF canopy's moment
and apparent-mass tensor, and failure modes.

The property is test_generated_scenarios.py's, for every generated input, in all three
models: it is refused with a typed :class:`~chutesim.errors.ScenarioError` naming a field the
input touched (never a panic, a RuntimeError or another field), or it flies to a known status,
and a flight that ends by impact is finite and bounded by its release energy plus the
wind's. Once through the public API (``Scenario.with_values`` + ``chutesim.simulate``) and once
as raw JSON straight to the core (``_core.simulate``), so that the core's own validation is
exercised without the Python layer's.
"""

from __future__ import annotations

import math
from typing import Any

from generated_flights import check_bounded, fly_core_json, fly_public
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import chutesim

#: Values outside any field's domain, or of the wrong type.
BAD = st.sampled_from(
    [math.nan, math.inf, -math.inf, -1.0, -1e300, 0.0, 1e300, "fast", None, True, [1.0], {}]
)


def num(lo: float, hi: float) -> st.SearchStrategy:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def maybe_bad(valid: st.SearchStrategy) -> st.SearchStrategy:
    """Mostly a valid value (6 in 7), sometimes one out of the domain: a table of a few such
    fields is then still valid often enough that the flights, not only the refusals, get
    exercised."""
    return st.one_of(*[valid] * 6, BAD)


def table(x: st.SearchStrategy, y: st.SearchStrategy, n_max: int = 5) -> st.SearchStrategy:
    """A (grid, values) pair: increasing grids, sometimes unsorted or of unequal lengths."""

    @st.composite
    def build(draw: Any) -> tuple[list[Any], list[Any]]:
        n = draw(st.integers(1, n_max))
        grid = sorted(draw(st.lists(x, min_size=n, max_size=n, unique=True)))
        values = draw(st.lists(y, min_size=n, max_size=n))
        how = draw(st.integers(0, 9))
        if how == 1:
            grid = list(reversed(grid)) + [grid[0]]
        elif how == 2:
            values = values + [values[0]]
        elif how == 3:
            values[0] = draw(BAD)
        return grid, values

    return build()


@st.composite
def cluster(draw: Any) -> dict[str, Any]:
    """A descent stage's cluster fields: `count`, or `canopies` with overrides."""
    out: dict[str, Any] = {}
    if draw(st.booleans()):
        out["stages[1].count"] = draw(st.one_of(st.integers(1, 4), st.integers(-2, 7), BAD))
    else:
        n = draw(st.integers(0, 5))
        canopies = []
        for _ in range(n):
            c: dict[str, Any] = {}
            if draw(st.booleans()):
                d0 = draw(num(2.0, 8.0))
                c["diameter_m"] = d0
                c["ref_area_m2"] = math.pi / 4 * d0**2
                if draw(st.integers(0, 3)) == 0:
                    c[draw(st.sampled_from(["diameter_m", "ref_area_m2"]))] = draw(BAD)
            if draw(st.booleans()):
                c["mass_kg"] = draw(maybe_bad(num(2.0, 40.0)))
            if draw(st.booleans()):
                c["delay_s"] = draw(maybe_bad(num(0.0, 1.0)))
            if draw(st.integers(0, 3)) == 0:  # the independent model's own riser
                c["riser_length_m"] = draw(maybe_bad(num(4.0, 20.0)))
                c["riser_ea_n"] = draw(maybe_bad(num(1e5, 5e6)))
            canopies.append(c)
        out["stages[1].canopies"] = canopies
    if draw(st.booleans()):
        out["stages[1].cluster_efficiency"] = draw(maybe_bad(num(0.5, 1.0)))
    if draw(st.booleans()):
        out["stages[1].cluster_model"] = draw(
            st.sampled_from(["independent", "independent", "composite", "bogus", 3])
        )
    return out


def deployment() -> st.SearchStrategy:
    return st.fixed_dictionaries(
        {
            "pack_cds_m2": maybe_bad(num(0.05, 2.0)),
            "lines_ea_n": maybe_bad(num(1e4, 1e7)),
            "lines_damping_ratio": maybe_bad(num(0.0, 0.8)),
        }
    )


def cpas() -> st.SearchStrategy:
    return st.fixed_dictionaries(
        {
            "kind": st.just("cpas"),
            "fill_distance": maybe_bad(num(2.0, 15.0)),
            "expopen": maybe_bad(num(0.5, 3.0)),
            "overinflation": maybe_bad(num(1.0, 1.5)),
            "ramp_down_s": maybe_bad(num(0.0, 1.0)),
        }
    )


@st.composite
def wake(draw: Any) -> dict[str, Any]:
    x, q = draw(table(num(0.5, 20.0), num(0.3, 1.0)))
    return {"x_over_d": x, "q_ratio": q}


@st.composite
def aero_moment(draw: Any) -> dict[str, Any]:
    alpha, cm = draw(table(num(1.0, 180.0), num(-0.2, 0.2), n_max=4))
    alpha, cm = [0.0, *alpha], [0.0, *cm]  # an axisymmetric table starts at 0 with cm 0
    return {"alpha_deg": alpha, "cm": cm, "cmq_per_rad": draw(maybe_bad(num(-2.0, 0.0)))}


def apparent_mass() -> st.SearchStrategy:
    return st.fixed_dictionaries(
        {
            "axial_coeff": maybe_bad(num(0.0, 2.0)),
            "normal_coeff": maybe_bad(num(0.0, 2.0)),
            "rotational_coeff": maybe_bad(num(0.0, 0.5)),
        }
    )


def failure() -> st.SearchStrategy:
    stage = st.sampled_from(["lifting", "descent", "nowhere"])
    return st.one_of(
        st.fixed_dictionaries(
            {"mode": st.just("fail_to_inflate"), "stage": stage, "fraction": maybe_bad(num(0, 1))},
            optional={"canopy": st.integers(-1, 4)},
        ),
        st.fixed_dictionaries(
            {"mode": st.just("skip_reef"), "stage": stage},
            optional={"canopy": st.integers(-1, 4)},
        ),
        st.fixed_dictionaries(
            {"mode": st.sampled_from(["no_cut_away", "riser_break"]), "stage": stage}
        ),
        st.fixed_dictionaries(
            {"mode": st.just("roll_control_fails"), "t_s": maybe_bad(num(0, 20))}
        ),
        st.fixed_dictionaries({"mode": st.just("melt"), "stage": stage}),
    )


@st.composite
def edits(draw: Any) -> dict[str, Any]:
    """One to four of the 0.3.0 inputs on the default scenario, in one of the three models."""
    out: dict[str, Any] = {"model": draw(st.sampled_from(["9dof", "12dof", "12dof", "3dof"]))}
    if out["model"] == "3dof":
        out["release.alt_m"] = 1000.0  # the drag-only 3-DOF lands before the descent stage at 60 m
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.integers(0, 8))
        k = draw(st.integers(0, 1))
        if kind == 0:
            out.update(draw(cluster()))
        elif kind == 1:
            out["stages[1].deployment"] = draw(deployment())
            out["events.stage2_line_stretch.action"] = {"kind": "deploy", "stage": "descent"}
        elif kind == 2:
            out[f"stages[{k}].inflation"] = draw(cpas())
        elif kind == 3:
            out[f"stages[{k}].wake"] = draw(wake())
        elif kind == 4:
            out[f"stages[{k}].aero_moment"] = draw(aero_moment())
        elif kind == 5:
            out[f"stages[{k}].apparent_mass"] = draw(apparent_mass())
            out[f"stages[{k}].added_mass_coeff"] = 0.0  # the tensor replaces it
        elif kind == 6:
            out["failures"] = draw(st.lists(failure(), min_size=1, max_size=3))
        elif kind == 7:
            out[f"stages[{k}].rated_strength_n"] = draw(maybe_bad(num(1e3, 3e5)))
            out[f"stages[{k}].design_factor"] = draw(maybe_bad(num(1.0, 2.5)))
        else:
            out["stages[1].reefing"] = [
                {
                    "fraction": draw(maybe_bad(num(0.05, 0.9))),
                    "disreef_after_s": draw(maybe_bad(num(0.1, 3.0))),
                }
            ]
    return out


#: The default scenario's event names, in order (edits name events, the core indexes them).
EVENT_NAMES = [ev.name for ev in chutesim.Scenario.default().events]


def check_result(doc: dict[str, Any], status: str, summary: dict[str, Any]) -> None:
    if not check_bounded(doc, status, summary):
        return
    # A riser that never pulled (a negative peak) is a rigid riser pushing: it must say so.
    pushed = any(w.startswith("riser_compression") for w in summary["warnings"])
    for s in summary["stages"]:
        for f in [s["peak_riser_force_n"], *(c["peak_riser_force_n"] for c in s["canopies"])]:
            assert math.isnan(f) or math.isfinite(f), s
            assert math.isnan(f) or f >= 0.0 or pushed, (s, summary["warnings"])


SETTINGS = settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(e=edits())
def test_generated_systems_public_api(default_scenario, e: dict[str, Any]) -> None:
    flown = fly_public(default_scenario, e, EVENT_NAMES)
    if flown is not None:
        check_result(*flown)


@SETTINGS
@given(e=edits())
def test_generated_systems_core_json(default_scenario, e: dict[str, Any]) -> None:
    flown = fly_core_json(default_scenario, e, EVENT_NAMES)
    if flown is not None:
        check_result(*flown)

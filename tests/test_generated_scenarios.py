"""Generated scenarios: every input either is refused with a typed error or flies to a known
status, and a flight that ends by impact is finite and physically bounded.

The property, for every generated input:

- it raises a :class:`chutesim.errors.ChutesimError` subclass (any other exception fails), or
- it returns a result whose status is one of the package's statuses (read at run time from
  ``chutesim.mc.STATUS_NAMES``: new statuses count as known), and
- if that status is ``impact``, every summary output is finite and the flight is bounded by
  energy: impact speed and apex altitude within the bounds of :mod:`flight_bounds` (release
  energy plus the wind's, see its docstring), apex not below the release altitude, impact
  within the time limit, angles within their ranges.

Cases (about 6,000 flights in all):

- ``test_batch_*``: Monte Carlo batches (``chutesim._core.run_batch``: sampling and flight in
  Rust on two threads) of perturbations of ``Scenario.default()`` over broad ranges of the
  release state, mass properties, CG and base position, riser lengths, CT scales, normal force
  slopes, fill constants, event times, wind, temperature offset and end limits; one batch in
  the valid domain, one crossing its edges (negative masses, lengths and times, zero and
  negative coefficients, temperatures below absolute zero, limits outside their ranges) whose
  out-of-domain samples must all end ``invalid_input``; one over the descent canopy's normal
  force slopes near zero (known to fail on main: xfail).
- ``test_generated_edits_*``: hypothesis, 1-4 edits of the default at once with values inside
  and outside the domain (NaN, inf, negative, huge, zero, wrong types), once through the
  public API (``Scenario.with_values`` + ``chutesim.simulate``) and once as raw JSON straight
  to the core (``_core.simulate``), so the core's own validation is exercised too.

Speed: flights whose canopy barely resists reversed flow (normal force slope below ~0.05/rad
on either stage) can take the integrator's 2,000,000-step budget (seconds each); the domains
here keep clear of that region except in the xfail batch (descent stage only, fast) and the
corpus (tests/data/property_reproducers.json).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
from flight_bounds import (
    SUMMARY_OUTPUTS,
    impact_problems,
)
from generated_flights import check_bounded, fly_core_json, fly_public
from hypothesis import given, settings
from hypothesis import strategies as st

import chutesim
from chutesim import _core
from chutesim.mc import STATUS_NAMES
from chutesim.mc.dispersions import Dispersion, Dispersions, Samples, Uniform

SEED = 20260111
THREADS = 2

#: A wind profile with shear (unit-ish; ``speed_scale`` is the dispersed speed).
WIND = {
    "alt_m": [0.0, 100.0, 600.0],
    "north_mps": [0.6, 0.9, 1.0],
    "east_mps": [0.0, 0.2, 0.3],
    "speed_scale": 0.0,
    "direction_offset_deg": 0.0,
}


def base_scenario() -> chutesim.Scenario:
    return chutesim.Scenario.default().with_values({"environment.wind": WIND})


def _abs(path: str | list[str], dist: Any, name: str | None = None) -> Dispersion:
    return Dispersion(path, dist, apply="absolute", name=name)


#: The valid domain: (dispersion, nothing else). Broad, but clear of the canopy reversal.
VALID = [
    _abs("release.mach", Uniform(0.2, 1.6)),
    _abs("release.alt_m", Uniform(20.0, 500.0)),
    _abs("release.flight_path_deg", Uniform(-25.0, 30.0)),
    _abs("release.heading_deg", Uniform(0.0, 360.0)),
    _abs("release.alpha_deg", Uniform(-20.0, 20.0)),
    _abs("release.beta_deg", Uniform(-20.0, 20.0)),
    _abs("release.roll_deg", Uniform(-180.0, 180.0)),
    _abs("release.p_dps", Uniform(-90.0, 90.0)),
    _abs("release.q_dps", Uniform(-90.0, 90.0)),
    _abs("release.r_dps", Uniform(-90.0, 90.0)),
    _abs("forebody.structure_mass_kg", Uniform(500.0, 2000.0)),
    _abs("stages.lifting.mass_kg", Uniform(3.0, 40.0)),
    _abs("stages.descent.mass_kg", Uniform(10.0, 100.0)),
    _abs("forebody.ixx_kgm2", Uniform(10.0, 60.0)),
    Dispersion(
        ["forebody.iyy_kgm2", "forebody.izz_kgm2"],
        Uniform(0.5, 2.0),
        apply="scale",
        name="transverse_inertia_scale",
    ),
    _abs("forebody.cm_to_base_m", Uniform(1.2, 2.6)),
    _abs("forebody.cg_offset_y_m", Uniform(-0.05, 0.05)),
    _abs("forebody.cg_offset_z_m", Uniform(-0.05, 0.05)),
    _abs("stages.lifting.riser_length_m", Uniform(2.0, 15.0)),
    _abs("stages.descent.riser_length_m", Uniform(4.0, 25.0)),
    _abs("stages.lifting.ct_scale", Uniform(0.5, 1.5)),
    _abs("stages.descent.ct_scale", Uniform(0.5, 1.5)),
    _abs("stages.descent.normal_force.cn_alpha_per_rad", Uniform(0.1, 1.0)),
    _abs("stages.lifting.normal_force.cn_alpha_per_rad", Uniform(0.15, 1.5)),
    _abs("stages.lifting.normal_force.trim_alpha_deg", Uniform(10.0, 35.0)),
    _abs("stages.lifting.inflation.fill_constant", Uniform(4.0, 16.0)),
    _abs("stages.descent.inflation.fill_constant", Uniform(4.0, 16.0)),
    _abs("events.stage1_line_stretch.trigger.t_s", Uniform(0.3, 1.5)),
    _abs("events.stage1_cut_away.trigger.t_s", Uniform(3.0, 8.0)),
    _abs("environment.wind.speed_scale", Uniform(0.0, 25.0)),
    _abs("environment.wind.direction_offset_deg", Uniform(0.0, 360.0)),
    _abs("environment.temperature_offset_k", Uniform(-30.0, 30.0)),
    _abs("end.max_canopy_swing_deg", Uniform(80.0, 89.9)),
    _abs("end.t_max_s", Uniform(60.0, 120.0)),
]


def _edge(path: str, bad: list[float], good: list[float], ok: Any) -> tuple[Dispersion, Any]:
    """A dispersion drawing one of ``bad`` (out of the domain) or ``good`` values at random
    (each good value listed 4 times: about 1 sample in 8 to 10 is out of the domain for each
    input), with the predicate telling a value in the domain."""
    return _abs(path, Samples(bad + 4 * good, pick="random")), ok


#: Out-of-domain values mixed with valid ones: (dispersion, is the drawn value valid?).
EDGES: list[tuple[Dispersion, Any]] = [
    _edge("release.mach", [-0.5, 0.0], [0.3, 0.95, 1.4], lambda v: v > 0),
    _edge("release.alt_m", [-10.0, 0.0], [30.0, 80.0, 200.0], lambda v: v > 0),
    _edge("release.flight_path_deg", [-91.0, 95.0], [-5.0, 0.0, 10.0], lambda v: -90 <= v <= 90),
    _edge("forebody.structure_mass_kg", [-1.0, 0.0], [800.0, 1040.0, 1500.0], lambda v: v > 0),
    _edge("stages.descent.mass_kg", [-5.0, 0.0], [20.0, 38.0, 60.0], lambda v: v > 0),
    _edge("forebody.ixx_kgm2", [-1.0, 0.0], [20.0, 26.0, 40.0], lambda v: v > 0),
    _edge("stages.descent.riser_length_m", [-1.0, 0.0], [8.0, 13.0, 18.0], lambda v: v > 0),
    _edge("stages.lifting.ct_scale", [-0.5], [0.7, 1.0, 1.3], lambda v: v >= 0),
    _edge(
        "stages.descent.normal_force.cn_alpha_per_rad",
        [-0.35],
        [0.1, 0.35, 0.8],
        lambda v: v >= 0,
    ),
    _edge("stages.descent.inflation.fill_constant", [-8.0, 0.0], [6.0, 8.0, 12.0], lambda v: v > 0),
    _edge("events.stage1_line_stretch.trigger.t_s", [-0.5], [0.4, 0.7, 1.0], lambda v: v >= 0),
    _edge(
        "environment.temperature_offset_k",
        [-400.0, -300.0],
        [-20.0, 0.0, 25.0],
        lambda v: v > -288.15,
    ),
    _edge("end.max_canopy_swing_deg", [0.5, 95.0], [60.0, 85.0, 89.0], lambda v: 1.0 <= v <= 89.9),
    _edge("end.t_max_s", [-1.0, 0.0], [30.0, 60.0, 120.0], lambda v: v > 0),
]


def run_batch(scenario: chutesim.Scenario, items: list[Dispersion], n: int) -> dict[str, Any]:
    ds = Dispersions(items)
    s = ds.prepare(scenario)
    sj, dj = s.to_json(), ds.to_json()
    raw = _core.run_batch(sj, dj, SEED, 0, n, threads=THREADS)
    raw["scenario_of"] = lambda i: json.loads(_core.sample_scenario(sj, dj, SEED, i))
    return raw


def batch_problems(raw: dict[str, Any], n: int) -> tuple[list[str], dict[str, int]]:
    """Rows breaking the property (one line each) and the status counts."""
    status = np.asarray(raw["status"])
    out = raw["outputs"]
    stage_cols = [c for c in raw["output_names"] if c not in SUMMARY_OUTPUTS]
    problems: list[str] = []
    assert len(status) == n
    counts: dict[str, int] = {}
    for i in range(n):
        code = int(status[i])
        if not 0 <= code < len(STATUS_NAMES):
            problems.append(f"sample {i}: unknown status code {code}")
            continue
        name = STATUS_NAMES[code]
        counts[name] = counts.get(name, 0) + 1
        if name != "impact":
            continue
        summary = {k: out[k][i] for k in SUMMARY_OUTPUTS}
        stages = {k: out[k][i] for k in stage_cols}
        for p in impact_problems(raw["scenario_of"](i), summary, stages):
            inputs = {k: round(float(v[i]), 4) for k, v in raw["inputs"].items()}
            problems.append(f"sample {i}: {p}; inputs {inputs}")
    return problems, counts


def test_batch_valid_domain() -> None:
    n = 4000
    raw = run_batch(base_scenario(), VALID, n)
    problems, counts = batch_problems(raw, n)
    assert not problems, "\n".join(problems[:20])
    # The energy invariant: no generated flight gains energy that no source supplies.
    assert counts.get("energy_gain", 0) == 0, counts
    # The domain is worth the name: most samples fly to the ground (a steep release or a late
    # line stretch reaches it before the canopies open: early_impact, not ok).
    assert counts.get("impact", 0) + counts.get("early_impact", 0) > n // 2, counts
    assert counts.get("impact", 0) > n // 3, counts


def test_batch_domain_edges() -> None:
    n = 1000
    items = [d for d, _ in EDGES]
    raw = run_batch(base_scenario(), items, n)
    problems, counts = batch_problems(raw, n)
    status = np.asarray(raw["status"])
    invalid = STATUS_NAMES.index("invalid_input")
    n_bad = 0
    for i in range(n):
        bad = [d.name for d, ok in EDGES if not ok(float(raw["inputs"][d.name][i]))]
        if bad:
            n_bad += 1
            if status[i] != invalid:
                problems.append(
                    f"sample {i}: out-of-domain {bad} flew to {STATUS_NAMES[status[i]]!r}"
                )
    assert not problems, "\n".join(problems[:20])
    assert 0 < n_bad < n and counts.get("impact", 0) > 0, counts


def test_batch_descent_normal_force_near_zero() -> None:
    """Descent canopy normal-force slopes in [0, 0.01]/rad: a canopy without enough restoring
    force turns into reversed flow. Before issue 11 its CT pushed there ('impact' at thousands
    of m/s; sample values: tests/data/property_reproducers.json); now the run ends as
    canopy_reversed, or flies within the energy bounds."""
    n = 300
    items = [_abs("stages.descent.normal_force.cn_alpha_per_rad", Uniform(0.0, 0.01))]
    raw = run_batch(base_scenario(), items, n)
    problems, counts = batch_problems(raw, n)
    assert not problems, "\n".join(problems[:20])
    assert counts.get("energy_gain", 0) == 0, counts
    assert counts.get("canopy_reversed", 0) > 0, counts


# ---------------------------------------------------------------------------------------------
# Hypothesis: edits of the default, inside and outside the domain


def num(lo: float, hi: float) -> st.SearchStrategy:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


#: Values outside any field's domain, or of the wrong type.
OUT_OF_DOMAIN = st.sampled_from(
    [math.nan, math.inf, -math.inf, -1.0, -1e300, 0.0, -0.0, 5e-324, "fast", None, True, [1.0], {}]
)
#: Large but not integrator-starving values (huge values of stiff terms, e.g. a canopy normal
#: force slope of 1e6, spend the whole 2e6-step budget: seconds per case).
HUGE = st.sampled_from([1e4, 1e6, 1e300])

#: (path, valid values, may huge values be tried). Descent stage = stages[1].
PATHS: list[tuple[str, st.SearchStrategy, bool]] = [
    ("release.mach", num(0.05, 2.0), False),
    ("release.alt_m", num(1.0, 2000.0), True),
    ("release.flight_path_deg", num(-90.0, 90.0), True),
    ("release.heading_deg", num(-720.0, 720.0), True),
    ("release.alpha_deg", num(-30.0, 30.0), False),
    ("release.beta_deg", num(-30.0, 30.0), False),
    ("release.roll_deg", num(-360.0, 360.0), True),
    ("release.p_dps", num(-200.0, 200.0), False),
    ("release.q_dps", num(-200.0, 200.0), False),
    ("release.r_dps", num(-200.0, 200.0), False),
    ("forebody.structure_mass_kg", num(100.0, 1e4), True),
    ("forebody.ixx_kgm2", num(1.0, 100.0), False),
    ("forebody.iyy_kgm2", num(1130.0, 1170.0), False),
    ("forebody.cm_to_base_m", num(0.5, 3.6), True),
    ("forebody.cg_offset_y_m", num(-0.1, 0.1), False),
    ("forebody.cg_offset_z_m", num(-0.1, 0.1), False),
    ("stages[0].mass_kg", num(2.0, 100.0), False),
    ("stages[1].mass_kg", num(5.0, 200.0), False),
    ("stages[0].roll_inertia_kgm2", num(0.5, 50.0), True),
    ("stages[1].transverse_inertia_kgm2", num(5.0, 500.0), False),
    ("stages[0].riser_length_m", num(1.0, 30.0), True),
    ("stages[1].riser_length_m", num(2.0, 40.0), False),
    ("stages[0].ct_scale", num(0.3, 2.0), False),
    ("stages[1].ct_scale", num(0.3, 2.0), False),
    ("stages[0].normal_force.cn_alpha_per_rad", num(0.05, 2.0), False),
    ("stages[1].normal_force.cn_alpha_per_rad", num(0.05, 2.0), False),
    ("stages[0].normal_force.trim_alpha_deg", num(-40.0, 40.0), False),
    ("stages[0].inflation.fill_constant", num(2.0, 30.0), True),
    ("stages[1].inflation.fill_constant", num(2.0, 30.0), True),
    ("events.stage1_line_stretch.trigger.t_s", num(0.0, 3.0), True),
    ("events.stage1_cut_away.trigger.t_s", num(1.0, 20.0), True),
    ("events.stage2_line_stretch.trigger.dt_s", num(0.0, 5.0), True),
    ("environment.temperature_offset_k", num(-100.0, 100.0), True),
    ("environment.ground_alt_msl_m", num(-1000.0, 5000.0), True),
    ("stages[0].ct[1]", num(0.0, 1.5), False),
    ("forebody.aero.cn[2][3]", num(-1.0, 3.0), False),
    ("end.t_max_s", num(5.0, 120.0), True),
    ("end.max_canopy_swing_deg", num(1.0, 89.9), False),
    ("end.impact_point", st.sampled_from(["cm", "nose", "tail"]), False),
    ("model", st.sampled_from(["9dof", "12dof", "6dof"]), False),
]

NORMAL_FORCE = st.one_of(
    st.builds(lambda c: {"kind": "axisymmetric", "cn_alpha_per_rad": c}, num(0.05, 2.0)),
    st.builds(
        lambda c, t, y: {
            "kind": "lifting",
            "cn_alpha_per_rad": c,
            "trim_alpha_deg": t,
            "cy_beta_per_rad": y,
        },
        num(0.05, 2.0),
        num(-40.0, 40.0),
        num(0.0, 2.0),
    ),
    st.sampled_from([{"kind": "axisymmetric"}, {"kind": "flat"}, {"cn_alpha_per_rad": 0.3}]),
)


@st.composite
def wind_table(draw: Any) -> Any:
    n = draw(st.integers(1, 4))
    alt = sorted(draw(st.lists(num(0.0, 3000.0), min_size=n, max_size=n, unique=True)))
    comp = st.lists(num(-15.0, 15.0), min_size=n, max_size=n)
    table = {"alt_m": alt, "north_mps": draw(comp), "east_mps": draw(comp)}
    bad = draw(st.integers(0, 5))
    if bad == 1:
        table["north_mps"] = table["north_mps"][:-1] + [math.nan]
    elif bad == 2:
        table["alt_m"] = list(reversed(alt)) + [alt[0]]
    elif bad == 3:
        table["east_mps"] = table["east_mps"] + [1.0]
    return table


@st.composite
def edits(draw: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.integers(0, 9))
        if kind <= 6:
            path, valid, huge = draw(st.sampled_from(PATHS))
            choice = draw(st.integers(0, 9))
            if choice <= 5:
                out[path] = draw(valid)
            elif choice <= 8 or not huge:
                bad = OUT_OF_DOMAIN
                if path.endswith("cn_alpha_per_rad"):
                    # 0 and tiny slopes are the canopy reversal: the xfail batch and the
                    # corpus have them (and on the lifting stage they take seconds each).
                    bad = bad.filter(lambda v: not (isinstance(v, float) and 0 <= v < 0.05))
                out[path] = draw(bad)
            else:
                out[path] = draw(HUGE)
        elif kind == 7:
            out[f"stages[{draw(st.integers(0, 1))}].normal_force"] = draw(NORMAL_FORCE)
        elif kind == 8:
            out["environment.wind"] = draw(wind_table())
        else:
            out["environment.gravity"] = draw(
                st.sampled_from(
                    [
                        {"kind": "constant", "g_mps2": 9.5},
                        {"kind": "inverse_square"},
                        {"kind": "constant", "g_mps2": -9.8},
                        {"kind": "moon"},
                    ]
                )
            )
    return out


@settings(max_examples=1000)
@given(e=edits())
def test_generated_edits_public_api(default_scenario, e: dict[str, Any]) -> None:
    """Scenario.with_values + chutesim.simulate: a ChutesimError, or a bounded flight."""
    flown = fly_public(default_scenario, e, EVENT_NAMES)
    if flown is not None:
        check_bounded(*flown)


#: The default scenario's event names, in order (edits name events, the core indexes them).
EVENT_NAMES = [ev.name for ev in chutesim.Scenario.default().events]


@settings(max_examples=1000)
@given(e=edits())
def test_generated_edits_core_json(default_scenario, e: dict[str, Any]) -> None:
    """The same edits written straight into the core's JSON (no Python validation): the core
    must refuse them with a ChutesimError (never a panic, a RuntimeError) or fly them within
    the same bounds."""
    flown = fly_core_json(default_scenario, e, EVENT_NAMES)
    if flown is not None:
        check_bounded(*flown)

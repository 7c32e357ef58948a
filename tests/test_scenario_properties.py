"""Property tests of the scenario model (hypothesis): round trips.

- TOML: ``Scenario.to_toml`` (CSV tables or inline) then ``Scenario.from_toml`` gives an equal
  scenario, and the same core JSON byte for byte (so -0.0, subnormals and 1e308 survive too).
- ``Scenario.with_values``: setting a path to its own value is the identity (equal scenario,
  same JSON sent to the core); setting a value changes exactly that entry of the core's
  document; reading it back with ``get`` returns it.

Scenarios are generated as valid perturbations of ``Scenario.default()``: new values for its
numbers (anywhere in each field's valid domain, extremes included), optional fields set or
unset, tagged variants switched (normal force, gravity, inflation), new tables (forebody aero,
CT, inflation, wind), reefing, renamed stages, the other model.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import chutesim
from chutesim import Scenario, ScenarioError
from chutesim.scenario.fields import Node, Tagged, parse_path

BASE = Scenario.default()

# ---------------------------------------------------------------------------------------------
# Strategies


def finite(lo: float | None = None, hi: float | None = None, **kw: Any) -> st.SearchStrategy:
    return st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False, **kw)


positive = finite(0.0, exclude_min=True)
non_negative = finite(0.0)
any_finite = finite()
#: Plausible magnitudes most of the time, any valid float sometimes.
moderate_positive = st.one_of(finite(1e-3, 1e4), positive)


def increasing(
    n_min: int, n_max: int, lo: float = -1e6, hi: float = 1e6, start: float | None = None
) -> st.SearchStrategy:
    """A strictly increasing list of floats (optionally starting at ``start``)."""

    def build(xs: list[float]) -> list[float]:
        out = sorted(set(xs))
        if start is not None:
            out = [start] + [x for x in out if x > start]
        return out

    return (
        st.lists(finite(lo, hi), min_size=n_min, max_size=n_max)
        .map(build)
        .filter(lambda g: len(g) >= max(n_min, 1))
    )


@st.composite
def table_1d(draw: Any, lo: float = 0.0, value: st.SearchStrategy = non_negative) -> tuple:
    grid = draw(increasing(1, 8, lo, 1e4))
    return grid, draw(st.lists(value, min_size=len(grid), max_size=len(grid)))


@st.composite
def aero_tables(draw: Any) -> dict[str, Any]:
    alpha = draw(increasing(1, 6, 0.0, 180.0))
    mach = draw(increasing(1, 5, 0.0, 10.0))
    shape = (len(alpha), len(mach))

    def table() -> list[list[float]]:
        flat = draw(
            st.lists(any_finite, min_size=shape[0] * shape[1], max_size=shape[0] * shape[1])
        )
        return np.array(flat).reshape(shape).tolist()

    return {
        "alpha_deg": alpha,
        "mach": mach,
        "ca": table(),
        "cn": table(),
        "cm": table(),
        "cmq_per_rad": draw(any_finite),
        "clp_per_rad": draw(any_finite),
        "cnr_per_rad": draw(st.none() | any_finite),
    }


@st.composite
def wind(draw: Any) -> dict[str, Any] | None:
    if draw(st.booleans()):
        return None
    alt = draw(increasing(1, 6, -1e3, 1e5))
    comp = st.lists(any_finite, min_size=len(alt), max_size=len(alt))
    return {
        "alt_m": alt,
        "north_mps": draw(comp),
        "east_mps": draw(comp),
        "speed_scale": draw(non_negative),
        "direction_offset_deg": draw(any_finite),
    }


@st.composite
def normal_force(draw: Any) -> dict[str, Any]:
    if draw(st.booleans()):
        return {"kind": "axisymmetric", "cn_alpha_per_rad": draw(non_negative)}
    return {
        "kind": "lifting",
        "cn_alpha_per_rad": draw(non_negative),
        "trim_alpha_deg": draw(finite(-80.0, 80.0)),
        "cy_beta_per_rad": draw(non_negative),
    }


@st.composite
def inflation(draw: Any) -> dict[str, Any]:
    grid, frac = draw(table_1d())
    if draw(st.booleans()):
        return {"kind": "shape", "fill_constant": draw(positive), "tau": grid, "fraction": frac}
    return {"kind": "time", "t_s": grid, "fraction": frac}


def gravity() -> st.SearchStrategy:
    return st.one_of(
        st.builds(lambda g: {"kind": "constant", "g_mps2": g}, non_negative),
        st.builds(
            lambda mu, r: {"kind": "inverse_square", "mu_m3_s2": mu, "radius_m": r},
            positive,
            positive,
        ),
    )


#: Stage names: unusual but CSV- and TOML-safe (see test_stage_name_* below for the others).
stage_name = st.text(
    alphabet=st.characters(
        codec="utf-8",
        categories=("L", "N", "Pd", "Pc", "Sm", "So"),
        exclude_characters=".[]",
    ),
    min_size=1,
    max_size=12,
)


def number_edits(s: Scenario) -> list[tuple[str, st.SearchStrategy]]:
    """(path, value strategy) for numbers of the default scenario, by their valid domains."""
    out: list[tuple[str, st.SearchStrategy]] = [
        ("environment.temperature_offset_k", finite(-200.0, 1e4)),
        ("environment.ground_alt_msl_m", any_finite),
        ("forebody.structure_mass_kg", moderate_positive),
        ("forebody.ixx_kgm2", finite(1.0, 1100.0)),
        ("forebody.length_m", finite(2.0, 1e3)),
        ("forebody.diameter_m", positive),
        ("forebody.ref_area_m2", positive),
        ("forebody.ref_length_m", positive),
        ("forebody.cm_to_base_m", finite(1e-3, 3.6)),
        ("forebody.cg_offset_y_m", any_finite),
        ("forebody.cg_offset_z_m", any_finite),
        ("forebody.aero.ca_scale", non_negative),
        ("forebody.aero.cn_scale", non_negative),
        ("forebody.aero.cm_scale", non_negative),
        ("forebody.aero.cmq_per_rad", any_finite),
        ("forebody.aero.ca[3][2]", any_finite),
        ("forebody.aero.cnr_per_rad", st.none() | any_finite),
        ("roll_control.kp_nm_per_rad", non_negative),
        ("roll_control.bank_cmd_deg", any_finite),
        ("roll_control.active_at_release", st.booleans()),
        ("release.alt_m", positive),
        ("release.mach", positive),
        ("release.flight_path_deg", finite(-90.0, 90.0)),
        ("release.heading_deg", any_finite),
        ("release.alpha_deg", any_finite),
        ("release.beta_deg", any_finite),
        ("release.roll_deg", any_finite),
        ("release.p_dps", any_finite),
        ("release.q_dps", any_finite),
        ("release.r_dps", any_finite),
        ("release.downrange_m", any_finite),
        ("events.stage1_line_stretch.trigger.t_s", finite(0.0, 5.0)),
        ("events.stage1_cut_away.trigger.t_s", finite(0.8, 1e4)),
        ("events.stage2_line_stretch.trigger.dt_s", finite(0.0, 1e4)),
        ("end.t_max_s", positive),
        ("end.max_canopy_swing_deg", finite(1.0, 89.9)),
        ("end.impact_point", st.sampled_from(["cm", "nose"])),
        ("model", st.sampled_from(["9dof", "12dof"])),
        ("name", st.text(max_size=20)),
    ]
    for i in range(len(s.stages)):
        p = f"stages[{i}]"
        out += [
            (f"{p}.diameter_m", positive),
            (f"{p}.ref_area_m2", positive),
            (f"{p}.mass_kg", moderate_positive),
            (f"{p}.roll_inertia_kgm2", positive),
            (f"{p}.transverse_inertia_kgm2", st.none() | positive),
            (f"{p}.riser_length_m", positive),
            (f"{p}.ct_scale", non_negative),
            (f"{p}.ct[1]", non_negative),
            (f"{p}.torsion_stiffness_nm_per_rad", non_negative),
            (f"{p}.torsion_damping_nms_per_rad", non_negative),
            (f"{p}.added_mass_coeff", non_negative),
            (f"{p}.riser.ea_n", positive),
            (f"{p}.riser.damping_ratio", non_negative),
            (f"{p}.normal_force", normal_force()),
            (f"{p}.inflation", inflation()),
        ]
    return out


@st.composite
def scenarios(draw: Any, max_edits: int = 12) -> Scenario:
    """A valid perturbation of the default scenario: edits drawn and applied one at a time; an
    edit the scenario rejects (a cross-field rule) is skipped."""
    s = BASE
    simple = number_edits(s)
    structural: list[tuple[str, st.SearchStrategy]] = [
        ("forebody.aero", aero_tables()),
        ("environment.wind", wind()),
        ("environment.gravity", gravity()),
    ]
    for _ in range(draw(st.integers(0, max_edits))):
        kind = draw(st.integers(0, 9))
        edit: dict[str, Any]
        if kind <= 5:
            path, strat = draw(st.sampled_from(simple))
            edit = {path: draw(strat)}
        elif kind == 6:
            path, strat = draw(st.sampled_from(structural))
            edit = {path: draw(strat)}
        elif kind == 7:
            i = draw(st.integers(0, len(s.stages) - 1))
            grid, ct = draw(table_1d())
            edit = {f"stages[{i}].ct_mach": grid, f"stages[{i}].ct": ct}
        elif kind == 8:
            # Air speed instead of Mach, or back.
            if s.release.mach is not None:
                edit = {"release.mach": None, "release.speed_mps": draw(non_negative)}
            else:
                edit = {"release.speed_mps": None, "release.mach": draw(positive)}
        else:
            # Rename a stage (and the events that name it), or give it reefing.
            i = draw(st.integers(0, len(s.stages) - 1))
            if draw(st.booleans()):
                old, new = s.stages[i].name, draw(stage_name)
                edit = {f"stages[{i}].name": new}
                for j, ev in enumerate(s.events):
                    if ev.action.stage == old:
                        edit[f"events[{j}].action.stage"] = new
            else:
                fracs = sorted(draw(st.lists(finite(0.0, 1.0), min_size=1, max_size=3)))
                edit = {f"stages[{i}].reefing": [{"fraction": f} for f in fracs]}
        try:
            s = s.with_values(edit)
        except ScenarioError:
            continue
    return s


# ---------------------------------------------------------------------------------------------
# TOML round trip


@settings(max_examples=100, suppress_health_check=[HealthCheck.too_slow])
@given(s=scenarios(), tables=st.sampled_from(["csv", "inline"]))
def test_toml_round_trip(s: Scenario, tables: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = s.to_toml(Path(tmp) / "scenario.toml", tables=tables)
        back = Scenario.from_toml(path)
    assert back == s
    assert back.to_json() == s.to_json()


def _csv_round_trip(name: str) -> Scenario:
    s = BASE.with_values({"stages[1].name": name, "events.stage2_line_stretch.action.stage": name})
    with tempfile.TemporaryDirectory() as tmp:
        back = Scenario.from_toml(s.to_toml(Path(tmp) / "s.toml", tables="csv"))
    assert back == s
    return back


@pytest.mark.parametrize("name", ["a,b", 'say "hi"', "mach", "tau"])
def test_stage_name_csv_round_trip(name: str) -> None:
    """Names the CSV writer must quote or rename (the grid header) still round-trip."""
    _csv_round_trip(name)


@pytest.mark.parametrize("name", [" descent", "descent ", "two\nlines", "tab\there"])
def test_stage_names_with_outer_blanks_or_control_characters_are_refused(name: str) -> None:
    """Such a name would name a CSV column that reads back as another stage (a trimmed cell, a
    split header line), or a path a user cannot type: the core refuses it when the scenario
    is built, naming the field."""
    with pytest.raises(chutesim.ScenarioError) as info:
        BASE.with_values({"stages[1].name": name})
    assert info.value.field == "stages[1].name"


# ---------------------------------------------------------------------------------------------
# with_values


def leaf_paths(node: Node, prefix: str = "") -> list[str]:
    """Dotted paths of every value of a scenario: fields, list items (by index and, for named
    items, by name), whole tables and some of their entries."""
    out: list[str] = []
    names = node._emit_names() if isinstance(node, Tagged) else [f for f in node._field_types()]
    for name in names:
        value = getattr(node, name)
        path = f"{prefix}.{name}" if prefix else name
        out.append(path)
        if isinstance(value, Node):
            out += leaf_paths(value, path)
        elif isinstance(value, tuple):
            for i, item in enumerate(value):
                out.append(f"{path}[{i}]")
                out += leaf_paths(item, f"{path}[{i}]")
                label = getattr(item, "name", None)
                if isinstance(label, str):
                    out.append(f"{path}.{label}")
                    out += leaf_paths(item, f"{path}.{label}")
        elif isinstance(value, np.ndarray):
            out.append(f"{path}[{len(value) - 1}]")
            if value.ndim == 2:
                out.append(f"{path}[0][{value.shape[1] - 1}]")
    return out


def core_index(doc: Any, tokens: list[str | int]) -> tuple[Any, Any]:
    """(container, key) of a dotted path in the core's document (names resolved to indices)."""
    cur = doc
    for k, tok in enumerate(tokens):
        if isinstance(tok, str) and isinstance(cur, list):
            tok = next(i for i, item in enumerate(cur) if item.get("name") == tok)
        if k == len(tokens) - 1:
            return cur, tok
        cur = cur[tok]
    raise AssertionError("empty path")


def same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    return bool(a == b) and type(a) is type(b)


@settings(max_examples=100, suppress_health_check=[HealthCheck.too_slow])
@given(s=scenarios(max_edits=6), data=st.data())
def test_with_values_own_value_is_identity(s: Scenario, data: Any) -> None:
    paths = data.draw(st.lists(st.sampled_from(leaf_paths(s)), min_size=1, max_size=4))
    edits = {p: s.get(p) for p in paths}
    s2 = s.with_values(edits)
    assert s2 == s
    assert s2.to_json() == s.to_json()
    for p in paths:
        assert same(s2.get(p), s.get(p))


def float_paths(s: Scenario) -> list[str]:
    return [p for p in leaf_paths(s) if isinstance(s.get(p), float)]


@settings(max_examples=150, suppress_health_check=[HealthCheck.too_slow])
@given(s=scenarios(max_edits=6), data=st.data())
def test_with_value_sets_exactly_that_value(s: Scenario, data: Any) -> None:
    path = data.draw(st.sampled_from(float_paths(s)))
    old = s.get(path)
    value = data.draw(
        st.one_of(
            finite(),
            st.sampled_from([0.0, -0.0, 1.0, 5e-324, 1e308]),
            st.builds(lambda f: old * f, finite(-1e3, 1e3)),
        ).filter(math.isfinite)
    )
    try:
        s2 = s.with_value(path, value)
    except ScenarioError:
        assume(False)
        return
    assert s2.get(path) == value
    assert math.copysign(1.0, s2.get(path)) == math.copysign(1.0, value)
    doc = s.to_core_dict()
    container, key = core_index(doc, parse_path(path))
    container[key] = value
    assert json.dumps(s2.to_core_dict()) == json.dumps(doc)

"""Generated Monte Carlo studies of the 0.3.0 systems: dispersions over a cluster's canopies,
a deployment's lines, the CPAS law, the 12-DOF canopy's moment and tensor and a riser's rated
strength, with drawn failure modes, some of their distributions reaching outside the fields'
domains.

The property, for every generated study:

- it is refused when built, with a typed error naming a dispersed path or ``failures``; or
- it runs, and every sample's row has a known status (a sample whose drawn value is out of its
  field's domain is an ``invalid_input`` row naming that path: the batch goes on), the
  statistics' counts add up, one and two threads give the same table bit for bit, and a
  sample re-flown alone gives its row's impact speed bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from validation import cluster as c

import chutesim
from chutesim.errors import DispersionError, ScenarioError
from chutesim.mc import STATUS_NAMES, MonteCarlo
from chutesim.mc.dispersions import Dispersions

N = 8


def _base(kind: str) -> chutesim.Scenario:
    d = chutesim.Scenario.default()
    if kind == "cluster":
        return c.descent_cluster(lag=(2, 0.2))
    if kind == "deploy":
        return d.with_values(
            {
                "stages[1].deployment": {
                    "pack_cds_m2": 0.5,
                    "lines_ea_n": 1e6,
                    "lines_damping_ratio": 0.1,
                },
                "events.stage2_line_stretch.action": {"kind": "deploy", "stage": "descent"},
            }
        )
    if kind == "cpas":
        law = {"kind": "cpas", "fill_distance": 8.0, "expopen": 2.0}
        return d.with_values(
            {"stages[1].inflation": {**law, "overinflation": 1.1, "ramp_down_s": 0.4}}
        )
    if kind == "moment":
        return d.with_values(
            {
                "model": "12dof",
                "stages[1].aero_moment": {
                    "alpha_deg": [0.0, 10.0, 30.0, 180.0],
                    "cm": [0.0, -0.02, -0.05, 0.0],
                    "cmq_per_rad": -0.5,
                },
                "stages[1].apparent_mass": {
                    "axial_coeff": 1.0,
                    "normal_coeff": 0.5,
                    "rotational_coeff": 0.1,
                },
                "stages[1].added_mass_coeff": 0.0,
            }
        )
    return d.with_values({"stages[1].rated_strength_n": 60000.0, "stages[1].design_factor": 1.5})


#: Per base: the numeric paths a study may disperse (each with its nominal value's size).
PATHS: dict[str, list[tuple[str, float]]] = {
    "cluster": [
        ("stages[1].canopies[2].delay_s", 0.2),
        ("stages[1].canopies[0].delay_s", 0.1),
        ("stages[1].cluster_efficiency", 0.93),
    ],
    "deploy": [
        ("stages[1].deployment.pack_cds_m2", 0.5),
        ("stages[1].deployment.lines_ea_n", 1e6),
        ("stages[1].deployment.lines_damping_ratio", 0.1),
    ],
    "cpas": [
        ("stages[1].inflation.fill_distance", 8.0),
        ("stages[1].inflation.expopen", 2.0),
        ("stages[1].inflation.overinflation", 1.1),
        ("stages[1].inflation.ramp_down_s", 0.4),
    ],
    "moment": [
        ("stages[1].aero_moment.cmq_per_rad", 0.5),
        ("stages[1].apparent_mass.normal_coeff", 0.5),
        ("stages[1].apparent_mass.rotational_coeff", 0.1),
    ],
    "rated": [("stages[1].rated_strength_n", 6e4), ("stages[1].design_factor", 1.5)],
}

BASES = {k: _base(k) for k in PATHS}


@st.composite
def dispersion(draw: Any, path: str, size: float) -> dict[str, Any]:
    # Mostly narrow; sometimes wide enough that some samples leave the field's domain.
    spread = size * draw(st.sampled_from([0.01, 0.05, 0.2, 3.0]))
    kind = draw(st.sampled_from(["normal", "uniform", "log_normal", "bad"]))
    if kind == "normal":
        return {"path": path, "dist": "normal", "std": spread}
    if kind == "uniform":
        return {"path": path, "dist": "uniform", "low": -spread, "high": spread}
    if kind == "log_normal":
        return {"path": path, "dist": "log_normal", "apply": "scale", "mu": 0.0, "sigma": 0.2}
    bad = draw(st.sampled_from([math.nan, -1.0, math.inf]))
    return {"path": path, "dist": "normal", "std": bad}


@st.composite
def failure(draw: Any, base: str) -> dict[str, Any]:
    p = draw(st.one_of(st.floats(0.0, 1.0), st.sampled_from([1.5, -0.1, math.nan])))
    mode = draw(st.sampled_from(["skip_reef", "fail_to_inflate", "riser_break", "no_cut_away"]))
    f: dict[str, Any] = {"mode": mode, "stage": "descent", "probability": p}
    if mode == "fail_to_inflate":
        f["fraction"] = draw(st.sampled_from([0.0, 0.1, 0.5]))
    if base == "cluster" and mode in ("skip_reef", "fail_to_inflate") and draw(st.booleans()):
        f["canopy"] = draw(st.integers(0, 3))
    return f


@st.composite
def studies(draw: Any) -> tuple[str, dict[str, Any]]:
    base = draw(st.sampled_from(sorted(PATHS)))
    chosen = draw(st.lists(st.sampled_from(PATHS[base]), min_size=1, max_size=3, unique=True))
    doc: dict[str, Any] = {"dispersions": [draw(dispersion(p, s)) for p, s in chosen]}
    if draw(st.booleans()):
        doc["failures"] = draw(st.lists(failure(base), min_size=1, max_size=2))
    return base, doc


def _named(exc: Exception, doc: dict[str, Any]) -> bool:
    text = str(exc)
    return "failures" in text or any(d["path"] in text for d in doc["dispersions"])


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "f":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=studies(), seed=st.integers(0, 2**32))
def test_generated_studies_run_right_or_refuse_loudly(case: tuple[str, dict], seed: int) -> None:
    base, doc = case
    try:
        mc = MonteCarlo(BASES[base], Dispersions.from_dict(doc), seed=seed)
    except (DispersionError, ScenarioError) as exc:
        assert _named(exc, doc), (str(exc), doc)
        event(f"refused: {type(exc).__name__}")
        return
    two = mc.run(N, threads=2)
    status = [STATUS_NAMES[int(k)] for k in two["status"]]
    assert len(status) == N
    for name in set(status):
        event(f"rows {name}")
    for s, msg in zip(status, two["message"], strict=True):
        if s == "invalid_input":
            assert any(d["path"] in msg for d in doc["dispersions"]) or "failures" in msg, msg
    stats = two.statistics()
    assert stats["n_ok"] + stats["n_kept_out"] + stats["n_failed"] == N, stats
    one = mc.run(N, threads=1)
    for name in two.columns:
        assert _same(one[name], two[name]), name
    landed = [i for i, s in enumerate(status) if s == "impact"]
    if landed:
        i = landed[-1]
        again = mc.rerun(i).summary()["impact_speed_mps"]
        assert again == two["impact_speed_mps"][i]

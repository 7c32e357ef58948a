"""chutesim.optimize: an optimum on an active constraint (checked against a bisection on the same
output), failed flights, the robust (Monte Carlo statistic) form, errors and the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import chutesim
from chutesim.cli import app as cli
from chutesim.design._eval import INTEGRATOR_DEFAULTS, evaluate, parse_quantity
from chutesim.errors import DesignError
from chutesim.mc.dispersions import Dispersion, Dispersions, Normal

CT = "stages.descent.ct_scale"
FILL = "stages.descent.inflation.fill_constant"
V = "impact_speed_mps"


@pytest.fixture(scope="module")
def scenario() -> chutesim.Scenario:
    return chutesim.Scenario.default()


def _impact_speed(sc: chutesim.Scenario, ct: float) -> float:
    q = parse_quantity(V, "t", sc, False)
    return evaluate(sc, {CT: ct}, [q], integrator=INTEGRATOR_DEFAULTS).values[V]


def test_smallest_descent_canopy_for_22_mps_is_on_the_active_constraint(
    scenario: chutesim.Scenario,
) -> None:
    res = chutesim.optimize(
        scenario,
        vary={CT: (0.6, 1.4)},
        objective=("min", CT),
        constraints=[(V, "<=", 22.0)],
    )
    assert res.success, res.message
    (c,) = res.constraints
    assert c["active"], c
    assert c["margin"] >= 0.0  # on the feasible side (was -1.8e-14)
    assert res.summary[V] == pytest.approx(22.0, abs=2e-3)
    # The same output by bisection: impact speed falls as the canopy grows.
    assert _impact_speed(scenario, 0.7) > 22.0 > _impact_speed(scenario, 1.2)
    root = brentq(lambda ct: _impact_speed(scenario, ct) - 22.0, 0.7, 1.2, xtol=1e-9)
    assert res.x[CT] == pytest.approx(root, abs=2e-4)
    # The optimum is feasible and nothing smaller is.
    assert res.x[CT] >= root - 2e-4
    assert res.n_evaluations == len(res.history) > 10
    stages = {h["stage"] for h in res.history}
    assert {"explore", "cobyla"} <= stages
    assert "optimisation converged" in res.report()
    json.dumps(res.to_dict(), allow_nan=False)


def test_the_two_variable_example_lands_on_the_feasible_side(scenario: chutesim.Scenario) -> None:
    # Issue 21 section 4: the docs' 2-D example reported success with the active constraint's
    # margin at -1.1e-5 m. Success now means every margin >= -constraint_tol (default 0).
    from design_examples import OPTIMIZE_2D

    res = chutesim.optimize(scenario, **OPTIMIZE_2D)
    assert res.success, res.message
    assert res.constraint_tol == [0.0, 0.0]
    speed, down = res.constraints
    assert down["active"] and not speed["active"]
    for c in res.constraints:
        assert c["margin"] >= 0.0 and c["satisfied"] and c["tol"] == 0.0, c
    # ... and it is still the optimum: on the downrange limit to well within the noise.
    assert down["margin"] < 1e-6
    assert res.x[FILL] == 16.0
    assert res.objective["value"] == pytest.approx(42583.0, abs=1.0)
    text = res.report()
    assert "margin" in text and "(tolerance 0)" in text and "VIOLATED" not in text
    assert "tol 0" in repr(res)
    d = res.to_dict()
    assert d["constraint_tol"] == [0.0, 0.0]
    assert all(c["margin"] >= 0.0 for c in d["constraints"])


def test_success_needs_every_margin_above_minus_constraint_tol(
    scenario: chutesim.Scenario,
) -> None:
    # An equality as two inequalities: no point meets both as written (the margins are
    # -+5e-12 m/s at the root), so success needs a tolerance, which is printed.
    kw = dict(
        vary={CT: (0.6, 1.4)},
        objective=("min", CT),
        constraints=[(V, "<=", 22.0), (V, ">=", 22.0)],
    )
    strict = chutesim.optimize(scenario, **kw)
    assert not strict.success
    assert min(c["margin"] for c in strict.constraints) < 0.0
    assert not all(c["satisfied"] for c in strict.constraints)
    assert "violated beyond constraint_tol" in strict.message and "VIOLATED" in strict.report()
    loose = chutesim.optimize(scenario, constraint_tol=1e-6, **kw)
    assert loose.success, loose.message
    assert loose.x == strict.x  # the tolerance decides the verdict, not the answer
    assert all(c["satisfied"] and c["tol"] == 1e-6 for c in loose.constraints)
    assert "met only to constraint_tol" in loose.message
    assert "(tolerance 1e-06)" in loose.report() and "tol 1e-06" in repr(loose)
    assert loose.to_dict()["constraint_tol"] == [1e-6, 1e-6]
    # One tolerance per constraint.
    per = chutesim.optimize(scenario, constraint_tol=[1e-6, 0.0], **kw)
    assert per.constraint_tol == [1e-6, 0.0]


def test_an_infeasible_box_is_no_success_whatever_the_tolerance(
    scenario: chutesim.Scenario,
) -> None:
    # No canopy in [0.6, 0.8] lands at 22 m/s: the least violating point, ~1 m/s too fast.
    kw = dict(vary={CT: (0.6, 0.8)}, objective=("min", CT), constraints=[(V, "<=", 22.0)])
    for tol in (0.0, 2.0):
        res = chutesim.optimize(scenario, n_start=4, constraint_tol=tol, **kw)
        (c,) = res.constraints
        assert not res.success and -2.0 < c["margin"] < -0.5
        assert res.x[CT] == pytest.approx(0.8)
        assert "no point meets every constraint" in res.message


def test_failed_design_points_are_penalised_and_counted(scenario: chutesim.Scenario) -> None:
    # Negative canopy scales are rejected by the scenario: those points fail.
    res = chutesim.optimize(
        scenario,
        vary={CT: (-1.0, 1.4)},
        objective=("min", CT),
        constraints=[(V, "<=", 22.0)],
        n_start=8,
    )
    assert res.n_failed > 0
    assert any(h["status"] == "invalid_input" for h in res.history)
    assert res.success
    assert res.constraints[0]["active"]
    assert res.summary[V] == pytest.approx(22.0, abs=2e-3)


def test_maximise_and_an_unconstrained_bound_optimum(scenario: chutesim.Scenario) -> None:
    # The longest range over the lifting canopy's size sits inside or on a bound; max works.
    res = chutesim.optimize(
        scenario,
        vary={"stages.lifting.ct_scale": (0.8, 1.2)},
        objective=("max", "impact_downrange_m"),
        n_start=8,
    )
    assert res.success, res.message
    grid = np.linspace(0.8, 1.2, 9)
    q = parse_quantity("impact_downrange_m", "t", scenario, False)
    best = max(
        evaluate(
            scenario, {"stages.lifting.ct_scale": g}, [q], integrator=INTEGRATOR_DEFAULTS
        ).values["impact_downrange_m"]
        for g in grid
    )
    assert res.objective["value"] >= best - 1e-6


def test_robust_constraint_on_a_percentile_with_common_random_numbers(
    scenario: chutesim.Scenario,
) -> None:
    disp = Dispersions(
        [
            Dispersion(CT, Normal(std=0.05), apply="scale"),
            Dispersion("release.mach", Normal(std=0.01)),
        ]
    )
    kw = dict(dispersions=disp, n=48, seed=3, threads=2)
    res = chutesim.optimize(
        scenario,
        vary={CT: (0.7, 1.4)},
        objective=("min", CT),
        constraints=[("p90:impact_speed_mps", "<=", 22.0)],
        n_start=4,
        **kw,
    )
    assert res.success, res.message
    assert res.constraints[0]["active"]
    assert res.robust is not None and res.robust["n"] == 48
    q = parse_quantity("p90:impact_speed_mps", "t", scenario, True)

    def p90(ct: float) -> float:
        return evaluate(scenario, {CT: ct}, [q], integrator=INTEGRATOR_DEFAULTS, **kw).values[
            q.name
        ]

    # Common random numbers: the same samples at every point, so re-evaluating is exact.
    assert p90(res.x[CT]) == res.constraints[0]["value"]
    root = brentq(lambda ct: p90(ct) - 22.0, 0.8, 1.3, xtol=1e-8)
    assert res.x[CT] == pytest.approx(root, abs=5e-4)
    # The design to a probability needs a larger canopy than the nominal design.
    nominal = brentq(lambda ct: _impact_speed(scenario, ct) - 22.0, 0.7, 1.2, xtol=1e-8)
    assert res.x[CT] > nominal


def test_a_dispersion_study_no_statistic_uses_warns_robust_unused(
    scenario: chutesim.Scenario,
) -> None:
    from chutesim.errors import DesignWarning

    kw = dict(
        vary={CT: (0.6, 1.4)},
        objective=("min", CT),
        constraints=[(V, "<=", 22.0)],
        dispersions=Dispersions.default(),
        n=20,
        n_start=4,
    )
    with pytest.warns(DesignWarning, match="^robust_unused: ") as caught:
        res = chutesim.optimize(scenario, **kw)
    assert len(caught) == 1
    assert res.robust is None
    assert [w.split(":")[0] for w in res.warnings] == ["robust_unused"]
    assert "warning: robust_unused:" in res.report()
    assert res.to_dict()["warnings"] == res.warnings
    # A statistic uses the study: no warning (pytest turns any warning into an error).
    kw["constraints"] = [("p90:impact_speed_mps", "<=", 22.0)]
    used = chutesim.optimize(scenario, **{**kw, "n": 8, "maxiter": 8, "polish": False})
    assert used.warnings == [] and used.robust is not None


def test_cli_optimize_prints_robust_unused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC + '\n[robust]\ndispersions = "default"\nn = 10\n')
    assert cli.main(["optimize", str(spec), "--json"]) == 0
    cap = capsys.readouterr()
    err = [line for line in cap.err.splitlines() if line]
    assert len(err) == 1 and err[0].startswith("chutesim optimize: warning: robust_unused: ")
    out = json.loads(cap.out.strip().splitlines()[-1])
    assert [w.split(":")[0] for w in out["warnings"]] == ["robust_unused"]
    assert cli.main(["optimize", str(spec)]) == 0
    cap = capsys.readouterr()
    assert "warning: robust_unused:" in cap.out and "robust_unused" in cap.err


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"objective": ("least", CT)}, "objective"),
        ({"objective": "min"}, "objective"),
        ({"constraints": [("nope_mps", "<=", 1.0)]}, "constraints[0]"),
        ({"constraints": [(V, "<", 1.0)]}, "constraints[0]"),
        ({"constraints": [(V, "<=", float("nan"))]}, "constraints[0]"),
        ({"constraints": [("p99:impact_speed_mps", "<=", 25.0)]}, "constraints[0]"),
        ({"constraints": [("p101:impact_speed_mps", "<=", 25.0)]}, "constraints[0]"),
        ({"constraints": [("q99:impact_speed_mps", "<=", 25.0)]}, "constraints[0]"),
        ({"vary": {CT: (1.2, 0.8)}}, f"vary.{CT}"),
        ({"vary": {"stages.descent.nope": (0.8, 1.2)}}, "vary.stages.descent.nope"),
        ({"vary": {"name": (0.8, 1.2)}}, "vary.name"),
        ({"vary": {}}, "vary"),
        ({"n": 10}, "dispersions"),
        ({"dispersions": Dispersions.none(), "n": 1}, "n"),
        ({"maxiter": 0}, "maxiter"),
        ({"integrator": {"rtoll": 1e-6}}, "integrator"),
        ({"constraint_tol": -1.0}, "constraint_tol"),
        ({"constraint_tol": [0.1, 0.2]}, "constraint_tol"),
        ({"constraint_tol": float("inf")}, "constraint_tol"),
        ({"constraint_tol": "0"}, "constraint_tol"),
    ],
)
def test_bad_input_names_the_field(scenario: chutesim.Scenario, kwargs: dict, field: str) -> None:
    args: dict = {
        "vary": {CT: (0.8, 1.2)},
        "objective": ("min", CT),
        "constraints": [(V, "<=", 22.0)],
    }
    args.update(kwargs)
    with pytest.raises(DesignError) as info:
        chutesim.optimize(scenario, **args)
    assert info.value.field == field


def test_absolute_dispersion_of_a_varied_path_is_refused(scenario: chutesim.Scenario) -> None:
    from chutesim.mc.dispersions import Uniform

    disp = Dispersions([Dispersion(CT, Uniform(0.9, 1.1), apply="absolute")])
    with pytest.raises(DesignError) as info:
        chutesim.optimize(
            scenario,
            vary={CT: (0.8, 1.2)},
            objective=("min", CT),
            constraints=[("p99:impact_speed_mps", "<=", 25.0)],
            dispersions=disp,
            n=10,
        )
    assert info.value.field == f"vary.{CT}"


SPEC = f"""
seed = 1
n_start = 8
[vary]
"{CT}" = [0.6, 1.4]
[objective]
min = "{CT}"
[[constraints]]
name = "{V}"
op = "<="
value = 22.0
"""


def test_cli_optimize_spec(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    assert cli.main(["optimize", str(spec), "--json", "--plots", str(tmp_path / "p")]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["success"] is True
    assert out["constraints"][0]["active"] is True
    assert out["constraint_tol"] == [0.0] and out["constraints"][0]["margin"] >= 0.0
    assert 0.8 < out["x"][CT] < 1.0
    assert (tmp_path / "p" / "optimize_history.png").is_file()
    assert cli.main(["optimize", str(spec)]) == 0
    assert "constraint: impact_speed_mps" in capsys.readouterr().out
    # A tolerance in the spec reaches the result and its report.
    spec.write_text("constraint_tol = 0.5\n" + SPEC)
    assert cli.main(["optimize", str(spec)]) == 0
    assert "(tolerance 0.5)" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("bogus = 1\n" + SPEC, "bogus"),
        (SPEC + "\nbogus = 1\n", "constraints[0].bogus"),
        (SPEC.replace('min = "', 'minimum = "'), "objective.minimum"),
        (SPEC.replace("[0.6, 1.4]", "[0.6]"), f"vary.{CT}"),
        (SPEC.replace('op = "<="', 'op = "=<"'), "constraints[0]"),
        (SPEC.replace("value = 22.0", ""), "constraints[0].value"),
        (SPEC + '\n[robust]\ndispersions = "default"\n', "robust.n"),
        (SPEC + '\n[robust]\ndispersions = "nope.toml"\nn = 10\n', "robust.dispersions"),
        (SPEC + "\n[robust]\nn = 10\n", "robust.dispersions"),
        (SPEC.replace("n_start = 8", "n_start = -1"), "n_start"),
        ("constraint_tol = -0.1\n" + SPEC, "constraint_tol"),
        ('scenario = "missing.toml"\n' + SPEC, "scenario"),
    ],
)
def test_cli_optimize_bad_spec_exits_2_naming_the_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, field: str
) -> None:
    from chutesim.design.spec import load_spec

    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    with pytest.raises(DesignError) as info:
        kw = load_spec(spec)
        chutesim.optimize(**kw)
    assert info.value.field == field
    assert cli.main(["optimize", str(spec)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("chutesim: error:") and field in err[0]

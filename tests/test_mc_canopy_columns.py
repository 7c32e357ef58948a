"""A cluster stage's canopies as Monte Carlo and sweep columns (``<stage>.canopy<i>.<field>``,
docs/systems.md "Clusters"): each column holds what a re-flown sample's summary says of that
canopy, the layout is the core's one declaration (design studies name the same outputs), a
stage of one canopy has none, and a canopy count cannot vary inside a study."""

from __future__ import annotations

import json

import numpy as np
import pytest
from validation import cluster as c

from chutesim import Scenario, simulate
from chutesim.design import sweep
from chutesim.design._eval import flat_summary, output_names, parse_quantity
from chutesim.errors import DispersionError, ScenarioError
from chutesim.mc import MonteCarlo
from chutesim.mc.dispersions import Dispersions
from chutesim.presentation import CANOPY_UNITS, output_display

CANOPY_COLUMNS = [
    f"descent.canopy{i}.{f}"
    for i in range(3)
    for f in ("peak_riser_force_n", "peak_riser_force_time_s")
]


@pytest.fixture(scope="module")
def study() -> MonteCarlo:
    disp = Dispersions(
        failures=[{"mode": "skip_reef", "stage": "descent", "canopy": 1, "probability": 0.5}]
    )
    return MonteCarlo(scenario=c.descent_cluster(), dispersions=disp, seed=11)


@pytest.fixture(scope="module")
def result(study: MonteCarlo):
    return study.run(12, threads=2)


def test_a_cluster_has_one_column_per_canopy_and_field(result) -> None:
    names = result.output_names
    assert [n for n in names if ".canopy" in n] == CANOPY_COLUMNS
    assert set(CANOPY_UNITS) == {"peak_riser_force_n", "peak_riser_force_time_s"}
    # They follow their stage's own fields.
    assert names.index("descent.canopy0.peak_riser_force_n") > names.index(
        "descent.snatch_margin_of_safety"
    )


def test_each_column_is_what_the_rerun_sample_says_of_its_canopy(study, result) -> None:
    skipped = np.asarray(result["failure.skip_reef.descent.canopy1"]) == 1.0
    assert 0 < skipped.sum() < 12
    for i in (int(np.argmax(skipped)), int(np.argmin(skipped))):
        canopies = study.rerun(i).summary()["stages"][1]["canopies"]
        for k, canopy in enumerate(canopies):
            for f in CANOPY_UNITS:
                assert result[f"descent.canopy{k}.{f}"][i] == canopy[f]
    # The canopy that skipped its reef carries the largest share, and only then.
    f = np.stack([result[f"descent.canopy{k}.peak_riser_force_n"] for k in range(3)])
    assert (np.argmax(f[:, skipped], axis=0) == 1).all()
    assert (f[1, skipped] > 1.5 * f[0, skipped]).all()
    assert (f[1, ~skipped] < 1.01 * f[0, ~skipped]).all()


def test_canopy_columns_have_statistics_and_labels(result) -> None:
    stats = result.statistics()
    assert stats["descent.canopy1.peak_riser_force_n"]["n"] == 12
    d = output_display("descent.canopy1.peak_riser_force_n")
    assert d.label == "descent stage, canopy 1: peak riser force"
    assert d.unit == "kN"
    # A stage field keeps its words; an unknown owner is not mistaken for a canopy.
    assert output_display("descent.peak_riser_force_n").label.startswith("descent stage: ")
    assert output_display("descent.canopy1.apex_alt_m").label.startswith("descent.canopy1 stage")


def test_a_single_canopy_or_a_cluster_of_one_has_no_canopy_columns() -> None:
    default = MonteCarlo(Scenario.default(), Dispersions.default(), seed=1)
    assert not [n for n in default.output_names if ".canopy" in n]
    assert not [n for n in output_names(c.equal_cluster(n=1)) if ".canopy" in n]


@pytest.mark.parametrize(
    "scenario",
    [Scenario.default(), c.descent_cluster(), c.equal_cluster(n=2), c.equal_cluster(n=4)],
)
def test_design_studies_name_the_batch_columns(scenario: Scenario) -> None:
    names = output_names(scenario)
    assert list(flat_summary(simulate(scenario).summary())) == names
    n = sweep(scenario, {"release.mach": [0.95]}).output_names
    assert n == names


def test_a_sweep_fills_the_canopy_columns() -> None:
    res = sweep(c.descent_cluster(), {"stages[1].ct_scale": [0.9, 1.1]})
    f = [res[f"descent.canopy{k}.peak_riser_force_n"] for k in range(3)]
    assert all(np.isfinite(x).all() for x in f)
    # More drag, more force on each canopy.
    assert all(x[1] > x[0] for x in f)


def test_a_design_quantity_can_name_a_canopy() -> None:
    q = parse_quantity(
        "descent.canopy2.peak_riser_force_n", "objective", c.descent_cluster(), False
    )
    assert q.kind == "output" and q.output == "descent.canopy2.peak_riser_force_n"
    p99 = parse_quantity(
        "p99:descent.canopy1.peak_riser_force_n", "constraints[0]", c.descent_cluster(), True
    )
    assert (p99.kind, p99.stat, p99.output) == ("stat", "p99", "descent.canopy1.peak_riser_force_n")


def test_a_study_refuses_to_vary_the_canopy_count() -> None:
    assert json.loads(c.descent_cluster().to_json())["stages"][1]["count"] == 3
    with pytest.raises(ScenarioError, match=r"stages\[1\]\.count.*output columns"):
        sweep(c.descent_cluster(), {"stages[1].count": [2, 3]})
    disp = Dispersions.from_dict(
        {"dispersions": [{"path": "stages[1].count", "dist": "uniform", "low": 2, "high": 4}]}
    )
    with pytest.raises(DispersionError, match=r"stages\[1\]\.count.*output columns"):
        MonteCarlo(c.descent_cluster(), disp, seed=1)


def test_an_independent_cluster_fills_each_column_from_its_own_riser() -> None:
    from validation import independent as ind

    disp = Dispersions(
        failures=[{"mode": "skip_reef", "stage": "descent", "canopy": 2, "probability": 0.5}]
    )
    sc = ind.independent(ind.worked_example())
    assert json.loads(sc.to_json())["stages"][1]["cluster_model"] == "independent"
    mc = MonteCarlo(scenario=sc, dispersions=disp, seed=4)
    res = mc.run(6, threads=2)
    assert [n for n in res.output_names if ".canopy" in n] == CANOPY_COLUMNS
    skipped = np.asarray(res["failure.skip_reef.descent.canopy2"]) == 1.0
    assert 0 < skipped.sum() < 6
    i = int(np.argmax(skipped))
    canopies = mc.rerun(i).summary()["stages"][1]["canopies"]
    for k, canopy in enumerate(canopies):
        assert res[f"descent.canopy{k}.peak_riser_force_n"][i] == canopy["peak_riser_force_n"]
    f = [res[f"descent.canopy{k}.peak_riser_force_n"][i] for k in range(3)]
    assert f[2] > 1.5 * max(f[0], f[1])


def test_the_run_text_has_a_table_of_a_clusters_canopies() -> None:
    traj = simulate(c.descent_cluster(skip_reef=1))
    text = traj.summary_text()
    canopies = traj.summary()["stages"][1]["canopies"]
    table = text.split("\nCanopies\n", 1)[1].splitlines()
    assert "peak riser force [kN]" in table[0]
    for i, canopy in enumerate(canopies):
        row = table[1 + i].split()
        assert row[:3] == ["descent", "canopy", str(i)]
        assert float(row[3]) == pytest.approx(canopy["peak_riser_force_n"] / 1e3, abs=5e-4)
    assert "Canopies" not in simulate(Scenario.default()).summary_text()

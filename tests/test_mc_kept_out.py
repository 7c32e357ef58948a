"""A Monte Carlo sample whose warning puts its result in doubt (a table looked up beyond its
grid, ...: ``WARNINGS_KEPT_OUT``, declared by the core) is counted and kept out of the study's
statistics; a warning that is a finding about the system (``negative_margin``) is not. The
release Mach is dispersed across the forebody table's last column (Mach 1.2), so some samples
clamp it and some do not."""

from __future__ import annotations

import json

import numpy as np
import pytest

from chutesim import cli
from chutesim.mc import MonteCarlo
from chutesim.mc.dispersions import Dispersion, Dispersions, Uniform
from chutesim.mc.worker import WARNING_CODES, WARNINGS_KEPT_OUT

CLAMP = 1 << WARNING_CODES.index("table_clamped")
MARGIN = 1 << WARNING_CODES.index("negative_margin")


@pytest.fixture(scope="module")
def result(default_scenario_module):
    base = default_scenario_module.with_value("stages.descent.rated_strength_n", 50_000.0)
    disp = Dispersions([Dispersion("release.mach", Uniform(1.0, 1.3), "absolute")])
    return MonteCarlo(base, disp, seed=5).run(60, threads=2)


@pytest.fixture(scope="module")
def default_scenario_module():
    from chutesim import Scenario

    return Scenario.default()


def test_the_core_classes_every_warning_code() -> None:
    assert set(WARNINGS_KEPT_OUT) <= set(WARNING_CODES)
    assert {"table_clamped", "sounding_short", "ref_area_mismatch"} <= set(WARNINGS_KEPT_OUT)
    assert not {"negative_margin", "riser_break", "wind_overridden"} & set(WARNINGS_KEPT_OUT)


def test_doubtful_samples_are_counted_and_kept_out_of_the_statistics(result) -> None:
    flags = np.asarray(result.column("warning_flags"))
    landed = np.asarray(result.reached_ground)
    clamped = landed & ((flags & CLAMP) != 0)
    assert 5 < clamped.sum() < landed.sum() - 5  # both kinds are there
    np.testing.assert_array_equal(result.kept_out, clamped)
    np.testing.assert_array_equal(result.ok, landed & ~clamped)
    st = result.statistics()
    assert st["n_kept_out"] == int(clamped.sum())
    assert st["kept_out_by_warning"] == {"table_clamped": int(clamped.sum())}
    assert st["n_ok"] + st["n_failed"] + st["n_kept_out"] == st["n"]
    v = np.asarray(result.column("impact_speed_mps"))
    assert st["impact_speed_mps"]["n"] == st["n_ok"]
    assert st["impact_speed_mps"]["mean"] == pytest.approx(v[landed & ~clamped].mean())
    assert st["impact_speed_mps"]["mean"] != pytest.approx(v[landed].mean(), rel=1e-9)
    # The warning that is a finding stays in: the 50 kN descent riser is short everywhere.
    assert np.all((flags[landed] & MARGIN) != 0)
    assert st["warnings"]["negative_margin"] == int(landed.sum())
    assert "kept out of the statistics: " in result.summary_table()


def test_success_probability_judges_only_the_samples_in_the_statistics(result) -> None:
    p = result.success_probability(["impact_speed_mps<=100"])
    assert p["n_kept_out"] == int(np.count_nonzero(result.kept_out))
    assert p["n"] == result.n - p["n_kept_out"]
    assert p["k"] == int(np.count_nonzero(result.ok))
    assert sum(m["n"] for m in p["by_failure_mode"].values()) == p["n"]


def test_the_cli_json_carries_the_counts(tmp_path, capsys) -> None:
    disp = tmp_path / "d.toml"
    disp.write_text(
        '[[dispersions]]\npath = "release.mach"\ndist = "uniform"\nlow = 1.0\nhigh = 1.3\n'
        'apply = "absolute"\n'
    )
    assert cli.main(["mc", "-n", "30", "--seed", "5", "--dispersions", str(disp), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["n_kept_out"] > 0
    assert out["kept_out_by_warning"] == {"table_clamped": out["n_kept_out"]}
    assert out["n_ok"] + out["n_failed"] + out["n_kept_out"] == 30


def test_a_probability_counts_the_doubtful_flights_it_rests_on(tmp_path) -> None:
    import chutesim

    disp = tmp_path / "d.toml"
    disp.write_text(
        '[[dispersions]]\npath = "release.mach"\ndist = "normal"\nstd = 0.15\n'
        'apply = "absolute"\nmean = 1.1\n'
    )
    res = chutesim.probability(
        None, disp, "impact_speed_mps>30", method="mc", seed=1, max_flights=200, threads=2
    )
    # Mach 1.1 ± 0.15 crosses the forebody table's last column (1.2) in about a quarter.
    n = res.doubtful_by_warning["table_clamped"]
    assert 20 < n < 100 and res.n_flights == 200
    assert res.to_dict()["doubtful_by_warning"] == {"table_clamped": n}

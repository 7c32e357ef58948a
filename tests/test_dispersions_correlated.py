"""Correlated normal dispersions: the dispersion TOML's [[correlations]] blocks, sampled in the
core. The sample correlation matches the declared one within its statistical error; samples
are reproducible; bad blocks are typed errors naming the field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import chutesim
from chutesim.errors import DispersionError
from chutesim.mc import MonteCarlo
from chutesim.mc.dispersions import Dispersion, Dispersions, LogNormal, Normal

TOML = """
[[dispersions]]
path = "release.mach"
dist = "normal"
std = 0.01

[[dispersions]]
path = "release.flight_path_deg"
dist = "normal"
std = 0.5

[[dispersions]]
path = "stages.descent.ct_scale"
dist = "log_normal"
sigma = 0.05
apply = "scale"

[[correlations]]
inputs = ["release.mach", "release.flight_path_deg", "stages.descent.ct_scale"]
correlation = [[1.0, -0.6, 0.3], [-0.6, 1.0, 0.0], [0.3, 0.0, 1.0]]
"""
RHO = np.array([[1.0, -0.6, 0.3], [-0.6, 1.0, 0.0], [0.3, 0.0, 1.0]])


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> MonteCarlo:
    p = tmp_path_factory.mktemp("corr") / "dispersions.toml"
    p.write_text(TOML)
    return MonteCarlo(chutesim.Scenario.default(), Dispersions.from_toml(p), seed=9)


def test_sample_correlation_matches_the_declared_one(study: MonteCarlo) -> None:
    n = 3000
    res = study.run(n, threads=2)
    cols = [
        res["release.mach"],
        res["release.flight_path_deg"],
        np.log(res["stages.descent.ct_scale"]),
    ]
    r = np.corrcoef(cols)
    # Fisher's z: atanh(r) ~ N(atanh(rho), 1/(n-3)); 4.5 standard errors.
    se = 1.0 / np.sqrt(n - 3)
    for i in range(3):
        for j in range(i):
            assert abs(np.arctanh(r[i, j]) - np.arctanh(RHO[i, j])) < 4.5 * se, (i, j, r)
    assert np.std(cols[0], ddof=1) == pytest.approx(0.01, rel=0.06)
    assert np.std(cols[1], ddof=1) == pytest.approx(0.5, rel=0.06)
    # The correlated inputs reach the flight: impact speed falls with the descent canopy.
    assert np.corrcoef(cols[2], res["impact_speed_mps"])[0, 1] < -0.5
    # Reproducible, for any thread count and chunking.
    again = study.run(n, threads=1, chunk_size=700)
    for name in ("release.mach", "stages.descent.ct_scale", "impact_speed_mps"):
        assert np.array_equal(res[name], again[name])
    assert study.sample_inputs(17)["release.mach"] == res["release.mach"][17]


def test_toml_round_trip_and_core_document(tmp_path: Path, study: MonteCarlo) -> None:
    d = study.dispersions
    assert len(d.correlations) == 1
    out = d.to_toml(tmp_path / "again.toml")
    back = Dispersions.from_toml(out)
    assert back == d
    assert json.loads(back.to_json())["correlations"][0]["inputs"][0] == "release.mach"
    # A set without correlations keeps its document (and so its study hash) unchanged.
    assert "correlations" not in json.loads(Dispersions.default().to_json())
    # Operations keep the blocks.
    assert d.with_setup({}).correlations == d.correlations
    assert (d + Dispersions()).correlations == d.correlations


def _set(block: dict) -> Dispersions:
    return Dispersions(
        [
            Dispersion("release.mach", Normal(std=0.01)),
            Dispersion("release.flight_path_deg", Normal(std=0.5)),
            Dispersion("stages.descent.ct_scale", LogNormal(sigma=0.05), apply="scale"),
        ],
        correlations=[block],
    )


@pytest.mark.parametrize(
    ("block", "field"),
    [
        (
            {
                "inputs": ["release.mach", "release.flight_path_deg"],
                "correlation": [[1, 1], [1, 1]],
            },
            "correlations[0].correlation",
        ),
        (
            {
                "inputs": ["release.mach", "release.flight_path_deg"],
                "correlation": [[1, 0.5], [0.2, 1]],
            },
            "correlations[0].correlation[1][0]",
        ),
        (
            {
                "inputs": ["release.mach", "release.flight_path_deg"],
                "covariance": [[1e-4, 0.0], [0.0, 0.3]],
            },
            "correlations[0].covariance[1][1]",
        ),
        (
            {"inputs": ["release.mach", "release.alt_m"], "correlation": [[1, 0], [0, 1]]},
            "correlations[0].inputs",
        ),
        ({"inputs": ["release.mach"], "correlation": [[1]]}, "correlations[0].inputs"),
        ({"inputs": ["release.mach", "release.flight_path_deg"]}, "correlations[0]"),
        (
            {"inputs": ["release.mach", "release.flight_path_deg"], "rho": 0.3},
            "correlations[0].rho",
        ),
    ],
)
def test_bad_blocks_name_the_field(default_scenario, block: dict, field: str) -> None:
    with pytest.raises(DispersionError) as info:
        MonteCarlo(default_scenario, _set(block))
    assert info.value.field == field


def test_a_block_that_is_not_a_table_is_refused() -> None:
    with pytest.raises(DispersionError) as info:
        Dispersions([], correlations=[3])  # type: ignore[list-item]
    assert info.value.field == "correlations[0]"
    with pytest.raises(DispersionError) as info:
        Dispersions.from_dict({"dispersions": [], "correlations": {"inputs": []}})
    assert info.value.field == "correlations"


def test_cli_mc_reads_correlations(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from chutesim.cli import app as cli

    p = tmp_path / "d.toml"
    p.write_text(TOML.replace("-0.6, 1.0, 0.0]", "-0.6, 1.0, 0.99]"))  # not symmetric
    assert cli.main(["mc", "-n", "4", "--dispersions", str(p), "--json"]) == 2
    assert "correlations[0].correlation" in capsys.readouterr().err


def test_results_keep_the_blocks_and_rerun_a_sample(study: MonteCarlo, tmp_path: Path) -> None:
    from chutesim.mc import load_results

    res = study.run(6, threads=1, out=tmp_path / "run")
    back = load_results(tmp_path / "run")
    assert back.study().dispersions.correlations == study.dispersions.correlations
    traj = back.rerun(4)
    assert traj.summary()["impact_speed_mps"] == res["impact_speed_mps"][4]

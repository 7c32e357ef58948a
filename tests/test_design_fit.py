"""chutesim.fit: recovery of known parameters within their intervals from a synthetic flight test,
the near-singular (cannot be told apart) warning, a time shift, scalar targets, errors, CLI."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from design_examples import DESCENT, LIFTING, NOISE_M, TRUTH, synthetic_flight_test

import chutesim
from chutesim.cli import app as cli
from chutesim.errors import DesignError, IdentifiabilityWarning
from chutesim.flight.compare import load_measured


@pytest.fixture(scope="module")
def flight_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return synthetic_flight_test(tmp_path_factory.mktemp("fit") / "flight.csv")


def test_recovers_the_known_parameters_within_their_intervals(
    default_scenario, flight_csv: Path
) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentifiabilityWarning)
        res = chutesim.fit(default_scenario, flight_csv, params=[DESCENT, LIFTING])
    assert res.success, res.message
    for path, true in TRUTH.items():
        p = res.params[path]
        lo, hi = p["ci95"]
        assert lo < true < hi, (path, p)
        assert 0.0 < p["std"] < 0.01, p  # 0.5 m noise on ~150 points: tight
        assert p["initial"] == 1.0
    # The residuals are the noise.
    assert set(res.residual_rms) == {"alt_m", "downrange_m"}
    for ch, rms in res.residual_rms.items():
        assert rms == pytest.approx(NOISE_M, rel=0.15), ch
    c = res.correlation
    assert c.shape == (2, 2) and np.allclose(c, c.T) and np.allclose(np.diag(c), 1.0)
    assert abs(c[0, 1]) < 0.99
    assert "95 % CI" in res.report()
    json.dumps(res.to_dict(), allow_nan=False)


def test_the_intervals_cover_the_truth_at_their_rate(default_scenario, tmp_path: Path) -> None:
    """Over 16 noise seeds, the 95 % intervals of both parameters miss the truth about 5 % of
    the time (32 intervals: at most 5 misses, a false alarm under 1 %), and the normalised
    errors have unit variance (the covariance is neither optimistic nor pessimistic)."""
    z = []
    for seed in range(100, 116):
        csv = synthetic_flight_test(tmp_path / f"f{seed}.csv", seed=seed)
        res = chutesim.fit(default_scenario, csv, params=[DESCENT, LIFTING])
        for path, true in TRUTH.items():
            p = res.params[path]
            z.append((p["value"] - true) / p["std"])
    z = np.asarray(z)
    assert np.sum(np.abs(z) > 1.96) <= 5, z
    # mean(z^2) ~ chi2(32)/32: 0.45 .. 1.75 holds with probability > 99.5 %.
    assert 0.45 < np.mean(z * z) < 1.75, z


def test_the_measured_data_object_and_units_are_used(default_scenario, tmp_path: Path) -> None:
    csv = synthetic_flight_test(tmp_path / "ft.csv", seed=6, feet=True)
    measured = load_measured(csv)
    assert measured.columns["alt"].unit == "ft"
    res = chutesim.fit(
        default_scenario.with_values({LIFTING: 1.10}),
        measured,
        params=[DESCENT],
        channels=["alt_m"],
    )
    assert list(res.residual_rms) == ["alt_m"]
    lo, hi = res.params[DESCENT]["ci95"]
    assert lo < 0.85 < hi
    # Feet converted to metres: the residuals are the 0.5 m noise.
    assert res.residual_rms["alt_m"] == pytest.approx(NOISE_M, rel=0.15)
    fig = res.plot(tmp_path / "residuals.png")
    assert (tmp_path / "residuals.png").stat().st_size > 1000
    assert len(fig.axes) == 1


def test_warns_when_two_parameters_cannot_be_told_apart(default_scenario, flight_csv: Path) -> None:
    # Drag is CT * S: the descent canopy's ct_scale and reference area act only as a product.
    with pytest.warns(IdentifiabilityWarning, match="cannot be told apart") as rec:
        res = chutesim.fit(
            default_scenario,
            flight_csv,
            params=[DESCENT, "stages.descent.ref_area_m2"],
            channels=["alt_m"],
        )
    msg = str(rec[0].message)
    assert DESCENT in msg and "stages.descent.ref_area_m2" in msg
    assert abs(res.correlation[0, 1]) > 0.99
    assert res.warnings


def test_fits_a_time_shift(default_scenario, tmp_path: Path) -> None:
    csv = synthetic_flight_test(tmp_path / "shift.csv", seed=7, shift_s=0.25)
    res = chutesim.fit(
        default_scenario.with_values({LIFTING: 1.10}),
        csv,
        params=[DESCENT],
        time_shift=True,
    )
    p = res.params["time_shift_s"]
    lo, hi = p["ci95"]
    assert lo < 0.25 < hi, p
    lo, hi = res.params[DESCENT]["ci95"]
    assert lo < 0.85 < hi


def test_scalar_targets_apex_and_range(default_scenario) -> None:
    truth = chutesim.simulate(default_scenario.with_values({DESCENT: 0.85})).summary()
    measured = {
        "apex_alt_m": (truth["apex_alt_m"], 0.5),
        "impact_downrange_m": (truth["impact_downrange_m"], 1.0),
    }
    res = chutesim.fit(default_scenario, measured, params=[DESCENT])
    assert res.params[DESCENT]["value"] == pytest.approx(0.85, abs=1e-3)
    assert res.dof == 1


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"params": ["stages.descent.nope"]}, "params[0]"),
        ({"params": ["name"]}, "params[0]"),
        ({"params": [DESCENT, DESCENT]}, "params[1]"),
        ({"params": []}, "params"),
        ({"channels": ["speed_mps"]}, "channels[0]"),
        ({"sigma": {"speed_mps": 1.0}}, "sigma.speed_mps"),
        ({"sigma": {"alt_m": -1.0}}, "sigma.alt_m"),
        ({"bounds": {DESCENT: (1.2, 1.5)}}, f"bounds.{DESCENT}"),
        ({"measured": {"apex_alt_m": (100.0, 0.0)}}, "measured.apex_alt_m"),
        ({"measured": {"nope": (100.0, 1.0)}}, "measured.nope"),
        ({"measured": 3}, "measured"),
    ],
)
def test_bad_input_names_the_field(
    default_scenario, flight_csv: Path, kwargs: dict, field: str
) -> None:
    args: dict = {"measured": flight_csv, "params": [DESCENT]}
    args.update(kwargs)
    with pytest.raises(DesignError) as info:
        chutesim.fit(default_scenario, **args)
    assert info.value.field == field


def test_cli_fit(flight_csv: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = chutesim.Scenario.write_default(tmp_path / "sc")
    argv = ["fit", str(scenario), str(flight_csv), "--param", DESCENT, "--param", LIFTING]
    assert cli.main([*argv, "--json", "--plots", str(tmp_path / "plots")]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for path, true in TRUTH.items():
        lo, hi = out["params"][path]["ci95"]
        assert lo < true < hi
    assert (tmp_path / "plots" / "fit_residuals.png").is_file()
    assert cli.main(argv) == 0
    assert "residual RMS alt_m" in capsys.readouterr().out
    # The near-singular warning goes to stderr as one line.
    assert cli.main([*argv[:3], "--param", DESCENT, "--param", "stages.descent.ref_area_m2"]) == 0
    err = capsys.readouterr().err
    assert "chutesim fit: warning:" in err and "cannot be told apart" in err
    assert cli.main([*argv[:3], "--param", "stages.nope.ct_scale"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "params[0]" in err[0]

"""Directions among a study's inputs (chutesim.mc.circular): declared by the scenario model,
ranked through their north and east components, invariant under where the circle is cut; and
Sobol' indices of a direction, which need no ranking."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

from chutesim.design.sobol import sobol_function
from chutesim.mc import MonteCarlo
from chutesim.mc import statistics as st
from chutesim.mc.circular import DirectionInput, direction_inputs, with_components
from chutesim.mc.dispersions import Dispersion, Dispersions, Normal, Uniform

SPEED = "environment.wind_perturbation.speed_mps"
TOWARD = "environment.wind_perturbation.toward_deg"
WIND = [DirectionInput(TOWARD, SPEED)]


def _wind(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The default set's wind: a half-normal speed (sigma 3 m/s) toward any direction, and
    an unrelated input."""
    rng = np.random.default_rng(seed)
    return (
        np.abs(rng.normal(0.0, 3.0, n)),
        rng.uniform(0.0, 360.0, n),
        rng.normal(0.0, 1.0, n),
    )


def _ranked(inputs: dict, out: np.ndarray) -> dict[str, float]:
    rho = st.rank_correlation(inputs, {"y": out})
    return {k: v["y"] for k, v in rho.items()}


def test_an_output_of_the_east_wind_is_ranked_by_the_east_component() -> None:
    speed, toward, other = _wind(4000, 1)
    east = speed * np.sin(np.radians(toward))
    y = east + 0.01 * other
    raw = {SPEED: speed, TOWARD: toward, "other": other}
    old = _ranked(raw, y)
    # The angle itself: a spurious -0.75 from where 0/360 is cut; the speed shows ~0.
    assert old[TOWARD] == pytest.approx(-0.75, abs=0.05)
    assert abs(old[SPEED]) < 0.05
    new = _ranked(with_components(raw, WIND), y)
    assert set(new) == {SPEED, f"{TOWARD}:north", f"{TOWARD}:east", "other"}
    assert new[f"{TOWARD}:east"] > 0.99
    assert abs(new[f"{TOWARD}:north"]) < 0.05
    assert max(new, key=lambda k: abs(new[k])) == f"{TOWARD}:east"


def test_an_output_of_the_speed_alone_is_ranked_by_the_speed() -> None:
    speed, toward, other = _wind(4000, 2)
    y = speed**2  # e.g. a drift magnitude: no direction in it
    new = _ranked(with_components({SPEED: speed, TOWARD: toward, "other": other}, WIND), y)
    assert new[SPEED] == pytest.approx(1.0)
    assert abs(new[f"{TOWARD}:north"]) < 0.05 and abs(new[f"{TOWARD}:east"]) < 0.05


@settings(max_examples=40, deadline=None)
@given(cut=hs.floats(-720.0, 720.0), turns=hs.integers(-3, 3), seed=hs.integers(0, 20))
def test_the_ranking_does_not_depend_on_where_the_circle_is_cut(
    cut: float, turns: int, seed: int
) -> None:
    speed, toward, _ = _wind(300, seed)
    y = speed * np.cos(np.radians(toward - 30.0))  # the wind along 30 degrees
    # The same directions written on [cut, cut + 360), plus whole turns for half of them.
    other_cut = np.mod(toward - cut, 360.0) + cut
    other_cut[::2] += 360.0 * turns
    a = _ranked(with_components({SPEED: speed, TOWARD: toward}, WIND), y)
    b = _ranked(with_components({SPEED: speed, TOWARD: other_cut}, WIND), y)
    for k in a:
        assert b[k] == pytest.approx(a[k], abs=1e-9)


def test_unit_components_without_a_dispersed_speed() -> None:
    theta = np.array([0.0, 90.0, 180.0, 270.0])
    heading = [DirectionInput("release.heading_deg")]
    out = with_components({"release.heading_deg": theta}, heading)
    assert np.allclose(out["release.heading_deg:north"], [1, 0, -1, 0], atol=1e-12)
    assert np.allclose(out["release.heading_deg:east"], [0, 1, 0, -1], atol=1e-12)
    # The speed's column from elsewhere (not among the inputs ranked).
    wind = with_components({TOWARD: theta}, WIND, lambda name: np.full(4, 2.0))
    assert np.allclose(wind[f"{TOWARD}:east"], [0, 2, 0, -2], atol=1e-12)


def test_directions_are_declared_by_the_scenario_model_not_guessed_by_name(
    default_scenario,
) -> None:
    sc = default_scenario.with_value(
        "environment.wind",
        {"alt_m": [0.0, 500.0], "north_mps": [1.0, 2.0], "east_mps": [0.0, 1.0]},
    )
    disp = Dispersions(
        [
            Dispersion(SPEED, Normal(std=1.0)),
            Dispersion(TOWARD, Uniform(0.0, 360.0), name="wind_dir"),
            Dispersion("release.heading_deg", Normal(std=5.0)),
            Dispersion("environment.wind.direction_offset_deg", Uniform(-180.0, 180.0)),
            Dispersion("release.roll_deg", Normal(std=1.0)),  # an angle, not a direction
            Dispersion("stages.lifting.normal_force.trim_alpha_deg", Normal(std=1.0)),
        ]
    )
    found = direction_inputs(sc, disp.to_core_dict()["dispersions"])
    assert found == [
        DirectionInput("wind_dir", SPEED),
        DirectionInput("release.heading_deg"),
        DirectionInput("environment.wind.direction_offset_deg"),
    ]
    # Without the speed dispersed, the wind's direction has unit components.
    alone = direction_inputs(sc, disp.without(SPEED).to_core_dict()["dispersions"])
    assert alone[0] == DirectionInput("wind_dir")


def test_the_default_study_ranks_crossrange_by_the_east_wind() -> None:
    # Issue 21 section 4: the top crossrange "sensitivity" was toward_deg (-0.75) and the
    # wind speed ~0; the crossrange is the east wind's drift.
    res = MonteCarlo(seed=5).run(300, threads=2)
    assert res.directions == WIND
    sens = res.sensitivity(outputs=["impact_crossrange_m", "impact_downrange_m"])
    assert TOWARD not in sens
    cross = {k: v["impact_crossrange_m"] for k, v in sens.items()}
    top = max(cross, key=lambda k: abs(cross[k]))
    assert top == f"{TOWARD}:east" and cross[top] > 0.95
    down = {k: v["impact_downrange_m"] for k, v in sens.items()}
    assert down[f"{TOWARD}:north"] > 0.4  # the north wind carries the store downrange
    # A tornado of the same, and the report says how directions are ranked.
    fig = res.plot_tornado("impact_crossrange_m")
    labels = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert labels[-1] == f"{TOWARD}:east"  # on top
    from chutesim.plots.report import study_report

    html = study_report(res, tornado="impact_crossrange_m", dpi=30)
    assert "ranked through its north and east components" in html
    assert f"{TOWARD}:east = {SPEED} * sin({TOWARD})" in html


def test_cli_mc_sensitivity_names_the_components(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from chutesim.cli import app as cli

    argv = ["mc", "-n", "60", "--tornado", "impact_crossrange_m", "--threads", "2"]
    assert cli.main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    cross = out["sensitivity"]["impact_crossrange_m"]
    assert f"{TOWARD}:east" in cross and TOWARD not in cross
    assert out["sensitivity_directions"] == [WIND[0].describe()]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "direction ranked by its components" in text and f"{TOWARD}:east" in text


def test_sobol_indices_of_a_direction_need_no_ranking() -> None:
    # y = s sin(theta), s ~ U(0, 6), theta ~ U(0, 360): E[y | s] = 0, so S1_s = 0;
    # S1_theta = E[s]^2 / E[s^2] = 9 / 12 = 0.75; ST_s = 1 - S1_theta; ST_theta = 1.
    def f(x: np.ndarray) -> np.ndarray:
        return x[:, 0] * np.sin(np.radians(x[:, 1]))

    res = sobol_function(f, {"s": (0.0, 6.0), "theta": (0.0, 360.0)}, n=4096, seed=3)
    first, total = res.first["f"], res.total["f"]
    assert first["s"] == pytest.approx(0.0, abs=0.03)
    assert first["theta"] == pytest.approx(0.75, abs=0.03)
    assert total["s"] == pytest.approx(0.25, abs=0.03)
    assert total["theta"] == pytest.approx(1.0, abs=0.03)

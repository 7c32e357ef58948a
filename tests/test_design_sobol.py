"""Sobol' indices: the estimators on the Ishigami function (indices known in closed form),
against scipy's own implementation, and on the simulator (descent drag dominates the landing
speed; a parameter that does nothing has zero indices)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import chutesim
from chutesim import ScenarioError
from chutesim.design import points as dp
from chutesim.design import sobol, sobol_function, sobol_indices

A, B = 7.0, 0.1
PI = math.pi


def ishigami(x: np.ndarray) -> np.ndarray:
    return np.sin(x[:, 0]) + A * np.sin(x[:, 1]) ** 2 + B * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_exact() -> tuple[np.ndarray, np.ndarray]:
    """First and total indices of the Ishigami function (Ishigami & Homma 1990; Sobol' 1999)."""
    v1 = 0.5 * (1 + B * PI**4 / 5) ** 2
    v2 = A**2 / 8
    v13 = B**2 * PI**8 * (1 / 18 - 1 / 50)
    v = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v


BOUNDS = {"x1": (-PI, PI), "x2": (-PI, PI), "x3": (-PI, PI)}


def test_ishigami_indices_within_their_intervals():
    s1_true, st_true = ishigami_exact()
    res = sobol_function(ishigami, BOUNDS, n=4096, seed=1, n_resamples=500)
    s1 = np.array([res.first["f"][p] for p in BOUNDS])
    st = np.array([res.total["f"][p] for p in BOUNDS])
    np.testing.assert_allclose(s1, s1_true, atol=0.03)
    np.testing.assert_allclose(st, st_true, atol=0.03)
    for j, p in enumerate(BOUNDS):
        lo, hi = res.first_ci["f"][p]
        assert lo <= s1_true[j] <= hi, (p, lo, s1_true[j], hi)
        lo, hi = res.total_ci["f"][p]
        assert lo <= st_true[j] <= hi, (p, lo, st_true[j], hi)
        assert 0.0 < hi - lo < 0.15
    # x3 acts only through its interaction with x1: no first-order share, a total one.
    assert abs(s1[2]) < 0.03 and st[2] > 0.2
    assert res.n_used["f"] == 4096


def test_intervals_shrink_with_more_base_points():
    small = sobol_function(ishigami, BOUNDS, n=256, seed=2, n_resamples=300)
    large = sobol_function(ishigami, BOUNDS, n=4096, seed=2, n_resamples=300)
    w_small = np.diff(small.total_ci["f"]["x1"])[0]
    w_large = np.diff(large.total_ci["f"]["x1"])[0]
    assert w_large < 0.5 * w_small


def test_estimators_match_scipy_sobol_indices():
    stats = pytest.importorskip("scipy.stats")
    if not hasattr(stats, "sobol_indices"):
        pytest.skip("scipy < 1.11 has no sobol_indices")
    lo, hi = np.full(3, -PI), np.full(3, PI)
    a, b, ab = dp.saltelli_points(lo, hi, 512, seed=5)
    f_a, f_b = ishigami(a), ishigami(b)
    f_ab = np.stack([ishigami(ab[i]) for i in range(3)])
    ours = sobol_indices(f_a, f_b, f_ab, n_resamples=10)
    theirs = stats.sobol_indices(
        func={"f_A": f_a[None, :], "f_B": f_b[None, :], "f_AB": f_ab[:, None, :]},
        n=512,
    )
    np.testing.assert_allclose(ours["S1"], np.ravel(theirs.first_order), rtol=1e-12)
    np.testing.assert_allclose(ours["ST"], np.ravel(theirs.total_order), rtol=1e-12)


def test_additive_function_has_equal_first_and_total_indices():
    res = sobol_function(
        lambda x: {"lin": 2.0 * x[:, 0] + x[:, 1], "const": 0.0 * x[:, 0] + 3.0},
        {"a": (0.0, 1.0), "b": (0.0, 1.0)},
        n=2048,
        n_resamples=200,
    )
    # Var(2a) : Var(b) = 4 : 1, no interaction.
    assert res.first["lin"]["a"] == pytest.approx(0.8, abs=0.02)
    assert res.total["lin"]["b"] == pytest.approx(0.2, abs=0.02)
    for p in ("a", "b"):
        assert res.first["lin"][p] == pytest.approx(res.total["lin"][p], abs=0.02)
    # A constant output has no variance to share: NaN, not a number pretending.
    assert math.isnan(res.first["const"]["a"])


def test_sobol_estimator_input_checks():
    with pytest.raises(ValueError):
        sobol_indices([1.0, 2.0], [1.0], [[1.0, 2.0]])
    with pytest.raises(ValueError):
        sobol_indices([1.0, np.nan], [1.0, 2.0], [[1.0, 2.0]])
    with pytest.raises(ValueError):
        sobol_indices([1.0, 2.0], [1.0, 3.0], [[1.0, 2.0]], level=1.5)


def test_simulator_descent_drag_dominates_landing_speed(default_scenario):
    res = sobol(
        default_scenario,
        bounds={
            "stages.descent.ct_scale": (0.8, 1.2),
            "release.mach": (0.9, 0.95),
            "forebody.ixx_kgm2": (25.0, 27.0),
        },
        n=64,
        outputs=["impact_speed_mps", "apex_alt_m"],
        threads=2,
        n_resamples=300,
    )
    assert res.sweep.n == 64 * (3 + 2) and res.sweep.n_failed == 0
    v = res["impact_speed_mps"]
    ct = v["stages.descent.ct_scale"]
    assert ct["S1"] > 0.9 and ct["ST"] > 0.9
    assert ct["S1_ci"][0] > 0.7 and ct["S1_ci"][0] <= ct["S1"] <= ct["S1_ci"][1]
    assert v["forebody.ixx_kgm2"]["ST"] < 0.02  # roll inertia barely touches the landing speed
    # The apex is set before the descent canopy opens: the release Mach, not its drag.
    apex = res["apex_alt_m"]
    assert apex["release.mach"]["ST"] > 0.5
    assert apex["stages.descent.ct_scale"]["ST"] < 0.05
    df = res.to_pandas()
    assert len(df) == 2 * 3 and {"S1", "S1_lo", "S1_hi", "ST", "ST_lo", "ST_hi"} <= set(df)
    assert "impact_speed_mps" in res.table()
    d = res.to_dict()
    assert d["indices"]["impact_speed_mps"]["stages.descent.ct_scale"]["S1"] == ct["S1"]
    assert chutesim.sobol is sobol


def test_sobol_is_deterministic_for_any_threads(default_scenario):
    kw = dict(bounds={"stages.descent.ct_scale": (0.9, 1.1), "release.mach": (0.9, 0.95)}, n=16)
    a = sobol(default_scenario, threads=1, n_resamples=50, **kw)
    b = sobol(default_scenario, threads=2, n_resamples=50, **kw)
    assert a.first == b.first and a.total_ci == b.total_ci


def test_sobol_errors_name_the_field(default_scenario):
    with pytest.raises(ScenarioError) as exc:
        sobol(default_scenario, bounds={"release.mach": (0.9, 0.95)}, n=8, outputs=["nope"])
    assert exc.value.field == "outputs"
    with pytest.raises(ScenarioError) as exc:
        sobol(default_scenario, bounds={}, n=8)
    assert exc.value.field == "bounds"
    with pytest.raises(ScenarioError) as exc:
        sobol(default_scenario, bounds={"release.nope": (0.9, 0.95)}, n=8)
    assert exc.value.field == "release.nope"


def test_failed_base_points_are_left_out_with_a_warning(default_scenario):
    # A time limit inside the range: the base points whose flights hit it are dropped.
    with pytest.warns(UserWarning, match="base points left out"):
        res = sobol(
            default_scenario,
            bounds={"end.t_max_s": (10.0, 30.0), "release.mach": (0.9, 0.95)},
            n=16,
            outputs=["impact_speed_mps"],
            n_resamples=50,
        )
    assert 0 < res.n_used["impact_speed_mps"] < 16


try:
    from hypothesis import given
    from hypothesis import strategies as hs
except ImportError:  # pragma: no cover - hypothesis is in the test extra
    given = None

if given is not None:

    @given(
        scale=hs.floats(0.01, 100.0) | hs.floats(-100.0, -0.01),
        shift=hs.floats(-1e4, 1e4),
        seed=hs.integers(0, 50),
    )
    def test_indices_are_invariant_under_affine_maps_of_the_output(scale, shift, seed):
        rng = np.random.default_rng(seed)
        f_a, f_b = rng.normal(size=64), rng.normal(size=64)
        f_ab = rng.normal(size=(3, 64)) + 0.5 * f_a
        ref = sobol_indices(f_a, f_b, f_ab, n_resamples=20, seed=seed)
        out = sobol_indices(
            scale * f_a + shift,
            scale * f_b + shift,
            scale * f_ab + shift,
            n_resamples=20,
            seed=seed,
        )
        for key in ("S1", "ST", "S1_ci", "ST_ci"):
            np.testing.assert_allclose(out[key], ref[key], rtol=1e-6, atol=1e-9)


def test_repr_is_one_short_line():
    bounds = {f"p{i}": (0.0, 1.0) for i in range(20)}
    res = sobol_function(lambda x: {f"out_{k}": x[:, k] + x[:, 0] for k in range(8)}, bounds, n=16)
    text = repr(res)
    assert "\n" not in text and len(text) < 200, text
    assert text.startswith("SobolResult(n=16, level=0.95, params=['p0', 'p1', 'p2', ...")
    assert "(20 in all)" in text and "(8 in all)" in text

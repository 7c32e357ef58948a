"""Sweeps (``chutesim.sweep``): design shapes of every mode, monotone physics, rows equal to
single flights, bit identity for any thread count and chunk size, resumable Parquet stores,
failures as rows, typed errors naming the path."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import chutesim
from chutesim import Scenario, ScenarioError
from chutesim.design import Sweep, load_sweep, sweep
from chutesim.design import points as dp
from chutesim.design.sweep import design_points
from chutesim.errors import ChutesimError

CT = "stages.descent.ct_scale"
MACH = "release.mach"
MASS = "forebody.structure_mass_kg"


@pytest.fixture(scope="module")
def sc():
    return Scenario.default()


def _bits(a: np.ndarray) -> list[int]:
    return np.asarray(a, dtype=np.float64).view(np.uint64).tolist()


# -- design matrices ------------------------------------------------------------------------


def test_grid_is_the_full_factorial_first_parameter_slowest():
    pts = dp.grid_points([np.array([1.0, 2.0]), np.array([10.0, 20.0, 30.0])])
    assert pts.tolist() == [
        [1.0, 10.0],
        [1.0, 20.0],
        [1.0, 30.0],
        [2.0, 10.0],
        [2.0, 20.0],
        [2.0, 30.0],
    ]


def test_oat_varies_one_parameter_at_a_time_about_the_nominal():
    pts, varied = dp.oat_points([1.0, 5.0], [np.array([0.5, 1.5]), np.array([4.0, 6.0, 7.0])])
    assert pts.tolist() == [[1, 5], [0.5, 5], [1.5, 5], [1, 4], [1, 6], [1, 7]]
    assert varied.tolist() == [-1, 0, 0, 1, 1, 1]


@pytest.mark.parametrize("make", [dp.lhs_points, dp.sobol_points])
def test_space_filling_designs_fill_the_box_reproducibly(make):
    lo, hi = np.array([0.7, 100.0]), np.array([1.3, 300.0])
    a = make(lo, hi, 64, seed=3)
    assert a.shape == (64, 2)
    assert (a >= lo).all() and (a <= hi).all()
    np.testing.assert_array_equal(a, make(lo, hi, 64, seed=3))
    assert not np.array_equal(a, make(lo, hi, 64, seed=4))
    # Space filling: each of 8 equal slices of each axis holds 8 of the 64 points.
    for j in range(2):
        counts = np.histogram(a[:, j], bins=8, range=(lo[j], hi[j]))[0]
        assert counts.tolist() == [8] * 8


def test_sobol_of_a_non_power_of_two_is_a_prefix_of_the_balanced_set():
    lo, hi = np.zeros(3), np.ones(3)
    np.testing.assert_array_equal(dp.sobol_points(lo, hi, 50), dp.sobol_points(lo, hi, 64)[:50])


# -- sweeps of the simulator --------------------------------------------------------------


def test_grid_sweep_is_monotone_in_descent_drag(sc):
    cts = np.linspace(0.7, 1.3, 9)
    res = sweep(sc, {CT: cts}, threads=2)
    assert res.n == 9 and res.n_failed == 0 and res.mode == "grid"
    np.testing.assert_allclose(res[CT], cts, rtol=0, atol=1e-15)
    speed = res["impact_speed_mps"]
    assert np.all(np.diff(speed) < 0), speed  # more drag area, slower landing
    assert np.all(np.diff(res["impact_time_s"]) > 0)  # ... and a longer descent
    # The nominal point is the nominal flight, bit for bit.
    i = int(np.argmin(np.abs(cts - 1.0)))
    assert speed[i] == 20.770091368013905
    assert list(res["status"]) == ["impact"] * 9
    assert list(res["warnings"]) == [""] * 9


def test_two_parameter_grid_shapes_and_columns(sc):
    cts, machs = [0.8, 1.0, 1.2], [0.85, 0.95]
    res = sweep(sc, {CT: cts, MACH: machs}, threads=1)
    assert res.n == 6
    assert res.points.tolist() == dp.grid_points([np.array(cts), np.array(machs)]).tolist()
    z = res.grid("impact_speed_mps")
    assert z.shape == (3, 2)
    assert np.all(np.diff(z, axis=0) < 0)
    assert res.axes()[MACH].tolist() == machs
    df = res.to_pandas()
    assert len(df) == 6
    for col in (CT, MACH, "impact_speed_mps", "descent.peak_riser_force_n", "status", "warnings"):
        assert col in df.columns
    assert set(res.output_names) <= set(df.columns)
    assert df["status"].astype(str).tolist() == ["impact"] * 6
    row = res.row(2)
    assert row[CT] == 1.0 and row["status"] == "impact"


def test_oat_sweep_has_the_nominal_first_and_one_line_per_parameter(sc):
    res = sweep(sc, {CT: [0.8, 1.2], MACH: [0.85, 0.9, 0.95]}, mode="oat", threads=2)
    assert res.n == 1 + 2 + 3
    assert list(res["varied"]) == ["", CT, CT, MACH, MACH, MACH]
    assert res[CT].tolist() == [1.0, 0.8, 1.2, 1.0, 1.0, 1.0]
    assert res[MACH].tolist() == [0.95, 0.95, 0.95, 0.85, 0.9, 0.95]
    nominal = res["impact_speed_mps"][0]
    assert nominal == 20.770091368013905
    x, y = res.oat(CT, "impact_speed_mps")
    assert x.tolist() == [0.8, 1.0, 1.2]
    assert y[0] > nominal > y[2]
    assert res["impact_speed_mps"][5] == nominal  # the mach line's 0.95 is the nominal
    assert "varied" in res.to_pandas().columns


@pytest.mark.parametrize("mode", ["lhs", "sobol"])
def test_space_filling_sweep_of_bounds(sc, mode):
    bounds = {CT: (0.8, 1.2), MACH: (0.85, 0.95)}
    res = sweep(sc, bounds=bounds, mode=mode, n=16, seed=2, threads=2)
    assert res.n == 16 and res.n_failed == 0
    assert res.design["bounds"] == {CT: [0.8, 1.2], MACH: [0.85, 0.95]}
    assert (res[CT] >= 0.8).all() and (res[CT] <= 1.2).all()
    # Ranges may be given as params too.
    again = sweep(sc, bounds, mode=mode, n=16, seed=2, threads=1)
    assert _bits(again["impact_speed_mps"]) == _bits(res["impact_speed_mps"])
    # Across the design, descent drag still explains the landing speed.
    rho = np.corrcoef(res[CT], res["impact_speed_mps"])[0, 1]
    assert rho < -0.9
    with pytest.raises(ValueError):
        res.grid("impact_speed_mps")


def test_points_mode_zips_columns(sc):
    res = sweep(sc, {CT: [0.9, 1.1], MACH: [0.9, 0.8]}, mode="points")
    assert res.points.tolist() == [[0.9, 0.9], [1.1, 0.8]]


def test_rows_equal_single_flights_of_the_point_scenario(sc):
    res = sweep(sc, {CT: [0.75, 1.25], MASS: [900.0]}, threads=2)
    for i in range(res.n):
        traj = res.rerun(i, dt_out=0.05)
        s = traj.summary()
        for name in ("impact_speed_mps", "impact_downrange_m", "apex_alt_m", "peak_axial_g"):
            assert s[name] == res[name][i], name
        assert traj.scenario.get(CT) == res[CT][i]
        # The same point set by hand through the Python scenario gives the same flight.
        by_hand = sc.with_values({CT: res[CT][i], MASS: res[MASS][i]})
        assert (
            chutesim.simulate(by_hand, summary_only=True).summary()["impact_speed_mps"]
            == (res["impact_speed_mps"][i])
        )


def test_bit_identical_for_any_threads_and_chunk_size(sc):
    params = {CT: np.linspace(0.8, 1.2, 5), MACH: [0.85, 0.9, 0.95]}
    ref = sweep(sc, params, threads=1, chunk_size=1000)
    for threads, chunk in ((2, 4), (2, 1), (None, 7)):
        other = sweep(sc, params, threads=threads, chunk_size=chunk)
        for name in ref.output_names + [CT, MACH, "n_steps", "status_code"]:
            assert _bits(ref[name]) == _bits(other[name]), (name, threads, chunk)


def test_a_sweep_of_monte_carlo_samples_reproduces_the_study_bit_for_bit(default_scenario):
    from chutesim.design.sweep import monte_carlo_points
    from chutesim.mc import MonteCarlo

    mc = MonteCarlo(default_scenario, seed=7)  # the default set: 29 dispersions
    study = mc.run(12, threads=2)
    cols = monte_carlo_points(study)
    assert "forebody.iyy_kgm2" in cols and "forebody.izz_kgm2" in cols  # a joint draw
    res = sweep(mc.scenario, cols, mode="points", threads=1, chunk_size=5)
    assert res.n == 12
    for name in study.output_names + ["n_steps", "warning_flags"]:
        assert _bits(res[name]) == _bits(study[name]), name
    assert res["status_code"].tolist() == study["status"].tolist()


def test_failed_points_are_rows_with_status_and_message(sc):
    res = sweep(sc, {MASS: [960.0, -10.0], "end.t_max_s": [3.0, 120.0]}, threads=2)
    status = list(res["status"])
    assert status == ["time_limit", "impact", "invalid_input", "invalid_input"]
    assert res.n_failed == 3
    assert res.failed_by_status() == {"invalid_input": 2, "time_limit": 1}
    assert "structure_mass_kg" in res["message"][2]
    assert math.isnan(res["impact_speed_mps"][2])
    assert np.isfinite(res["apex_alt_m"][0])  # reached before the time limit
    fails = res.failures()
    assert [f[0] for f in fails] == [0, 2, 3]
    z = res.grid("impact_speed_mps")
    assert np.isnan(z[1]).all() and np.isnan(z[0, 0]) and np.isfinite(z[0, 1])


def test_parquet_store_resumes_and_refuses_another_sweep(sc, tmp_path):
    out = tmp_path / "sw"
    params = {CT: np.linspace(0.8, 1.2, 7)}
    calls = []

    def stop_after_first(done: int, n: int) -> None:
        calls.append(done)
        if len(calls) == 1:
            raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        sweep(sc, params, out=out, chunk_size=3, on_chunk=stop_after_first)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["kind"] == "sweep" and len(manifest["chunks"]) >= 1
    res = sweep(sc, params, out=out, chunk_size=3, threads=2)
    assert res.n_run is not None and res.n_run < 7  # the first chunk was reused
    assert (out / "results.parquet").exists()
    full = sweep(sc, params, threads=1)
    assert _bits(res["impact_speed_mps"]) == _bits(full["impact_speed_mps"])
    back = load_sweep(out)
    assert back.mode == "grid" and back.params == [CT]
    assert _bits(back["impact_speed_mps"]) == _bits(full["impact_speed_mps"])
    assert list(back["status"]) == ["impact"] * 7
    assert back.rerun(3, dt_out=0.1).summary()["impact_speed_mps"] == full["impact_speed_mps"][3]
    # Other points into the same folder: refused, unless resume=False.
    with pytest.raises(ChutesimError, match="different study"):
        sweep(sc, {CT: [0.9, 1.0]}, out=out)
    again = sweep(sc, {CT: [0.9, 1.0]}, out=out, resume=False)
    assert again.n == 2
    # A Monte Carlo reader is not fooled by a sweep, nor the sweep reader by a study.
    from chutesim.mc import MonteCarlo, load_results

    with pytest.raises(ChutesimError, match="sweep"):
        load_results(out)
    MonteCarlo(sc, seed=1).run(4, out=tmp_path / "mc")
    with pytest.raises(ChutesimError, match="not a sweep"):
        load_sweep(tmp_path / "mc")


def test_npz_single_file_store(sc, tmp_path):
    res = sweep(sc, {CT: [0.9, 1.1]}, out=tmp_path / "s.npz")
    assert res.path == tmp_path / "s.npz" and res.path.exists()
    assert load_sweep(tmp_path / "s.npz")["impact_speed_mps"].tolist() == (
        res["impact_speed_mps"].tolist()
    )


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"params": {"release.nope": [1.0]}}, "release.nope"),
        ({"params": {"forebody.aero.ca": [1.0]}}, "forebody.aero.ca"),
        ({"params": {CT: [1.0], "stages[1].ct_scale": [1.0]}}, "stages[1].ct_scale"),
        ({"params": {CT: [1.0, math.nan]}}, CT),
        ({"params": {CT: []}}, CT),
        ({"params": {CT: "abc"}}, CT),
        ({"params": {CT: [1.0]}, "mode": "zigzag"}, "mode"),
        ({"params": {CT: [1.0]}, "n": 4}, "n"),
        ({"bounds": {CT: (1.2, 0.8)}, "mode": "lhs", "n": 4}, CT),
        ({"bounds": {CT: (0.8, 1.2)}, "mode": "lhs"}, "n"),
        ({"bounds": {CT: (0.8, 1.2)}, "mode": "sobol", "n": 0}, "n"),
        ({"params": {CT: [1.0], MACH: [0.9, 0.8]}, "mode": "points"}, "params"),
        ({"params": {"release.speed_mps": [100.0]}, "mode": "oat"}, "release.speed_mps"),
    ],
)
def test_bad_sweeps_are_scenario_errors_naming_the_field(sc, kwargs, field):
    with pytest.raises(ScenarioError) as exc:
        sweep(sc, **kwargs)
    assert exc.value.field == field, exc.value


def test_unset_options_can_be_swept(sc):
    # release.speed_mps is unset (Mach is given): setting it too is the core's cross-field
    # error, reported per point as invalid input, not as an error of the sweep.
    res = sweep(sc, {"release.speed_mps": [300.0]})
    assert list(res["status"]) == ["invalid_input"]
    assert "speed_mps" in res["message"][0] or "mach" in res["message"][0]


def test_sweep_object_and_top_level_names(sc):
    st = Sweep(sc, [CT], [[0.9], [1.1]])
    assert st.n == 2 and st.nominal == [1.0]
    assert "Sweep(" in repr(st)
    assert chutesim.sweep is sweep
    assert chutesim.load_sweep is load_sweep
    with pytest.raises(AttributeError):
        chutesim.no_such_name  # noqa: B018


try:
    from hypothesis import given
    from hypothesis import strategies as hs
except ImportError:  # pragma: no cover - hypothesis is in the test extra
    given = None

if given is not None:
    _axis = hs.lists(hs.floats(-1e3, 1e3), min_size=1, max_size=4)

    @given(hs.lists(_axis, min_size=1, max_size=3))
    def test_grid_points_hold_every_combination_once(axes):
        values = [np.array(a) for a in axes]
        pts = dp.grid_points(values)
        assert pts.shape == (math.prod(len(a) for a in axes), len(axes))
        # Row r is the combination of the C-order multi-index of r.
        for r, idx in enumerate(np.ndindex(*[len(a) for a in axes])):
            assert pts[r].tolist() == [values[j][i] for j, i in enumerate(idx)]

    @given(hs.lists(_axis, min_size=1, max_size=3), hs.data())
    def test_oat_points_differ_from_the_nominal_only_where_varied(axes, data):
        nominal = data.draw(hs.lists(hs.floats(-1e3, 1e3), min_size=len(axes), max_size=len(axes)))
        pts, varied = dp.oat_points(nominal, [np.array(a) for a in axes])
        assert len(pts) == 1 + sum(len(a) for a in axes)
        for row, j in zip(pts, varied):
            for k, v in enumerate(row):
                if k != j:
                    assert v == nominal[k]


@pytest.mark.parametrize("mode", ["lhs", "sobol"])
def test_an_empty_params_dict_counts_as_not_given(default_scenario, mode):
    sc = default_scenario
    box = {"stages.descent.ct_scale": (0.9, 1.1)}
    a = design_points(sc, {}, mode=mode, n=4, bounds=box, seed=3)
    b = design_points(sc, None, mode=mode, n=4, bounds=box, seed=3)
    assert a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2] == b[2]
    c = design_points(sc, box, mode=mode, n=4, bounds={}, seed=3)
    assert np.array_equal(c[1], b[1])
    with pytest.raises(ScenarioError, match="not both"):
        design_points(sc, box, mode=mode, n=4, bounds=box, seed=3)
    g = design_points(sc, {"release.mach": [0.9]}, mode="grid", n=None, bounds={}, seed=0)
    assert g[1].shape == (1, 1)
    assert sweep(sc, {}, mode=mode, n=4, bounds=box, threads=1).n == 4  # the call

"""Monte Carlo dispersion studies: reproducibility, failures, resume, files, statistics."""

from __future__ import annotations

import hashlib
import json
import math
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from lock_holder import hold_lock

import chutesim
from chutesim import _core
from chutesim.errors import (
    ChutesimError,
    DamagedResultsError,
    DamagedResultsWarning,
    DispersionError,
    OutputInUseError,
)
from chutesim.mc import STATUS_NAMES, MonteCarlo, MonteCarloResult, load_results
from chutesim.mc import statistics as st
from chutesim.mc.dispersions import (
    Dispersion,
    Dispersions,
    LogNormal,
    Normal,
    Samples,
    Triangular,
    TruncatedNormal,
    Uniform,
)
from chutesim.mc.store import LOCK_FILE

N = 120


def assert_same(a: MonteCarloResult, b: MonteCarloResult) -> None:
    """Every column bit-identical."""
    assert a.n == b.n
    assert a.columns == b.columns
    for name in a.columns:
        x, y = a[name], b[name]
        if x.dtype == object:
            assert list(x) == list(y), name
        else:
            assert x.dtype == y.dtype, name
            assert x.tobytes() == y.tobytes(), name


@pytest.fixture(scope="module")
def mc() -> MonteCarlo:
    return MonteCarlo(seed=7)


@pytest.fixture(scope="module")
def reference(mc: MonteCarlo) -> MonteCarloResult:
    return mc.run(N, threads=2, chunk_size=1000)


# ---------------------------------------------------------------------------------------------
# Reproducibility


def test_default_study_runs_every_sample_to_impact(reference: MonteCarloResult) -> None:
    assert reference.n == N
    assert reference.n_failed == 0
    assert reference.failed_by_status() == {}
    assert list(reference["index"]) == list(range(N))
    # Inputs really are dispersed, outputs finite.
    assert np.std(reference["release.mach"]) > 0.005
    assert np.isfinite(reference["impact_downrange_m"]).all()
    assert set(reference.table) == set(reference.columns)


def test_threads_one_and_two_are_bit_identical(mc: MonteCarlo, reference: MonteCarloResult):
    assert_same(mc.run(N, threads=1), reference)


def test_chunk_size_does_not_matter(mc: MonteCarlo, reference: MonteCarloResult) -> None:
    assert_same(mc.run(N, threads=2, chunk_size=7), reference)
    assert_same(mc.run(N, threads=2, chunk_size=100), reference)


def test_thread_pool_executor_is_identical(mc: MonteCarlo, reference: MonteCarloResult) -> None:
    with ThreadPoolExecutor(max_workers=2) as ex:
        res = mc.run(N, threads=1, chunk_size=25, executor=ex, max_pending=3)
    assert_same(res, reference)


def test_dask_local_cluster_is_identical(mc: MonteCarlo, reference: MonteCarloResult) -> None:
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        res = mc.run(N, threads=1, chunk_size=40, executor=client.get_executor())
    assert_same(res, reference)


def test_samples_depend_only_on_seed_and_index(mc: MonteCarlo, reference: MonteCarloResult):
    # A later window of the same study holds the same rows.
    tail = MonteCarlo(seed=7).run(N + 10, threads=2, chunk_size=50)
    for name in reference.columns:
        x, y = reference[name], tail[name][:N]
        assert list(x) == list(y) if x.dtype == object else x.tobytes() == y.tobytes()
    row = mc.sample_inputs(17)
    for name, value in row.items():
        assert reference[name][17] == value
    other = MonteCarlo(seed=8).run(10, threads=2)
    assert not np.array_equal(other["release.mach"], reference["release.mach"][:10])


@pytest.mark.parametrize("index", [0, 1, 37, N - 1])
def test_rerun_equals_the_batch_row(
    mc: MonteCarlo, reference: MonteCarloResult, index: int
) -> None:
    traj = mc.rerun(index)
    s = traj.summary()
    assert traj.status == STATUS_NAMES[int(reference["status"][index])]
    for name in reference.output_names:
        if "." in name:
            stage, key = name.split(".", 1)
            value = next(st for st in s["stages"] if st["name"] == stage)[key]
        else:
            value = s[name]
        col = float(reference[name][index])
        assert (math.isnan(col) and math.isnan(value)) or col == value, name
    assert s["n_steps"] == reference["n_steps"][index]
    # The rerun flew the dispersed scenario.
    sc = mc.sample_scenario(index)
    assert sc.release.mach == reference["release.mach"][index]
    assert sc.get("stages.descent.ct_scale") == reference["stages.descent.ct_scale"][index]
    # From a result as well.
    again = reference.rerun(index)
    assert again.summary()["impact_speed_mps"] == s["impact_speed_mps"]


# ---------------------------------------------------------------------------------------------
# The default set


def test_default_dispersions_fly_the_scenario_as_written(default_scenario) -> None:
    d = Dispersions.default()
    assert len(d) >= 25
    names = d.names
    for path in (
        "release.mach",
        "release.alt_m",
        "release.alpha_deg",
        "release.p_dps",
        "forebody.structure_mass_kg",
        "forebody.cg_offset_y_m",
        "forebody.aero.ca_scale",
        "stages.descent.ct_scale",
        "stages.lifting.normal_force.trim_alpha_deg",
        "stages.lifting.inflation.fill_constant",
        "events.stage1_cut_away.trigger.t_s",
        "environment.wind_perturbation.speed_mps",
        "environment.wind_perturbation.toward_deg",
        "environment.temperature_offset_k",
    ):
        assert path in names, path
    assert d["release.mach"].dist == Normal(std=0.01)
    # The one setup: roll control on from release to stage-2 line stretch, as the reference
    # vehicle's dispersion studies fly; reported as changes to the scenario.
    assert d.setup == {"roll_control.active_at_release": True}
    assert [e["name"] if isinstance(e, dict) else e.name for e in d.events] == ["roll_control_off"]
    base = default_scenario
    prepared = d.prepare(base)
    assert prepared.roll_control.active_at_release and prepared.events[:3] == base.events
    assert [c.path for c in d.setup_changes(base)] == [
        "roll_control.active_at_release",
        "events.roll_control_off",
    ]
    # The wind dispersions are deltas on the scenario's (zero) perturbation, never a
    # replacement of its wind.
    for path in (
        "environment.wind_perturbation.speed_mps",
        "environment.wind_perturbation.toward_deg",
    ):
        assert d[path].apply == "delta", path
    assert not any(p.startswith("environment.wind.") for p in names)
    # Round trip through TOML.
    assert Dispersions.from_dict(d.to_dict()) == d


_EAST_10 = {"alt_m": [0.0, 1000.0], "north_mps": [0.0, 0.0], "east_mps": [10.0, 10.0]}


def test_a_study_disperses_the_scenarios_own_wind(default_scenario) -> None:
    # Issue 11 item 4: a scenario with a 10 m/s wind toward east drifts ~147 m east; the
    # default study used to replace its wind by calm air (mean crossrange ~0).
    windy = default_scenario.with_value("environment.wind", _EAST_10)
    single = chutesim.simulate(windy).summary()
    assert single["impact_crossrange_m"] > 140.0
    n = 200
    mc = MonteCarlo(windy, seed=3)
    # The setup turns roll control on and leaves the wind alone.
    assert mc.scenario.environment.wind == windy.environment.wind
    assert [c.path for c in mc.setup_changes] == [
        "roll_control.active_at_release",
        "events.roll_control_off",
    ]
    # (Roll control at zero roll changes the nominal only at rounding level.)
    aim = (single["impact_downrange_m"], single["impact_crossrange_m"])
    assert mc.aim == pytest.approx(aim, rel=1e-12)
    res = mc.run(n, threads=2, chunk_size=100)
    assert res.n_failed == 0 and res.setup_changes == mc.setup_changes
    # Every sample flies the scenario's wind plus its perturbation: against the same samples
    # in calm air its impact is moved by exactly the scenario wind times its flight time (a
    # uniform wind only carries the air, and everything in it, along), to the integrator's
    # tolerance (its steps differ with the absolute velocities).
    calm = MonteCarlo(seed=3).run(n, threads=2, chunk_size=100)
    shift = res["impact_crossrange_m"] - calm["impact_crossrange_m"]
    np.testing.assert_allclose(shift, 10.0 * res["impact_time_s"], atol=0.02)
    np.testing.assert_allclose(res["impact_time_s"], calm["impact_time_s"], rtol=1e-5)
    for i in (0, 7):
        sc = mc.sample_scenario(i)
        assert list(sc.environment.wind.east_mps) == [10.0, 10.0]
        assert (
            sc.environment.wind_perturbation.speed_mps
            == res["environment.wind_perturbation.speed_mps"][i]
        )
    # With roll control the flight time hardly shifts under the dispersions, so the mean
    # drift is the single run's (it was -1.5 m about an aim of 0 before the fix).
    mean = float(np.mean(res["impact_crossrange_m"][res.ok]))
    assert abs(mean - single["impact_crossrange_m"]) < 4.0, (mean, single)


_ROLL_SETUP = Dispersions(
    [Dispersion("release.mach", Normal(std=0.01))],
    setup={"roll_control.active_at_release": True, "environment.wind": _EAST_10},
    events=[
        {
            "name": "roll_control_off",
            "trigger": {"kind": "after_event", "event": "stage1_cut_away", "dt_s": 0.0},
            "action": {"kind": "roll_control_off"},
        }
    ],
)


def test_setup_changes_are_listed_recorded_and_kept_in_results(
    default_scenario, tmp_path: Path
) -> None:
    base = default_scenario
    changes = _ROLL_SETUP.setup_changes(base)
    assert [c.path for c in changes] == [
        "roll_control.active_at_release",
        "environment.wind",
        "events.roll_control_off",
    ]
    assert (changes[0].scenario, changes[0].setup) == (False, True)
    assert str(changes[0]) == "roll_control.active_at_release: false -> true"
    assert changes[1].scenario is None
    assert changes[1].setup["east_mps"] == [10.0, 10.0]
    assert str(changes[1]).startswith("environment.wind: (unset) -> {")
    assert changes[2].scenario is None and changes[2].setup["action"] == {
        "kind": "roll_control_off"
    }
    # A setup value equal to the scenario's is no change.
    same = Dispersions(setup={"release.mach": base.release.mach})
    assert same.setup_changes(base) == []
    mc = MonteCarlo(base, _ROLL_SETUP, seed=1)
    assert mc.setup_changes == changes
    res = mc.run(6, threads=2, out=tmp_path / "run")
    assert res.setup_changes == changes
    manifest = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert manifest["setup_changes"] == [c.to_dict() for c in changes]
    assert load_results(tmp_path / "run").setup_changes == changes
    assert res.study().setup_changes == changes


def test_toml_round_trip(tmp_path: Path) -> None:
    d = Dispersions(
        [
            Dispersion("release.mach", Normal(std=0.01)),
            Dispersion("release.alt_m", TruncatedNormal(std=3.0, low=-5.0, high=5.0)),
            Dispersion("stages.descent.ct_scale", LogNormal(sigma=0.05), apply="scale"),
            Dispersion("release.q_dps", Triangular(-1, 0, 2)),
            Dispersion("release.r_dps", Samples([1.0, 2.0, 3.0], pick="random")),
            Dispersion(
                ["forebody.iyy_kgm2", "forebody.izz_kgm2"], Normal(std=0.02), "scale", name="iyz"
            ),
        ],
        setup={"roll_control.active_at_release": True},
    )
    path = d.to_toml(tmp_path / "d.toml")
    back = Dispersions.from_toml(path)
    assert back == d
    assert back.names == [
        "release.mach",
        "release.alt_m",
        "stages.descent.ct_scale",
        "release.q_dps",
        "release.r_dps",
        "iyz",
    ]
    # Samples from a CSV file beside the TOML.
    (tmp_path / "winds.csv").write_text("# wind speeds\nspeed\n1.0\n2.5\n4.0\n")
    (tmp_path / "w.toml").write_text(
        '[[dispersions]]\npath = "release.p_dps"\ndist = "samples"\ncsv = "winds.csv"\n'
        'column = "speed"\napply = "absolute"\n'
    )
    w = Dispersions.from_toml(tmp_path / "w.toml")
    assert list(w[0].dist.values) == [1.0, 2.5, 4.0]


# ---------------------------------------------------------------------------------------------
# Bad declarations


def test_unknown_path_raises_dispersion_error_naming_it() -> None:
    for path in ("release.mac", "stages.nope.ct_scale", "events.release_9.trigger.t_s"):
        with pytest.raises(DispersionError) as info:
            MonteCarlo(dispersions=[Dispersion(path, Normal(std=1.0))])
        assert info.value.field == path
        assert path in str(info.value)


@pytest.mark.parametrize(
    "make",
    [
        lambda: Normal(std=-1.0),
        lambda: Normal(0.0),
        lambda: Uniform(2.0, 1.0),
        lambda: TruncatedNormal(std=1.0, low=1.0, high=0.0),
        lambda: LogNormal(sigma=-0.1),
        lambda: Triangular(0.0, 3.0, 2.0),
        lambda: Samples([]),
        lambda: Samples([1.0, math.nan]),
        lambda: Normal(std=math.inf),
    ],
)
def test_bad_parameters_raise(make) -> None:  # type: ignore[no-untyped-def]
    # A value that is not of the document's types (missing, not finite) is refused at once;
    # the rules on the parameters are the core's, checked once the distribution is declared
    # for a path, which the error names.
    try:
        dist = make()
    except DispersionError:
        return
    with pytest.raises(DispersionError) as info:
        Dispersion("release.mach", dist)
    assert info.value.field == "release.mach"


def test_bad_parameters_in_a_file_name_the_path(tmp_path: Path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text('[[dispersions]]\npath = "release.mach"\ndist = "normal"\nstd = -0.01\n')
    with pytest.raises(DispersionError) as info:
        Dispersions.from_toml(p)
    assert info.value.field == "release.mach"
    p.write_text('[[dispersions]]\npath = "release.mach"\ndist = "gauss"\nstd = 0.01\n')
    with pytest.raises(DispersionError, match="release.mach"):
        Dispersions.from_toml(p)
    p.write_text('[[dispersions]]\npath = "release.mach"\ndist = "normal"\nsd = 0.01\n')
    with pytest.raises(DispersionError, match="release.mach"):
        Dispersions.from_toml(p)


def test_other_declaration_errors() -> None:
    with pytest.raises(DispersionError, match="absolute"):
        Dispersion("release.mach", Normal(std=0.1), apply="absolute")
    with pytest.raises(DispersionError, match="apply"):
        Dispersion("release.mach", Normal(std=0.1), apply="add")
    with pytest.raises(DispersionError, match="duplicate"):
        Dispersions([Dispersion("release.mach", Normal(std=0.1))] * 2)
    # Unset option: only absolute may set it.
    with pytest.raises(DispersionError) as info:
        MonteCarlo(dispersions=[Dispersion("release.speed_mps", Normal(std=1.0))])
    assert info.value.field == "release.speed_mps"
    # Samples with pick="index" limit the run length.
    mc = MonteCarlo(dispersions=[Dispersion("release.q_dps", Samples([0.0, 1.0, 2.0]))])
    with pytest.raises(DispersionError, match="release.q_dps"):
        mc.run(4)
    assert mc.run(3).n == 3


# ---------------------------------------------------------------------------------------------
# Failures


def test_time_limit_fraction_is_reported_not_fatal() -> None:
    # Impact is near t = 14.7 s: a time limit uniform in [13, 19] s stops about a third.
    disp = Dispersions.default() + Dispersion("end.t_max_s", Uniform(13.0, 19.0), "absolute")
    res = MonteCarlo(dispersions=disp, seed=2).run(N, threads=2, chunk_size=40)
    counts = res.failed_by_status()
    assert set(counts) == {"time_limit"}
    assert 0.1 * N < counts["time_limit"] < 0.6 * N
    assert res.n_failed == counts["time_limit"]
    msgs = res["message"][~res.ok]
    assert all(m for m in msgs)
    assert all(m == "" for m in res["message"][res.ok])
    stats = res.statistics()
    assert stats["n_failed"] == res.n_failed
    assert stats["failed_by_status"] == counts
    assert stats["impact_speed_mps"]["n"] == N - res.n_failed
    # Reached before the end: apex; never reached: impact.
    bad = ~res.ok
    assert np.isfinite(res["apex_alt_m"][bad]).all()
    assert np.isnan(res["impact_downrange_m"][bad]).all()


def test_invalid_dispersed_input_is_a_row_with_its_message() -> None:
    deltas = [-2000.0 if i % 4 == 0 else 0.0 for i in range(40)]
    disp = [Dispersion("forebody.structure_mass_kg", Samples(deltas))]
    mc = MonteCarlo(dispersions=disp, seed=0)
    res = mc.run(40, threads=2, chunk_size=15)
    assert res.failed_by_status() == {"invalid_input": 10}
    bad = np.flatnonzero(~res.ok)
    assert list(bad) == list(range(0, 40, 4))
    for i in bad:
        assert "structure_mass_kg" in res["message"][i]
        assert res["forebody.structure_mass_kg"][i] == -960.0
    assert res.failures()[0][:2] == (0, "invalid_input")


# ---------------------------------------------------------------------------------------------
# Files and resume


@pytest.fixture(params=["parquet", "npz"])
def fmt(request: pytest.FixtureRequest) -> str:
    """Each store format (Parquet only where pyarrow is installed)."""
    if request.param == "parquet":
        pytest.importorskip("pyarrow")
    return str(request.param)


def test_streamed_files_match_memory(
    tmp_path: Path, mc: MonteCarlo, reference: MonteCarloResult, fmt: str
) -> None:
    out = tmp_path / "run"
    res = mc.run(N, threads=2, chunk_size=50, out=out, fmt=fmt)
    assert_same(res, reference)
    assert (out / f"results.{fmt}").exists()
    assert (out / "manifest.json").exists()
    assert not list(out.glob("chunk-*"))
    loaded = load_results(out)
    assert_same(loaded, reference)
    # A single-file output.
    f = tmp_path / f"single.{fmt}"
    res = mc.run(N, threads=2, chunk_size=50, out=f)
    assert f.exists() and not (tmp_path / f"single.{fmt}.parts").exists()
    assert_same(load_results(f), reference)
    # Manifest holds what rerun needs.
    assert load_results(f).rerun(3).summary()["impact_time_s"] == reference["impact_time_s"][3]


def test_npz_keeps_failure_messages(tmp_path: Path) -> None:
    deltas = [-2000.0 if i % 3 == 0 else 0.0 for i in range(12)]
    mc = MonteCarlo(dispersions=[Dispersion("forebody.structure_mass_kg", Samples(deltas))])
    mem = mc.run(12, threads=2)
    res = mc.run(12, threads=2, chunk_size=5, out=tmp_path / "m.npz")
    assert_same(res, mem)
    assert_same(load_results(tmp_path / "m.npz"), mem)


class Stop(Exception):
    pass


def _stop_after(k: int):  # type: ignore[no-untyped-def]
    calls = []

    def cb(done: int, n: int) -> None:
        calls.append(done)
        if len(calls) == k:
            raise Stop

    return cb


def test_interrupted_run_resumes_to_the_same_results(
    tmp_path: Path, mc: MonteCarlo, reference: MonteCarloResult, fmt: str
) -> None:
    out = tmp_path / "run"
    with pytest.raises(Stop):
        mc.run(N, threads=2, chunk_size=30, out=out, fmt=fmt, on_chunk=_stop_after(2))
    chunks = sorted(out.glob("chunk-*"))
    assert len(chunks) == 2
    # A partial run can be loaded as it stands.
    assert load_results(out).n == 60
    done = []
    res = mc.run(
        N, threads=1, chunk_size=45, out=out, fmt=fmt, on_chunk=lambda d, n: done.append(d)
    )
    assert done[0] == 60 + 45  # only the missing samples ran
    assert res.n_run == N - 60
    assert_same(res, reference)
    # Resuming a complete run runs nothing.
    res = mc.run(N, out=out, on_chunk=lambda d, n: pytest.fail("nothing to run"))
    assert_same(res, reference)
    # Extending it runs only the new samples.
    longer = mc.run(N + 20, threads=2, chunk_size=50, out=out)
    assert longer.n_run == 20
    assert_same(longer, mc.run(N + 20, threads=2))


def test_resume_after_lost_chunks(tmp_path: Path, mc: MonteCarlo, reference: MonteCarloResult):
    out = tmp_path / "run.parquet" if _have_pyarrow() else tmp_path / "run.npz"
    with pytest.raises(Stop):
        mc.run(N, threads=2, chunk_size=20, out=out, on_chunk=_stop_after(4))
    parts = out.with_name(out.name + ".parts")
    chunks = sorted(parts.glob("chunk-*"))
    assert len(chunks) == 4
    chunks[-1].unlink()  # as if the process died while writing the last chunk
    chunks[1].unlink()
    # A temporary file of another run (another pid) is not this run's to delete.
    foreign = parts / ".chunk-000000000020-000000020.parquet.tmp-1-x"
    foreign.write_bytes(b"garbage")
    res = mc.run(N, threads=2, chunk_size=20, out=out)
    assert_same(res, reference)
    assert [f.name for f in parts.iterdir()] == [foreign.name]
    foreign.unlink()
    # Without it the emptied parts directory goes away after the merge.
    res = mc.run(N + 20, threads=2, chunk_size=20, out=out)
    assert res.n_run == 20 and not parts.exists()


# ---------------------------------------------------------------------------------------------
# Damaged results and concurrent writers (issue 11 item 5)


def _stopped(mc: MonteCarlo, out: Path, fmt: str, k: int = 4) -> list[Path]:
    """A run of N samples in chunks of 20, stopped after ``k`` chunks; its chunk files."""
    with pytest.raises(Stop):
        mc.run(N, threads=2, chunk_size=20, out=out, fmt=fmt, on_chunk=_stop_after(k))
    chunks = sorted(out.glob("chunk-*"))
    assert len(chunks) == k
    return chunks


def _fmt(fmt: str) -> str:
    if fmt == "parquet":
        pytest.importorskip("pyarrow")
    return fmt


def _resume_logged(mc: MonteCarlo, out: Path, n: int = N, **kw):  # type: ignore[no-untyped-def]
    """Resumes the run; returns the result and the ordered log of warnings and chunks."""
    import warnings

    log: list[tuple[str, str]] = []
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda msg, cat, *a, **k: log.append((cat.__name__, str(msg)))
        res = mc.run(
            n,
            threads=2,
            chunk_size=20,
            out=out,
            on_chunk=lambda done, total: log.append(("chunk", str(done))),
            **kw,
        )
    return res, log


def test_flipped_bytes_in_a_chunk_are_named_and_run_again_first(
    tmp_path: Path, mc: MonteCarlo, reference: MonteCarloResult, fmt: str
) -> None:
    # (a) 64 bytes flipped in a chunk: the resume used to merge 9 silently wrong rows.
    out = tmp_path / "run"
    chunks = _stopped(mc, out, _fmt(fmt))
    data = bytearray(chunks[1].read_bytes())
    mid = len(data) // 2
    data[mid : mid + 64] = bytes(b ^ 0xFF for b in data[mid : mid + 64])
    chunks[1].write_bytes(bytes(data))
    res, log = _resume_logged(mc, out)
    assert_same(res, reference)
    warned = [m for c, m in log if c == "DamagedResultsWarning"]
    assert len(warned) == 1 and str(chunks[1]) in warned[0] and "checksum mismatch" in warned[0]
    assert log[0][0] == "DamagedResultsWarning"  # before any sampling
    assert all(c == "chunk" for c, _ in log[1:])
    assert res.n_run == N - 60  # the damaged chunk and the two never run


def test_a_chunk_copied_over_another_is_named_and_run_again(
    tmp_path: Path, mc: MonteCarlo, reference: MonteCarloResult
) -> None:
    # (b) chunk 0 copied over another (the resume used to hold index 0..19 twice), and a copy
    # under a name the manifest never recorded.
    out = tmp_path / "run"
    chunks = _stopped(mc, out, "npz")
    chunks[3].write_bytes(chunks[0].read_bytes())
    stray = out / "chunk-000000000100-000000020.npz"
    stray.write_bytes(chunks[0].read_bytes())
    res, log = _resume_logged(mc, out)
    assert_same(res, reference)
    assert list(res["index"]) == list(range(N))
    warned = sorted(m for c, m in log if c == "DamagedResultsWarning")
    assert len(warned) == 2
    assert str(chunks[3]) in warned[0] and "holds 20 rows 0..19, not rows 60..79" in warned[0]
    assert str(stray) in warned[1] and "not recorded in the manifest" in warned[1]
    assert [c for c, _ in log[:2]] == ["DamagedResultsWarning"] * 2


def test_a_truncated_chunk_is_named_before_sampling_and_stays_repaired(
    tmp_path: Path, mc: MonteCarlo, reference: MonteCarloResult, fmt: str
) -> None:
    # (c) a truncated chunk: the error used to come only after the other chunks had run, did
    # not name the file, and came back on every resume.
    import warnings

    out = tmp_path / "run"
    chunks = _stopped(mc, out, _fmt(fmt))
    chunks[2].write_bytes(chunks[2].read_bytes()[:300])
    res, log = _resume_logged(mc, out)
    assert_same(res, reference)
    assert log[0][0] == "DamagedResultsWarning" and str(chunks[2]) in log[0][1]
    assert "rows 40..59 will be run again" in log[0][1]
    with warnings.catch_warnings():
        warnings.simplefilter("error", DamagedResultsWarning)
        again = mc.run(N, out=out, on_chunk=lambda d, n: pytest.fail("nothing to run"))
    assert_same(again, reference)


def test_a_damaged_merged_file_is_run_again(
    tmp_path: Path, mc: MonteCarlo, reference: MonteCarloResult
) -> None:
    out = tmp_path / "run"
    mc.run(N, threads=2, chunk_size=40, out=out, fmt="npz")
    final = out / "results.npz"
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["final"]["sha256"] == hashlib.sha256(final.read_bytes()).hexdigest()
    assert manifest["chunks"] == {}
    data = bytearray(final.read_bytes())
    data[-200:-100] = bytes(100)
    final.write_bytes(bytes(data))
    res, log = _resume_logged(mc, out, N + 20)
    assert log[0][0] == "DamagedResultsWarning" and str(final) in log[0][1]
    assert res.n_run == N + 20
    assert_same(res, mc.run(N + 20, threads=2))


def test_a_damaged_manifest_stops_at_once_naming_it(tmp_path: Path, mc: MonteCarlo) -> None:
    out = tmp_path / "run"
    chunks = _stopped(mc, out, "npz")
    before = {c.name: c.read_bytes() for c in chunks}
    (out / "manifest.json").write_text('{"hash": ')
    with pytest.raises(DamagedResultsError) as info:
        mc.run(N, out=out, on_chunk=lambda d, n: pytest.fail("nothing may run"))
    assert info.value.path == str(out / "manifest.json")
    assert "manifest.json" in str(info.value) and "--no-resume" in str(info.value)
    assert {c.name: c.read_bytes() for c in sorted(out.glob("chunk-*"))} == before
    # A missing manifest beside chunks cannot be verified either.
    (out / "manifest.json").unlink()
    with pytest.raises(DamagedResultsError, match="manifest is missing"):
        mc.run(N, out=out)
    # resume=False starts over.
    assert mc.run(30, threads=2, out=out, resume=False).n_run == 30


def test_load_results_names_a_damaged_chunk(tmp_path: Path, mc: MonteCarlo) -> None:
    out = tmp_path / "run"
    chunks = _stopped(mc, out, "npz")
    assert load_results(out).n == 80
    chunks[1].write_bytes(chunks[1].read_bytes()[:-10])
    with pytest.raises(DamagedResultsError) as info:
        load_results(out)
    assert info.value.path == str(chunks[1])


def test_a_second_writer_is_refused_while_the_folder_is_locked(
    tmp_path: Path, mc: MonteCarlo
) -> None:
    # (d) two writers on one output used to both succeed, leaving a stray chunk.
    out = tmp_path / "run"
    mc.run(40, threads=2, chunk_size=20, out=out)
    before = sorted((p.name, p.read_bytes()) for p in out.iterdir())
    with hold_lock(out) as pid:
        for kwargs in ({}, {"resume": False}):
            with pytest.raises(OutputInUseError) as info:
                mc.run(60, out=out, on_chunk=lambda d, n: pytest.fail("nothing may run"), **kwargs)
            assert info.value.pid == pid and info.value.path == str(out)
            assert f"pid {pid}" in str(info.value) and "in use" in str(info.value)
        # Nothing of the folder was touched (the lock file is the holder's).
        after = sorted((p.name, p.read_bytes()) for p in out.iterdir() if p.name != LOCK_FILE)
        assert after == before
    # Once it lets go, the run goes ahead, and lets go of the lock itself when done.
    assert mc.run(60, threads=2, chunk_size=20, out=out).n_run == 20
    assert not (out / LOCK_FILE).exists()


def test_the_lock_is_released_when_a_run_stops(tmp_path: Path, mc: MonteCarlo) -> None:
    out = tmp_path / "run.npz"
    with pytest.raises(Stop):
        mc.run(N, chunk_size=20, out=out, on_chunk=_stop_after(1))
    parts = out.with_name(out.name + ".parts")
    assert not (parts / LOCK_FILE).exists()
    with hold_lock(parts):
        with pytest.raises(OutputInUseError):
            mc.run(N, out=out)
    assert mc.run(N, threads=2, chunk_size=20, out=out).n_run == N - 20


def test_resume_with_other_inputs_is_refused(tmp_path: Path, mc: MonteCarlo) -> None:
    out = tmp_path / "run"
    mc.run(30, threads=2, out=out)
    other = MonteCarlo(seed=8)
    with pytest.raises(ChutesimError, match="different study"):
        other.run(30, out=out)
    with pytest.raises(ChutesimError):
        MonteCarlo(seed=7, rtol=1e-7).run(30, out=out)
    # resume=False starts over.
    res = other.run(30, threads=2, out=out, resume=False)
    assert_same(res, other.run(30, threads=2))
    assert json.loads((out / "manifest.json").read_text())["seed"] == 8


def test_loaded_result_reads_a_replaced_file_afresh(tmp_path: Path, mc: MonteCarlo) -> None:
    # A loaded result keeps its file's parsed Parquet footer between column reads; when the
    # file is replaced (a new run into the same place) the footer is parsed again.
    if not _have_pyarrow():
        pytest.skip("needs pyarrow")
    out = tmp_path / "run"
    mc.run(60, threads=2, chunk_size=20, out=out)
    res = load_results(out)
    first = res._reader.column("apex_alt_m")
    assert first.tobytes() == mc.run(60, threads=2)["apex_alt_m"].tobytes()
    other = MonteCarlo(seed=8)
    other.run(60, threads=2, chunk_size=30, out=out, resume=False)
    again = res._reader.column("apex_alt_m")
    assert again.tobytes() == other.run(60, threads=2)["apex_alt_m"].tobytes()
    assert again.tobytes() != first.tobytes()


def _have_pyarrow() -> bool:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    return True


# ---------------------------------------------------------------------------------------------
# Statistics, sensitivity, convergence, plots


def test_statistics_agree_with_numpy(reference: MonteCarloResult, mc: MonteCarlo) -> None:
    s = reference.statistics()
    ok = reference.ok
    v = reference["impact_speed_mps"][ok]
    d = s["impact_speed_mps"]
    assert d["n"] == v.size
    assert d["mean"] == pytest.approx(np.mean(v), rel=1e-12)
    assert d["std"] == pytest.approx(np.std(v, ddof=1), rel=1e-12)
    assert d["p99"] == pytest.approx(np.percentile(v, 99), rel=1e-12)
    lo, hi = d["mean_ci"]
    assert lo < d["mean"] < hi
    x, y = reference["impact_downrange_m"][ok], reference["impact_crossrange_m"][ok]
    r = np.hypot(x - x.mean(), y - y.mean())
    assert s["cep50_m"] == pytest.approx(np.quantile(r, 0.5))
    assert s["cep90_m"] == pytest.approx(np.quantile(r, 0.9))
    aim = mc.aim
    assert aim is not None and s["aim_m"] == list(aim)
    assert aim[0] == mc.nominal()["impact_downrange_m"]
    ra = np.hypot(x - aim[0], y - aim[1])
    assert s["cep50_aim_m"] == pytest.approx(np.quantile(ra, 0.5))
    assert s["cep90_aim_m"] == pytest.approx(np.quantile(ra, 0.9))
    ell = s["footprint"]["ellipses"]
    assert set(ell) == {"1sigma", "2sigma", "3sigma"}
    assert ell["3sigma"]["semi_major_m"] == pytest.approx(3 * ell["1sigma"]["semi_major_m"])
    assert s["apex_alt_m"]["mean"] == pytest.approx(np.mean(reference["apex_alt_m"][ok]))
    assert s["n"] == N and s["n_failed"] == 0
    lo, hi = s["cep50_ci_m"]
    assert lo <= s["cep50_m"] <= hi
    json.dumps(s)  # plain Python values


_STATISTICS_KEYS = {
    "n",
    "n_ok",
    "n_failed",
    "failed_by_status",
    "n_kept_out",
    "kept_out_by_warning",
    "warnings",
    "seed",
    "aim_m",
    "aim_basis",
    "cep50_m",
    "cep90_m",
    "cep50_aim_m",
    "cep90_aim_m",
    "mean_miss_m",
    "cep50_ci_m",
    "footprint",
    "wall_time_s",
    "samples_per_s",
}
_DESCRIBE_KEYS = {"n", "mean", "std", "min", "max", "p1", "p5", "p50", "p95", "p99"}
_CI_OUTPUTS = ("impact_downrange_m", "impact_crossrange_m", "impact_speed_mps", "apex_alt_m")


def _order_statistic_median_ci(v: np.ndarray, level: float) -> tuple[float, float]:
    """The order-statistic CI of the median, by a full sort (independent of quantile_ci)."""
    from scipy import stats

    n = v.size
    srt = np.sort(v)
    lo_rank = int(stats.binom.ppf((1 - level) / 2, n, 0.5))
    hi_rank = int(stats.binom.ppf((1 + level) / 2, n, 0.5)) + 1
    return float(srt[lo_rank - 1]), float(srt[hi_rank - 1])


def _t_mean_ci(v: np.ndarray, level: float) -> tuple[float, float]:
    from scipy import stats

    half = stats.t.ppf((1 + level) / 2, v.size - 1) * np.std(v, ddof=1) / math.sqrt(v.size)
    return float(np.mean(v) - half), float(np.mean(v) + half)


def test_statistics_keys_and_intervals(reference: MonteCarloResult) -> None:
    s = reference.statistics()
    assert set(s) == _STATISTICS_KEYS | set(reference.output_names)
    for name in reference.output_names:
        want = _DESCRIBE_KEYS | ({"mean_ci"} if name in _CI_OUTPUTS else set())
        # No rated strength and no deployment in the default: all NaN.
        nan_in_default = (
            ".margin_of_safety",
            ".deploy_time_s",
            ".peak_snatch_force_n",
            ".snatch_is_estimate",
            ".snatch_margin_of_safety",
        )
        if name.endswith(nan_in_default):
            want = {"n"}
        assert set(s[name]) == want, name
    ok = reference.ok
    x, y = reference["impact_downrange_m"][ok], reference["impact_crossrange_m"][ok]
    r = np.hypot(x - x.mean(), y - y.mean())
    assert s["cep50_ci_m"] == pytest.approx(_order_statistic_median_ci(r, 0.95), rel=1e-12)
    v = reference["impact_speed_mps"][ok]
    assert s["impact_speed_mps"]["mean_ci"] == pytest.approx(_t_mean_ci(v, 0.95), rel=1e-12)
    s90 = reference.statistics(level=0.9)
    assert s90["cep50_ci_m"] == pytest.approx(_order_statistic_median_ci(r, 0.9), rel=1e-12)
    lo, hi = s["impact_speed_mps"]["mean_ci"]
    lo90, hi90 = s90["impact_speed_mps"]["mean_ci"]
    assert lo < lo90 < hi90 < hi


def test_statistics_n_resamples_is_ignored_with_a_warning(reference: MonteCarloResult) -> None:
    with pytest.warns(DeprecationWarning, match="n_resamples"):
        s = reference.statistics(n_resamples=50)
    assert s["cep50_ci_m"] == reference.statistics()["cep50_ci_m"]


def _synthetic(reference: MonteCarloResult, n: int, seed: int = 0) -> MonteCarloResult:
    """A result of ``n`` rows: the reference rows resampled, every float output jittered by
    5 % of its standard deviation (no ties); a few rows marked failed."""
    from chutesim.mc.store import MemoryReader

    rng = np.random.default_rng(seed)
    rows = rng.integers(0, reference.n, n)
    cols: dict[str, np.ndarray] = {"index": np.arange(n, dtype=np.int64)}
    status = reference["status"][rows].copy()
    status[rng.integers(0, n, 50)] = STATUS_NAMES.index("time_limit")
    cols["status"] = status
    cols["n_steps"] = reference["n_steps"][rows]
    cols["warning_flags"] = reference["warning_flags"][rows]
    cols["message"] = np.where(status == 0, "", "time limit").astype(object)
    for name in reference.input_names + reference.output_names:
        v = reference[name][rows]
        finite = np.isfinite(v)
        sd = float(np.std(v[finite])) if finite.any() else 0.0
        cols[name] = v + 0.05 * sd * rng.standard_normal(n)
    return MonteCarloResult(MemoryReader(cols, n), reference.manifest, study=reference.study)


def test_statistics_of_a_large_result_match_direct_computation(
    reference: MonteCarloResult,
) -> None:
    res = _synthetic(reference, 200_000)
    s = res.statistics()
    ok = res.ok
    assert s["n"] == 200_000 and s["n_failed"] == 200_000 - int(ok.sum()) > 0
    x, y = res["impact_downrange_m"][ok], res["impact_crossrange_m"][ok]
    r = np.hypot(x - x.mean(), y - y.mean())
    low, high = _order_statistic_median_ci(r, 0.95)
    assert s["cep50_ci_m"] == [low, high]  # the order statistics themselves, exactly
    assert s["cep50_m"] == pytest.approx(np.median(r), rel=1e-12)
    assert low < s["cep50_m"] < high
    # About 2 * 1.96 * sqrt(n) / 2 ranks wide: a narrow interval, a fraction of a percent.
    assert 0.0 < (high - low) / s["cep50_m"] < 0.02
    for name in _CI_OUTPUTS:
        v = res[name][ok]
        assert s[name]["mean_ci"] == pytest.approx(_t_mean_ci(v, 0.95), rel=1e-12), name
        assert s[name]["p99"] == pytest.approx(np.percentile(v, 99), rel=1e-12), name
        assert s[name]["std"] == pytest.approx(np.std(v, ddof=1), rel=1e-12), name


def test_statistics_and_sensitivity_hold_one_column_at_a_time(
    tmp_path: Path, mc: MonteCarlo, reference: MonteCarloResult
) -> None:
    mc.run(N, threads=2, chunk_size=50, out=tmp_path / "run")
    res = load_results(tmp_path / "run")
    s = res.statistics()
    # Only the footprint's columns (and the status) stay cached; the outputs were read,
    # summarised and dropped one by one.
    assert set(res._cache) <= {"status", "impact_downrange_m", "impact_crossrange_m"}
    want = reference.statistics()
    for key in ("wall_time_s", "samples_per_s"):
        s.pop(key), want.pop(key)
    assert s == want
    # sensitivity() takes the first max_n rows of every column without caching them.
    sens = res.sensitivity(max_n=100)
    assert set(res._cache) <= {"status", "impact_downrange_m", "impact_crossrange_m"}
    assert sens == reference.sensitivity(max_n=100)


def test_sensitivity(reference: MonteCarloResult) -> None:
    sens = reference.sensitivity()
    # The wind's direction by its north and east components (chutesim.mc.circular).
    toward = "environment.wind_perturbation.toward_deg"
    assert set(sens) == (set(reference.input_names) - {toward}) | {
        f"{toward}:north",
        f"{toward}:east",
    }
    row = sens["environment.temperature_offset_k"]
    assert "impact_downrange_m" in row
    assert all(-1.0 <= v <= 1.0 for r in sens.values() for v in r.values())
    # Stage-2 line-stretch time follows the release-event time exactly.
    assert sens["events.stage1_cut_away.trigger.t_s"]["descent.line_stretch_time_s"] > 0.99


def test_run_until_converged(mc: MonteCarlo) -> None:
    res = mc.run_until_converged(
        "impact_speed_mps", tol=0.15, min_n=40, step=40, max_n=400, threads=2, chunk_size=40
    )
    conv = res.convergence
    assert conv is not None and conv["converged"]
    assert conv["half_width"] <= 0.15
    assert res.n == conv["n"] == conv["history"][-1]["n"]
    assert [h["n"] for h in conv["history"]] == list(range(40, res.n + 1, 40))
    # The half width is the exact interval's for the mean and quantiles (t, order statistics).
    ok = res.column("impact_speed_mps")[res.ok]
    low, high = st.mean_ci(ok)
    assert conv["half_width"] == pytest.approx(0.5 * (high - low), rel=1e-12)
    med = mc.run_until_converged(
        "impact_speed_mps", statistic="p90", tol=10.0, min_n=40, max_n=40, chunk_size=40
    )
    low, high = st.quantile_ci(med.column("impact_speed_mps")[med.ok], 0.9)
    assert med.convergence["half_width"] == pytest.approx(0.5 * (high - low))  # type: ignore[index]
    # Not reached within max_n.
    res = mc.run_until_converged("apex_alt_m", tol=1e-6, min_n=30, step=30, max_n=60, threads=2)
    assert not res.convergence["converged"] and res.n == 60  # type: ignore[index]
    # Same rows as a plain run.
    assert_same(res, mc.run(60, threads=2))


def test_plots_and_pandas(tmp_path: Path, reference: MonteCarloResult) -> None:
    paths = reference.save_plots(tmp_path / "plots")
    for name in ("footprint", "histograms", "tornado"):
        p = tmp_path / "plots" / f"{name}.png"
        assert paths[name] == p and p.stat().st_size > 1000
    df = reference.to_pandas()
    assert len(df) == N
    assert (df["status_name"] == "impact").all()
    assert df["release.mach"].to_numpy().tobytes() == reference["release.mach"].tobytes()


def test_result_columns_are_arrays(reference: MonteCarloResult) -> None:
    for name in reference.columns:
        assert isinstance(reference[name], np.ndarray)
    assert reference["status"].dtype == np.uint8
    assert reference["index"].dtype == np.int64
    with pytest.raises(KeyError):
        reference["nope"]


def test_batch_binding_directly(default_scenario) -> None:
    sc = default_scenario
    disp = Dispersions([Dispersion("release.mach", Normal(std=0.01))])
    raw = _core.run_batch(sc.to_json(), disp.to_json(), 5, 10, 4, threads=2)
    assert list(raw["index"]) == [10, 11, 12, 13]
    assert raw["input_names"] == ["release.mach"]
    assert "descent.peak_riser_force_n" in raw["output_names"]
    assert raw["message"] == ["", "", "", ""]
    text = _core.sample_scenario(sc.to_json(), disp.to_json(), 5, 11)
    assert json.loads(text)["release"]["mach"] == raw["inputs"]["release.mach"][1]
    with pytest.raises(DispersionError):
        _core.validate_dispersions(sc.to_json(), '{"dispersions": [{"path": "x.y"}]}')
    with pytest.raises(ValueError):
        MonteCarlo(dispersions=disp).run(10, threads=0)


def test_wind_profiles_as_joint_samples_and_table_scaling() -> None:
    north = [[1.0, 2.0, 3.0], [0.0, -1.0, -2.0], [5.0, 5.0, 5.0]]
    east = [[0.5, 0.5, 0.5], [1.0, 2.0, 4.0], [-3.0, 0.0, 3.0]]
    disp = Dispersions(
        [
            Dispersion(
                "environment.wind.north_mps", Samples(north, "random", group="w"), "absolute"
            ),
            Dispersion("environment.wind.east_mps", Samples(east, "random", group="w"), "absolute"),
            Dispersion("forebody.aero.ca", Normal(std=0.05), "scale", name="ca_table_scale"),
        ],
        setup={
            "environment.wind": {
                "alt_m": [0.0, 100.0, 1000.0],
                "north_mps": [0.0, 0.0, 0.0],
                "east_mps": [0.0, 0.0, 0.0],
            }
        },
    )
    mc = MonteCarlo(dispersions=disp, seed=4)
    res = mc.run(12, threads=2)
    assert res.n_failed == 0
    rows = res["environment.wind.north_mps"]
    assert set(rows) <= {0.0, 1.0, 2.0} and len(set(rows)) > 1
    assert (rows == res["environment.wind.east_mps"]).all()  # same row for the group
    base = mc.scenario.forebody.aero.ca
    for i in (0, 5):
        sc = mc.sample_scenario(i)
        r = int(rows[i])
        assert list(sc.environment.wind.north_mps) == north[r]
        assert list(sc.environment.wind.east_mps) == east[r]
        factor = res["ca_table_scale"][i]
        np.testing.assert_allclose(sc.forebody.aero.ca, base * factor, rtol=1e-15)
    assert mc.rerun(5).summary()["impact_downrange_m"] == res["impact_downrange_m"][5]


def test_rerun_beyond_the_results_warns_and_still_flies() -> None:
    mc = MonteCarlo(seed=7)
    assert mc.rerun(50, dt_out=1.0).ok  # no run yet: any sample, silently
    res = mc.run(5, threads=1)
    with pytest.warns(UserWarning, match=r"rerun\(5\): the results hold samples 0\.\.4 \(5\)"):
        beyond = mc.rerun(5, dt_out=1.0)
    assert beyond.summary()["impact_time_s"] == mc.run(6, threads=1)["impact_time_s"][5]
    with pytest.warns(UserWarning, match=r"rerun\(9\): the results hold samples 0\.\.4"):
        res.rerun(9, dt_out=1.0)
    mc.rerun(4, dt_out=1.0)  # a row: no warning (warnings are errors here)
    res.rerun(4, dt_out=1.0)

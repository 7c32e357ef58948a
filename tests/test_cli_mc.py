"""``chutesim mc``: the Monte Carlo command line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import pytest
from lock_holder import hold_lock

from chutesim.cli import mc as cli_mc


def _main() -> Callable[[list[str]], int]:
    try:
        from chutesim.cli.app import main
    except ImportError:  # the main CLI is optional here
        return cli_mc.main
    return lambda argv: main(["mc", *argv])


main = _main()


def test_json_output_has_the_statistics(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["-n", "60", "--seed", "3", "--threads", "2", "--chunk-size", "25", "--json"]) == 0
    out, err = capsys.readouterr()
    lines = [line for line in out.splitlines() if line.strip()]
    assert len(lines) == 1
    stats = json.loads(lines[0])
    for key in (
        "n",
        "n_failed",
        "failed_by_status",
        "cep50_m",
        "cep90_m",
        "wall_time_s",
        "samples_per_s",
    ):
        assert key in stats, key
    assert stats["n"] == 60
    assert stats["n_failed"] == 0 and stats["failed_by_status"] == {}
    for key in ("mean", "std", "p99"):
        assert isinstance(stats["impact_speed_mps"][key], float)
    for key in ("mean", "std"):
        assert isinstance(stats["apex_alt_m"][key], float)
    assert stats["cep90_m"] > stats["cep50_m"] > 0
    assert stats["samples_per_s"] > 0
    lo, hi = stats["cep50_ci_m"]  # order-statistic interval of the CEP50
    assert lo <= stats["cep50_m"] <= hi
    lo, hi = stats["impact_speed_mps"]["mean_ci"]  # Student t
    assert lo < stats["impact_speed_mps"]["mean"] < hi


def test_same_seed_same_statistics(capsys: pytest.CaptureFixture[str]) -> None:
    runs = []
    for threads in ("1", "2"):
        assert main(["-n", "30", "--seed", "9", "--threads", threads, "--json"]) == 0
        stats = json.loads(capsys.readouterr().out)
        runs.append({k: v for k, v in stats.items() if k not in ("wall_time_s", "samples_per_s")})
    assert runs[0] == runs[1]


def test_table_output_out_and_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "res"
    plots = tmp_path / "plots"
    code = main(
        [
            "-n",
            "40",
            "--threads",
            "2",
            "--out",
            str(out),
            "--plots",
            str(plots),
            "--chunk-size",
            "20",
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "CEP50" in text and "impact_speed_mps" in text
    for name in ("footprint.png", "histograms.png", "tornado.png"):
        assert (plots / name).stat().st_size > 1000
    assert (out / "manifest.json").exists()
    assert list(out.glob("results.*"))


def test_scenario_and_dispersion_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    from chutesim import Scenario
    from chutesim.mc.dispersions import Dispersion, Dispersions, Normal, Uniform

    scen = Scenario.write_default(tmp_path / "scen")
    disp = Dispersions(
        [
            Dispersion("release.mach", Normal(std=0.01)),
            Dispersion("end.t_max_s", Uniform(13.0, 19.0), apply="absolute"),
        ]
    ).to_toml(tmp_path / "d.toml")
    out = tmp_path / "r.npz"
    code = main(
        [
            str(scen),
            "-n",
            "40",
            "--dispersions",
            str(disp),
            "--json",
            "--out",
            str(out),
            "--format",
            "npz",
        ]
    )
    assert code == 0
    stats = json.loads(capsys.readouterr().out)
    assert stats["n_failed"] > 0
    assert set(stats["failed_by_status"]) == {"time_limit"}
    assert out.exists()


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["nope.toml", "-n", "5"], "nope.toml"),
        (["-n", "5", "--dispersions", "missing.toml"], "missing.toml"),
    ],
)
def test_user_errors_exit_2_with_one_line(
    argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert needle in err


def test_bad_dispersion_parameters_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[dispersions]]\npath = "release.mach"\ndist = "uniform"\nlow = 2\nhigh = 1\n')
    assert main(["-n", "5", "--dispersions", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "release.mach" in err
    bad.write_text('[[dispersions]]\npath = "release.mach_number"\ndist = "normal"\nstd = 1\n')
    assert main(["-n", "5", "--dispersions", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "release.mach_number" in err


def test_bad_arguments_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    try:
        code = main(["-n", "0"])
    except SystemExit as exc:  # argparse's own exit when run standalone
        code = int(exc.code or 0)
    assert code == 2


def test_resume_refused_for_other_inputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    out = tmp_path / "res"
    assert main(["-n", "20", "--seed", "1", "--out", str(out), "--json"]) == 0
    capsys.readouterr()
    assert main(["-n", "20", "--seed", "2", "--out", str(out), "--json"]) == 2
    assert "different study" in capsys.readouterr().err
    assert main(["-n", "20", "--seed", "2", "--out", str(out), "--json", "--no-resume"]) == 0


def test_setup_changes_are_printed_before_running_and_recorded(
    default_scenario, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    disp = tmp_path / "d.toml"
    disp.write_text(
        '[setup]\n"roll_control.active_at_release" = true\n'
        '"environment.wind" = { alt_m = [0.0, 1000.0], north_mps = [0.0, 0.0], '
        "east_mps = [10.0, 10.0] }\n"
        '[[setup_events]]\nname = "roll_control_off"\n'
        'trigger = { kind = "after_event", event = "stage1_cut_away", dt_s = 0.0 }\n'
        'action = { kind = "roll_control_off" }\n'
        '[[dispersions]]\npath = "release.mach"\ndist = "normal"\nstd = 0.01\n'
    )
    out = tmp_path / "res"
    argv = ["-n", "8", "--dispersions", str(disp), "--out", str(out), "--chunk-size", "4"]
    assert main(argv) == 0
    text = capsys.readouterr().out.splitlines()
    setup = [line for line in text if line.startswith("chutesim mc: setup: ")]
    from chutesim.mc.dispersions import Dispersions

    want = Dispersions.from_toml(disp).setup_changes(default_scenario)
    assert len(want) == 3
    assert setup == [f"chutesim mc: setup: {c}" for c in want]
    assert text[:3] == setup  # printed first, before the summary
    assert setup[0] == "chutesim mc: setup: roll_control.active_at_release: false -> true"
    assert setup[1].startswith("chutesim mc: setup: environment.wind: (unset) -> {")
    assert setup[2].startswith("chutesim mc: setup: events.roll_control_off: (unset) -> {")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["setup_changes"] == [c.to_dict() for c in want]
    # With --json: the lines go to stderr, the object lists the changes.
    assert main([*argv, "--json", "--no-resume"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["setup_changes"] == [c.to_dict() for c in want]
    assert [line for line in captured.err.splitlines() if "setup:" in line] == setup


def _messages(err: str) -> list[str]:
    """stderr lines other than the setup changes printed before every run and the line that
    says what a resume found."""
    info = ("chutesim mc: setup: ", "chutesim mc: resuming ")
    return [ln for ln in err.strip().splitlines() if not ln.startswith(info)]


def test_default_set_prints_its_setup_changes(capsys: pytest.CaptureFixture[str]) -> None:
    # The default study turns roll control on (the reference vehicle's dispersion studies):
    # said before running, and recorded.
    assert main(["-n", "4", "--json"]) == 0
    captured = capsys.readouterr()
    changes = json.loads(captured.out)["setup_changes"]
    assert [c["path"] for c in changes] == [
        "roll_control.active_at_release",
        "events.roll_control_off",
    ]
    assert "chutesim mc: setup: roll_control.active_at_release: false -> true" in captured.err


def _stopped_run(out: Path, n: int, chunk_size: int, k: int) -> list[Path]:
    """A run of the CLI's default study (seed 0) stopped after ``k`` chunks."""
    from chutesim.mc import MonteCarlo

    class Stop(Exception):
        pass

    def stop(done: int, total: int) -> None:
        if done >= k * chunk_size:
            raise Stop

    with pytest.raises(Stop):
        MonteCarlo(seed=0).run(n, chunk_size=chunk_size, out=out, fmt="npz", on_chunk=stop)
    return sorted(out.glob("chunk-*"))


def test_a_damaged_chunk_is_named_on_one_line_and_run_again(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "res"
    chunks = _stopped_run(out, 40, 10, 3)
    chunks[1].write_bytes(chunks[1].read_bytes()[:-64])  # truncated
    argv = ["-n", "40", "--chunk-size", "10", "--out", str(out), "--json"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    lines = _messages(captured.err)
    assert len(lines) == 1
    lead = f"chutesim mc: warning: damaged Monte Carlo results file {chunks[1]}: "
    assert lines[0].startswith(lead)
    assert "rows 10..19 will be run again" in lines[0]
    # The damaged chunk is not counted as kept (stderr: stdout is the JSON).
    assert f"resuming {out}: 20 of 40 samples are there already" in captured.err
    assert json.loads(captured.out)["n"] == 40
    assert main(argv) == 0  # repaired: the next resume is clean
    assert _messages(capsys.readouterr().err) == []


def test_a_damaged_manifest_exits_2_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "res"
    _stopped_run(out, 40, 10, 2)
    (out / "manifest.json").write_text("not json")
    assert main(["-n", "40", "--chunk-size", "10", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(out / "manifest.json") in err and "--no-resume" in err
    assert main(["-n", "40", "--chunk-size", "10", "--out", str(out), "--no-resume"]) == 0


def test_a_second_writer_exits_2_naming_the_holder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "res"
    with hold_lock(out) as pid:
        assert main(["-n", "20", "--out", str(out), "--json"]) == 2
        err = "\n".join(_messages(capsys.readouterr().err))
        assert len(err.splitlines()) == 1
        assert "in use by another chutesim Monte Carlo run" in err
        assert f"pid {pid}" in err and str(out) in err
        assert not list(out.glob("chunk-*")) and not (out / "manifest.json").exists()
    assert main(["-n", "20", "--out", str(out), "--json"]) == 0

"""The command line's messages and output formats (issue 15, section 4): hints that name real
flags, interrupt and resume counts, a quiet broken pipe, plain help text, one-line errors,
units said once, files listed in order."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import pytest

import chutesim
from chutesim.cli import app as cli
from chutesim.cli import mc as cli_mc
from chutesim.mc import MonteCarlo
from chutesim.mc.executor import progress_bar
from chutesim.mc.study import PROGRESS_LABEL


def _one_error_line(err: str, prog: str = "chutesim") -> str:
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith(f"{prog}: error: ")
    return lines[0]


# ---------------------------------------------------------------- hints that point to something


def test_run_plots_onto_a_file_names_the_problem_not_force(tmp_path, capsys) -> None:
    target = tmp_path / "taken.png"
    target.write_text("x")
    assert cli.main(["run", "--plots", str(target)]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "not a directory" in line and "--force" not in line
    assert target.read_text() == "x"
    assert cli.main(["compare", "a.toml", "b.csv", "--plots", str(target)]) == 2  # same check


def test_init_overwrite_lists_files_sorted_with_the_flag(tmp_path, capsys) -> None:
    assert cli.main(["init", str(tmp_path / "d")]) == 0
    capsys.readouterr()
    assert cli.main(["init", str(tmp_path / "d")]) == 2
    line = _one_error_line(capsys.readouterr().err)
    listed = line.split("would overwrite ", 1)[1].split(" in ", 1)[0].split(", ")
    assert listed == sorted(listed) and "scenario.toml" in listed
    assert line.endswith("(use --force to overwrite)")  # init has --force
    with pytest.raises(FileExistsError) as exc:  # the library's own message too
        chutesim.Scenario.write_default(tmp_path / "d")
    names = str(exc.value).split("would overwrite ", 1)[1].split(" in ", 1)[0].split(", ")
    assert names == sorted(names) and len(names) >= 6


def test_resume_with_other_inputs_names_the_cli_flag(tmp_path, capsys) -> None:
    out = str(tmp_path / "run")
    assert cli.main(["mc", "-n", "10", "--out", out, "--no-progress"]) == 0
    capsys.readouterr()
    assert cli.main(["mc", "-n", "10", "--seed", "9", "--out", out]) == 2
    line = _one_error_line(capsys.readouterr().err, "chutesim mc")
    assert "run with --no-resume" in line


# ---------------------------------------------------------------- interrupt and resume


def test_interrupt_and_resume_say_how_many_samples(tmp_path, capsys, monkeypatch) -> None:
    out = str(tmp_path / "run")
    argv = ["mc", "-n", "50", "--chunk-size", "10", "--out", out, "--no-progress"]
    chunk = cli_mc._Tracker.chunk

    def stop_after_two(self, done: int, n: int) -> None:
        chunk(self, done, n)
        if done >= 20:
            raise KeyboardInterrupt

    monkeypatch.setattr(cli_mc._Tracker, "chunk", stop_after_two)
    assert cli.main(argv) == 130
    err = capsys.readouterr().err
    assert f"interrupted: 20 of 50 samples kept in {out}" in err
    assert "run the same command again to resume" in err and "larger -n extends" in err
    monkeypatch.setattr(cli_mc._Tracker, "chunk", chunk)
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert f"resuming {out}: 20 of 50 samples are there already; running the other 30" in printed
    assert "samples 50   ok 50" in printed
    assert cli.main([*argv[:2], "80", *argv[3:]]) == 0  # extend
    assert "50 of 80 samples are there already" in capsys.readouterr().out
    assert cli.main(argv[:2] + ["80"] + argv[3:]) == 0
    assert "all 80 samples are there already: nothing to run" in capsys.readouterr().out


def test_interrupt_without_out_says_nothing_was_kept(capsys, monkeypatch) -> None:
    def stop(self, done: int, n: int) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_mc._Tracker, "chunk", stop)
    assert cli.main(["mc", "-n", "20", "--chunk-size", "10", "--no-progress"]) == 130
    err = capsys.readouterr().err
    assert "interrupted: no samples kept" in err and "--out DIR" in err


# ---------------------------------------------------------------- error and help messages


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX pipes")
@pytest.mark.parametrize("argv", [["run"], ["run", "--json"], ["schema"]])
def test_a_reader_that_goes_away_is_no_error(argv) -> None:
    """`chutesim run | head`: the pipe closes; chutesim stops quietly (status 141, as a
    command killed by SIGPIPE), no 'Broken pipe' line."""
    with subprocess.Popen(
        [sys.executable, "-m", "chutesim", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    ) as proc:
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.close()
        err = proc.stderr.read().decode()
        proc.wait(timeout=120)
    assert err == "" and proc.returncode == 141


def test_mc_help_is_plain_text(capsys) -> None:
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["mc", "--help"])
    text = capsys.readouterr().out
    assert "``" not in text and "::" not in text and ":func:" not in text
    head = text.split("\n\n")[1]
    assert head.startswith("Run a Monte Carlo dispersion study")
    assert "--no-resume starts over" in text and "--report FILE.html" in text


def _subcommands() -> list[str]:
    import argparse

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return list(sub.choices)


@pytest.mark.parametrize("command", _subcommands())
def test_every_help_is_plain_text(capsys, command) -> None:
    # reStructuredText markup (``x``, :func:, `x`) reads as noise in a terminal.
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args([command, "--help"])
    text = capsys.readouterr().out
    assert "`" not in text and "::" not in text and ":func:" not in text, text


def test_sweep_help_says_what_the_param_forms_mean(capsys) -> None:
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["sweep", "--help"])
    head = capsys.readouterr().out.split("\n\n")[1]
    assert head.startswith("Fly a parameter sweep")


def test_to_pandas_without_pandas_says_how_to_install(default_scenario, monkeypatch) -> None:
    r = MonteCarlo(None, None, 0).run(3)
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas -> ImportError
    with pytest.raises(ImportError, match=r"to_pandas\(\) needs pandas.*pip install pandas"):
        r.to_pandas()
    t = chutesim.simulate(default_scenario)
    with pytest.raises(ImportError, match="pip install pandas"):
        t.to_pandas()


def test_design_results_to_pandas_without_pandas_say_how_to_install(monkeypatch) -> None:
    from chutesim.design import sobol_function, sweep

    sw = sweep(None, {"stages.descent.ct_scale": [0.9, 1.1]}, threads=1)
    sob = sobol_function(lambda x: x[:, 0], {"a": (0.0, 1.0), "b": (0.0, 1.0)}, n=8)
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas -> ImportError
    with pytest.raises(ImportError, match=r"SweepResult\.to_pandas\(\) needs pandas.*pip inst"):
        sw.to_pandas()
    with pytest.raises(ImportError, match=r"SobolResult\.to_pandas\(\) needs pandas.*pip inst"):
        sob.to_pandas()


def test_a_mistyped_table_is_one_short_line(tmp_path, capsys) -> None:
    chutesim.Scenario.write_default(tmp_path)
    text = (tmp_path / "scenario.toml").read_text().replace("[[stages]]", "[[stage]]")
    (tmp_path / "typo.toml").write_text(text)
    assert cli.main(["run", str(tmp_path / "typo.toml")]) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "`stage`" in line and "did you mean `stages`?" in line
    assert "{" not in line and "..." not in line and len(line) < 250
    # A scalar's value is still shown.
    (tmp_path / "c.toml").write_text(text.replace("[[stage]]", "[[stages]]") + '\ncolour = "red"\n')
    assert cli.main(["run", str(tmp_path / "c.toml")]) == 2
    assert "`end.colour`: 'red'" in capsys.readouterr().err


# ---------------------------------------------------------------- output formatting


def test_progress_bar_reads_samples_per_second(monkeypatch) -> None:
    buf = io.StringIO()
    monkeypatch.setattr(sys, "stderr", buf)
    bar = progress_bar(True, 10_000, PROGRESS_LABEL)
    bar.update(1450)
    text = bar.format_meter(**{**bar.format_dict, "rate": 1450.3, "elapsed": 1.0})
    bar.close()
    assert "1450/10000" in text and "1450.30 samples/s" in text
    assert "ksamples" not in text and "1.45k" not in text


def _drawn_counts(text: str) -> list[int]:
    """The "k/n" count of each state of a tqdm bar written to a file."""
    import re

    return [int(m.group(1)) for m in re.finditer(r"\| *(\d+)/\d+ \[", text)]


@pytest.mark.parametrize("resume", [False, True])
def test_progress_to_a_file_draws_each_state_once(tmp_path, monkeypatch, resume) -> None:
    mc = MonteCarlo(None, None, 0)
    out = tmp_path / "r"
    if resume:
        mc.run(20, chunk_size=10, out=out)
    buf = io.StringIO()  # a file, not a terminal: every draw stays
    monkeypatch.setattr(sys, "stderr", buf)
    mc.run(40, chunk_size=10, out=out, progress=True)
    counts = _drawn_counts(buf.getvalue())
    assert counts[0] == 0 and counts[-1] == 40, buf.getvalue()
    assert 20 in counts or not resume  # a resume draws the samples it found (at 20) at once
    assert all(a < b for a, b in zip(counts, counts[1:])), counts  # none drawn twice
    assert buf.getvalue().endswith("\n") and buf.getvalue().count("\n") == 1


def test_csv_header_says_each_unit_once(tmp_path) -> None:
    out = tmp_path / "run.csv"
    assert cli.main(["run", "--csv", str(out)]) == 0
    header = Path(out).read_text().splitlines()[0].split(",")
    assert header[:4] == ["t_s", "downrange_m", "crossrange_m", "alt_m"]
    assert not any("[" in h for h in header)


def test_a_missing_table_names_the_absolute_path_tried(tmp_path, capsys, monkeypatch) -> None:
    chutesim.Scenario.write_default(tmp_path / "case")
    (tmp_path / "case" / "forebody_CA.csv").unlink()
    monkeypatch.chdir(tmp_path)  # the scenario given by a relative path
    assert cli.main(["run", "case/scenario.toml"]) == 2
    line = _one_error_line(capsys.readouterr().err)
    tried = tmp_path / "case" / "forebody_CA.csv"
    assert f"cannot read the CSV file {tried}: No such file or directory" in line, line
    assert "`forebody.aero.ca`" in line

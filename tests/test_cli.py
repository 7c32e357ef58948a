"""The chutesim command line, through cli.main([...]) (and once as `python -m chutesim`)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from chutesim import Scenario, simulate
from chutesim.cli import app as cli
from chutesim.flight.trajectory import SUMMARY_KEYS


def _error_line(err: str) -> str:
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("chutesim: error: ")
    return lines[0]


@pytest.fixture
def scenario_dir(tmp_path) -> Path:
    Scenario.write_default(tmp_path / "sc")
    return tmp_path / "sc"


def test_run_default_prints_events_and_summary(capsys) -> None:
    assert cli.main(["run"]) == 0
    out = capsys.readouterr().out
    assert "notional_laydown" in out and "9dof" in out
    for piece in ("Events", "stage1_line_stretch", "impact", "t [s]", "altitude [m]"):
        assert piece in out
    for label in ("apex altitude [m]", "impact speed [m/s]", "peak axial deceleration [g]"):
        assert label in out


def test_run_json(capsys) -> None:
    assert cli.main(["run", "--json"]) == 0
    out = capsys.readouterr().out
    assert len(out.strip().splitlines()) == 1
    doc = json.loads(out)
    assert set(SUMMARY_KEYS) <= set(doc)
    assert doc["status"] == "impact"
    assert 13.0 < doc["impact_time_s"] < 17.0
    assert [s["name"] for s in doc["stages"]] == ["lifting", "descent"]


def test_run_plots_csv_with_json(tmp_path, capsys) -> None:
    plots = tmp_path / "plots"
    csv = tmp_path / "run.csv"
    rc = cli.main(["run", "--json", "--plots", str(plots), "--csv", str(csv), "--dt-out", "0.05"])
    assert rc == 0
    captured = capsys.readouterr()
    json.loads(captured.out)  # stdout stays one JSON object; file notes go to stderr
    names = ["trajectory.png", "attitude.png", "canopy.png", "loads.png"]
    for name in names:
        assert (plots / name).stat().st_size > 1000
        assert name in captured.err
    assert csv.read_text().startswith("t_s,downrange_m,")


def test_init_then_run(default_scenario, tmp_path, capsys) -> None:
    target = tmp_path / "mine"
    assert cli.main(["init", str(target)]) == 0
    out = capsys.readouterr().out
    assert "scenario.toml" in out and "forebody_CA.csv" in out
    assert (target / "scenario.toml").is_file() and (target / "parachute_CT.csv").is_file()
    assert "dispersions.toml" in out and (target / "dispersions.toml").is_file()
    assert f"--dispersions {target / 'dispersions.toml'}" in out
    assert cli.main(["run", str(target / "scenario.toml"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    ref = simulate(default_scenario).summary()
    assert doc["impact_time_s"] == pytest.approx(ref["impact_time_s"])
    # A second init refuses to overwrite, --force overwrites.
    assert cli.main(["init", str(target)]) == 2
    line = _error_line(capsys.readouterr().err)
    assert "--force" in line and "scenario.toml" in line
    assert cli.main(["init", str(target), "--force"]) == 0
    assert "(overwritten)" in capsys.readouterr().out


def test_init_writes_the_default_dispersion_set(tmp_path, capsys) -> None:
    from chutesim.mc import MonteCarlo
    from chutesim.mc.dispersions import Dispersions

    target = tmp_path / "mine"
    assert cli.main(["init", str(target)]) == 0
    capsys.readouterr()
    written = target / "dispersions.toml"
    assert Dispersions.from_toml(written) == Dispersions.default()
    assert MonteCarlo(dispersions=written).study_hash == MonteCarlo().study_hash
    # The CLI study with the written file is the default study, exactly.
    runs = []
    for extra in ([], ["--dispersions", str(written)]):
        argv = ["mc", str(target / "scenario.toml"), "-n", "6", "--threads", "2", "--json"]
        assert cli.main([*argv, *extra]) == 0
        stats = json.loads(capsys.readouterr().out)
        runs.append({k: v for k, v in stats.items() if k not in ("wall_time_s", "samples_per_s")})
    assert runs[0] == runs[1]
    # An existing dispersions.toml alone is refused too (nothing is written), --force overwrites.
    (target / "scenario.toml").unlink()
    written.write_text("# mine\n")
    assert cli.main(["init", str(target)]) == 2
    assert "dispersions.toml" in _error_line(capsys.readouterr().err)
    assert not (target / "scenario.toml").exists() and written.read_text() == "# mine\n"
    assert cli.main(["init", str(target), "--force"]) == 0
    assert Dispersions.from_toml(written) == Dispersions.default()


def test_run_options(capsys) -> None:
    assert cli.main(["run", "--model", "12dof", "--rtol", "1e-5", "--dt-out", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "12dof" in out and "rtol=1e-05" in out
    assert cli.main(["run", "--method", "rk4", "--json", "--dt-out", "steps"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "impact"


def test_missing_file(tmp_path, capsys) -> None:
    missing = tmp_path / "nope.toml"
    assert cli.main(["run", str(missing)]) == 2
    line = _error_line(capsys.readouterr().err)
    assert str(missing) in line and "no such scenario file" in line


def test_bad_toml_syntax(tmp_path, capsys) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "unterminated\n')
    assert cli.main(["run", str(bad)]) == 2
    line = _error_line(capsys.readouterr().err)
    assert "bad.toml" in line and "TOML syntax error" in line


def test_negative_mass_names_the_field(scenario_dir, capsys) -> None:
    toml = scenario_dir / "scenario.toml"
    text = toml.read_text()
    assert "structure_mass_kg = 1040.0" in text
    toml.write_text(text.replace("structure_mass_kg = 1040.0", "structure_mass_kg = -5.0"))
    assert cli.main(["run", str(toml)]) == 2
    line = _error_line(capsys.readouterr().err)
    assert "forebody.structure_mass_kg" in line and "-5.0" in line


def test_unknown_key_names_the_field(scenario_dir, capsys) -> None:
    toml = scenario_dir / "scenario.toml"
    toml.write_text(toml.read_text().replace("alt_m = 60.0", "alt_m = 60.0\naltitude = 60.0"))
    assert cli.main(["run", str(toml)]) == 2
    assert "altitude" in _error_line(capsys.readouterr().err)


def test_usage_error_exit_2(capsys) -> None:
    assert cli.main(["run", "--dt-out", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--dt-out" in err and "Traceback" not in err
    assert cli.main([]) == 2
    capsys.readouterr()
    assert cli.main(["--help"]) == 0
    assert "run" in capsys.readouterr().out


def test_non_impact_exit_1(scenario_dir, capsys) -> None:
    toml = scenario_dir / "scenario.toml"
    toml.write_text(toml.read_text().replace("t_max_s = 120.0", "t_max_s = 1.0"))
    assert cli.main(["run", str(toml)]) == 1
    captured = capsys.readouterr()
    assert "time_limit" in captured.out
    assert "status time_limit" in captured.err and "Traceback" not in captured.err


def _measured_csv(path: Path, offset_m: float) -> Path:
    traj = simulate(Scenario.default(), dt_out=0.05)
    t = traj.t[(traj.t > 0.01) & (np.diff(traj.t, append=np.inf) > 0)]
    alt_ft = (traj.interp("alt_m", t) + offset_m) / 0.3048
    rows = "\n".join(
        f"{a:.9g},{b:.9g},{c:.9g}" for a, b, c in zip(t, alt_ft, traj.interp("speed_mps", t))
    )
    path.write_text("# test data\ntime [s],height_ft,V [m/s]\n" + rows + "\n")
    return path


def test_compare(scenario_dir, tmp_path, capsys) -> None:
    meas = _measured_csv(tmp_path / "meas.csv", 5.0)
    toml = str(scenario_dir / "scenario.toml")
    rc = cli.main(["compare", toml, str(meas), "--map", "height_ft=alt_m", "--map", "V=speed_mps"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "| alt_m | height_ft | m |" in out and "| speed_mps | V | m/s |" in out
    rc = cli.main(["compare", toml, str(meas), "--map", "height_ft=alt_m", "--json"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["channels"]["alt_m"]["rms"] == pytest.approx(5.0, abs=0.01)
    # Bad mapping, bad CSV, missing file: one error line, exit 2.
    assert cli.main(["compare", toml, str(meas), "--map", "height_ft"]) == 2
    assert "MEASURED=CHANNEL" in _error_line(capsys.readouterr().err)
    assert cli.main(["compare", toml, str(meas), "--map", "height_ft=altitude"]) == 2
    assert "altitude" in _error_line(capsys.readouterr().err)
    bad = tmp_path / "bad.csv"
    bad.write_text("time,alt_m\n0,1\n1,oops\n")
    assert cli.main(["compare", toml, str(bad)]) == 2
    assert "bad.csv:3" in _error_line(capsys.readouterr().err)
    assert cli.main(["compare", toml, str(tmp_path / "none.csv")]) == 2
    assert "none.csv" in _error_line(capsys.readouterr().err)


def test_python_m_chutesim_subprocess(tmp_path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "chutesim", "run", "--json"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert set(SUMMARY_KEYS) <= set(doc)

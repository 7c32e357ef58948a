"""Input hardening (issue 11, item 6): hostile or malformed input gives a typed error naming
the field (API) or exit status 2 with one line and no traceback (CLI), never a traceback, a
hang, an abort or unbounded memory."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from chutesim import Scenario, _core, simulate
from chutesim.cli import app as cli
from chutesim.errors import DispersionError, ScenarioError, TableError
from chutesim.files import MAX_INPUT_BYTES
from chutesim.flight.compare import MeasuredDataError, load_measured
from chutesim.flight.simulate import MAX_OUTPUT_SAMPLES, check_output_size
from chutesim.mc.dispersions import Dispersion, Dispersions, Normal, Samples

HUGE = 10**400  # a Python int no float holds


def _error_line(err: str) -> str:
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith(("chutesim: error: ", "chutesim mc: error: "))
    return lines[0]


def _cli_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert cli.main(argv) == 2
    return _error_line(capsys.readouterr().err)


def _python(*args: str) -> subprocess.CompletedProcess[str]:
    """``python ARGS`` in a child process (5 minutes at most), its output captured."""
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, timeout=300, check=False
    )


@pytest.fixture
def scenario_dir(tmp_path: Path) -> Path:
    Scenario.write_default(tmp_path / "sc")
    return tmp_path / "sc"


def _edit(toml: Path, old: str, new: str) -> Path:
    text = toml.read_text()
    assert old in text
    toml.write_text(text.replace(old, new, 1))
    return toml


@pytest.fixture
def fifo(tmp_path: Path):
    """A FIFO with no writer. A watchdog opens its write end after a while should anything
    block reading it, so that a regression fails (EOF, a different error) instead of hanging."""
    path = tmp_path / "pipe.csv"
    os.mkfifo(path)
    stop = threading.Event()

    def unblock() -> None:
        while not stop.wait(20.0):
            try:
                fd = os.open(path, os.O_WRONLY | os.O_NONBLOCK)  # only if a reader waits
            except OSError:
                continue
            os.close(fd)

    watchdog = threading.Thread(target=unblock, daemon=True)
    watchdog.start()
    yield path
    stop.set()
    watchdog.join()


# ---------------------------------------------------------------------------------------------
# Python ints that no float holds


@pytest.mark.parametrize(
    "value", [HUGE, -HUGE, 10**5000], ids=["huge", "minus_huge", "beyond_str_digits"]
)
def test_huge_int_in_a_float_field_is_a_scenario_error(default_scenario, value: int) -> None:
    with pytest.raises(ScenarioError) as info:
        default_scenario.with_value("stages[0].mass_kg", value)
    assert info.value.field == "stages[0].mass_kg"
    assert "too large for a float" in str(info.value)
    assert len(str(info.value)) < 300


def test_huge_int_in_an_array_names_the_entry(default_scenario) -> None:
    s = default_scenario
    n = len(s.stages[0].ct)
    with pytest.raises(TableError) as info:
        s.with_value("stages[0].ct", [0.5] * (n - 1) + [HUGE])
    assert info.value.field == "stages[0].ct"
    assert f"entry [{n - 1}] is too large for a float" in str(info.value)
    with pytest.raises(ScenarioError) as info2:
        s.with_value("forebody.aero.ca[1][2]", HUGE)
    assert info2.value.field == "forebody.aero.ca[1][2]"
    assert "too large for a float" in str(info2.value)


def test_huge_int_from_a_dict_and_in_dispersions(default_scenario) -> None:
    doc = default_scenario.to_dict()
    doc["release"]["alt_m"] = HUGE
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc)
    assert info.value.field == "release.alt_m"
    with pytest.raises(DispersionError, match="too large for a float"):
        Normal(0.0, HUGE)
    with pytest.raises(DispersionError, match="too large for a float"):
        Samples([1.0, HUGE])
    with pytest.raises(ScenarioError, match="too large for a float") as info3:
        simulate(default_scenario, dt_out=HUGE)
    assert info3.value.field == "dt_out"


def test_huge_int_in_toml_cli(scenario_dir: Path, capsys) -> None:
    toml = _edit(
        scenario_dir / "scenario.toml", "structure_mass_kg = 1040.0", f"structure_mass_kg = {HUGE}"
    )
    line = _cli_error(["run", str(toml)], capsys)
    assert "forebody.structure_mass_kg" in line and "too large for a float" in line
    with pytest.raises(ScenarioError) as info:
        Scenario.from_toml(toml)
    assert info.value.field == "forebody.structure_mass_kg"


# ---------------------------------------------------------------------------------------------
# numpy scalars and 0-d arrays


def test_zero_d_array_where_a_list_is_expected(default_scenario) -> None:
    with pytest.raises(ScenarioError) as info:
        default_scenario.with_value("stages.lifting.reefing", np.array(1.0))
    assert info.value.field == "stages[0].reefing"
    assert "0-d array" in str(info.value)
    with pytest.raises(ScenarioError) as info2:
        default_scenario.with_value("events", np.array(None))
    assert info2.value.field == "events"
    with pytest.raises(TableError) as info3:
        default_scenario.with_value("stages[0].ct", np.array(0.5))
    assert info3.value.field == "stages[0].ct"


def test_zero_d_arrays_and_numpy_scalars_where_a_scalar_is_expected(default_scenario) -> None:
    s = default_scenario.with_values(
        {
            "release.mach": np.array(0.9),
            "stages[0].mass_kg": np.float32(12.5),
            "name": np.array("zero_d"),
            "model": np.str_("12dof"),
            "roll_control.active_at_release": np.array(True),
            "end.impact_point": np.array("nose"),
            "forebody.aero.ca[0][1]": np.array(0.31),
            "stages[0].normal_force.kind": np.array("lifting"),
            "stages[0].normal_force.trim_alpha_deg": np.array(25.0),
        }
    )
    assert s.release.mach == 0.9 and type(s.release.mach) is float
    assert s.stages[0].mass_kg == 12.5 and type(s.stages[0].mass_kg) is float
    assert s.name == "zero_d" and type(s.name) is str and type(s.model) is str
    assert s.roll_control.active_at_release is True
    assert s.end.impact_point == "nose"
    assert s.forebody.aero.ca[0][1] == 0.31
    assert s.stages[0].normal_force.kind == "lifting"
    assert type(s.stages[0].normal_force.kind) is str
    assert s.stages[0].normal_force.trim_alpha_deg == 25.0
    assert Scenario.from_json(s.to_json()) == s  # plain JSON types throughout
    # A 1-element 1-D array is not a scalar.
    with pytest.raises(ScenarioError) as info:
        default_scenario.with_value("release.mach", np.array([0.9]))
    assert info.value.field == "release.mach"


def test_zero_d_arrays_in_dispersions() -> None:
    d = Dispersion(
        np.array("release.mach"), Normal(np.array(0.0), np.array(0.01)), np.array("delta")
    )
    assert d.paths == ("release.mach",) and d.apply == "delta"
    assert json.loads(Dispersions([d]).to_json())["dispersions"][0]["std"] == 0.01
    with pytest.raises(DispersionError, match="at least one value"):
        Samples(np.array(1.0))


# ---------------------------------------------------------------------------------------------
# Malformed files: encodings, nesting


_BAD_BYTES = {
    "utf16_bom": ("utf16", "UTF-16"),
    "utf16_no_bom": ("utf-16-le", "NUL character"),
    "utf32": ("utf32", "UTF-32"),
    "latin1": ("latin-1", "not UTF-8 text"),
}


def _encoded(text: str, how: str) -> bytes:
    encoding = _BAD_BYTES[how][0]
    if how == "latin1":
        text = "# caf\xe9\n" + text
    return text.encode(encoding)


@pytest.mark.parametrize("how", list(_BAD_BYTES))
def test_scenario_toml_not_utf8(scenario_dir: Path, how: str, capsys) -> None:
    toml = scenario_dir / "scenario.toml"
    toml.write_bytes(_encoded(toml.read_text(), how))
    with pytest.raises(ScenarioError, match=_BAD_BYTES[how][1]) as info:
        Scenario.from_toml(toml)
    assert info.value.field == str(toml)
    line = _cli_error(["run", str(toml)], capsys)
    assert _BAD_BYTES[how][1] in line and "scenario.toml" in line


def test_utf8_bom_is_accepted(default_scenario, scenario_dir: Path) -> None:
    toml = scenario_dir / "scenario.toml"
    toml.write_bytes(b"\xef\xbb\xbf" + toml.read_bytes())
    assert Scenario.from_toml(toml) == default_scenario


@pytest.mark.parametrize("nest", ["array", "inline_table"])
def test_deeply_nested_toml(tmp_path: Path, nest: str, capsys) -> None:
    n = 100_000
    body = "[" * n + "]" * n if nest == "array" else "{a = " * n + "1" + "}" * n
    toml = tmp_path / "deep.toml"
    toml.write_text(f"name = {body}\n")
    with pytest.raises(ScenarioError, match="nested too deeply"):
        Scenario.from_toml(toml)
    assert "nested too deeply" in _cli_error(["run", str(toml)], capsys)
    with pytest.raises(DispersionError, match="nested too deeply"):
        Dispersions.from_toml(toml)
    with pytest.raises(ScenarioError, match="nested too deeply"):
        Scenario.from_json("[" * n + "]" * n)


def test_deeply_nested_dotted_keys(tmp_path: Path) -> None:
    """Dotted keys nest without recursion in the parser; the error must still be short."""
    toml = tmp_path / "dotted.toml"
    toml.write_text(".".join(["k"] * 5000) + " = 1\n")
    with pytest.raises(ScenarioError) as info:
        Scenario.from_toml(toml)
    assert info.value.field == "k" and len(str(info.value)) < 400


@pytest.mark.parametrize("how", ["utf16_bom", "latin1"])
def test_dispersion_toml_and_measured_csv_not_utf8(
    scenario_dir: Path, tmp_path: Path, how: str, capsys
) -> None:
    disp = tmp_path / "disp.toml"
    disp.write_bytes(
        _encoded('[[dispersions]]\npath = "release.mach"\ndist = "normal"\nstd = 0.01\n', how)
    )
    with pytest.raises(DispersionError, match=_BAD_BYTES[how][1]):
        Dispersions.from_toml(disp)
    line = _cli_error(["mc", "-n", "2", "--dispersions", str(disp), "--no-progress"], capsys)
    assert _BAD_BYTES[how][1] in line
    meas = tmp_path / "meas.csv"
    meas.write_bytes(_encoded("time,alt_m\n0,1\n1,2\n", how))
    with pytest.raises(MeasuredDataError, match=_BAD_BYTES[how][1]):
        load_measured(meas)
    line = _cli_error(["compare", str(scenario_dir / "scenario.toml"), str(meas)], capsys)
    assert _BAD_BYTES[how][1] in line


def test_table_csv_not_utf8(scenario_dir: Path) -> None:
    ct = scenario_dir / "parachute_CT.csv"
    ct.write_bytes(ct.read_text().encode("utf16"))
    with pytest.raises(TableError, match="UTF-16") as info:
        Scenario.from_toml(scenario_dir / "scenario.toml")
    assert info.value.field == "stages[0].ct"


# ---------------------------------------------------------------------------------------------
# Special files and the size cap


def _ct_ref(scenario_dir: Path, target: str) -> Path:
    return _edit(
        scenario_dir / "scenario.toml",
        'ct = { csv = "parachute_CT.csv", column = "stage1_lifting" }',
        f'ct = {{ csv = "{target}", column = "stage1_lifting" }}',
    )


def test_csv_reference_to_a_fifo(scenario_dir: Path, fifo: Path, capsys) -> None:
    toml = _ct_ref(scenario_dir, str(fifo))
    with pytest.raises(TableError, match="FIFO") as info:
        Scenario.from_toml(toml)
    assert info.value.field == "stages[0].ct"
    assert "FIFO" in _cli_error(["run", str(toml)], capsys)


def test_csv_reference_to_dev_zero(scenario_dir: Path, capsys) -> None:
    toml = _ct_ref(scenario_dir, "/dev/zero")
    with pytest.raises(TableError, match="character device") as info:
        Scenario.from_toml(toml)
    assert info.value.field == "stages[0].ct"
    assert "character device" in _cli_error(["run", str(toml)], capsys)


def test_csv_reference_to_a_directory(scenario_dir: Path) -> None:
    (scenario_dir / "adir").mkdir()
    with pytest.raises(TableError, match="directory"):
        Scenario.from_toml(_ct_ref(scenario_dir, "adir"))


def test_input_files_over_the_size_cap(scenario_dir: Path, tmp_path: Path, capsys) -> None:
    big = scenario_dir / "big.csv"
    with open(big, "wb") as fh:
        fh.truncate(MAX_INPUT_BYTES + 1)  # sparse: costs no disk
    toml = _ct_ref(scenario_dir, "big.csv")
    with pytest.raises(TableError, match="more than the limit") as info:
        Scenario.from_toml(toml)
    assert info.value.field == "stages[0].ct"
    assert "64 MiB" in str(info.value)
    line = _cli_error(["run", str(big)], capsys)
    assert "more than the limit" in line
    with pytest.raises(MeasuredDataError, match="more than the limit"):
        load_measured(big)
    with pytest.raises(DispersionError, match="more than the limit"):
        Dispersions.from_toml(big)


def test_scenario_measured_and_dispersion_files_that_are_special(
    scenario_dir: Path, fifo: Path, capsys
) -> None:
    toml = str(scenario_dir / "scenario.toml")
    for argv in (
        ["run", str(fifo)],
        ["run", "/dev/zero"],
        ["compare", toml, str(fifo)],
        ["compare", toml, "/dev/zero"],
        ["mc", "-n", "2", "--dispersions", str(fifo), "--no-progress"],
        ["mc", "-n", "2", "--dispersions", "/dev/zero", "--no-progress"],
    ):
        assert "not a regular file" in _cli_error(argv, capsys), argv
    with pytest.raises(ScenarioError, match="FIFO"):
        Scenario.from_toml(fifo)
    with pytest.raises(MeasuredDataError, match="FIFO"):
        load_measured(fifo)
    with pytest.raises(DispersionError, match="FIFO"):
        Dispersions.from_toml(fifo)


def test_cli_fifo_subprocess_does_not_hang(scenario_dir: Path, fifo: Path) -> None:
    toml = _ct_ref(scenario_dir, str(fifo))
    proc = _python("-m", "chutesim", "run", str(toml))
    assert proc.returncode == 2, proc.stderr
    assert "FIFO" in _error_line(proc.stderr)


# ---------------------------------------------------------------------------------------------
# The output size bound


def test_dt_out_too_fine_is_refused_up_front(default_scenario, capsys) -> None:
    with pytest.raises(ScenarioError) as info:
        simulate(default_scenario, dt_out=1e-9)
    assert info.value.field == "dt_out"
    assert "1.200e+11 output samples" in str(info.value)
    assert str(MAX_OUTPUT_SAMPLES) in str(info.value)
    line = _cli_error(["run", "--dt-out", "1e-9"], capsys)
    assert "dt_out" in line and str(MAX_OUTPUT_SAMPLES) in line


def test_output_size_check_bounds() -> None:
    assert MAX_OUTPUT_SAMPLES == _core.MAX_OUTPUT_SAMPLES == 10**7
    check_output_size(1e7, 1.0)  # exactly at the cap
    check_output_size(120.0, None)  # every step: bounded by the step budget
    for dt in (0.999999, 1e-300, 5e-324, 0.0, -1.0):
        with pytest.raises(ScenarioError) as info:
            check_output_size(1e7, dt)
        assert info.value.field == "dt_out"


_CORE_PROBE = """
import resource, sys
limit = 8 * 1024**3
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
from chutesim import Scenario, _core
from chutesim.errors import ScenarioError
try:
    _core.simulate(Scenario.default().to_json(), dt_out=float(sys.argv[1]))
except ScenarioError as exc:
    print(exc.field)
    print(exc)
"""


def test_core_refuses_a_huge_recording_itself() -> None:
    """Past the Python check, the binding refuses too (in a child with a memory limit, so a
    regression fails fast instead of exhausting the machine)."""
    proc = _python("-c", _CORE_PROBE, "1e-9")
    assert proc.returncode == 0, proc.stderr
    field, message = proc.stdout.splitlines()[:2]
    assert field == "dt_out"
    assert "1.200e11 output samples" in message and "10000000" in message


def test_cli_dt_out_subprocess_exits_2() -> None:
    proc = _python("-m", "chutesim", "run", "--dt-out", "1e-9")
    assert proc.returncode == 2, proc.stderr
    assert "dt_out" in _error_line(proc.stderr)


# ---------------------------------------------------------------------------------------------
# Table references outside the scenario's folder; excerpts of file contents


def test_relative_csv_path_leaving_the_folder(scenario_dir: Path, capsys) -> None:
    outside = scenario_dir.parent / "outside.csv"
    outside.write_text((scenario_dir / "parachute_CT.csv").read_text())
    for ref in ("../outside.csv", "../../etc/passwd", "sub/../../outside.csv"):
        toml = scenario_dir / "scenario.toml"
        text = (scenario_dir / "scenario.toml").read_text()
        toml2 = scenario_dir / "s2.toml"
        toml2.write_text(
            text.replace(
                'csv = "parachute_CT.csv", column = "stage1_lifting"',
                f'csv = "{ref}", column = "stage1_lifting"',
            )
        )
        assert toml2.read_text() != text
        with pytest.raises(TableError, match="inside the scenario's folder") as info:
            Scenario.from_toml(toml2)
        assert info.value.field == "stages[0].ct.csv"
        line = _cli_error(["run", str(toml2)], capsys)
        assert "stages[0].ct.csv" in line and "root:" not in line
        assert toml.exists()


def test_csv_paths_inside_the_folder_and_absolute_ones_are_read(
    default_scenario, scenario_dir: Path
) -> None:
    (scenario_dir / "sub").mkdir()
    outside = scenario_dir.parent / "elsewhere" / "ct.csv"
    outside.parent.mkdir()
    outside.write_text((scenario_dir / "parachute_CT.csv").read_text())
    for ref in ("sub/../parachute_CT.csv", "./parachute_CT.csv", str(outside)):
        toml = scenario_dir / "s2.toml"
        toml.write_text(
            (scenario_dir / "scenario.toml")
            .read_text()
            .replace(
                'csv = "parachute_CT.csv", column = "stage1_lifting"',
                f'csv = "{ref}", column = "stage1_lifting"',
            )
        )
        assert Scenario.from_toml(toml) == default_scenario, ref


def test_errors_show_only_a_short_excerpt_of_a_file(
    scenario_dir: Path, tmp_path: Path, capsys
) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:" + "S" * 200 + "\n" + "line two\n")
    toml = _ct_ref(scenario_dir, str(secret))
    with pytest.raises(TableError) as info:
        Scenario.from_toml(toml)
    message = str(info.value)
    # The excerpt: the first 40 characters of the line and "...", escaped (repr).
    assert "'root:x:0:0:" + "S" * 29 + "...'" in message
    assert "S" * 30 not in message and "line two" not in message
    line = _cli_error(["run", str(toml)], capsys)
    assert "S" * 30 not in line
    # A header of many long names, in a table and in measured data.
    wide = tmp_path / "wide.csv"
    wide.write_text(",".join("time" if i == 0 else "c" * 100 + str(i) for i in range(50)) + "\n")
    wide.write_text(wide.read_text() + ",".join(["x"] * 50) + "\n")
    Scenario.write_default(scenario_dir, overwrite=True)
    toml = _ct_ref(scenario_dir, str(wide))
    with pytest.raises(TableError) as info2:
        Scenario.from_toml(toml)
    assert "c" * 41 not in str(info2.value) and len(str(info2.value)) < 1000
    meas = tmp_path / "meas.csv"
    meas.write_text("t_s," + "P" * 300 + "\n0,1\n1,oops" + "Q" * 300 + "\n")
    with pytest.raises(MeasuredDataError) as info3:
        load_measured(meas)
    assert "Q" * 41 not in str(info3.value) and "P" * 41 not in str(info3.value)
    meas.write_text("x" * 300 + ",y\n0,1\n")
    with pytest.raises(MeasuredDataError) as info4:
        load_measured(meas)
    assert "x" * 41 not in str(info4.value)


def test_dispersion_samples_csv_outside_the_folder(tmp_path: Path) -> None:
    inner = tmp_path / "inner"
    inner.mkdir()
    (tmp_path / "samples.csv").write_text("mach\n0.9\n0.95\n")
    (inner / "samples.csv").write_text("mach\n0.9\n0.95\n")
    ref = {"path": "release.mach", "dist": "samples", "apply": "absolute", "column": "mach"}
    with pytest.raises(DispersionError, match="inside the dispersion file's folder") as info:
        Dispersion.from_dict({**ref, "csv": "../samples.csv"}, inner)
    assert info.value.field == "release.mach"
    ok = Dispersion.from_dict({**ref, "csv": "samples.csv"}, inner)
    assert list(ok.dist.values) == [0.9, 0.95]  # type: ignore[attr-defined]
    ok2 = Dispersion.from_dict({**ref, "csv": str(tmp_path / "samples.csv")}, inner)
    assert list(ok2.dist.values) == [0.9, 0.95]  # type: ignore[attr-defined]
    (inner / "bad.csv").write_text("mach\n" + "Z" * 300 + "\n")
    with pytest.raises(DispersionError) as info2:
        Dispersion.from_dict({**ref, "csv": "bad.csv"}, inner)
    assert "Z" * 41 not in str(info2.value)


# ---------------------------------------------------------------------------------------------
# Empty keys: field names are never empty


def test_empty_top_level_key(default_scenario, scenario_dir: Path, capsys) -> None:
    doc = default_scenario.to_dict()
    doc[""] = 1
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc)
    assert info.value.field == "'' (empty key)"
    assert "`'' (empty key)`" in str(info.value)
    toml = scenario_dir / "scenario.toml"
    toml.write_text('"" = 1\n' + toml.read_text())
    assert "'' (empty key)" in _cli_error(["run", str(toml)], capsys)


def test_empty_nested_key_and_empty_field(default_scenario) -> None:
    doc = default_scenario.to_dict()
    doc["forebody"][""] = 1
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc)
    assert info.value.field == "forebody.'' (empty key)"
    err = ScenarioError("something is wrong", "", 3)
    assert err.field and "(unnamed field)" in str(err)


# ---------------------------------------------------------------------------------------------
# Parse errors of the core name their JSON path


def test_core_parse_error_names_the_json_path(default_scenario) -> None:
    doc = default_scenario.to_dict()
    doc["stages"][1]["normal_force"]["kind"] = "nope"
    with pytest.raises(ScenarioError) as info:
        _core.validate_scenario(json.dumps(doc))
    assert info.value.field == "stages[1].normal_force.kind"
    assert "`stages[1].normal_force.kind`" in str(info.value)
    doc = default_scenario.to_dict()
    doc["release"]["alt_m"] = "high"
    with pytest.raises(ScenarioError) as info2:
        _core.simulate(json.dumps(doc))
    assert info2.value.field == "release.alt_m"
    with pytest.raises(ScenarioError) as info3:
        _core.validate_scenario("{")
    assert info3.value.field is None and "invalid scenario" in str(info3.value)


def test_core_dispersion_parse_error_names_the_json_path(default_scenario) -> None:
    base = default_scenario.to_json()
    bad = {"dispersions": [{"path": "release.mach", "apply": "delta", "dist": "weibull"}]}
    with pytest.raises(DispersionError) as info:
        _core.validate_dispersions(base, json.dumps(bad))
    assert info.value.field == "dispersions[0].dist"
    bad = {"dispersions": [{"path": "release.mach", "dist": "normal", "std": "wide"}]}
    with pytest.raises(DispersionError) as info:
        _core.validate_dispersions(base, json.dumps(bad))
    assert info.value.field == "dispersions[0].std"

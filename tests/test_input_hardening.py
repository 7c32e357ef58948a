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

from chutesim import Scenario, _core, cli, simulate
from chutesim.dispersions import Dispersion, Dispersions, Normal, Samples
from chutesim.errors import DispersionError, ScenarioError, TableError
from chutesim.simulate import MAX_OUTPUT_SAMPLES, check_output_size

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
def test_huge_int_in_a_float_field_is_a_scenario_error(value: int) -> None:
    with pytest.raises(ScenarioError) as info:
        Scenario.default().with_value("stages[0].mass_kg", value)
    assert info.value.field == "stages[0].mass_kg"
    assert "too large for a float" in str(info.value)
    assert len(str(info.value)) < 300


def test_huge_int_in_an_array_names_the_entry() -> None:
    s = Scenario.default()
    n = len(s.stages[0].ct)
    with pytest.raises(TableError) as info:
        s.with_value("stages[0].ct", [0.5] * (n - 1) + [HUGE])
    assert info.value.field == "stages[0].ct"
    assert f"entry [{n - 1}] is too large for a float" in str(info.value)
    with pytest.raises(ScenarioError) as info2:
        s.with_value("forebody.aero.ca[1][2]", HUGE)
    assert info2.value.field == "forebody.aero.ca[1][2]"
    assert "too large for a float" in str(info2.value)


def test_huge_int_from_a_dict_and_in_dispersions() -> None:
    doc = Scenario.default().to_dict()
    doc["release"]["alt_m"] = HUGE
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc)
    assert info.value.field == "release.alt_m"
    with pytest.raises(DispersionError, match="too large for a float"):
        Normal(0.0, HUGE)
    with pytest.raises(DispersionError, match="too large for a float"):
        Samples([1.0, HUGE])
    with pytest.raises(ScenarioError, match="too large for a float") as info3:
        simulate(Scenario.default(), dt_out=HUGE)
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


def test_zero_d_array_where_a_list_is_expected() -> None:
    with pytest.raises(ScenarioError) as info:
        Scenario.default().with_value("stages.lifting.reefing", np.array(1.0))
    assert info.value.field == "stages[0].reefing"
    assert "0-d array" in str(info.value)
    with pytest.raises(ScenarioError) as info2:
        Scenario.default().with_value("events", np.array(None))
    assert info2.value.field == "events"
    with pytest.raises(TableError) as info3:
        Scenario.default().with_value("stages[0].ct", np.array(0.5))
    assert info3.value.field == "stages[0].ct"


def test_zero_d_arrays_and_numpy_scalars_where_a_scalar_is_expected() -> None:
    s = Scenario.default().with_values(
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
        Scenario.default().with_value("release.mach", np.array([0.9]))
    assert info.value.field == "release.mach"


def test_zero_d_arrays_in_dispersions() -> None:
    d = Dispersion(
        np.array("release.mach"), Normal(np.array(0.0), np.array(0.01)), np.array("delta")
    )
    assert d.paths == ("release.mach",) and d.apply == "delta"
    assert json.loads(Dispersions([d]).to_json())["dispersions"][0]["dist"]["std"] == 0.01
    with pytest.raises(DispersionError, match="at least one value"):
        Samples(np.array(1.0))


# ---------------------------------------------------------------------------------------------
# The output size bound


def test_dt_out_too_fine_is_refused_up_front(capsys) -> None:
    with pytest.raises(ScenarioError) as info:
        simulate(Scenario.default(), dt_out=1e-9)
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
    proc = subprocess.run(
        [sys.executable, "-c", _CORE_PROBE, "1e-9"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    field, message = proc.stdout.splitlines()[:2]
    assert field == "dt_out"
    assert "1.200e11 output samples" in message and "10000000" in message


def test_cli_dt_out_subprocess_exits_2() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "chutesim", "run", "--dt-out", "1e-9"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 2, proc.stderr
    assert "dt_out" in _error_line(proc.stderr)


# ---------------------------------------------------------------------------------------------
# Empty keys: field names are never empty


def test_empty_top_level_key(scenario_dir: Path, capsys) -> None:
    doc = Scenario.default().to_dict()
    doc[""] = 1
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc)
    assert info.value.field == "'' (empty key)"
    assert "`'' (empty key)`" in str(info.value)
    toml = scenario_dir / "scenario.toml"
    toml.write_text('"" = 1\n' + toml.read_text())
    assert "'' (empty key)" in _cli_error(["run", str(toml)], capsys)


def test_empty_nested_key_and_empty_field() -> None:
    doc = Scenario.default().to_dict()
    doc["forebody"][""] = 1
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(doc)
    assert info.value.field == "forebody.'' (empty key)"
    err = ScenarioError("something is wrong", "", 3)
    assert err.field and "(unnamed field)" in str(err)


# ---------------------------------------------------------------------------------------------
# Parse errors of the core name their JSON path


def test_core_parse_error_names_the_json_path() -> None:
    doc = Scenario.default().to_dict()
    doc["stages"][1]["normal_force"]["kind"] = "nope"
    with pytest.raises(ScenarioError) as info:
        _core.validate_scenario(json.dumps(doc))
    assert info.value.field == "stages[1].normal_force.kind"
    assert "`stages[1].normal_force.kind`" in str(info.value)
    doc = Scenario.default().to_dict()
    doc["release"]["alt_m"] = "high"
    with pytest.raises(ScenarioError) as info2:
        _core.simulate(json.dumps(doc))
    assert info2.value.field == "release.alt_m"
    with pytest.raises(ScenarioError) as info3:
        _core.validate_scenario("{")
    assert info3.value.field is None and "invalid scenario" in str(info3.value)


def test_core_dispersion_parse_error_names_the_json_path() -> None:
    base = Scenario.default().to_json()
    bad = {"dispersions": [{"path": "release.mach", "apply": "delta", "dist": {"kind": "weibull"}}]}
    with pytest.raises(DispersionError) as info:
        _core.validate_dispersions(base, json.dumps(bad))
    assert info.value.field == "dispersions[0].dist.kind"

"""Smoke test of scripts/validation_report.py: its building blocks on small cases (the whole
report, with its 12-DOF runs and the cargo test run, is ``python scripts/validation_report.py``)."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from chutesim import Scenario, simulate  # noqa: E402

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "validation_report.py"


@pytest.fixture(scope="module")
def vr():
    spec = importlib.util.spec_from_file_location("validation_report", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module by name
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.modules.pop(spec.name, None)


@pytest.fixture(scope="module")
def traj9():
    return simulate(Scenario.default(), dt_out=1e-3, rtol=1e-8)


def test_knacke_section_on_the_9dof_case(vr, traj9, tmp_path):
    table, _ = vr.load_knacke()
    est = vr.knacke_estimates(traj9, table)
    assert [e["stage"] for e in est] == ["lifting", "descent"]
    for e in est:
        # F = Cx CdS q with CdS = CT(M_ls) S0 and q at line stretch.
        assert e["f_knacke"] == pytest.approx(e["cx"] * e["cds_ls"] * e["q_ls"])
        assert 0.0 < e["ratio"] < 1.0  # Knacke's infinite-mass estimate bounds the peak
        assert 0.0 < e["x1_pflanz"] <= 1.0
    lift, desc = est
    assert lift["cx"] == 1.4 and desc["cx"] == 1.7
    assert lift["n_scenario"] == 10.0 and desc["n_scenario"] == 8.0
    # Stage 1 is nearly infinite-mass, stage 2 a finite-mass opening.
    assert lift["x1_pflanz"] > 0.9 > 0.6 > desc["x1_pflanz"]
    # The point-mass opening with the scenario's shape brackets the simulated peak.
    assert lift["c_eff"] == pytest.approx(lift["x_shape"], rel=0.05)
    assert desc["c_eff"] == pytest.approx(desc["x_shape"], rel=0.1)

    ctx = vr.Context.at(tmp_path)
    text, est2 = vr.section_knacke(ctx, [traj9])
    assert text.startswith("## 3. Opening loads")
    assert "extended_skirt_10pct_flat" in text and "flat_circular" in text
    assert (tmp_path / "img" / "validation" / "knacke_opening_loads.png").is_file()
    assert [e["ratio"] for e in est2] == [e["ratio"] for e in est]


def test_pflanz_x1_limits(vr):
    assert vr.pflanz_x1(2.0, 1e9) == pytest.approx(1.0, abs=1e-6)  # infinite mass
    assert vr.pflanz_x1(2.0, 0.5) < vr.pflanz_x1(2.0, 2.0) < 1.0
    # The numerical point-mass opening with a t^2 shape reproduces the closed form.
    tau = np.linspace(0.0, 1.0, 201)
    shape = np.append(tau**2, 1.0)
    tau = np.append(tau, 1.0 + 1e-9)
    assert vr.shape_opening_factor(tau, shape, 0.8) == pytest.approx(
        vr.pflanz_x1(2.0, 0.8), rel=2e-3
    )


def test_us76_probe_reads_the_atmosphere(vr):
    sea = vr.us76_probe(0.0)
    assert sea["T_K"] == pytest.approx(288.15, abs=1e-9)
    assert sea["p_Pa"] == pytest.approx(101325.0, rel=1e-6)
    assert sea["rho"] == pytest.approx(1.225, rel=1e-5)
    trop = vr.us76_probe(11_019.1)
    assert trop["T_K"] == pytest.approx(216.65, abs=1e-3)


def test_euler_321_of_a_level_flight(vr, traj9):
    e = vr.euler_321_deg(traj9)
    assert e.shape == (len(traj9.t), 3)
    # The notional case flies north in the pitch plane: while |theta| < 90 deg, 3-2-1 yaw and
    # roll stay zero and the 3-2-1 pitch is the paper-order pitch theta (past -90 deg the 3-2-1
    # set flips to yaw = roll = 180 deg).
    theta = np.asarray(traj9["theta_deg"])
    m = np.abs(theta) < 85.0
    assert np.count_nonzero(m) > 0.5 * len(m)
    assert np.max(np.abs(e[m, 0])) < 1e-9 and np.max(np.abs(e[m, 2])) < 1e-9
    assert np.max(np.abs(e[m, 1] - theta[m])) < 1e-9


def test_nesc_case4_through_the_api(vr):
    r = vr.nesc_case(4, label="sphere")
    assert r.rate_max < 1e-9
    assert abs(r.alt30_ft) < 0.01 and abs(r.vd30_fps) < 0.001


def test_parse_cargo_output(vr):
    text = "\n".join(
        [
            "   Compiling chutesim-core v0.1.0",
            "     Running tests/us76.rs (target/debug/deps/us76-abc)",
            "",
            "running 3 tests",
            "test quiet ... ok",
            "test us76_table_points_every_row ... us76_table_points: max |dT| = 4.873e-4 K",
            "  second line",
            "ok",
            "test bad ... thread 'bad' (1) panicked at tests/us76.rs:3:4:",
            "expected 1, got 2",
            "stack backtrace:",
            "   0: rust_begin_unwind",
            "FAILED",
            "",
            "failures:",
            "    bad",
            "",
            "test result: FAILED. 2 passed; 1 failed; 0 ignored; 0 measured; 0 filtered out; "
            "finished in 0.01s",
        ]
    )
    (b,) = vr.parse_cargo_output(text)
    assert b.name == "tests/us76.rs"
    assert (b.passed, b.failed, b.ignored) == (2, 1, 0)
    assert b.failures == ["bad"] and b.panics == ["expected 1, got 2"]
    assert b.lines == ["us76_table_points: max |dT| = 4.873e-4 K", "  second line"]


def test_fnum_and_table(vr):
    assert vr.fnum(math.nan) == "–" and vr.fnum(-0.0001, ".2f") == "0.00"
    table = vr.md_table(["a", "b"], [["x", "1"]])
    assert table.splitlines()[1] == "|---|---:|"

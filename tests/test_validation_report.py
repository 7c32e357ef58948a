"""The validation report's renderer (``scripts/report_sections``) on small figure directories
written here in the format of the Rust tests' ``common::figures::record``: tables and pass
marks, a figure that violates its tolerance rendered as a failure, malformed files refused, and
the case names the report expects present in the Rust tests. (The whole report, with its
12-DOF flights and the cargo run, is ``python scripts/validation_report.py``.)"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

from report_sections import core  # noqa: E402
from report_sections.figures import (  # noqa: E402
    Check,
    FiguresError,
    FigureSet,
    checks_table,
    parse_case,
)  # noqa: E402
from report_sections.markdown import Context, fnum, md_table  # noqa: E402


def check(name: str, value: Any, lo: Any = None, hi: Any = None, unit: str = "") -> dict:
    return {"name": name, "value": value, "lo": lo, "hi": hi, "unit": unit}


def nesc_case(alt_err: float, tol: float = 2e-3) -> dict[str, Any]:
    """Case 2 at 30 s: altitude and pitch, with tools 05 and 06, as the Rust test writes it."""
    rows, checks = [], []
    for q, unit, ours, t05, t06, tol_q in (
        ("altitudeMsl_ft", "ft", 15_000.0 + alt_err, 15_000.0, 15_000.0005, tol),
        ("eulerAngle_deg_Pitch", "deg", 10.0002, 10.0, 10.0001, 1e-3),
    ):
        err, lo, hi = ours - t05, min(0.0, t06 - t05), max(0.0, t06 - t05)
        checks.append(
            check(
                f"{q} at 30 s, chutesim - tool 05",
                err,
                max(lo - tol_q, -tol_q),
                min(hi + tol_q, tol_q),
                unit,
            )
        )
        rows.append(
            {
                "quantity": q,
                "unit": unit,
                "chutesim": ours,
                "tool05": t05,
                "tools_min": t05 + lo,
                "tools_max": t05 + hi,
                "n_tools": 2,
                "chutesim_minus_tool05": err,
                "tol": tol_q,
            }
        )
    checks.append(check("max abs Euler angle error every 5 s vs tool 05", 2e-4, None, 1e-3, "deg"))
    return {
        "case": "nesc_earth.case02",
        "test_crate": "validation_nesc_earth",
        "checks": checks,
        "data": {
            "case": "02",
            "description": "tumbling brick",
            "tools": ["05", "06"],
            "rows": rows,
        },
    }


def write(directory: Path, doc: dict[str, Any]) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    (directory / f"{doc['case']}.json").write_text(json.dumps(doc), encoding="utf-8")


TORQUE_FREE = {
    "case": "physics.torque_free",
    "test_crate": "validation_physics",
    "checks": [
        check("max relative rotational-energy drift", 3e-13, None, 1e-9),
        check("|w_end - w0| / |w0| (the body tumbles)", 0.8, 0.1, None),
    ],
    "data": {"dw_rps": 0.5},
}


def test_checks_pass_only_inside_their_bounds() -> None:
    assert Check("a", 1.0, None, 1.0).passed
    assert not Check("a", 1.0 + 1e-12, None, 1.0).passed
    assert Check("a", -2e-3, -2e-3, 2e-3).passed and not Check("a", 3e-3, -2e-3, 2e-3).passed
    assert not Check("a", 0.05, 0.1, None).passed
    assert not Check("a", None, None, 1.0).passed  # NaN is written as null
    assert not Check("a", math.nan, None, 1.0).passed and not Check("a", math.inf).passed
    assert Check("a", 5.0).passed  # an unbounded figure is shown, not judged
    assert Check("a", 1.0, -2.0, 2.0).bound_text() == "± 2"
    assert Check("a", 1.0, None, 1e-9).bound_text() == "≤ 1e-09"


def test_passing_figures_render_as_passed(tmp_path: Path) -> None:
    figs_dir = tmp_path / "figures"
    write(figs_dir, nesc_case(alt_err=-4e-6))
    write(figs_dir, TORQUE_FREE)
    figs = FigureSet.load(figs_dir)
    assert len(figs) == 2 and not figs.failed_checks()
    table = core.nesc_case_table(figs.cases["nesc_earth.case02"])
    lines = table.splitlines()
    assert lines[0].startswith("| at 30 s | chutesim | tools min | tools max |")
    alt = next(ln for ln in lines if ln.startswith("| altitude [ft]"))
    cells = [c.strip() for c in alt.strip("|").split("|")]
    assert cells[1:5] == ["15000.0000", "15000.0000", "15000.0005", "2"]
    assert cells[5] == "-4.00e-06" and cells[-1] == "pass"
    text = "\n".join(core.section_rust_checks(figs, "cargo note"))
    assert "2 cases, 5 checks: all pass." in text and "**FAIL**" not in text
    assert "cargo note" in text


def test_a_figure_outside_its_tolerance_renders_as_a_failure(tmp_path: Path) -> None:
    figs_dir = tmp_path / "figures"
    write(figs_dir, nesc_case(alt_err=0.01))  # 0.01 ft off tool 05, tolerance 0.002 ft
    write(figs_dir, TORQUE_FREE)
    figs = FigureSet.load(figs_dir)
    ((case, bad),) = figs.failed_checks()
    assert case.case == "nesc_earth.case02" and bad.name.startswith("altitudeMsl_ft")
    alt = next(
        ln
        for ln in core.nesc_case_table(figs.cases["nesc_earth.case02"]).splitlines()
        if ln.startswith("| altitude")
    )
    assert alt.rstrip(" |").endswith("**FAIL**")
    text = "\n".join(core.section_rust_checks(figs, ""))
    assert "5 checks: **1 fail**" in text
    assert "| `nesc_earth.case02` | `validation_nesc_earth` | 3 | 1 | **FAIL** |" in text
    assert "| `physics.torque_free` | `validation_physics` | 2 | 0 | pass |" in text


def test_the_nesc_section_flags_missing_and_failing_cases(tmp_path: Path) -> None:
    figs_dir = tmp_path / "figures"
    write(figs_dir, nesc_case(alt_err=0.01))
    ctx = Context.at(tmp_path / "out")
    figs = FigureSet.load(figs_dir)
    lines = core.section_nesc_rotating(ctx, figs)
    text = "\n".join(lines)
    assert "**Case 2**: tumbling brick (tools 05, 06) — **1 checks fail**." in text
    # The cases nobody recorded are reported missing, not silently dropped.
    for c in ("01", "03", "05", "06", "09", "10"):
        assert f"no figures recorded for `nesc_earth.case{c}`" in text
    assert (ctx.img / "nesc_rotating_earth.png").is_file()


def test_checks_table_escapes_pipes_and_prints_counts() -> None:
    fig = parse_case(
        {
            "case": "x",
            "checks": [check("max |H_I| drift", 1e-14, None, 1e-9), check("steps", 5740.0, 101)],
        }
    )
    rows = checks_table(fig).splitlines()[2:]
    assert rows[0] == "| max \\|H_I\\| drift | 1e-14 | ≤ 1e-09 | – | pass |"
    assert rows[1] == "| steps | 5740 | ≥ 101 | – | pass |"


def test_a_missing_case_is_reported_in_the_other_sections(tmp_path: Path) -> None:
    figs_dir = tmp_path / "figures"
    write(figs_dir, TORQUE_FREE)
    figs = FigureSet.load(figs_dir)
    text = "\n".join(core.section_conservation(figs))
    assert "change by 0.500 rad/s" in text
    assert "no figures recorded for `twelve.free_system`" in text
    assert "no figures recorded for `physics.drag_decay`" in "\n".join(
        core.section_closed_forms(figs)
    )


@pytest.mark.parametrize(
    "doc",
    [
        {"checks": []},
        {"case": "x", "checks": {"name": "a"}},
        {"case": "x", "checks": [{"value": 1.0}]},
        {"case": "x", "checks": [check("a", "1.0")]},
        {"case": "x", "checks": [check("a", True)]},
        {"case": "x", "checks": [], "data": [1]},
    ],
)
def test_malformed_figure_files_are_refused(doc: dict[str, Any]) -> None:
    with pytest.raises(FiguresError):
        parse_case(doc)


def test_a_truncated_file_is_refused_and_temporary_files_are_skipped(tmp_path: Path) -> None:
    write(tmp_path, TORQUE_FREE)
    (tmp_path / ".physics.x.json.123.tmp").write_text("{", encoding="utf-8")
    (tmp_path / ".hidden.json").write_text("{", encoding="utf-8")
    assert list(FigureSet.load(tmp_path).cases) == ["physics.torque_free"]
    (tmp_path / "broken.json").write_text('{"case": "b", "checks": [', encoding="utf-8")
    with pytest.raises(FiguresError, match="broken.json"):
        FigureSet.load(tmp_path)


def test_the_cases_the_report_reads_are_recorded_by_the_rust_tests() -> None:
    """Every case name the renderer looks up is written by a ``figures::record`` call (Rust) or
    a ``figures.record`` call (``tests/test_validation_cases.py``)."""
    rust = "\n".join(p.read_text(encoding="utf-8") for p in (ROOT / "rust/core/tests").glob("*.rs"))
    source = (ROOT / "scripts/report_sections/core.py").read_text(encoding="utf-8")
    py = (ROOT / "tests/test_validation_cases.py").read_text(encoding="utf-8")
    wanted = set(re.findall(r'"((?:us76|nesc|physics|twelve|earth|py)\.[a-z0-9_]+)"', source))
    assert {"physics.drag_decay", "twelve.free_system", "us76.pdas", "py.nesc_case04"} <= wanted
    for case in sorted(wanted):
        where = py if case.startswith("py.") else rust
        assert f'"{case}"' in where, f"no test records {case}"
    assert 'format!("nesc_earth.case{case}")' in rust
    # Each rotating case has its own test (`fn case02_tumbling_brick_wgs84`), which records it
    # through `finish_case` (possibly by way of a helper shared by similar cases).
    for c in core.NESC_EARTH_CASES:
        body = re.search(rf"fn case{c}_\w+\(\) \{{(.*?)\n\}}", rust, re.S)
        assert body, f"case {c} has no test"
        assert f'"{c}"' in body.group(1), f"the test of case {c} does not record it"


def test_fnum_and_table() -> None:
    assert fnum(math.nan) == "–" and fnum(-0.0001, ".2f") == "0.00"
    table = md_table(["a", "b"], [["x", "1"]])
    assert table.splitlines()[1] == "|---|---:|"


def test_the_python_recorder_writes_what_the_renderer_reads(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from validation import figures as rec

    monkeypatch.delenv(rec.FIGURES_DIR_VAR, raising=False)
    assert rec.record("py.x", [rec.at_most("a", 1.0, 2.0)], {}) is None
    monkeypatch.setenv(rec.FIGURES_DIR_VAR, str(tmp_path))
    path = rec.record(
        "py.x",
        [rec.at_most("a", 1.0, 2.0, "m"), rec.abs_at_most("b", math.nan, 1.0)],
        {"rows": [1.5, math.inf]},
        source="pytest:here",
    )
    assert path == tmp_path / "py.x.json"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["py.x.json"]  # no temporary left
    fig = FigureSet.load(tmp_path).cases["py.x"]
    assert fig.test_crate == "pytest:here" and fig.data == {"rows": [1.5, None]}
    assert [c.passed for c in fig.checks] == [True, False]  # NaN is written as null: a failure
    with pytest.raises(ValueError, match="case name"):
        rec.record("../x", [], {})

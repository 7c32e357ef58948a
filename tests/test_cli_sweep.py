"""``chutesim sweep``: grid, one-at-a-time and space-filling designs from the command line,
the ``--json`` last line, resumable output, plots, requirements, and one-line errors (exit 2)."""

from __future__ import annotations

import json

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from chutesim.cli.app import main
from chutesim.cli.sweep import _Usage, parse_param, parse_requirement
from chutesim.design import load_sweep

CT = "stages.descent.ct_scale"


def _last_json(out: str) -> dict:
    return json.loads(out.strip().splitlines()[-1])


def test_grid_sweep_json_and_resume(tmp_path, capsys):
    out = tmp_path / "sw"
    args = ["sweep", "--param", f"{CT}=0.8:1.2:5", "--out", str(out), "--json", "--threads", "2"]
    assert main(args) == 0
    doc = _last_json(capsys.readouterr().out)
    assert doc["n"] == 5 and doc["n_failed"] == 0
    assert doc["out"] == str(out / "results.parquet")
    assert doc["mode"] == "grid" and doc["params"] == [CT]
    res = load_sweep(out)
    assert res[CT].tolist() == pytest.approx([0.8, 0.9, 1.0, 1.1, 1.2])
    # The same command again resumes: nothing left to run, the same results.
    assert main(args) == 0
    again = _last_json(capsys.readouterr().out)
    assert again["n"] == 5
    assert load_sweep(out)["impact_speed_mps"].tolist() == res["impact_speed_mps"].tolist()


def test_two_parameter_grid_with_plots_and_requirement(tmp_path, capsys):
    plots = tmp_path / "plots"
    rc = main(
        [
            "sweep",
            "--param", f"{CT}=0.7:1.3:5",
            "--param", "release.mach=0.85,0.95",
            "--out", str(tmp_path / "sw"),
            "--plots", str(plots),
            "--require", "impact_speed_mps<=22",
            "--plot-output", "impact_speed_mps",
            "--json",
        ]
    )  # fmt: skip
    assert rc == 0
    doc = _last_json(capsys.readouterr().out)
    assert doc["n"] == 10
    req = doc["requirements"]["impact_speed_mps"]
    assert req["op"] == "<=" and req["value"] == 22.0
    assert 0 < req["n_violating"] < 10  # the low-drag end lands too fast
    names = sorted(p.rsplit("/", 1)[-1] for p in doc["plots"])
    assert names == ["contour_impact_speed_mps.png", "line_impact_speed_mps.png"]
    for p in doc["plots"]:
        assert (tmp_path / "plots" / p.rsplit("/", 1)[-1]).stat().st_size > 10_000


@pytest.mark.parametrize("flag", ["--lhs", "--sobol"])
def test_space_filling_sweeps(tmp_path, capsys, flag):
    rc = main(
        [
            "sweep",
            "--param", f"{CT}=0.8:1.2",
            "--param", "release.mach=0.85:0.95",
            flag, "8",
            "--seed", "3",
            "--out", str(tmp_path / "sw"),
            "--json",
        ]
    )  # fmt: skip
    assert rc == 0
    doc = _last_json(capsys.readouterr().out)
    assert doc["n"] == 8 and doc["mode"] == flag[2:]


def test_oat_and_text_output(tmp_path, capsys):
    rc = main(
        ["sweep", "--param", f"{CT}=0.9,1.1", "--oat", "--out", str(tmp_path / "sw"), "--require",
         "impact_speed_mps<=22"]
    )  # fmt: skip
    assert rc == 0
    text = capsys.readouterr().out
    assert "sweep (oat)" in text and "3 points" in text
    assert "requirement impact_speed_mps <= 22" in text
    assert "results:" in text


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--param", "release.nope=1:2:3"], "release.nope"),
        (["--param", f"{CT}=1.2:0.8:3"], "LO must be below HI"),
        (["--param", f"{CT}=0.8:1.2"], "needs its number of values"),
        (["--param", f"{CT}=0.8:1.2:4", "--lhs", "8"], "fills ranges"),
        (["--param", f"{CT}=a:b:3"], "not a number"),
        (["--param", f"{CT}"], "expected PATH=LO:HI:N"),
        (["--param", f"{CT}=0.8:1.2:0"], "N must be >= 1"),
        (["--param", f"{CT}=1,2", "--param", f"{CT}=3"], "given twice"),
        (["--param", f"{CT}=1,2", "--require", "impact_speed<=3"], "not a summary output"),
        (["--param", f"{CT}=1,2", "--require", "impact_speed_mps~3"], "expected OUTPUT<=VALUE"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, needle):
    rc = main(["sweep", *args, "--out", str(tmp_path / "sw")])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("chutesim sweep: error: "), err
    assert needle in err[0]


def test_out_is_required(capsys):
    assert main(["sweep", "--param", f"{CT}=1,2"]) == 2
    assert "--out" in capsys.readouterr().err


def test_parsers():
    assert parse_param("a.b=1:2:3") == ("a.b", {"range": (1.0, 2.0), "n": 3})
    assert parse_param("a.b = 1, 2 ,4") == ("a.b", {"values": [1.0, 2.0, 4.0]})
    assert parse_requirement("x.y >= -3.5") == ("x.y", (">=", -3.5))


@pytest.mark.parametrize(
    ("spec", "problems"),
    [
        ("1.4:0.6:x", ["LO must be below HI, got LO 1.4 and HI 0.6", "N must be an integer"]),
        ("x:y:0", ["LO 'x' is not a number", "HI 'y' is not a number", "N must be >= 1, got 0"]),
        ("1:nan", ["HI 'nan' is not finite"]),
        ("1,x,inf", ["'x' is not a number", "'inf' is not finite"]),
    ],
)
def test_a_bad_param_names_every_problem_with_balanced_quotes(tmp_path, capsys, spec, problems):
    assert main(["sweep", "--param", f"{CT}={spec}", "--out", str(tmp_path / "sw")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"chutesim sweep: error: --param {CT}={spec}: "), line
    for p in problems:
        assert p in line, line
    assert line.count("'") % 2 == 0, line  # no quote left open


def test_an_unknown_output_keeps_its_quotes(tmp_path, capsys):
    args = ["--param", f"{CT}=1,2", "--plot-output", "nope", "--out", str(tmp_path / "sw")]
    assert main(["sweep", *args]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "error: 'nope' is not a summary output" in line, line


_finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@given(lo=_finite, hi=_finite, n=st.integers(1, 10**6))
def test_parse_param_reads_any_range_back(lo, hi, n):
    assume(lo < hi)
    assert parse_param(f"p.q={lo!r}:{hi!r}:{n}") == ("p.q", {"range": (lo, hi), "n": n})


@given(st.text(alphabet="0123456789.:,=-+eEinfax ", max_size=20))
def test_parse_param_parses_or_says_one_usage_error(spec):
    try:
        parse_param(f"p.q={spec}")
    except _Usage as exc:
        assert str(exc).startswith("--param") and "\n" not in str(exc)

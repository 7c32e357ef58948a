"""chutesim.plots.report: the self-contained HTML reports of a run and of a study (``--report``) and
the notebook views (``_repr_html_``): they parse, hold their sections, refer to nothing
outside the file, and their embedded figures decode."""

from __future__ import annotations

import base64
import re
from html.parser import HTMLParser

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

import chutesim  # noqa: E402
from chutesim.cli import app as cli  # noqa: E402
from chutesim.mc import MonteCarlo, MonteCarloResult  # noqa: E402
from chutesim.plots import report  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"
VOID = {"meta", "img", "br", "hr", "link", "input"}


class _Doc(HTMLParser):
    """Collects the tags (checking that they nest), ids, URL attributes and text."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.ids: list[str] = []
        self.urls: list[tuple[str, str, str]] = []
        self.imgs: list[str] = []
        self.text: list[str] = []
        self.errors: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        d = dict(attrs)
        if d.get("id"):
            self.ids.append(str(d["id"]))
        for key in ("src", "href", "action", "data"):
            if d.get(key) is not None:
                self.urls.append((tag, key, str(d[key])))
        if tag == "img":
            self.imgs.append(str(d.get("src")))
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag: str) -> None:
        if tag in VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1:] or 'nothing'}")
            return
        self.stack.pop()

    def handle_data(self, data: str) -> None:
        self.text.append(data)


def _parse(text: str) -> _Doc:
    doc = _Doc()
    doc.feed(text)
    doc.close()
    assert not doc.errors, doc.errors[:5]
    assert not doc.stack, doc.stack
    return doc


def _self_contained(text: str, doc: _Doc) -> None:
    """No reference to a URL or another file: every src/href is an embedded image or an
    anchor in the page; no http(s) anywhere in an attribute or a CSS url()."""
    for tag, key, url in doc.urls:
        assert url.startswith(("data:image/png;base64,", "#")), (tag, key, url[:60])
        assert not re.match(r"(?i)\s*(https?:|//|file:)", url)
    assert not re.search(r"(?i)(src|href)\s*=\s*[\"']?\s*(https?:)?//", text)
    assert "url(" not in text and "@import" not in text


def _images(doc: _Doc, at_least: int) -> None:
    assert len(doc.imgs) >= at_least
    for src in doc.imgs:
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert data[:8] == PNG and len(data) > 5000


@pytest.fixture(scope="module")
def traj() -> chutesim.Trajectory:
    return chutesim.simulate(chutesim.Scenario.default(), dt_out=0.02)


@pytest.fixture(scope="module")
def result() -> MonteCarloResult:
    return MonteCarlo(None, None, 3).run(120)


def test_run_report(traj: chutesim.Trajectory, tmp_path) -> None:
    path = report.write_run_report(traj, tmp_path / "run.html", dpi=50)
    text = path.read_text(encoding="utf-8")
    doc = _parse(text)
    _self_contained(text, doc)
    _images(doc, at_least=6)  # every standard figure
    assert {"summary", "warnings", "events", "figures", "inputs"} <= set(doc.ids)
    words = " ".join(doc.text)
    for ev in ("stage1_line_stretch", "stage1_cut_away", "stage2_line_stretch", "impact"):
        assert ev in words
    s = traj.summary()
    assert f"{s['impact_speed_mps']:.2f}" in words  # the summary's values, to their decimals
    assert f"{s['impact_lat_deg']:.7f}" in words  # a coordinate to 7 decimals
    assert "peak riser force [kN]" in words and "No warnings." in words
    assert "forebody.aero.ca" in words and "stages.lifting.ct" in words  # the inputs
    assert "table 19×9" in words


def test_run_report_of_a_flight_that_did_not_land(default_scenario, tmp_path) -> None:
    t = chutesim.simulate(default_scenario.with_value("end.t_max_s", 2.0))
    text = report.run_report(t, dpi=40)
    doc = _parse(text)
    _self_contained(text, doc)
    assert "time_limit" in " ".join(doc.text)
    assert 'class="bad"' in text


def test_study_report(result: MonteCarloResult, tmp_path) -> None:
    outs = ["impact_speed_mps", "lifting.peak_riser_force_n"]
    path = report.write_study_report(result, tmp_path / "study.html", tornado=outs, dpi=50)
    text = path.read_text(encoding="utf-8")
    doc = _parse(text)
    _self_contained(text, doc)
    _images(doc, at_least=3)  # footprint, tornado, histograms
    for section in (
        "counts",
        "warnings",
        "statistics",
        "footprint",
        "sensitivities",
        "histograms",
        "dispersions",
        "inputs",
    ):
        assert section in doc.ids, section
    words = " ".join(doc.text)
    stats = result.statistics(ci=result.output_names)
    lo, hi = stats["impact_speed_mps"]["mean_ci"]
    assert f"{lo:.2f} … {hi:.2f}" in words  # the mean's confidence interval, to 0.01 m/s
    klo, khi = (v / 1000.0 for v in stats["lifting.peak_riser_force_n"]["mean_ci"])
    assert f"{klo:.3f} … {khi:.3f}" in words  # in kN, to 1 N
    c_lo, c_hi = stats["cep50_ci_m"]
    assert f"{c_lo:.1f} … {c_hi:.1f}" in words  # CEP50 with its interval, to 0.1 m
    mean_lat = stats["impact_lat_deg"]["mean"]
    assert f"{mean_lat:.7f}" in words  # a coordinate to 7 decimals (1 cm), not 5 figures
    assert "lifting stage: peak riser force" in words
    sens = result.sensitivity(outputs=outs)
    top = max(sens, key=lambda k: abs(sens[k]["impact_speed_mps"]))
    assert top in words
    assert "events.stage1_cut_away.trigger.t_s" in words  # the dispersions
    with pytest.raises(ValueError, match="not an output"):
        report.study_report(result, tornado="nope")


def test_study_report_when_every_sample_failed(default_scenario) -> None:
    s = default_scenario.with_value("end.t_max_s", 2.0)
    r = MonteCarlo(s, None, 0).run(8)
    text = report.study_report(r, dpi=40)
    doc = _parse(text)
    _self_contained(text, doc)
    words = " ".join(doc.text)
    assert "no footprint" in words and "No sensitivities" in words and "time_limit" in words


def test_repr_html(default_scenario, traj: chutesim.Trajectory, result: MonteCarloResult) -> None:
    for obj, must in (
        (default_scenario, ["notional_laydown", "lifting", "stage1_cut_away"]),
        (traj, ["impact speed [m/s]", "stage2_line_stretch", f"{len(traj.t)} points"]),
        (result, ["120 samples", "CEP50", "lifting stage: peak riser force [kN]"]),
    ):
        text = obj._repr_html_()
        doc = _parse(text)
        assert not doc.imgs and len(text) < 20_000  # compact: tables only
        words = " ".join(doc.text)
        for m in must:
            assert m in words, (type(obj).__name__, m)


def test_cli_run_report(tmp_path, capsys) -> None:
    out = tmp_path / "r.html"
    assert cli.main(["run", "--report", str(out)]) == 0
    assert f"wrote report {out}" in capsys.readouterr().out
    _images(_parse(out.read_text(encoding="utf-8")), at_least=6)
    assert cli.main(["run", "--report", str(tmp_path / "no" / "r.html")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_cli_mc_report_and_tornado(tmp_path, capsys) -> None:
    out = tmp_path / "s.html"
    args = ["mc", "-n", "60", "--no-progress", "--report", str(out)]
    assert cli.main([*args, "--tornado", "impact_speed_mps"]) == 0
    printed = capsys.readouterr().out
    assert f"report: {out}" in printed
    assert "sensitivity of impact_speed_mps" in printed
    text = out.read_text(encoding="utf-8")
    assert "Sensitivities" in text and "impact speed (impact_speed_mps)" in text
    # A bad output or report directory is an error before anything runs.
    assert cli.main([*args, "--tornado", "impact_speeed"]) == 2
    err = capsys.readouterr().err
    assert "--tornado impact_speeed: not an output" in err and "impact_speed_mps" in err
    bad = ["mc", "-n", "60", "--report", str(tmp_path / "none" / "s.html")]
    assert cli.main(bad) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.parametrize(
    "bad",
    [
        '<img src="https://example.org/x.png">',
        '<a href="http://example.org">x</a>',
        '<link href="//cdn.example.org/s.css">',
        '<img src="figure.png">',
        "<style>body { background: url(x.png) }</style>",
    ],
)
def test_the_self_containment_check_catches_references(bad: str) -> None:
    with pytest.raises(AssertionError):
        _self_contained(bad, _parse(bad))

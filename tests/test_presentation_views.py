"""Every view shows a quantity as :mod:`chutesim.presentation` declares it: the console text,
the HTML reports (run and study) and the Monte Carlo text table. (The explorer page: see
test_explore.py and test_explore_browser.py.)"""

from __future__ import annotations

import html
import re

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

import chutesim  # noqa: E402
from chutesim.flight.trajectory import STAGE_KEYS, SUMMARY_KEYS  # noqa: E402
from chutesim.mc import MonteCarlo, MonteCarloResult  # noqa: E402
from chutesim.plots import report  # noqa: E402
from chutesim.presentation import output_display  # noqa: E402

# A release site away from (0, 0): 5 significant figures of 35.06 / -106.6 are 1 km.
SITE = {"release.lat_deg": 35.06, "release.lon_deg": -106.6}


@pytest.fixture(scope="module")
def traj() -> chutesim.Trajectory:
    return chutesim.simulate(chutesim.Scenario.default().with_values(SITE), dt_out=0.05)


@pytest.fixture(scope="module")
def result() -> MonteCarloResult:
    return MonteCarlo(chutesim.Scenario.default().with_values(SITE), None, 3).run(16)


def _rows(page: str) -> list[list[str]]:
    """Every table row of an HTML page, as its cells' text."""
    page = page.replace("<br>", " ")
    return [
        [
            html.unescape(re.sub("<[^>]+>", "", c)).strip()
            for c in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", tr, re.S)
        ]
        for tr in re.findall(r"<tr>(.*?)</tr>", page, re.S)
    ]


def test_console_summary(traj: chutesim.Trajectory) -> None:
    s = traj.summary()
    lines = traj.summary_text().splitlines()
    for key in SUMMARY_KEYS:
        d = output_display(key)
        want = re.compile(rf"^  {re.escape(d.axis_label)} +{re.escape(d.format(s[key]))}$")
        assert any(want.match(line) for line in lines), (key, d.format(s[key]))
    lat = next(line for line in lines if "impact latitude" in line)
    assert lat.split()[-1] == f"{s['impact_lat_deg']:.7f}"
    # stages: one column each; the riser force in kN to 1 N, its label says kN
    force = next(line for line in lines if line.lstrip().startswith("peak riser force [kN]"))
    assert force.split()[-len(s["stages"]) :] == [
        f"{st['peak_riser_force_n'] / 1000:.3f}" for st in s["stages"]
    ]
    for key in STAGE_KEYS[1:]:
        assert any(line.lstrip().startswith(output_display(key).axis_label) for line in lines)


def test_run_report_tables(traj: chutesim.Trajectory) -> None:
    s = traj.summary()
    rows = _rows(report.run_report(traj, dpi=30))
    cells = {r[0]: r[1:] for r in rows if len(r) == 2}
    for key in SUMMARY_KEYS:
        d = output_display(key)
        assert cells[d.axis_label] == [d.format(s[key])], key
    assert cells["impact latitude [deg]"] == [f"{s['impact_lat_deg']:.7f}"]
    assert cells["impact longitude [deg]"] == [f"{s['impact_lon_deg']:.7f}"]
    head = next(r for r in rows if r[0] == "stage")
    col = head.index("peak riser force [kN]")
    stage_rows = [r for r in rows if r[0] in {st["name"] for st in s["stages"]}]
    assert [r[col] for r in stage_rows] == [
        f"{st['peak_riser_force_n'] / 1000:.3f}" for st in s["stages"]
    ]


def test_study_report_statistics(result: MonteCarloResult) -> None:
    stats = result.statistics()
    rows = _rows(report.study_report(result, dpi=30))
    for name in ("impact_lat_deg", "impact_lon_deg", "lifting.peak_riser_force_n"):
        d = output_display(name)
        row = next(r for r in rows if r[0] == f"{d.axis_label} {name}")
        assert row[2] == d.format(stats[name]["mean"]), name  # the mean, as declared
    lat = next(r for r in rows if r[0].startswith("impact latitude [deg]"))
    assert lat[2] == f"{stats['impact_lat_deg']['mean']:.7f}"


def test_monte_carlo_text(result: MonteCarloResult) -> None:
    stats = result.statistics()
    text = result.summary_table(outputs=["impact_lat_deg", "lifting.peak_riser_force_n"])
    lat = next(line for line in text.splitlines() if line.startswith("impact_lat_deg"))
    assert lat.split()[1:3] == ["deg", f"{stats['impact_lat_deg']['mean']:.7f}"]
    force = next(line for line in text.splitlines() if line.startswith("lifting.peak_riser"))
    kn = stats["lifting.peak_riser_force_n"]["mean"] / 1000
    assert force.split()[1:3] == ["kN", f"{kn:.3f}"]

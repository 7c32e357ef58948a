"""`chutesim explore` in a real browser: headless Chromium (Debian's), driven by Selenium.

A missing browser FAILS these tests (CI installs it in .ci/run); they skip only when
CHUTESIM_NO_BROWSER=1 is set deliberately. The measured latencies (slider released -> plots
redrawn, performance.now() in the page) are printed, not asserted: the speed target is
checked by benches/bench_explore.py.
"""

from __future__ import annotations

import statistics

import pytest
from browser import (
    BrowserMissing,
    browser_opt_out,
    chrome_driver,
    open_page,
    release_slider,
    served,
    wait_for,
)

from chutesim import Scenario, simulate
from chutesim.explore import Explorer, default_parameters
from chutesim.presentation import declarations_json, output_display


@pytest.fixture(scope="module")
def driver():
    try:
        d = chrome_driver()
    except BrowserMissing as exc:
        if browser_opt_out():
            pytest.skip(f"CHUTESIM_NO_BROWSER=1: {exc}")
        pytest.fail(f"browser test cannot run: {exc}")
    try:
        yield d
    finally:
        d.quit()


@pytest.fixture(scope="module")
def server():
    sc = Scenario.default()
    with served(Explorer(sc, default_parameters(sc))) as srv:
        yield srv


@pytest.fixture
def page(driver, server):
    open_page(driver, server.url)
    return driver


def _index(driver, path: str) -> int:
    paths = driver.execute_script("return window.chutesimExplore.params.map(p => p.path)")
    return paths.index(path)


def _settle(driver) -> None:
    """Waits until no request is under way or waiting (every change so far is drawn)."""
    wait_for(driver, "!window.chutesimExplore.inflight && !window.chutesimExplore.pending")


def _enter(driver, element, text: str) -> None:
    """Types ``text`` into a control's box and presses Enter; waits until it is flown."""
    element.clear()  # (fires a change of its own: flown too, then superseded)
    element.send_keys(text + "\n")
    _settle(driver)


def _impact(driver) -> str:
    return driver.find_element("id", "impact").text


def _pixels(driver, plot: str) -> str:
    """The plot's curves as drawn: its canvas's pixels (a PNG data URL)."""
    return driver.execute_script(
        "return document.getElementById(arguments[0]).toDataURL()", f"{plot}-canvas"
    )


def _curves(driver, plot: str) -> list[str]:
    """The curves drawn on the plot's canvas last: "cur:K" / "base:K" (series K)."""
    el = driver.find_element("id", f"{plot}-canvas")
    return (el.get_attribute("data-curves") or "").split()


def test_page_loads_with_controls_plots_and_summary(page):
    labels = page.execute_script("return window.chutesimExplore.params.map(p => p.path)")
    assert "release.mach" in labels and "environment.wind_perturbation.toward_deg" in labels
    blank = page.execute_script(
        "const c = document.createElement('canvas'); const o = document.getElementById"
        "('traj-canvas'); c.width = o.width; c.height = o.height; return c.toDataURL()"
    )
    for plot in ("traj", "track", "speed", "q", "decel", "riser", "att", "canopy"):
        assert "cur:0" in _curves(page, plot) or "cur:1" in _curves(page, plot)
        assert _pixels(page, plot) != blank, plot
    # identically zero curves are listed, not drawn: yaw and roll of this planar case
    att = page.find_element("id", "fig-att").find_element("tag name", "figcaption").text
    assert "yaw ψ ≡ 0" in att and "roll φ ≡ 0" in att and _curves(page, "att") == ["cur:0", "cur:3"]
    assert _impact(page).startswith("impact: downrange 1014.2 m, crossrange 0.0 m")
    assert "20.77 m/s" in _impact(page)
    assert page.find_element("id", "warnings").text == "no warnings"
    summary = page.find_element("id", "summary").text
    assert "impact speed 20.77 m/s" in summary and "peak axial deceleration" in summary
    # nothing fetched from anywhere but the server
    hosts = page.execute_script(
        "return performance.getEntriesByType('resource').map(e => new URL(e.name).host)"
    )
    assert set(hosts) <= {page.current_url.split("/")[2]}


def test_dragging_a_slider_reflies_and_redraws(page):
    from selenium.webdriver.common.action_chains import ActionChains

    i = _index(page, "release.mach")
    before_pixels, before_impact = _pixels(page, "traj"), _impact(page)
    n0 = page.execute_script("return window.chutesimExplore.latencies.length")
    slider = page.find_element("id", f"rng-{i}")
    # press on the thumb's side, drag left, release: the browser's own input/change events
    ActionChains(page).click_and_hold(slider).move_by_offset(-60, 0).release().perform()
    wait_for(page, "window.chutesimExplore.latencies.length > arguments[0]", 20, n0)
    wait_for(page, "!window.chutesimExplore.inflight && !window.chutesimExplore.pending")
    value = float(page.find_element("id", f"num-{i}").get_attribute("value"))
    assert value != 0.95 and 0.1 <= value <= 1.2
    assert _pixels(page, "traj") != before_pixels
    assert _impact(page) != before_impact and _impact(page).startswith("impact: downrange")
    assert page.find_element("id", "error").get_attribute("hidden") is not None


def test_wind_moves_the_impact_point_across(page):
    speed = _index(page, "environment.wind_perturbation.speed_mps")
    toward = _index(page, "environment.wind_perturbation.toward_deg")
    before = _impact(page)
    track_before = _pixels(page, "track")
    for idx, value in ((toward, "90"), (speed, "10")):
        box = page.find_element("id", f"num-{idx}")
        _enter(page, box, value)
    wait_for(page, "document.getElementById('impact').textContent !== arguments[0]", 20, before)
    wait_for(page, "!window.chutesimExplore.inflight && !window.chutesimExplore.pending")
    text = _impact(page)
    crossrange = float(text.split("crossrange ")[1].split(" m")[0])
    assert crossrange > 10.0  # drifted east, toward 90 deg
    assert _pixels(page, "track") != track_before


def test_bad_value_shows_the_typed_error_naming_the_field(page):
    i = _index(page, "release.mach")
    box = page.find_element("id", f"num-{i}")
    _enter(page, box, "-1")
    wait_for(page, "!document.getElementById('error').hidden")
    text = page.find_element("id", "error").text
    assert "ScenarioError" in text and "release.mach" in text and "must be finite and > 0" in text
    ctl = page.find_element("css selector", ".ctl[data-path='release.mach']")
    assert "invalid" in ctl.get_attribute("class")
    assert page.execute_script("return window.chutesimExplore.lastError.field") == "release.mach"
    # a word instead of a number: the same check, naming that field
    j = _index(page, "stages[0].ct_scale")
    other = page.find_element("id", f"num-{j}")
    _enter(page, other, "abc")
    wait_for(page, "window.chutesimExplore.lastError.field === 'stages[0].ct_scale'")
    assert "must be a number" in page.find_element("id", "error").text
    # fixing both clears it
    for el, good in ((box, "0.9"), (other, "1")):
        _enter(page, el, good)
    wait_for(page, "document.getElementById('error').hidden")
    assert not page.find_elements("css selector", ".ctl.invalid")


def test_cross_field_error_is_shown_too(page):
    # the cut-away before its stage's line stretch: the event check names the event's field
    i = next(
        k
        for k, p in enumerate(page.execute_script("return window.chutesimExplore.params"))
        if p["label"].startswith("cut-away")
    )
    box = page.find_element("id", f"num-{i}")
    _enter(page, box, "0.1")
    wait_for(page, "!document.getElementById('error').hidden")
    assert "EventError" in page.find_element("id", "error").text
    assert page.execute_script("return window.chutesimExplore.lastError.field").startswith(
        "events["
    )


def test_overlay_draws_the_baseline_under_the_change(page):
    i = _index(page, "stages[0].ct_scale")
    box = page.find_element("id", f"num-{i}")
    _enter(page, box, "1.3")
    wait_for(page, "window.chutesimExplore.current.summary.stages[0].peak_riser_force_n > 2.2e5")
    assert _curves(page, "riser") == ["cur:0"]
    alone = _pixels(page, "riser")
    page.find_element("id", "overlay").click()
    assert _curves(page, "riser") == ["base:0", "cur:0"]
    assert _pixels(page, "riser") != alone
    assert "baseline" in page.find_element("id", "summary").text
    page.find_element("id", "overlay").click()


def test_latency_release_to_redraw_is_measured(page, capsys):
    """Releases the Mach slider at 20 values not flown before (no cache hits) and reports
    the page's own measurement of release -> redrawn (printed; the bench checks it)."""
    i = _index(page, "release.mach")
    lat = release_slider(page, i, [0.6 + 0.013 * k for k in range(20)])
    assert len(lat) == 20 and not any(x["cached"] or x["error"] for x in lat)
    ms = [x["ms"] for x in lat]
    with capsys.disabled():
        print(
            f"\nexplore latency release->redraw over {len(ms)} fresh flights: median "
            f"{statistics.median(ms):.0f} ms, max {max(ms):.0f} ms"
        )


def _rows(driver, table: str) -> dict[str, str]:
    rows = driver.find_elements("css selector", f"#{table} tr")[1:]
    return {r.find_element("tag name", "td").text: r.text for r in rows}


def _ylabel(driver, plot: str) -> str:
    return driver.find_element("css selector", f"#fig-{plot} svg .axes text[transform]").text


def test_tables_and_axes_show_what_the_presentation_layer_declares(default_scenario, page):
    s = simulate(default_scenario).summary()
    stages = _rows(page, "stages")
    force = output_display("peak_riser_force_n")
    want = " ".join(["peak riser force", *(force.format(st["peak_riser_force_n"]) for st in
                                           s["stages"]), "kN"])  # fmt: skip
    assert stages["peak riser force"] == want  # kN to 1 N, as the summary and the plot
    summary = _rows(page, "summary")
    lat = output_display("impact_lat_deg")
    assert summary["impact latitude"] == f"impact latitude {lat.format(s['impact_lat_deg'])} deg"
    assert _ylabel(page, "riser") == "riser force [kN]"
    assert _ylabel(page, "decel") == "axial deceleration (+ slowing) [g]"
    assert _ylabel(page, "speed") == "m/s"


def test_the_page_reads_the_declarations_from_the_endpoint(default_scenario, driver):
    """A server whose /api/display declares the riser force in MN to 4 decimals: the page
    follows (nothing of it is written in the page itself)."""
    import json

    doc = declarations_json()
    mn = {"unit": "MN", "scale": 1e-6, "decimals": 4}
    doc["outputs"]["peak_riser_force_n"] |= mn | {"label": "riser peak"}
    doc["channels"]["riser_force_n"] |= mn | {"axis_label": "riser force [MN]"}
    sc = default_scenario
    with served(Explorer(sc, default_parameters(sc)[:1])) as srv:
        srv._display = json.dumps(doc).encode()
        open_page(driver, srv.url)
        s = simulate(sc).summary()
        want = " ".join(
            ["riser peak", *(f"{st['peak_riser_force_n'] / 1e6:.4f}" for st in s["stages"]), "MN"]
        )
        assert _rows(driver, "stages")["riser peak"] == want
        assert _ylabel(driver, "riser") == "riser force [MN]"


# Counts the pen lifts (moveTo) of each canvas's next redraw, and where each curve starts.
_COUNT_STROKES = """
const out = {};
for (const id of arguments[0]) {
  const ctx = document.getElementById(id + '-canvas').getContext('2d');
  const rec = out[id] = { moves: [], w: ctx.canvas.width };
  ctx.moveTo = ((orig) => function (x, y) { rec.moves.push(x); return orig.call(this, x, y); })(
    CanvasRenderingContext2D.prototype.moveTo);
}
window.chutesimExplore._redraw();
for (const id of arguments[0]) {
  delete document.getElementById(id + '-canvas').getContext('2d').moveTo;
}
return out;
"""


def test_canopy_curves_start_at_line_stretch_and_break_at_cut_away(page):
    drawn = page.execute_script(_COUNT_STROKES, ["canopy", "riser", "speed"])
    g = page.execute_script(
        "const s = document.getElementById('fig-canopy').__g.scale;"
        "return {lo: s.xa.lo, hi: s.xa.hi, n: s.drawn.length}"
    )
    stretch = 0.7  # stage1_line_stretch; the cut-away and stage 2's line stretch at 5.1 s
    x_stretch = (stretch - g["lo"]) / (g["hi"] - g["lo"]) * drawn["canopy"]["w"]
    # Each canopy curve: two runs (one per canopy), the first from the line stretch, not 0.
    assert len(drawn["canopy"]["moves"]) == 2 * g["n"], drawn["canopy"]
    assert min(drawn["canopy"]["moves"]) >= x_stretch - 1.0
    assert len(drawn["riser"]["moves"]) == 2
    n_speed = page.execute_script(
        "return document.getElementById('fig-speed').__g.scale.drawn.length"
    )
    assert len(drawn["speed"]["moves"]) == n_speed  # forebody channels: unbroken curves


def test_riser_force_axis_starts_at_zero(page):
    lo = page.execute_script("return document.getElementById('fig-riser').__g.scale.ya.lo")
    assert lo == 0
    text = page.find_element("id", "fig-riser").find_element("tag name", "svg").text
    assert "-50" not in text and "\u221250" not in text

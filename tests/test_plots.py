"""chutesim.plots.flight: every plot builds a Figure (no pyplot), renders to PNG, overlays
others; the conventions (kN, deceleration, inertial speed), scale drawings and event labels hold."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402  (only to check that no pyplot figure appears)
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as hs  # noqa: E402
from hypothesis.extra.numpy import arrays  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from chutesim import Scenario, Trajectory, _core, simulate  # noqa: E402
from chutesim import presentation as labels  # noqa: E402
from chutesim.plots import flight as plots  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"
# Planar default flight: yaw, roll, canopy yaw and relative roll are zero throughout.
PLOTS = [
    (plots.plot_comparison_set, 4),
    (plots.plot_flight_path, 2),
    (plots.plot_flight, 4),
    (plots.plot_attitude, 2),
    (plots.plot_canopy, 2),
    (plots.plot_loads, 3),
]


@pytest.fixture(scope="module")
def traj() -> Trajectory:
    return simulate(Scenario.default(), dt_out=0.02)


@pytest.fixture(scope="module")
def traj12() -> Trajectory:
    return simulate(Scenario.default(), dt_out=0.02, model="12dof")


@pytest.fixture(scope="module")
def windy() -> Trajectory:
    """A 10 m/s wind toward east, and a sideslip at release (so the flight is not planar)."""
    s = Scenario.default().with_values(
        {
            "environment.wind_perturbation.speed_mps": 10.0,
            "environment.wind_perturbation.toward_deg": 90.0,
            "release.beta_deg": 3.0,
            "release.roll_deg": 5.0,
        }
    )
    return simulate(s, dt_out=0.02)


def _visible_axes(fig: Figure) -> list:
    return [ax for ax in fig.axes if ax.get_visible()]


def _legend_texts(fig: Figure) -> list[str]:
    return [t.get_text() for lg in fig.legends for t in lg.get_texts()]


def _axis(fig: Figure, ylabel_part: str):
    for ax in _visible_axes(fig):
        if ylabel_part in ax.get_ylabel():
            return ax
    raise AssertionError(f"no axes with {ylabel_part!r} in {[a.get_ylabel() for a in fig.axes]}")


@pytest.mark.parametrize(("make", "n_axes"), PLOTS)
def test_plot_builds_with_event_key(traj: Trajectory, make, n_axes: int) -> None:
    fig = make(traj)
    assert isinstance(fig, Figure)
    assert len(_visible_axes(fig)) == n_axes
    key = _legend_texts(fig)
    assert key == [
        "1  stage1_line_stretch  t = 0.700 s",
        "2  stage1_cut_away + stage2_line_stretch  t = 5.100 s",  # simultaneous: one number
        f"3  impact  t = {traj.event('impact').t_s:.3f} s",
    ]
    for ax in _visible_axes(fig):
        assert ax.get_ylabel()
        assert len(ax.lines) >= 1
    fig.savefig(io.BytesIO(), format="png", dpi=30)
    assert plt.get_fignums() == []


def test_event_tags_sit_above_the_plotting_area(traj: Trajectory) -> None:
    """The numbered tags of a time history are outside the axes (above them), so no curve
    runs under them; on a path they mark the event's point."""
    fig = plots.plot_flight(traj)
    fig.draw_without_rendering()
    for ax in _visible_axes(fig):
        tags = [t for t in ax.texts if t.get_text() in ("1", "2", "3")]
        assert [t.get_text() for t in tags] == ["1", "2", "3"]
        box = ax.get_window_extent()
        for t in tags:
            assert t.get_window_extent().y0 >= box.y1 - 0.5  # wholly above the axes
    side = plots.plot_flight_path(traj).axes[0]
    numbered = [a for a in side.texts if a.get_text() == "2"]
    assert numbered and numbered[0].xy == pytest.approx(
        (traj.interp("downrange_m", 5.1), traj.interp("alt_m", 5.1))
    )


def test_close_events_share_one_tag() -> None:
    groups = [plots.EventGroup(1, 0.70, ("a",)), plots.EventGroup(2, 0.72, ("b",))]
    groups.append(plots.EventGroup(3, 9.0, ("c",)))
    tags = plots._tag_positions(groups, span=10.0)
    assert [text for _, text in tags] == ["1,2", "3"]
    assert tags[0][0] == pytest.approx(0.71)


def test_comparison_set_content(traj: Trajectory) -> None:
    fig = plots.plot_comparison_set(traj)
    axs = _visible_axes(fig)
    assert [ax.get_ylabel() for ax in axs] == [
        "inertial speed |V| (= airspeed: no wind) [m/s]",
        "dynamic pressure q [kPa], log scale",
        "axial deceleration (+ slowing) [g]",
        "altitude above ground [m]",
    ]
    assert axs[3].get_xlabel() == "downrange [m]"
    np.testing.assert_array_equal(axs[0].lines[0].get_ydata(), traj["speed_mps"])
    np.testing.assert_array_equal(axs[3].lines[0].get_xdata(), traj["downrange_m"])


def test_loads_in_summary_units_and_sign(traj: Trajectory) -> None:
    """Riser force in kN and the axial deceleration positive, as the summary gives them: the
    plotted peaks are the summary's peaks (found on the continuous solution, so the sampled
    curve may fall just short)."""
    fig = plots.plot_loads(traj)
    riser = _axis(fig, "riser force")
    assert riser.get_ylabel() == "riser force [kN]"
    y = riser.lines[0].get_ydata()
    _, shown = plots.by_canopy(traj.t, traj["riser_force_n"] / 1000.0, traj["stage"])
    np.testing.assert_allclose(y, shown)
    s = traj.summary()
    peak_kn = max(st["peak_riser_force_n"] for st in s["stages"]) / 1000.0
    assert 0.97 * peak_kn <= np.nanmax(y) <= peak_kn * (1 + 1e-9)
    decel = _axis(fig, "axial deceleration")
    d = decel.lines[0].get_ydata()
    np.testing.assert_array_equal(d, -traj["axial_g"])
    assert 0.97 * s["peak_axial_g"] <= np.max(d) <= s["peak_axial_g"] * (1 + 1e-9)


def test_zero_panels_are_left_out_and_named(traj: Trajectory, windy: Trajectory) -> None:
    planar = plots.plot_attitude(traj)
    assert [ax.get_ylabel() for ax in _visible_axes(planar)] == [
        "pitch θ [deg]",
        "angle of attack [deg]",
    ]
    assert "not drawn, zero throughout: yaw ψ, roll φ" in planar.get_suptitle()
    canopy = plots.plot_canopy(traj)
    assert "canopy yaw σ, canopy relative roll ξ" in canopy.get_suptitle()
    full = plots.plot_attitude(windy)
    assert len(_visible_axes(full)) == 4 and "not drawn" not in full.get_suptitle()
    # An overlay with data in a panel keeps it.
    fake = {"t_s": traj.t, "psi_deg": np.full(len(traj.t), 1.0)}
    assert len(_visible_axes(plots.plot_attitude(traj, others=[("x", fake)]))) == 3


def _metres_per_pixel(ax) -> tuple[float, float]:
    (x0, y0), (x1, y1) = ax.transData.transform([(0.0, 0.0), (100.0, 100.0)])
    return 100.0 / (x1 - x0), 100.0 / (y1 - y0)


@pytest.mark.parametrize("which", ["comparison_set", "flight_path"])
def test_paths_are_drawn_to_scale(traj: Trajectory, windy: Trajectory, which: str) -> None:
    for t in (traj, windy):
        fig = plots.PLOTS[which](t)
        fig.draw_without_rendering()
        paths = [ax for ax in _visible_axes(fig) if ax.get_xlabel() == "downrange [m]"]
        assert paths
        for ax in paths:
            mx, my = _metres_per_pixel(ax)
            assert mx == pytest.approx(my, rel=0.02), ax.get_ylabel()
            lo, hi = ax.get_ylim()
            y = ax.lines[0].get_ydata()
            assert lo <= np.min(y) and np.max(y) <= hi  # the whole path is in view


def test_ground_track_shows_the_wind_drift(windy: Trajectory) -> None:
    fig = plots.plot_flight_path(windy)
    track = _axis(fig, "north")
    x = track.lines[0].get_xdata()
    s = windy.summary()
    assert s["impact_crossrange_m"] > 100.0  # 10 m/s toward east for ~15 s
    assert x[-1] == pytest.approx(s["impact_crossrange_m"], abs=0.5)
    assert f"{s['impact_crossrange_m']:.1f} m crossrange" in fig.get_suptitle()


def test_ground_track_is_a_map_north_up_east_right(windy: Trajectory) -> None:
    fig = plots.plot_flight_path(windy)
    fig.draw_without_rendering()
    track = _axis(fig, "north")
    assert track.get_xlabel() == "crossrange, east [m]"
    assert track.get_ylabel() == "downrange, north [m]"
    np.testing.assert_array_equal(track.lines[0].get_xdata(), windy["crossrange_m"])  # east
    np.testing.assert_array_equal(track.lines[0].get_ydata(), windy["downrange_m"])  # north
    assert not track.xaxis_inverted() and not track.yaxis_inverted()
    # On the screen: the impact, north-east of the release, is up and to the right of it.
    (px0, py0), (px1, py1) = track.transData.transform(
        [(0.0, 0.0), (windy["crossrange_m"][-1], windy["downrange_m"][-1])]
    )
    assert px1 > px0 and py1 > py0
    mx, my = _metres_per_pixel(track)
    assert mx == pytest.approx(my, rel=0.02)  # to scale
    lo, hi = track.get_ylim()
    assert lo <= 0.0 and windy["downrange_m"].max() <= hi


def _runs(y: np.ndarray) -> list[np.ndarray]:
    """The maximal runs of finite values of a drawn line (what is drawn joined)."""
    out, cur = [], []
    for v in y:
        if np.isfinite(v):
            cur.append(v)
        elif cur:
            out.append(np.array(cur))
            cur = []
    return [*out, np.array(cur)] if cur else out


@pytest.mark.parametrize(
    ("make", "part", "channel", "scale"),
    [
        (plots.plot_canopy, "canopy pitch", "eta_deg", 1.0),
        (plots.plot_canopy, "swing", "swing_deg", 1.0),
        (plots.plot_loads, "riser force", "riser_force_n", 1e-3),
        (plots.plot_loads, "drag area", "drag_area_m2", 1.0),
    ],
)
def test_canopy_channels_break_where_no_canopy_is_attached(
    traj: Trajectory, make, part: str, channel: str, scale: float
) -> None:
    stage = np.asarray(traj["stage"])
    assert stage[0] == -1 and set(stage) == {-1.0, 0.0, 1.0}  # no canopy, then two
    line = _axis(make(traj), part).lines[0]
    t, y = line.get_xdata(), line.get_ydata()
    assert np.isnan(y[t < traj.event("stage1_line_stretch").t_s]).all()  # no canopy: not 0
    # One drawn run per canopy, each exactly that canopy's samples: no line joins the two.
    v = np.asarray(traj[channel]) * scale
    runs = _runs(y)
    assert len(runs) == 2
    for k, run in zip((0, 1), runs):
        np.testing.assert_array_equal(run, v[stage == k])


def test_dynamic_pressure_in_kpa_on_a_log_scale(traj: Trajectory) -> None:
    for fig in (plots.plot_flight(traj), plots.plot_comparison_set(traj)):
        fig.draw_without_rendering()
        ax = _axis(fig, "dynamic pressure")
        assert ax.get_ylabel() == "dynamic pressure q [kPa], log scale"
        assert ax.get_yscale() == "log"
        y = ax.lines[0].get_ydata()
        np.testing.assert_allclose(y, traj["q_pa"] / 1000.0)
        lo, hi = ax.get_ylim()
        # The descent's tenths of a kPa and the release's tens of kPa both in view.
        descent = y[traj.t > 10.0]
        assert lo <= descent.min() < 1.0 and 30.0 < y.max() <= hi
        assert hi / lo < 1e4


def test_speed_says_which_speed(windy: Trajectory) -> None:
    ax = plots.plot_comparison_set(windy).axes[0]
    assert "inertial" in ax.get_ylabel() and "airspeed" in ax.get_ylabel()
    names = [ln.get_label() for ln in ax.lines]
    assert names[:2] == ["chutesim 9dof inertial speed |V|", "chutesim 9dof airspeed"]
    np.testing.assert_array_equal(ax.lines[1].get_ydata(), windy["airspeed_mps"])


def test_overlays(traj: Trajectory, traj12: Trajectory) -> None:
    t = np.linspace(0.5, 14.0, 30)
    measured = {
        "t_s": t,
        "speed_mps": traj.interp("speed_mps", t) + 1.0,
        "riser_force_n": traj.interp("riser_force_n", t),
    }
    fig = plots.plot_comparison_set(
        traj, others=[("12-DOF", traj12), ("test", measured)], label="9-DOF"
    )
    speed_ax, q_ax = fig.axes[0], fig.axes[1]
    labels_ = [ln.get_label() for ln in speed_ax.lines]
    assert labels_[:3] == ["9-DOF", "12-DOF", "test"]
    assert speed_ax.lines[2].get_linestyle() == "None"  # measured data as markers
    assert [ln.get_label() for ln in q_ax.lines][:2] == ["9-DOF", "12-DOF"]  # no q in `test`
    fig = plots.plot_attitude(traj, others=[("12-DOF", traj12)])
    assert len(fig.axes[0].lines) >= 2
    loads = plots.plot_loads(traj, others=[("test", measured)])
    riser = _axis(loads, "riser force")
    np.testing.assert_allclose(riser.lines[1].get_ydata(), measured["riser_force_n"] / 1000.0)


def test_png_render(traj: Trajectory) -> None:
    buf = io.BytesIO()
    plots.plot_loads(traj).savefig(buf, format="png", dpi=40)
    assert buf.getvalue()[:8] == PNG and len(buf.getvalue()) > 2000


def test_save_all_names(tmp_path, traj: Trajectory) -> None:
    paths = plots.save_all(traj, tmp_path / "out", dpi=40)
    assert [p.name for p in paths] == [
        "trajectory.png",
        "flight_path.png",
        "flight.png",
        "attitude.png",
        "canopy.png",
        "loads.png",
    ]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == PNG and len(data) > 2000
    assert plt.get_fignums() == []


def test_non_impact_trajectory_plots(default_scenario) -> None:
    t = simulate(default_scenario.with_value("end.t_max_s", 2.0), dt_out=0.05)
    for make, _ in PLOTS:
        fig = make(t)
        assert "time_limit" in fig.get_suptitle()
        assert not any("stage2_line_stretch" in text for text in _legend_texts(fig))
        fig.savefig(io.BytesIO(), format="png", dpi=30)


def test_every_output_has_words_and_the_core_unit() -> None:
    for name, unit in _core.channels():
        d = labels.channel_display(name)
        assert name in labels.CHANNELS, name
        assert d.unit == unit or name.endswith("riser_force_n"), name  # kN
    for name, unit in [*_core.summary_fields(), *_core.stage_fields()]:
        assert name in labels.OUTPUTS, name
        d = labels.output_display(f"descent.{name}")
        assert d.label.startswith("descent stage: ")
        assert d.unit == ("kN" if unit == "N" else unit)
    assert labels.output_display("lifting.peak_riser_force_n").scale == 1e-3
    assert labels.output_display("peak_axial_g").label == "peak axial deceleration"


_coords = arrays(
    float,
    hs.integers(1, 40),
    elements=hs.floats(-1e5, 1e5, allow_nan=False, allow_infinity=False),
)


@settings(max_examples=200, deadline=None)
@given(x=_coords, y=_coords, ground=hs.booleans())
def test_scaled_limits_hold_the_path_in_a_bounded_frame(x, y, ground: bool) -> None:
    """Whatever the path: every point inside, the frame's height/width within [0.12, 1] (so
    an equal-aspect panel is neither a sliver nor a tower), and the ground in view."""
    n = min(len(x), len(y))
    x, y = x[:n], y[:n]
    (x0, x1), (y0, y1) = plots._scaled_limits(x, y, ground=ground)
    assert x0 <= x.min() and x.max() <= x1
    assert y0 <= y.min() and y.max() <= y1
    ratio = (y1 - y0) / (x1 - x0)
    assert 0.12 * (1 - 1e-9) <= ratio <= 1.0 * (1 + 1e-9)
    if ground:
        assert y0 <= 0.0

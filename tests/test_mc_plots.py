"""Tests of chutesim.plots.mc: figures, artists and PNG output, headless."""

from concurrent.futures import ThreadPoolExecutor

import matplotlib

matplotlib.use("Agg")  # before pyplot is imported anywhere; the module itself never uses pyplot

import matplotlib.pyplot as plt  # noqa: E402  (only to check no pyplot figure is created)
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from chutesim.mc import statistics as st  # noqa: E402
from chutesim.plots import mc as mp  # noqa: E402


@pytest.fixture
def impacts():
    rng = np.random.default_rng(0)
    xy = rng.multivariate_normal([400.0, -50.0], [[900.0, 300.0], [300.0, 400.0]], size=3000)
    return xy[:, 0], xy[:, 1]


def _assert_png(fig, path):
    fig.savefig(path, dpi=60)
    data = path.read_bytes()
    assert len(data) > 1000
    assert data[:8] == b"\x89PNG\r\n\x1a\n"


# --------------------------------------------------------------------------- footprint


@pytest.mark.parametrize(("ellipses", "cep"), [((1, 2, 3), True), ((2,), False), ((), True)])
def test_plot_footprint_artists(impacts, tmp_path, ellipses, cep):
    x, y = impacts
    fig = mp.plot_footprint(x, y, aim=(350.0, 0.0), ellipses=ellipses, cep=cep)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 1
    ax = fig.axes[0]

    assert len(ax.collections) == 1  # the scatter
    assert ax.collections[0].get_offsets().shape == (3000, 2)
    n_lines = len(ellipses) + (2 if cep else 0) + 2  # + mean and aim markers
    assert len(ax.lines) == n_lines
    assert len(ax.get_legend().get_texts()) == n_lines + 1
    # A map: crossrange (east) to the right, downrange (north) up.
    assert ax.get_xlabel() == "crossrange y, east [m]"
    assert ax.get_ylabel() == "downrange x, north [m]"
    assert ax.get_aspect() == 1.0
    np.testing.assert_array_equal(ax.collections[0].get_offsets(), np.column_stack([y, x]))

    # The drawn ellipses / circles are the statistics module's.
    for line, k in zip(ax.lines, ellipses):
        xs, ys = st.covariance_ellipse(x, y, k).points()
        np.testing.assert_allclose(line.get_xdata(), ys)
        np.testing.assert_allclose(line.get_ydata(), xs)
    if cep:
        mx, my = np.mean(x), np.mean(y)
        for line, level in zip(ax.lines[len(ellipses) :], (0.5, 0.9)):
            r = np.hypot(line.get_xdata() - my, line.get_ydata() - mx)
            np.testing.assert_allclose(r, st.cep(x, y, level), rtol=1e-9)
    aim_line = ax.lines[-1]
    assert (aim_line.get_xdata()[0], aim_line.get_ydata()[0]) == (0.0, 350.0)

    _assert_png(fig, tmp_path / "footprint.png")


def test_footprint_is_a_map_north_up_east_right():
    # Impacts north-east of the aim: up and to the right of it on the screen.
    x = np.array([900.0, 1000.0, 1100.0, 1000.0])  # downrange, north
    y = np.array([150.0, 200.0, 250.0, 180.0])  # crossrange, east
    fig = mp.plot_footprint(x, y, aim=(0.0, 0.0), ellipses=(), cep=False)
    fig.draw_without_rendering()
    ax = fig.axes[0]
    assert not ax.xaxis_inverted() and not ax.yaxis_inverted()
    aim_px = ax.transData.transform((0.0, 0.0))
    for px, py in ax.transData.transform(ax.collections[0].get_offsets()):
        assert px > aim_px[0] and py > aim_px[1]
    # The northernmost impact is the highest on the screen.
    offsets = ax.collections[0].get_offsets()
    assert offsets[np.argmax(offsets[:, 1])][1] == x.max()


def test_plot_footprint_into_existing_axes(impacts, tmp_path):
    x, y = impacts
    fig = Figure()
    ax_left, ax_right = fig.subplots(1, 2)
    assert mp.plot_footprint(x, y, ax=ax_right) is fig
    assert len(ax_right.lines) == 3 + 2 + 2 and not ax_left.lines

    parent = Figure()
    sub = parent.subfigures(1, 2)[1]
    ax_sub = sub.add_subplot()
    assert mp.plot_footprint(x, y, ax=ax_sub, ellipses=(1,)) is parent  # root, not the SubFigure
    assert len(ax_sub.lines) == 1 + 2 + 2
    _assert_png(parent, tmp_path / "sub.png")


def test_plot_footprint_rejects_bad_input(impacts):
    x, y = impacts
    with pytest.raises(ValueError, match="mismatched lengths"):
        mp.plot_footprint(x, y[:-1])
    with pytest.raises(ValueError, match="y: .*NaN"):
        mp.plot_footprint(x, np.where(np.arange(x.size) == 3, np.nan, y))


# --------------------------------------------------------------------------- histograms


def test_plot_histograms_grid(tmp_path):
    rng = np.random.default_rng(1)
    outputs = {
        "impact_speed_m_s": rng.normal(7.0, 0.4, 2000),
        "flight_time_s": rng.gamma(5.0, 10.0, 2000),
        "max_load_n": rng.lognormal(8.0, 0.3, 2000),
        "constant_m": np.full(2000, 3.0),
    }
    fig = mp.plot_histograms(outputs, bins=40)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 4
    assert [ax.get_title() for ax in fig.axes] == list(outputs)
    for ax, values in zip(fig.axes, outputs.values()):
        assert len(ax.patches) == 40  # the bars
        assert sum(p.get_height() for p in ax.patches) == values.size
        d = st.describe(values, percentiles=(1, 99))
        xs = [line.get_xdata()[0] for line in ax.lines]
        np.testing.assert_allclose(xs, [d["mean"], d["p1"], d["p99"]])
    _assert_png(fig, tmp_path / "hist.png")

    one = mp.plot_histograms({"a": np.arange(10.0)})
    assert len(one.axes) == 1 and len(one.axes[0].patches) == 50


def test_plot_histograms_rejects_bad_input():
    with pytest.raises(ValueError, match="outputs: empty"):
        mp.plot_histograms({})
    with pytest.raises(ValueError, match=r"outputs\['b'\].*NaN"):
        mp.plot_histograms({"a": np.ones(3), "b": np.array([1.0, np.nan])})


def test_plot_histograms_with_names_and_units():
    """Titles in words, the unit on the axis, forces shown in kN (the summary's unit), few
    enough x ticks that their labels cannot collide."""
    from chutesim.presentation import output_display

    rng = np.random.default_rng(4)
    outputs = {
        "impact_speed_mps": rng.normal(21.0, 0.7, 800),
        "lifting.peak_riser_force_n": rng.normal(2.17e5, 1.7e4, 800),
    }
    labels = {k: output_display(k) for k in outputs}
    fig = mp.plot_histograms(outputs, labels=labels)
    speed, force = fig.axes
    assert speed.get_title() == "impact speed" and speed.get_xlabel() == "impact speed [m/s]"
    assert force.get_title() == "lifting stage: peak riser force"
    assert force.get_xlabel() == "lifting stage: peak riser force [kN]"
    mean_line = force.lines[0].get_xdata()[0]
    assert mean_line == pytest.approx(np.mean(outputs["lifting.peak_riser_force_n"]) / 1000.0)
    fig.draw_without_rendering()
    for ax in fig.axes:
        assert not ax.xaxis.get_offset_text().get_text()  # no "1e5" offset
        boxes = [t.get_window_extent() for t in ax.get_xticklabels() if t.get_text()]
        boxes = [b for b in boxes if ax.get_window_extent().x0 - 1 <= b.x0]
        assert len(boxes) <= 7
        for a, b in zip(boxes, boxes[1:]):
            assert a.x1 < b.x0, [t.get_text() for t in ax.get_xticklabels()]


def test_histogram_legends_cover_no_bar_and_say_units_at_one_precision():
    from chutesim.plots.labels import output_display

    rng = np.random.default_rng(4)
    outputs = {
        "impact_speed_mps": rng.normal(21.0, 0.7, 800),
        "impact_downrange_m": rng.normal(1014.0, 40.0, 800),
        "lifting.peak_riser_force_n": rng.normal(2.17e5, 1.7e4, 800),
        "apex_alt_m": rng.uniform(100.0, 200.0, 800),  # flat: bars up to the legend's side
    }
    labels = {k: output_display(k) for k in outputs}
    fig = mp.plot_histograms(outputs, labels=labels)
    fig.draw_without_rendering()
    for ax, name in zip(fig.axes, outputs):
        legend = ax.get_legend().get_window_extent()
        for bar in ax.patches:
            if bar.get_height() > 0:
                assert not legend.overlaps(bar.get_window_extent()), name
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        unit = labels[name].unit
        assert all(t.endswith(f" {unit}") for t in texts), texts
        decimals = {len(t.split()[1].partition(".")[2]) for t in texts}
        assert len(decimals) == 1, texts  # one precision for the output's values
    speed = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert speed[0] == f"mean {np.mean(outputs['impact_speed_mps']):.2f} m/s"
    downrange = fig.axes[1].get_legend().get_texts()[0].get_text()
    assert downrange == f"mean {np.mean(outputs['impact_downrange_m']):.0f} m"


@pytest.mark.parametrize(
    ("lo", "hi", "decimals"),
    [(19.6, 22.7, 2), (914.0, 1118.0, 0), (0.00412, 0.0051, 6), (3.0, 3.0, 3), (0.0, 0.0, 0)],
)
def test_stat_decimals_show_the_spread_to_three_digits(lo, hi, decimals):
    assert mp.stat_decimals(lo, hi) == decimals


# --------------------------------------------------------------------------- tornado


def test_plot_tornado_sorted_bars(tmp_path):
    rng = np.random.default_rng(2)
    names = [f"input_{i:02d}" for i in range(20)]
    values = rng.uniform(-1.0, 1.0, 20)
    sens = {n: {"range_m": float(v), "other": 0.0} for n, v in zip(names, values)}
    fig = mp.plot_tornado(sens, "range_m", top=15)
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    ax = fig.axes[0]
    bars = ax.patches
    assert len(bars) == 15

    # Largest |value| at the top (highest y), top-15 only, signs preserved.
    by_height = sorted(bars, key=lambda b: b.get_y(), reverse=True)
    widths = np.array([b.get_width() for b in by_height])
    expected = sorted(values, key=abs, reverse=True)[:15]
    np.testing.assert_allclose(widths, expected)
    labels = [t.get_text() for t in ax.get_yticklabels()][::-1]
    assert labels == [names[i] for i in np.argsort(-np.abs(values))[:15]]
    assert all((b.get_facecolor()[0] > b.get_facecolor()[2]) == (b.get_width() > 0) for b in bars)
    assert len(ax.texts) == 15  # value annotations
    assert "range_m" in ax.get_xlabel()
    _assert_png(fig, tmp_path / "tornado.png")

    assert len(mp.plot_tornado(sens, "range_m", top=50).axes[0].patches) == 20


def test_plot_tornado_from_rank_correlation():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=500), rng.normal(size=500)
    sens = st.rank_correlation({"a": a, "b": b, "c": np.ones(500)}, {"out": a - 0.2 * b})
    ax = mp.plot_tornado(sens, "out").axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["c", "b", "a"]


def test_plot_tornado_rejects_bad_input():
    with pytest.raises(ValueError, match=r"'missing' not in sensitivity.*available outputs"):
        mp.plot_tornado({"a": {"x": 0.1}}, "missing")
    with pytest.raises(ValueError, match="sensitivity: empty"):
        mp.plot_tornado({}, "x")
    with pytest.raises(ValueError, match="non-finite"):
        mp.plot_tornado({"a": {"x": float("nan")}}, "x")


def test_plot_tornado_several_outputs_and_title_inside_the_figure():
    rng = np.random.default_rng(5)
    names = [f"forebody.aero.a_very_long_input_name_{i:02d}" for i in range(12)]
    sens = {n: {"impact_downrange_m": rng.uniform(-1, 1), "impact_speed_mps": 0.1} for n in names}
    from chutesim.presentation import output_display

    outs = ["impact_downrange_m", "impact_speed_mps"]
    fig = mp.plot_tornado(sens, outs, top=8, labels={o: output_display(o) for o in outs})
    assert len(fig.axes) == 2 and all(len(ax.patches) == 8 for ax in fig.axes)
    assert fig.axes[0].get_title(loc="left").startswith("Sensitivity of impact downrange")
    assert fig.axes[1].get_xlabel() == "Spearman rank correlation with impact speed"
    fig.draw_without_rendering()
    width = fig.bbox.width
    for ax in fig.axes:  # titles and value labels inside the figure (the old title ran off)
        for t in [ax.title, ax._left_title, *ax.texts]:  # noqa: SLF001
            if t.get_text():
                b = t.get_window_extent()
                assert 0 <= b.x0 and b.x1 <= width, t.get_text()
    with pytest.raises(ValueError, match="no output"):
        mp.plot_tornado(sens, [])


# --------------------------------------------------------------------------- headless / threads


def test_plots_work_in_threads_without_pyplot(impacts, tmp_path):
    x, y = impacts

    def job(i):
        fig = mp.plot_footprint(x + i, y)
        path = tmp_path / f"fp{i}.png"
        fig.savefig(path, dpi=50)
        return path.stat().st_size

    with ThreadPoolExecutor(max_workers=4) as pool:
        sizes = list(pool.map(job, range(4)))
    assert all(s > 1000 for s in sizes)
    assert plt.get_fignums() == []  # nothing went through pyplot's figure manager

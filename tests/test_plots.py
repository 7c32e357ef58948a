"""chutesim.plots: every plot builds a Figure (no pyplot), renders to PNG, overlays others."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402  (only to check that no pyplot figure appears)
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from chutesim import Scenario, Trajectory, plots, simulate  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"
PLOTS = [
    (plots.plot_comparison_set, 4),
    (plots.plot_attitude, 4),
    (plots.plot_canopy, 4),
    (plots.plot_loads, 3),
]


@pytest.fixture(scope="module")
def traj() -> Trajectory:
    return simulate(Scenario.default(), dt_out=0.02)


@pytest.fixture(scope="module")
def traj12() -> Trajectory:
    return simulate(Scenario.default(), dt_out=0.02, model="12dof")


def _texts(fig: Figure) -> str:
    return " ".join(t.get_text() for ax in fig.axes for t in ax.texts)


@pytest.mark.parametrize(("make", "n_axes"), PLOTS)
def test_plot_builds_with_event_markers(traj: Trajectory, make, n_axes: int) -> None:
    fig = make(traj)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == n_axes
    texts = _texts(fig)
    assert "stage1_line_stretch" in texts and "impact" in texts
    assert "stage1_cut_away / stage2_line_stretch" in texts  # simultaneous events share a label
    for ax in fig.axes:
        assert ax.get_ylabel()
        assert len(ax.lines) >= 1
    assert plt.get_fignums() == []


def test_comparison_set_content(traj: Trajectory) -> None:
    fig = plots.plot_comparison_set(traj)
    ylabels = [ax.get_ylabel() for ax in fig.axes]
    assert ylabels == [
        "speed [m/s]",
        "dynamic pressure q [Pa]",
        "axial acceleration [g]",
        "altitude above ground [m]",
    ]
    assert fig.axes[3].get_xlabel() == "downrange [m]"
    np.testing.assert_array_equal(fig.axes[0].lines[0].get_ydata(), traj["speed_mps"])
    np.testing.assert_array_equal(fig.axes[3].lines[0].get_xdata(), traj["downrange_m"])


def test_overlays(traj: Trajectory, traj12: Trajectory) -> None:
    t = np.linspace(0.5, 14.0, 30)
    measured = {"t_s": t, "speed_mps": traj.interp("speed_mps", t) + 1.0}
    fig = plots.plot_comparison_set(
        traj, others=[("12-DOF", traj12), ("test", measured)], label="9-DOF"
    )
    speed_ax, q_ax = fig.axes[0], fig.axes[1]
    labels = [ln.get_label() for ln in speed_ax.lines]
    assert labels[:3] == ["9-DOF", "12-DOF", "test"]
    assert speed_ax.lines[2].get_linestyle() == "None"  # measured data as markers
    assert [ln.get_label() for ln in q_ax.lines][:2] == ["9-DOF", "12-DOF"]  # no q in `test`
    fig = plots.plot_attitude(traj, others=[("12-DOF", traj12)])
    assert len(fig.axes[0].lines) >= 2


def test_png_render(traj: Trajectory) -> None:
    buf = io.BytesIO()
    plots.plot_loads(traj).savefig(buf, format="png", dpi=40)
    assert buf.getvalue()[:8] == PNG and len(buf.getvalue()) > 2000


def test_save_all_names(tmp_path, traj: Trajectory) -> None:
    paths = plots.save_all(traj, tmp_path / "out", dpi=40)
    assert [p.name for p in paths] == ["trajectory.png", "attitude.png", "canopy.png", "loads.png"]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == PNG and len(data) > 2000
    assert plt.get_fignums() == []


def test_non_impact_trajectory_plots() -> None:
    t = simulate(Scenario.default().with_value("end.t_max_s", 2.0), dt_out=0.05)
    fig = plots.plot_comparison_set(t)
    assert "time_limit" in fig.get_suptitle()
    assert "stage2_line_stretch" not in _texts(fig)

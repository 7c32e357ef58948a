"""Design-study figures: the Sobol' chart's shape and whiskers, and parameter axes that say
their units (issue 22, section 4)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from chutesim.design import SobolResult, sweep  # noqa: E402
from chutesim.design.plots import param_label, param_unit, plot_sobol  # noqa: E402

CT = "stages.descent.ct_scale"
MASS = "forebody.structure_mass_kg"
PARAMS = [CT, "stages.lifting.ct_scale", MASS, "release.mach", "release.flight_path_deg"]


def _sobol_result(top_ci: float) -> SobolResult:
    outputs = ["impact_speed_mps", "impact_downrange_m", "apex_alt_m"]
    res = SobolResult(params=PARAMS, outputs=outputs, n=512, level=0.95, bounds={})
    for o in outputs:
        res.first[o] = {p: 0.1 for p in PARAMS}
        res.total[o] = {p: 0.12 for p in PARAMS}
        res.first_ci[o] = {p: (0.05, 0.15) for p in PARAMS}
        res.total_ci[o] = {p: (0.08, 0.16) for p in PARAMS}
        res.n_used[o] = 512
    res.first["impact_speed_mps"][CT] = 0.98
    res.first_ci["impact_speed_mps"][CT] = (0.85, top_ci)
    return res


def test_sobol_figure_is_not_a_strip_and_shows_every_whisker():
    fig = plot_sobol(_sobol_result(top_ci=1.12))
    w, h = fig.get_size_inches()
    assert w / h < 2.5 and w <= 16.0, (w, h)  # was 25.5 x 3.8 inches for 3 x 5
    fig.draw_without_rendering()
    for ax in fig.axes:
        lo, hi = ax.get_ylim()
        for coll in ax.collections:
            if isinstance(coll, LineCollection):  # the interval whiskers
                ys = np.concatenate([seg[:, 1] for seg in coll.get_segments()])
                assert lo <= ys.min() and ys.max() <= hi, (ax.get_title(), ys.max(), hi)
    assert fig.axes[0].get_ylim()[1] >= 1.12
    assert fig.axes[1].get_ylim()[1] == pytest.approx(1.05)  # [0, 1] and a margin otherwise


@pytest.mark.parametrize(
    ("path", "unit"),
    [(MASS, "kg"), (CT, "-"), ("release.mach", "-"), ("release.flight_path_deg", "deg"),
     ("release.speed_mps", "m/s"), ("release.alt_m", "m"), ("environment.wind.alt_m", "m")],
)  # fmt: skip
def test_param_unit_from_the_name(path, unit):
    assert param_unit(path) == unit
    assert param_label(path) == f"{path} [{unit}]"


@pytest.fixture(scope="module")
def grid():
    return sweep(None, {CT: [0.8, 1.0, 1.2], MASS: [900.0, 1040.0, 1200.0]}, threads=2)


def test_sweep_axes_say_their_units(grid):
    fig = grid.plot_contour("impact_speed_mps")
    ax = fig.axes[0]
    assert ax.get_xlabel() == f"{CT} [-]" and ax.get_ylabel() == f"{MASS} [kg]"
    assert fig.axes[1].get_ylabel() == "impact_speed_mps [m/s]"  # the colour bar
    line = grid.plot_line("impact_speed_mps", MASS).axes[0]
    assert line.get_xlabel() == f"{MASS} [kg]"
    labels = [ln.get_label() for ln in line.lines]
    assert f"{CT} = 0.8" in labels  # a dimensionless family: no unit to add
    by_mass = grid.plot_line("impact_speed_mps", CT).axes[0]
    assert f"{MASS} = 900 kg" in [ln.get_label() for ln in by_mass.lines]
    lhs = sweep(None, bounds={CT: (0.8, 1.2), MASS: (900.0, 1200.0), "release.mach": (0.9, 0.95)},
                mode="lhs", n=8, threads=2)  # fmt: skip
    scatter = lhs.plot_contour("impact_speed_mps").axes[0]
    assert scatter.get_xlabel() == f"{CT} [-]" and scatter.get_ylabel() == f"{MASS} [kg]"

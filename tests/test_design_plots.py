"""Design-study figures: the Sobol' chart's shape and whiskers, and parameter axes that say
their units (issue 22, section 4)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from chutesim.design import sweep  # noqa: E402
from chutesim.design.plots import param_label, param_unit  # noqa: E402

CT = "stages.descent.ct_scale"
MASS = "forebody.structure_mass_kg"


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

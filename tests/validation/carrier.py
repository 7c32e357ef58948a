"""The forebody as a carrier at constant velocity, for the closed-form checks of what hangs
from it (the CPAS inflation's infinite-mass limit, the snatch's spring–mass): no gravity, no
aerodynamic force or moment, its mass and inertia scaled up together."""

from __future__ import annotations

from typing import Any

from chutesim import Gravity


def carrier_values(
    structure_mass_kg: float, speed_mps: float, inertia_scale: float
) -> dict[str, Any]:
    """Scenario values (``Scenario.with_values``) that make the forebody a carrier of
    ``structure_mass_kg`` released at ``speed_mps``, its inertia ``inertia_scale`` times the
    notional forebody's."""
    return {
        "environment.gravity": Gravity.constant(0.0),
        "forebody.structure_mass_kg": structure_mass_kg,
        "forebody.ixx_kgm2": 26.0 * inertia_scale,
        "forebody.iyy_kgm2": 1150.0 * inertia_scale,
        "forebody.izz_kgm2": 1150.0 * inertia_scale,
        "forebody.aero.ca_scale": 0.0,
        "forebody.aero.cn_scale": 0.0,
        "forebody.aero.cm_scale": 0.0,
        "release.mach": None,
        "release.speed_mps": speed_mps,
    }

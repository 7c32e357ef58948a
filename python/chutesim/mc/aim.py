"""The aim point of a study's footprint statistics: the nominal flight, in calm air.

Miss distances (``mean_miss_m``, ``cep50_aim_m``, ``cep90_aim_m``) are measured from the aim
point, the impact of the undispersed (nominal) flight. With turbulence on, one flight of the
nominal scenario meets one gust realisation: its impact is a random sample like any dispersed
flight's, tens of metres from the calm one, and a miss measured from it reads as a bias of the
whole study. So the aim is the nominal flown with turbulence off; the scenario's wind profile
and wind perturbation stay (they are not random). Each study records which flight its aim is
(``aim_basis`` in its manifest and statistics, a stable code):

- ``nominal``: the nominal flight (the scenario has no turbulence);
- ``calm_nominal``: the nominal flight in calm air (turbulence off);
- ``gust_realisation``: the nominal flight in one gust realisation: results stored before the
  aim was the calm flight, whose miss distances include that realisation's drift.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

__all__ = ["AIM_BASES", "aim_basis_of", "aim_scenario"]

#: Each aim basis (a stable code) and what it says in reports.
AIM_BASES: dict[str, str] = {
    "nominal": "nominal flight",
    "calm_nominal": "calm nominal flight (turbulence off)",
    "gust_realisation": (
        "nominal flight in one gust realisation (results stored before the aim was the calm "
        "flight: the miss distances include that realisation's drift)"
    ),
}


def aim_scenario(scenario: Any) -> tuple[Any, str]:
    """The scenario whose flight is the aim point, and its basis (``nominal`` or
    ``calm_nominal``: the scenario with ``environment.turbulence`` unset)."""
    if scenario.environment.turbulence is None:
        return scenario, "nominal"
    return scenario.with_value("environment.turbulence", None), "calm_nominal"


def aim_basis_of(manifest: Mapping[str, Any]) -> str:
    """The aim basis a study's manifest records; for one stored before it was recorded, from
    its scenario (``gust_realisation`` when it has turbulence)."""
    recorded = manifest.get("aim_basis")
    if recorded:
        return str(recorded)
    doc = json.loads(manifest.get("scenario_json") or "{}")
    turbulent = (doc.get("environment") or {}).get("turbulence") is not None
    return "gust_realisation" if turbulent else "nominal"

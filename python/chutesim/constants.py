"""The physical constants, as the core declares them (``_core.CONSTANTS``): read them here,
never write their values again.

- ``G0_MPS2``: standard gravity, m/s² (US76; also the g of accelerations shown in g);
- ``R0_M``: the US76 effective Earth radius of the geopotential formula, m;
- ``R_STAR_J_KMOL_K``, ``M0_KG_KMOL``, ``GAMMA_AIR``: the US76 gas constant, sea-level molecular
  weight of air and ratio of specific heats; ``R_AIR_J_KG_K`` = R*/M0.
"""

from __future__ import annotations

from chutesim import _core

__all__ = ["GAMMA_AIR", "G0_MPS2", "M0_KG_KMOL", "R0_M", "R_AIR_J_KG_K", "R_STAR_J_KMOL_K"]

G0_MPS2: float = _core.CONSTANTS["g0_mps2"]
R0_M: float = _core.CONSTANTS["r0_m"]
R_STAR_J_KMOL_K: float = _core.CONSTANTS["r_star_j_kmol_k"]
M0_KG_KMOL: float = _core.CONSTANTS["m0_kg_kmol"]
GAMMA_AIR: float = _core.CONSTANTS["gamma_air"]
R_AIR_J_KG_K: float = _core.CONSTANTS["r_air_j_kg_k"]

"""The physical constants are the core's (``_core.CONSTANTS``), with the 1976 standard's values,
and the Python layer reads them from there."""

from __future__ import annotations

import pytest

from chutesim import _core, constants

# The U.S. Standard Atmosphere 1976 document's values, written here on purpose: an independent
# statement of what the core must declare.
US76 = {
    "g0_mps2": 9.80665,
    "r0_m": 6_356_766.0,
    "r_star_j_kmol_k": 8314.32,
    "m0_kg_kmol": 28.9644,
    "gamma_air": 1.4,
}


def test_core_declares_the_us76_constants() -> None:
    got = dict(_core.CONSTANTS)
    assert {k: got[k] for k in US76} == US76
    assert got["r_air_j_kg_k"] == pytest.approx(8314.32 / 28.9644, rel=1e-15)
    assert set(got) == {*US76, "r_air_j_kg_k"}


def test_python_names_read_the_core() -> None:
    assert constants.G0_MPS2 == _core.CONSTANTS["g0_mps2"]
    assert constants.R0_M == _core.CONSTANTS["r0_m"]
    assert constants.R_AIR_J_KG_K == _core.CONSTANTS["r_air_j_kg_k"]


def test_the_atmosphere_uses_them() -> None:
    # Speed of sound at sea level, sqrt(gamma R T0) with T0 = 288.15 K: 340.294 m/s in US76.
    ((_, _, _, a),) = _core.atmosphere([0.0])  # (T, p, rho, a)
    assert a == pytest.approx((constants.GAMMA_AIR * constants.R_AIR_J_KG_K * 288.15) ** 0.5)

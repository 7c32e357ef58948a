"""The unit registry (:mod:`chutesim.units`): one module, read by the measured-data comparison
(which keeps raising its own error) and by the presentation layer."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from chutesim import _core, units
from chutesim.flight import compare
from chutesim.units import UNITS, UnitError, convert, parse_column_name, unit_info


def test_the_readers_use_the_registry_of_the_units_module() -> None:
    # the same objects, not a copy: one registry (compare and the sounding CSV reader)
    from chutesim.environment import sounding_csv

    assert compare.unit_info is unit_info
    assert compare.parse_column_name is parse_column_name
    assert sounding_csv.unit_info is unit_info
    assert not hasattr(compare, "UNITS")


def test_g_is_the_core_g0() -> None:
    assert unit_info("g") == ("acceleration", _core.CONSTANTS["g0_mps2"])
    assert unit_info("kgf") == ("force", _core.CONSTANTS["g0_mps2"])


def test_errors() -> None:
    with pytest.raises(UnitError, match="unknown unit 'furlong'"):
        convert(1.0, "furlong", "m")
    with pytest.raises(UnitError, match="different dimensions"):
        convert(1.0, "ft", "Pa")
    # compare keeps its own error type, which is a UnitError
    with pytest.raises(compare.MeasuredDataError, match="unknown unit"):
        compare.convert(1.0, "furlong", "m")
    assert issubclass(compare.MeasuredDataError, UnitError)


_BY_DIM: dict[str, list[str]] = {}
for _name, (_dim, _) in UNITS.items():
    _BY_DIM.setdefault(_dim, []).append(_name)
_PAIRS = st.sampled_from(sorted(_BY_DIM)).flatmap(
    lambda d: st.tuples(st.sampled_from(_BY_DIM[d]), st.sampled_from(_BY_DIM[d]))
)


@given(_PAIRS, st.floats(-1e6, 1e6, allow_nan=False))
def test_conversions_within_a_dimension_round_trip(pair: tuple[str, str], v: float) -> None:
    a, b = pair
    back = float(convert(convert(v, a, b), b, a))
    assert math.isclose(back, v, rel_tol=1e-12, abs_tol=1e-9)


@given(st.sampled_from(sorted(UNITS)))
def test_every_spelling_reads_back_from_a_column_name(unit: str) -> None:
    name, base, got = parse_column_name(f"speed [{unit}]")
    assert (name, base, got) == ("speed", "speed", unit)
    assert units.unit_info(unit) == UNITS[unit]

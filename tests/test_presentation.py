"""The presentation layer (:mod:`chutesim.presentation`): one display declaration for every
channel and output the core declares, each scale converting the SI unit into the shown unit,
and every value shown to its declared precision."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from chutesim import _core, presentation
from chutesim.presentation import CHANNELS, OUTPUTS, Display, channel_display, output_display
from chutesim.units import convert

_CORE_CHANNELS = dict(_core.channels())
_CORE_OUTPUTS = {**dict(_core.stage_fields()), **dict(_core.summary_fields())}


def test_exactly_the_core_channels_and_outputs_are_declared() -> None:
    assert sorted(CHANNELS) == sorted(_CORE_CHANNELS)
    assert sorted(OUTPUTS) == sorted(_CORE_OUTPUTS)


def test_the_import_check_finds_a_missing_an_extra_and_a_wrong_scale() -> None:
    decls = dict(presentation._CHANNEL_DECLS)
    assert presentation.check_declarations(decls, _CORE_CHANNELS, "channel") == []
    del decls["alt_m"]
    decls["altitude_ft"] = Display("", "altitude", "ft", 1 / 0.3048, 0)
    decls["riser_force_n"] = Display("", "riser force", "kN", 1.0, 3)
    decls["q_pa"] = Display("", "q", "", 1e-3, 0)
    decls["mach"] = Display("", "Mach", "m", 1.0, 3)
    problems = presentation.check_declarations(decls, _CORE_CHANNELS, "channel")
    assert len(problems) == 5, problems
    text = "\n".join(problems)
    for name in ("alt_m", "altitude_ft", "riser_force_n", "q_pa", "mach"):
        assert repr(name) in text
    with pytest.raises(RuntimeError, match="disagrees with the core"):
        presentation._resolve(decls, _CORE_CHANNELS, "channel")


_NAMES = st.sampled_from(
    [("channel", n) for n in CHANNELS] + [("output", n) for n in OUTPUTS]
    + [("output", f"descent.{n}") for n in dict(_core.stage_fields())]
)  # fmt: skip


def _display(kind_name: tuple[str, str]) -> Display:
    kind, name = kind_name
    return channel_display(name) if kind == "channel" else output_display(name)


@given(_NAMES)
def test_every_scale_converts_the_si_unit_into_the_shown_unit(kind_name: tuple[str, str]) -> None:
    d = _display(kind_name)
    si = (_CORE_CHANNELS if kind_name[0] == "channel" else _CORE_OUTPUTS)[
        kind_name[1].rpartition(".")[2]
    ]
    assert d.decimals is not None and d.label and d.label != d.name
    assert abs(d.scale) == pytest.approx(float(convert(1.0, si, d.unit)), rel=1e-12)


@given(_NAMES, st.floats(-1e7, 1e7, allow_nan=False))
def test_any_value_formats_to_its_declared_precision(kind_name: tuple[str, str], v: float) -> None:
    d = _display(kind_name)
    text = d.format(v)
    assert d.decimals is not None
    whole, _, frac = text.partition(".")
    assert len(frac) == d.decimals and whole.lstrip("-").isdigit()
    # the text is the shown value rounded to the declared decimals
    assert abs(float(text) - d.value(v)) <= 0.5 * 10.0**-d.decimals * (1 + 1e-9) + 1e-9 * abs(v)


@given(_NAMES, st.sampled_from([math.nan, math.inf, -math.inf, None]))
def test_no_value_is_a_dash(kind_name: tuple[str, str], v: float | None) -> None:
    assert _display(kind_name).format(v) == "-"


def test_the_issue_22_conventions() -> None:
    # a coordinate to 7 decimals (1 cm), not 5 significant figures (1 km)
    assert output_display("impact_lat_deg").format(35.0612345678) == "35.0612346"
    assert output_display("impact_lon_deg").format(-106.612345678) == "-106.6123457"
    assert channel_display("lat_deg").decimals == 7
    # a force in kN, with a label that says kN, wherever it is shown
    for d in (channel_display("riser_force_n"), output_display("descent.peak_riser_force_n")):
        assert d.unit == "kN" and d.axis_label.endswith("[kN]") and d.value(12_345.0) == 12.345
    assert output_display("descent.peak_riser_force_n").axis_label == (
        "descent stage: peak riser force [kN]"
    )
    # deceleration positive while slowing
    assert channel_display("axial_g").value(-3.0) == 3.0


def test_an_undeclared_name_is_shown_as_is() -> None:
    d = output_display("my_tool_column")
    assert (d.label, d.unit, d.scale, d.decimals) == ("my_tool_column", "", 1.0, None)
    assert d.format(1234.56789) == "1234.57"


def test_declarations_json_is_every_declaration() -> None:
    doc = presentation.declarations_json()
    assert set(doc["channels"]) == set(CHANNELS) and set(doc["outputs"]) == set(OUTPUTS)
    assert doc["outputs"]["peak_riser_force_n"] == {
        "label": "peak riser force",
        "unit": "kN",
        "scale": 1e-3,
        "decimals": 3,
        "axis_label": "peak riser force [kN]",
        "column_label": "peak riser force [kN]",
    }

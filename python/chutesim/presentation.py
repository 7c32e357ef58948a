"""How every quantity chutesim outputs is shown: its name in words, display unit and scale, and
precision. The console text, the HTML reports, the figures and the explorer page (through its
``/api/display`` endpoint) all read this one module.

The core declares each channel's and summary field's name and SI unit (``_core.channels()``,
``_core.summary_fields()``, ``_core.stage_fields()``); this module declares, for each of them
and for nothing else (checked at import), what a reader sees:

- the words (``"impact latitude"``);
- the display unit and the factor from the SI value (``shown = scale * value``): forces in
  kN; the axial acceleration channel ``axial_g`` (negative while the forebody slows) as the
  **axial deceleration** ``-axial_g``, the convention of the summary's ``peak_axial_g``;
- the number of decimals: latitudes and longitudes to 7 (1 cm), positions to 0.1 m, times to
  1 ms, forces to 1 N (0.001 kN), pressures to 1 Pa.

::

    d = channel_display("riser_force_n")   # label 'riser force', unit 'kN', scale 0.001
    d.axis_label                           # 'riser force [kN]'
    d.values(traj["riser_force_n"])        # in kN
    output_display("impact_lat_deg").format(35.0612345678)   # '35.0612346'
    output_display("descent.peak_riser_force_n").axis_label
    # 'descent stage: peak riser force [kN]'
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from chutesim import _core
from chutesim.formatting import format_number
from chutesim.units import unit_info

__all__ = [
    "CANOPY_UNITS",
    "CHANNELS",
    "DISTANCE",
    "EVENT_CHANNELS",
    "OUTPUTS",
    "STAGE_KEYS",
    "STAGE_UNITS",
    "SUMMARY_KEYS",
    "SUMMARY_UNITS",
    "TIME",
    "Display",
    "channel_display",
    "check_declarations",
    "declarations_json",
    "output_display",
]

#: Scalar keys of a trajectory's summary (besides ``stages``), as the core declares them
#: (``_core.summary_fields()``, also the Monte Carlo output columns), and their SI units.
SUMMARY_UNITS: dict[str, str] = dict(_core.summary_fields())
SUMMARY_KEYS: tuple[str, ...] = tuple(SUMMARY_UNITS)

#: Keys of each per-stage entry of ``summary()["stages"]`` (``name``, then
#: ``_core.stage_fields()``), and the SI units of the per-stage fields.
STAGE_UNITS: dict[str, str] = dict(_core.stage_fields())
STAGE_KEYS: tuple[str, ...] = ("name", *STAGE_UNITS)

#: Keys of each entry of a stage's ``canopies`` (``_core.canopy_fields()``, also the Monte
#: Carlo columns ``<stage>.canopy<i>.<key>`` of a cluster) and their SI units.
CANOPY_UNITS: dict[str, str] = dict(_core.canopy_fields())

#: Significant digits of a quantity with no declaration (a Monte Carlo column of another tool).
UNDECLARED_FORMAT = ".6g"


@dataclass(frozen=True)
class Display:
    """How one quantity is shown: words, display unit, the factor from its SI value
    (``shown = scale * value``; -1 flips a sign convention) and decimals (None: not declared,
    :data:`UNDECLARED_FORMAT`)."""

    name: str
    label: str
    unit: str
    scale: float = 1.0
    decimals: int | None = None
    #: Fewer words for a narrow table column (empty: the label).
    short: str = ""

    @property
    def axis_label(self) -> str:
        """``label [unit]`` (just the label for a dimensionless quantity)."""
        return self._with_unit(self.label)

    @property
    def column_label(self) -> str:
        """``short [unit]``: a narrow column's head (the axis label when none is declared)."""
        return self._with_unit(self.short or self.label)

    def _with_unit(self, words: str) -> str:
        return f"{words} [{self.unit}]" if self.unit not in ("", "-") else words

    @property
    def fmt(self) -> str:
        """The format spec of a shown value (``.7f``)."""
        return UNDECLARED_FORMAT if self.decimals is None else f".{self.decimals}f"

    def values(self, v: Any) -> np.ndarray:
        """``v`` (SI) in the display unit and sign."""
        a = np.asarray(v, dtype=float)
        return a if self.scale == 1.0 else a * self.scale

    def value(self, v: float) -> float:
        """``v`` (SI) in the display unit and sign."""
        return float(v) * self.scale

    def format(self, v: Any, width: int = 0) -> str:
        """``v`` (SI, or None) shown: in the display unit, to the declared decimals; "-" when
        not finite."""
        x = math.nan if v is None else float(v)
        return format_number(self.value(x), self.fmt, width)

    def to_json(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "unit": self.unit,
            "scale": self.scale,
            "decimals": self.decimals,
            "axis_label": self.axis_label,
            "column_label": self.column_label,
        }


def _d(
    label: str, decimals: int, unit: str | None = None, scale: float = 1.0, short: str = ""
) -> Display:
    """A declaration; ``unit=None``: the core's SI unit (filled in below)."""
    return Display("", label, unit if unit is not None else "", scale, decimals, short)


#: Channel name -> display (words, unit, scale, decimals).
_CHANNEL_DECLS: dict[str, Display] = {
    "downrange_m": _d("downrange", 1),
    "crossrange_m": _d("crossrange", 1),
    "alt_m": _d("altitude above ground", 1, short="altitude"),
    "lat_deg": _d("latitude", 7),
    "lon_deg": _d("longitude", 7),
    "vn_mps": _d("velocity north", 2),
    "ve_mps": _d("velocity east", 2),
    "vd_mps": _d("velocity down", 2),
    "u_mps": _d("body velocity u", 2),
    "v_mps": _d("body velocity v", 2),
    "w_mps": _d("body velocity w", 2),
    "speed_mps": _d("inertial speed |V|", 2, short="speed"),
    "airspeed_mps": _d("airspeed", 2),
    "wind_n_mps": _d("wind toward north", 2),
    "wind_e_mps": _d("wind toward east", 2),
    "wind_d_mps": _d("wind downward", 2),
    "flight_path_deg": _d("flight-path angle γ (+ climbing)", 2),
    "mach": _d("Mach number", 3, short="Mach"),
    "q_pa": _d("dynamic pressure q", 0, short="q"),
    "alpha_deg": _d("angle of attack α", 2),
    "beta_deg": _d("sideslip β", 2),
    "alpha_total_deg": _d("total angle of attack", 2),
    "theta_deg": _d("pitch θ", 2),
    "psi_deg": _d("yaw ψ", 2),
    "phi_deg": _d("roll φ", 2),
    "heading_deg": _d("heading (clockwise from north)", 2),
    "pitch_deg": _d("pitch (3-2-1)", 2),
    "bank_deg": _d("bank about the body axis", 2),
    "p_dps": _d("roll rate p", 2),
    "q_dps": _d("pitch rate q", 2),
    "r_dps": _d("yaw rate r", 2),
    "axial_accel_mps2": _d("axial acceleration", 2),
    "axial_g": _d("axial deceleration (+ slowing)", 2, "g", -1.0),
    "riser_force_n": _d("riser force", 3, "kN", 1e-3),
    "riser_strain": _d("riser strain", 4),
    "forebody_mass_kg": _d("forebody mass", 3),
    "stage": _d("stage number", 0),
    "sigma_deg": _d("canopy yaw σ", 2),
    "eta_deg": _d("canopy pitch η", 2),
    "xi_deg": _d("canopy relative roll ξ", 2),
    "sigma_dot_dps": _d("canopy yaw rate", 2),
    "eta_dot_dps": _d("canopy pitch rate", 2),
    "xi_dot_dps": _d("canopy relative roll rate", 2),
    "swing_deg": _d("canopy swing from trailing", 2),
    "canopy_downrange_m": _d("canopy downrange", 1),
    "canopy_crossrange_m": _d("canopy crossrange", 1),
    "canopy_alt_m": _d("canopy altitude", 1),
    "canopy_mach": _d("canopy Mach number", 3),
    "canopy_q_pa": _d("canopy dynamic pressure", 0),
    "canopy_alpha_deg": _d("canopy angle of attack", 2),
    "drag_area_m2": _d("canopy drag area CdS", 3),
    "inflation_fraction": _d("inflation fraction", 3),
    **{
        f"canopy{k}_drag_area_m2": _d(f"canopy {k} drag area CdS", 3, short=f"CdS {k}")
        for k in range(4)
    },
    **{f"canopy{k}_riser_force_n": _d(f"canopy {k} riser force", 3, "kN", 1e-3) for k in range(4)},
}

#: Summary and per-stage field name -> display (a stage's field ``descent.peak_q_pa`` is
#: shown as its field, its label prefixed by the stage).
_OUTPUT_DECLS: dict[str, Display] = {
    "impact_downrange_m": _d("impact downrange", 1),
    "impact_crossrange_m": _d("impact crossrange", 1),
    "impact_lat_deg": _d("impact latitude", 7),
    "impact_lon_deg": _d("impact longitude", 7),
    "impact_time_s": _d("impact time", 3),
    "impact_speed_mps": _d("impact speed", 2),
    "impact_path_angle_deg": _d("impact path angle below horizontal", 2),
    "impact_theta_deg": _d("impact pitch θ", 2),
    "impact_psi_deg": _d("impact yaw ψ", 2),
    "impact_phi_deg": _d("impact roll φ", 2),
    "impact_heading_deg": _d("impact heading", 2),
    "impact_pitch_deg": _d("impact pitch (3-2-1)", 2),
    "impact_bank_deg": _d("impact bank", 2),
    "impact_alpha_total_deg": _d("impact total angle of attack", 2),
    "apex_alt_m": _d("apex altitude", 1),
    "apex_time_s": _d("apex time", 3),
    "peak_axial_g": _d("peak axial deceleration", 2),
    "peak_q_pa": _d("peak dynamic pressure", 0),
    "end_time_s": _d("end time", 3),
    "line_stretch_time_s": _d("line stretch time", 3),
    "line_stretch_speed_mps": _d("line stretch speed", 2),
    "peak_riser_force_n": _d("peak riser force", 3, "kN", 1e-3),
    "peak_riser_force_time_s": _d("peak riser force time", 3),
    "peak_canopy_q_pa": _d("peak canopy dynamic pressure", 0),
    "margin_of_safety": _d("riser margin of safety", 3),
    "deploy_time_s": _d("deploy time", 3),
    "peak_snatch_force_n": _d("snatch force", 3, "kN", 1e-3),
    "snatch_is_estimate": _d("snatch force is the spring-mass estimate (1) or flown (0)", 0),
    "snatch_margin_of_safety": _d("snatch margin of safety", 3),
}


def _core_outputs() -> dict[str, str]:
    """The summary's and the stages' fields with their SI units (``peak_axial_g`` is both)."""
    out = dict(SUMMARY_UNITS)
    for name, unit in [*STAGE_UNITS.items(), *CANOPY_UNITS.items()]:
        if out.setdefault(name, unit) != unit:
            raise RuntimeError(f"core output {name!r} has two units: {out[name]!r}, {unit!r}")
    return out


def check_declarations(
    decls: Mapping[str, Display], core: Mapping[str, str], what: str
) -> list[str]:
    """What is wrong with ``decls`` for the core's ``core`` (name -> SI unit): names declared
    here and not there or the reverse, and display scales that do not convert the SI unit into
    the display unit (as :mod:`chutesim.units` knows them; a sign flip is allowed)."""
    problems = [
        f"{what} {n!r}: the core has it, no display declared" for n in core if n not in decls
    ]
    problems += [f"{what} {n!r}: declared, but not in the core" for n in decls if n not in core]
    for name, d in decls.items():
        si = core.get(name)
        if si is None:
            continue
        if d.unit in ("", si):
            if abs(d.scale) != 1.0:
                problems.append(f"{what} {name!r}: scale {d.scale} without a change of unit")
            continue
        a, b = unit_info(si), unit_info(d.unit)
        if a is None or b is None or a[0] != b[0]:
            problems.append(f"{what} {name!r}: cannot show {si!r} in {d.unit!r}")
        elif not math.isclose(abs(d.scale), a[1] / b[1], rel_tol=1e-12):
            problems.append(f"{what} {name!r}: {si} -> {d.unit} is x{a[1] / b[1]:g}, not {d.scale}")
    return problems


def _resolve(
    decls: Mapping[str, Display], core: Mapping[str, str], what: str
) -> dict[str, Display]:
    problems = check_declarations(decls, core, what)
    if problems:
        raise RuntimeError("chutesim.presentation disagrees with the core: " + "; ".join(problems))
    return {
        n: Display(n, d.label, d.unit or core[n], d.scale, d.decimals, d.short)
        for n, d in decls.items()
    }


#: The time of a history or an event (the core's ``t``, not a channel).
TIME = Display("t_s", "time", "s", 1.0, 3, short="t")

#: A distance over the ground of a study's statistics (CEP, footprint means and ellipses).
DISTANCE = Display("distance_m", "distance", "m", 1.0, 1)

#: The channels of the event tables (console and HTML), in their order.
EVENT_CHANNELS: tuple[str, ...] = (
    "alt_m",
    "downrange_m",
    "crossrange_m",
    "speed_mps",
    "mach",
    "q_pa",
    "theta_deg",
)

#: Every channel the core declares -> its display (checked against the core at import).
CHANNELS: dict[str, Display] = _resolve(_CHANNEL_DECLS, dict(_core.channels()), "channel")
#: Every summary and stage field the core declares -> its display (checked at import).
OUTPUTS: dict[str, Display] = _resolve(_OUTPUT_DECLS, _core_outputs(), "output")
_unknown = set(EVENT_CHANNELS) - set(CHANNELS)
if _unknown:  # a channel renamed in the core
    raise RuntimeError(f"event table channels not in the core: {sorted(_unknown)}")


@functools.cache
def channel_display(name: str) -> Display:
    """How the channel ``name`` is shown (an unknown name: as is, unit unknown)."""
    return CHANNELS.get(name) or Display(name, name, "")


@functools.cache
def output_display(name: str) -> Display:
    """How a summary field, a stage field or a Monte Carlo output column is shown:
    ``impact_speed_mps``, ``descent.peak_riser_force_n`` (stage ``descent``'s field),
    ``descent.canopy1.peak_riser_force_n`` (its second canopy's); an unknown name: as is,
    unit unknown."""
    owner, dot, field = name.rpartition(".")
    d = OUTPUTS.get(field if dot else name)
    if d is None:
        return Display(name, name, "")
    if not dot:
        return Display(name, d.label, d.unit, d.scale, d.decimals, d.short)
    stage, canopy = owner, None
    m = _CANOPY_OWNER.fullmatch(owner)
    if m and field in CANOPY_UNITS:
        stage, canopy = m.group(1), int(m.group(2))
    whose = f"{stage} stage" if canopy is None else f"{stage} stage, canopy {canopy}"
    return Display(name, f"{whose}: {d.label}", d.unit, d.scale, d.decimals, d.short)


#: A cluster canopy's column owner: ``<stage>.canopy<i>``.
_CANOPY_OWNER = re.compile(r"(.+)\.canopy(\d+)")


def declarations_json() -> dict[str, Any]:
    """Every declaration as JSON (the explorer page's ``/api/display``): ``time``, and
    ``channels`` and ``outputs``, name -> label, unit, scale, decimals, axis_label, column_label."""
    return {
        "time": TIME.to_json(),
        "channels": {n: d.to_json() for n, d in CHANNELS.items()},
        "outputs": {n: d.to_json() for n, d in OUTPUTS.items()},
    }

"""Human names and display units of chutesim's outputs, for figures and reports.

The names and SI units of the quantities are declared once, in the core (``_core.channels()``,
``_core.summary_fields()``, ``_core.stage_fields()``); this module adds what a reader needs:
a name in words, and the display convention of the few quantities not shown in their SI unit
or sign:

- forces are shown in kN (the summary's unit for riser forces);
- the axial acceleration channel ``axial_g`` (negative while the forebody slows) is shown as
  the **axial deceleration** ``-axial_g``, positive while slowing, which is the convention of
  the summary's ``peak_axial_g`` ("peak axial deceleration") and of the per-stage peaks.

::

    d = channel_display("riser_force_n")   # Display(label='riser force', unit='kN', scale=0.001)
    d.axis_label                           # 'riser force [kN]'
    d.values(traj["riser_force_n"])        # in kN
    output_display("descent.peak_riser_force_n").axis_label
    # 'descent stage: peak riser force [kN]'
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from chutesim import _core

__all__ = ["Display", "channel_display", "output_display"]


@dataclass(frozen=True)
class Display:
    """How one quantity is shown: words, unit, and the factor from its SI value
    (``shown = scale * value``; -1 flips a sign convention)."""

    name: str
    label: str
    unit: str
    scale: float = 1.0

    @property
    def axis_label(self) -> str:
        """``label [unit]`` (just the label for a dimensionless quantity)."""
        return f"{self.label} [{self.unit}]" if self.unit not in ("", "-") else self.label

    def values(self, v: Any) -> np.ndarray:
        """``v`` (SI) in the display unit and sign."""
        a = np.asarray(v, dtype=float)
        return a if self.scale == 1.0 else a * self.scale

    def value(self, v: float) -> float:
        return float(v) * self.scale


#: Channel name -> words (units come from the core).
CHANNEL_LABELS: dict[str, str] = {
    "downrange_m": "downrange",
    "crossrange_m": "crossrange",
    "alt_m": "altitude above ground",
    "lat_deg": "latitude",
    "lon_deg": "longitude",
    "vn_mps": "velocity north",
    "ve_mps": "velocity east",
    "vd_mps": "velocity down",
    "u_mps": "body velocity u",
    "v_mps": "body velocity v",
    "w_mps": "body velocity w",
    "speed_mps": "inertial speed |V|",
    "airspeed_mps": "airspeed",
    "flight_path_deg": "flight-path angle γ (+ climbing)",
    "mach": "Mach number",
    "q_pa": "dynamic pressure q",
    "alpha_deg": "angle of attack α",
    "beta_deg": "sideslip β",
    "alpha_total_deg": "total angle of attack",
    "theta_deg": "pitch θ",
    "psi_deg": "yaw ψ",
    "phi_deg": "roll φ",
    "heading_deg": "heading (clockwise from north)",
    "pitch_deg": "pitch (3-2-1)",
    "bank_deg": "bank about the body axis",
    "wind_n_mps": "wind toward north",
    "wind_e_mps": "wind toward east",
    "wind_d_mps": "wind downward",
    "p_dps": "roll rate p",
    "q_dps": "pitch rate q",
    "r_dps": "yaw rate r",
    "axial_accel_mps2": "axial acceleration",
    "axial_g": "axial deceleration (+ slowing)",
    "riser_force_n": "riser force",
    "riser_strain": "riser strain",
    "forebody_mass_kg": "forebody mass",
    "stage": "stage",
    "sigma_deg": "canopy yaw σ",
    "eta_deg": "canopy pitch η",
    "xi_deg": "canopy relative roll ξ",
    "sigma_dot_dps": "canopy yaw rate",
    "eta_dot_dps": "canopy pitch rate",
    "xi_dot_dps": "canopy relative roll rate",
    "swing_deg": "canopy swing from trailing",
    "canopy_downrange_m": "canopy downrange",
    "canopy_crossrange_m": "canopy crossrange",
    "canopy_alt_m": "canopy altitude",
    "canopy_mach": "canopy Mach number",
    "canopy_q_pa": "canopy dynamic pressure",
    "canopy_alpha_deg": "canopy angle of attack",
    "drag_area_m2": "canopy drag area CdS",
    "inflation_fraction": "inflation fraction",
}

#: Summary and per-stage field name -> words (units come from the core).
OUTPUT_LABELS: dict[str, str] = {
    "impact_downrange_m": "impact downrange",
    "impact_crossrange_m": "impact crossrange",
    "impact_lat_deg": "impact latitude",
    "impact_lon_deg": "impact longitude",
    "impact_time_s": "impact time",
    "impact_speed_mps": "impact speed",
    "impact_path_angle_deg": "impact path angle below horizontal",
    "impact_theta_deg": "impact pitch θ",
    "impact_psi_deg": "impact yaw ψ",
    "impact_phi_deg": "impact roll φ",
    "impact_heading_deg": "impact heading",
    "impact_pitch_deg": "impact pitch (3-2-1)",
    "impact_bank_deg": "impact bank",
    "impact_alpha_total_deg": "impact total angle of attack",
    "apex_alt_m": "apex altitude",
    "apex_time_s": "apex time",
    "peak_axial_g": "peak axial deceleration",
    "peak_q_pa": "peak dynamic pressure",
    "end_time_s": "end time",
    "line_stretch_time_s": "line stretch time",
    "line_stretch_speed_mps": "line stretch speed",
    "peak_riser_force_n": "peak riser force",
    "peak_riser_force_time_s": "peak riser force time",
    "peak_canopy_q_pa": "peak canopy dynamic pressure",
}

#: Channels shown with another sign or unit than their SI value: name -> (unit, scale).
_CHANNEL_CONVENTIONS: dict[str, tuple[str, float]] = {
    "riser_force_n": ("kN", 1e-3),
    "axial_g": ("g", -1.0),
}

#: Units shown in another unit: SI unit -> (display unit, scale).
_UNIT_CONVENTIONS: dict[str, tuple[str, float]] = {"N": ("kN", 1e-3)}


@functools.lru_cache(maxsize=1)
def _channel_units() -> dict[str, str]:
    return dict(_core.channels())


@functools.lru_cache(maxsize=1)
def _output_units() -> dict[str, str]:
    return {**dict(_core.stage_fields()), **dict(_core.summary_fields())}


@functools.cache
def channel_display(name: str) -> Display:
    """How the channel ``name`` is shown (an unknown name: as is, unit unknown)."""
    unit = _channel_units().get(name, "")
    scale = 1.0
    if name in _CHANNEL_CONVENTIONS:
        unit, scale = _CHANNEL_CONVENTIONS[name]
    return Display(name, CHANNEL_LABELS.get(name, name), unit, scale)


@functools.cache
def output_display(name: str) -> Display:
    """How a summary field, a stage field or a Monte Carlo output column is shown:
    ``impact_speed_mps``, ``descent.peak_riser_force_n`` (stage ``descent``'s field)."""
    stage, dot, field = name.rpartition(".")
    key = field if dot else name
    unit = _output_units().get(key, "")
    scale = 1.0
    if unit in _UNIT_CONVENTIONS:
        unit, scale = _UNIT_CONVENTIONS[unit]
    words = OUTPUT_LABELS.get(key, key)
    label = f"{stage} stage: {words}" if dot else words
    return Display(name, label, unit, scale)

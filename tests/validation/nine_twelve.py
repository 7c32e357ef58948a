"""The notional laydown case flown by the 9-DOF and the 12-DOF models, and the quantities that
explain their differences (riser constants, canopy tilt, pendulum statistics)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from chutesim import Scenario, Trajectory, simulate

from .signals import dcm_if, local_peaks


@dataclass
class Pair:
    """The notional case flown by both models (``t12`` None if the 12-DOF is unavailable)."""

    t9: Trajectory
    t12: Trajectory
    stiff12: Trajectory
    light12: Trajectory


def fly_pair(scenario: Scenario, *, dt_out: float = 5e-4, rtol: float = 1e-8) -> Pair:
    """Flies ``scenario`` with the 9-DOF and the 12-DOF models (the latter also with a 100x
    stiffer riser, and with a tenth of the canopies' transverse inertia)."""
    t9 = simulate(scenario, dt_out=dt_out, rtol=rtol, model="9dof")
    t12 = simulate(scenario, dt_out=dt_out, rtol=rtol, model="12dof")
    stiff, light = scenario, scenario
    for i, st in enumerate(scenario.stages):
        stiff = stiff.with_value(f"stages[{i}].riser.ea_n", 100.0 * st.riser.ea_n)
        light = light.with_value(
            f"stages[{i}].transverse_inertia_kgm2", 0.1 * transverse_inertia(st)
        )
    stiff12 = simulate(stiff, dt_out=dt_out, rtol=rtol, model="12dof")
    light12 = simulate(light, dt_out=dt_out, rtol=rtol, model="12dof")
    return Pair(t9, t12, stiff12, light12)


def transverse_inertia(stage: Any) -> float:
    """A canopy's transverse inertia as the 12-DOF uses it: the scenario's, or the core's
    default m (0.35 D0)^2 (a thin hemispherical shell of the inflated canopy,
    ``rust/core/src/compile/stage.rs``)."""
    if stage.transverse_inertia_kgm2 is not None:
        return float(stage.transverse_inertia_kgm2)
    return float(stage.mass_kg * (0.35 * stage.diameter_m) ** 2)


SUMMARY_ROWS: list[tuple[str, str, str]] = [
    ("apex altitude [m]", "apex_alt_m", ".2f"),
    ("apex time [s]", "apex_time_s", ".3f"),
    ("impact time [s]", "impact_time_s", ".3f"),
    ("impact downrange [m]", "impact_downrange_m", ".2f"),
    ("impact crossrange [m]", "impact_crossrange_m", ".3f"),
    ("impact speed [m/s]", "impact_speed_mps", ".3f"),
    ("impact path angle below horizontal [deg]", "impact_path_angle_deg", ".2f"),
    ("impact pitch θ [deg]", "impact_theta_deg", ".2f"),
    ("impact total angle of attack [deg]", "impact_alpha_total_deg", ".2f"),
    ("peak axial deceleration [g]", "peak_axial_g", ".2f"),
]


def summary_values(traj: Trajectory) -> dict[str, float]:
    """The summary's scalars plus per-stage keys ``{stage}.{key}`` (riser force in kN)."""
    s = traj.summary()
    out = {key: float(s[key]) for _, key, _ in SUMMARY_ROWS}
    for st in s["stages"]:
        name = st["name"]
        out[f"{name}.peak_riser_force_kn"] = st["peak_riser_force_n"] / 1000.0
        out[f"{name}.peak_riser_force_time_s"] = st["peak_riser_force_time_s"]
        out[f"{name}.peak_axial_g"] = st["peak_axial_g"]
        out[f"{name}.line_stretch_speed_mps"] = st["line_stretch_speed_mps"]
    return out


def summary_rows(traj: Trajectory) -> list[tuple[str, str, str]]:
    rows = list(SUMMARY_ROWS)
    for st in traj.summary()["stages"]:
        n = st["name"]
        rows += [
            (f"{n}: line stretch speed [m/s]", f"{n}.line_stretch_speed_mps", ".2f"),
            (f"{n}: peak riser force [kN]", f"{n}.peak_riser_force_kn", ".2f"),
            (f"{n}: time of peak riser force [s]", f"{n}.peak_riser_force_time_s", ".4f"),
            (f"{n}: peak axial deceleration [g]", f"{n}.peak_axial_g", ".2f"),
        ]
    return rows


def canopy_tilt_deg(traj: Trajectory) -> np.ndarray:
    """12-DOF only: signed angle between the canopy axis x_C and the line from the canopy CM
    to the riser attachment at the forebody base (zero by construction in the 9-DOF), in the
    vertical plane of the forebody's flight path (positive: x_C turned nose-up about the
    horizontal normal to the path), degrees; NaN while no canopy is attached."""
    sc = traj.scenario
    assert sc is not None
    c_if = dcm_if(traj)
    c_ic = dcm_if(traj, "canopy_")
    r_f = np.stack([traj.state(n) for n in ("x_m", "y_m", "z_m")], axis=1)
    r_c = np.stack([traj.state(n) for n in ("canopy_x_m", "canopy_y_m", "canopy_z_m")], axis=1)
    fbd = sc.forebody
    b = np.array([-fbd.cm_to_base_m, -fbd.cg_offset_y_m, -fbd.cg_offset_z_m])
    d = r_f + np.einsum("nij,j->ni", c_if, b) - r_c
    norm = np.linalg.norm(d, axis=1)
    x_c = c_ic[:, :, 0]
    heading = np.arctan2(np.asarray(traj["ve_mps"]), np.asarray(traj["vn_mps"]))
    normal = np.stack([-np.sin(heading), np.cos(heading), np.zeros_like(heading)], axis=1)
    ok = (np.asarray(traj["stage"]) >= 0) & (norm > 1e-6)
    out = np.full(len(norm), np.nan)
    u = d[ok] / norm[ok, None]
    sin_part = np.einsum("ni,ni->n", np.cross(u, x_c[ok]), normal[ok])
    cos_part = np.einsum("ni,ni->n", u, x_c[ok])
    out[ok] = np.degrees(np.arctan2(sin_part, cos_part))
    return out


def riser_constants(traj: Trajectory, stage_index: int) -> dict[str, float]:
    """The 12-DOF riser's spring constants for a stage (``twelve.rs``: k = EA/l,
    c = 2 zeta sqrt(k m_red)), its axial natural frequency, and the aerodynamic damping ratio
    of the canopy drag d(D)/dV = rho V CdS at line stretch."""
    sc = traj.scenario
    assert sc is not None
    st = sc.stages[stage_index]
    ev = traj.event(f"line_stretch:{st.name}")
    m_f = ev["forebody_mass_kg"]
    m_red = m_f * st.mass_kg / (m_f + st.mass_kg)
    k = st.riser.ea_n / st.riser_length_m
    omega = math.sqrt(k / m_red)
    v = ev["airspeed_mps"]
    rho = 2.0 * ev["q_pa"] / v**2
    ct = float(np.interp(ev["mach"], st.ct_mach, st.ct)) * st.ct_scale
    cds = ct * st.ref_area_m2
    zeta_aero = rho * v * cds / (2.0 * math.sqrt(k * m_red))
    return {
        "k": k,
        "m_red": m_red,
        "f_hz": omega / (2.0 * math.pi),
        "zeta": st.riser.damping_ratio,
        "zeta_aero": zeta_aero,
        "l": st.riser_length_m,
        "t_ls": ev.t_s,
    }


def pendulum_stats(traj: Trajectory, t0: float) -> dict[str, float]:
    """Period and per-cycle amplitude ratio of the canopy pitch η oscillation after t0."""
    t = traj.t
    m = t > t0
    tp, yp = local_peaks(t[m], np.asarray(traj["eta_deg"])[m])
    keep = yp > 0
    tp, yp = tp[keep], yp[keep]
    if len(tp) < 3:
        return {"period_s": math.nan, "decay": math.nan, "n": len(tp), "last_peak": math.nan}
    period = float(np.mean(np.diff(tp)))
    decay = float((yp[-1] / yp[0]) ** (1.0 / (len(yp) - 1)))
    return {
        "period_s": period,
        "decay": decay,
        "n": len(tp),
        "first_peak": float(yp[0]),
        "last_peak": float(yp[-1]),
    }


def stages_end(traj: Trajectory, i: int) -> float:
    """End time of stage ``i``'s attachment (its release, or the end of the flight)."""
    sc = traj.scenario
    assert sc is not None
    name = sc.stages[i].name
    for ev in traj.events:
        if ev.kind == f"release:{name}":
            return ev.t_s
    return traj.end_time_s

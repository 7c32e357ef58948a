"""Deployment and snatch (docs/model.md §5.4): the validation cases and their closed forms,
shared by ``tests/test_snatch.py`` (which asserts them) and the validation report's §10
(``scripts/report_sections/snatch.py``, which plots them).

The case: the default scenario's descent stage alone, its pack deployed (``deploy``) at
``T_DEPLOY`` from a forebody in level flight that keeps its velocity (a million-kilogram
forebody, its aerodynamics and gravity off: the closed form's assumptions hold exactly), the
canopy's own aerodynamics and added mass off after line stretch, so that the snatch is the
two-body spring-mass problem. The closed forms are written out here independently of the
core's (``dynamics::deployment``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import chutesim
from chutesim import Action, Deployment, Event, Scenario, SolverOptions, Trigger
from validation.carrier import carrier_values

#: When the pack leaves the forebody, s after release.
T_DEPLOY = 0.5
#: The case's defaults: pack drag area, line stiffness, speed and altitude.
PACK_CDS_M2 = 0.5
LINES_EA_N = 1.0e6
SPEED_MPS = 60.0
ALT_M = 3000.0
#: The "heavy" forebody, kg.
HEAVY_KG = 1.0e6
#: Tight tolerances: the validation measures the model, not the integrator's default error.
TIGHT = SolverOptions(rtol=1e-10)


def snatch_scenario(
    base: Scenario,
    *,
    speed_mps: float = SPEED_MPS,
    damping_ratio: float = 0.0,
    pack_cds_m2: float = PACK_CDS_M2,
    lines_ea_n: float = LINES_EA_N,
    forebody_kg: float = HEAVY_KG,
) -> Scenario:
    """The spring-mass snatch case (module docs) from ``base``'s descent stage."""
    d = next(s for s in base.stages if s.name == "descent")
    stage = d.replace(
        deployment=Deployment(pack_cds_m2, lines_ea_n, damping_ratio),
        ct_scale=0.0,
        added_mass_coeff=0.0,
        wake=None,
        normal_force=d.normal_force.replace(cn_alpha_per_rad=0.0),
    )
    sc = dataclasses.replace(
        base,
        stages=(stage,),
        events=(Event("deploy", Trigger.time(T_DEPLOY), Action.deploy("descent")),),
    )
    big = forebody_kg / 1000.0
    # Long enough for the line stretch and its snatch (the closed form's time and half a
    # second).
    rho = chutesim.atmosphere(ALT_M + base.environment.ground_alt_msl_m)["density_kg_m3"]
    t_ls, _ = pack_stretch_closed_form(speed_mps, d.mass_kg, rho, pack_cds_m2, d.riser_length_m)
    return sc.with_values(
        {
            **carrier_values(forebody_kg, speed_mps, big),
            "release.flight_path_deg": 0.0,
            "release.alt_m": ALT_M,
            "end.t_max_s": T_DEPLOY + t_ls + 0.5,
        }
    )


def pack_stretch_closed_form(
    v0_mps: float, mass_kg: float, density_kg_m3: float, cds_m2: float, length_m: float
) -> tuple[float, float]:
    """(t_ls, dV): the pack leaves a forebody at constant speed V0 and decelerates on its drag,
    v = V0 / (1 + V0 t / L_b), L_b = 2 m / (rho CdS); its distance behind the forebody is
    s(t) = V0 t - L_b ln(1 + V0 t / L_b). Line stretch where s = l (bisection on tau =
    V0 t / L_b), dV = V0 tau / (1 + tau)."""
    lb = 2.0 * mass_kg / (density_kg_m3 * cds_m2)
    a = length_m / lb
    lo, hi = 0.0, 1.0
    while hi - math.log1p(hi) < a:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid - math.log1p(mid) < a:
            lo = mid
        else:
            hi = mid
    tau = 0.5 * (lo + hi)
    return tau * lb / v0_mps, v0_mps * tau / (1.0 + tau)


def damped_snatch_peak(delta_v: float, k: float, m_red: float, zeta: float) -> float:
    """Peak of the force k x + c x' of the damped spring-mass x'' + 2 zeta w x' + w^2 x = 0,
    x(0) = 0, x'(0) = dV (w^2 = k / m_red, c = 2 zeta sqrt(k m_red)):
    F(t) = dV sqrt(k m) e^(-zeta w t) [(1 - 2 zeta^2)/s sin(w_d t) + 2 zeta cos(w_d t)],
    s = sqrt(1 - zeta^2), w_d = s w; dF/dt = 0 at tan(w_d t) = (1 - 4 zeta^2) s /
    (zeta (3 - 4 zeta^2)) (t = 0 for zeta >= 1/2); zeta = 0 gives dV sqrt(k m)."""
    f0 = delta_v * math.sqrt(k * m_red)
    if zeta >= 0.5:
        return f0 * 2.0 * zeta
    s = math.sqrt(1.0 - zeta * zeta)
    phi = math.atan2((1.0 - 4.0 * zeta * zeta) * s, zeta * (3.0 - 4.0 * zeta * zeta))
    shape = (1.0 - 2.0 * zeta * zeta) / s * math.sin(phi) + 2.0 * zeta * math.cos(phi)
    return f0 * math.exp(-zeta * phi / s) * shape


@dataclass(frozen=True)
class SnatchCase:
    """One flown snatch case and its closed forms."""

    model: str
    stage: dict[str, Any]
    t_ls_s: float
    t_ls_closed_s: float
    delta_v_mps: float
    force_n: float
    force_closed_n: float
    traj: Any


def fly_snatch(sc: Scenario, model: str = "12dof", options: SolverOptions = TIGHT) -> SnatchCase:
    """Flies the case and computes its closed forms (density at the release altitude, the
    forebody's mass after it shed the pack)."""
    traj = chutesim.simulate(sc, model=model, solver=options, dt_out=0.002)
    stage = traj.summary()["stages"][0]
    st = sc.stages[0]
    dep = st.deployment
    assert dep is not None
    alt_msl = sc.release.alt_m + sc.environment.ground_alt_msl_m
    rho = chutesim.atmosphere(alt_msl)["density_kg_m3"]
    t_rel, dv = pack_stretch_closed_form(
        float(sc.release.speed_mps or 0.0), st.mass_kg, rho, dep.pack_cds_m2, st.riser_length_m
    )
    mf = sc.forebody.structure_mass_kg
    m_red = mf * st.mass_kg / (mf + st.mass_kg)
    k = dep.lines_ea_n / st.riser_length_m
    return SnatchCase(
        model=model,
        stage=stage,
        t_ls_s=stage["line_stretch_time_s"] - stage["deploy_time_s"],
        t_ls_closed_s=t_rel,
        delta_v_mps=dv,
        force_n=stage["peak_snatch_force_n"],
        force_closed_n=damped_snatch_peak(dv, k, m_red, dep.lines_damping_ratio),
        traj=traj,
    )

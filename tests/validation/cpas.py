"""The CPAS inflation law in closed form (docs/model.md §7.1), written here independently of
the core, and the simple openings that check it: a near-infinite mass at constant speed and a
point-mass opening against Pflanz's X1 (``validation.knacke.pflanz_x1``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from chutesim import Action, CpasPhase, Event, Inflation, ReefStage, Scenario, Trigger
from validation.carrier import carrier_values

#: The opening's line-stretch time after release, s.
T_LS = 0.05


def cpas_phase(
    dt: np.ndarray, f_i: float, f_f: float, t_f: float, e: float, ck: float, tk: float
) -> np.ndarray:
    """f(t_i + dt) of one phase: f_i + (f_f - f_i)(dt/t_f)^e up to C_k f_f, then linear to f_f
    over tk (a phase starting at or above its target only ramps from f_i)."""
    dt = np.asarray(dt, dtype=float)
    if f_f > f_i:
        t_pk = t_f * ((ck * f_f - f_i) / (f_f - f_i)) ** (1.0 / e)
        f_pk = ck * f_f
        rise = f_i + (f_f - f_i) * (np.clip(dt, 0.0, None) / t_f) ** e
    else:
        t_pk, f_pk = 0.0, f_i
        rise = np.full_like(dt, f_i)
    ramp = f_pk - (f_pk - f_f) * (dt - t_pk) / tk if tk > 0 else np.full_like(dt, f_f)
    return np.where(dt <= t_pk, rise, np.where(dt < t_pk + tk, ramp, f_f))


def cpas_history(
    t: np.ndarray,
    starts: Sequence[float],
    speeds: Sequence[float],
    targets: Sequence[float],
    law: dict[str, float] | Sequence[dict[str, float]],
    d0: float,
) -> np.ndarray:
    """The fraction over the phases begun at ``starts`` (line stretch, the disreefs) with the
    forebody air speeds ``speeds`` there and the targets ``targets`` (reefed fractions, 1);
    ``law``: one for every phase, or one per phase."""
    laws = [law] * len(starts) if isinstance(law, dict) else list(law)
    t = np.asarray(t, dtype=float)
    out = np.zeros_like(t)
    f_i = 0.0
    for k, (t0, v, f_f) in enumerate(zip(starts, speeds, targets)):
        n, e, ck, tk = (
            laws[k][key] for key in ("fill_distance", "expopen", "overinflation", "ramp_down_s")
        )
        t_f = n * d0 / max(v, 1.0)
        t1 = starts[k + 1] if k + 1 < len(starts) else np.inf
        m = (t >= t0) & (t < t1) if k + 1 < len(starts) else t >= t0
        out[m] = cpas_phase(t[m] - t0, f_i, f_f, t_f, e, ck, tk)
        if np.isfinite(t1):
            f_i = float(cpas_phase(np.array([t1 - t0]), f_i, f_f, t_f, e, ck, tk)[0])
    return out


def opening_scenario(
    base: Scenario,
    law: dict[str, float],
    *,
    structure_mass_kg: float,
    canopy_mass_kg: float = 38.0,
    speed_mps: float = 100.0,
    ct: float = 0.8,
    reefing: Sequence[ReefStage] = (),
    t_max_s: float = 3.0,
    stage_changes: dict[str, Any] | None = None,
) -> Scenario:
    """The notional descent canopy alone, opened at ``T_LS`` in level flight with no gravity,
    a constant CT and no forebody aerodynamics: the drag area is the only force."""
    big = structure_mass_kg / 1040.0
    descent = dataclasses.replace(
        base.stage("descent"),
        inflation=Inflation.cpas(**law),
        ct_mach=np.array([0.0, 2.0]),
        ct=np.array([ct, ct]),
        mass_kg=canopy_mass_kg,
        reefing=tuple(reefing),
        **(stage_changes or {}),
    )
    sc = dataclasses.replace(
        base,
        stages=(descent,),
        events=(
            Event(
                "line_stretch",
                Trigger.time(T_LS),
                Action.line_stretch("descent"),
            ),
        ),
    )
    return sc.with_values(
        {**carrier_values(structure_mass_kg, speed_mps, big), "end.t_max_s": t_max_s}
    )


#: The reefed case: one reefed stage at 0.3, disreefed 1.2 s after line stretch.
REEFED_LAW = {"fill_distance": 8.0, "expopen": 2.0, "overinflation": 1.15, "ramp_down_s": 0.3}


def fly_reefed(
    base: Scenario, reefed_law: dict[str, float] | None = None
) -> tuple[Any, np.ndarray, np.ndarray]:
    """The reefed opening (1040 kg forebody; ``reefed_law``: the reefed stage's own CPAS law,
    ``reefing[0].cpas``) and the simulated fraction and the closed form's."""
    import chutesim

    own = CpasPhase(**reefed_law) if reefed_law else None
    reef = (ReefStage(0.3, disreef_after_s=1.2, cpas=own),)
    sc = opening_scenario(base, REEFED_LAW, structure_mass_kg=1040.0, reefing=reef)
    traj = chutesim.simulate(sc, dt_out=0.002)
    ls, dr = traj.event("line_stretch:descent"), traj.event("disreef:descent")
    t = np.asarray(traj.t)
    want = cpas_history(
        t,
        [ls.t_s, dr.t_s],
        [ls["airspeed_mps"], dr["airspeed_mps"]],
        [0.3, 1.0],
        [reefed_law or REEFED_LAW, REEFED_LAW],
        sc.stage("descent").diameter_m,
    )
    return traj, np.asarray(traj["inflation_fraction"]), want


def pflanz_case(base: Scenario, expopen: float, canopy_mass_kg: float = 1.0) -> dict[str, Any]:
    """The finite-mass opening with C_k = 1 and its Pflanz X1 (the riser carries the
    forebody's share m_F / (m_F + m_P) of the deceleration)."""
    import chutesim

    from .knacke import pflanz_x1

    law = {"fill_distance": 8.0, "expopen": expopen, "overinflation": 1.0, "ramp_down_s": 0.0}
    sc = opening_scenario(base, law, structure_mass_kg=1040.0, canopy_mass_kg=canopy_mass_kg)
    traj = chutesim.simulate(sc, dt_out=0.005)
    ls = traj.event("line_stretch:descent")
    (st,) = traj.summary()["stages"]
    v, q = ls["airspeed_mps"], ls["q_pa"]
    cds = 0.8 * sc.stage("descent").ref_area_m2
    t_f = 8.0 * sc.stage("descent").diameter_m / v
    m_f = ls["forebody_mass_kg"]
    share = m_f / (m_f + canopy_mass_kg)
    ballistic = 2.0 * (m_f + canopy_mass_kg) / ((2.0 * q / v**2) * cds * v * t_f)
    x1 = pflanz_x1(expopen, ballistic)
    return {
        "traj": traj,
        "expopen": expopen,
        "t_ls": ls.t_s,
        "t_f": t_f,
        "q": q,
        "cds": cds,
        "share": share,
        "ballistic": ballistic,
        "x1": x1,
        "peak": st["peak_riser_force_n"],
        "ratio": st["peak_riser_force_n"] / (x1 * q * cds * share),
    }

"""The notional 12-DOF with a damping Cmq on its canopies (``stages[k].aero_moment``, a zero
Cm table: the trim is unchanged, only the canopies' own rotation is damped) against today's
undamped canopies (docs/model.md §12.1; docs/validation.md §8)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from chutesim import CanopyMoment, Scenario, Trajectory, simulate

#: The damping derivative of the figure, per rad (on q S0 D0 per rad of omega D0 / 2V).
CMQ_PER_RAD = -0.5


def damped(base: Scenario, cmq_per_rad: float = CMQ_PER_RAD) -> Scenario:
    """``base`` as a 12-DOF scenario (the moment needs it) with every canopy damped by
    ``cmq_per_rad`` and no static moment."""
    changes: dict[str, object] = {"model": "12dof"}
    for st in base.stages:
        lifting = st.normal_force.kind == "lifting"
        alpha = [-180.0, 180.0] if lifting else [0.0, 180.0]
        moment = CanopyMoment(alpha_deg=np.array(alpha), cm=np.zeros(2), cmq_per_rad=cmq_per_rad)
        changes[f"stages.{st.name}.aero_moment"] = moment
    return base.with_values(changes)


@dataclass
class DampedPair:
    """The notional 12-DOF undamped (today's) and with the canopies' Cmq."""

    today: Trajectory
    damped: Trajectory


def fly_damped(base: Scenario, *, dt_out: float = 5e-4, rtol: float = 1e-8) -> DampedPair:
    today = simulate(base, dt_out=dt_out, rtol=rtol, model="12dof")
    with_cmq = simulate(damped(base), dt_out=dt_out, rtol=rtol, model="12dof")
    return DampedPair(today, with_cmq)


def rocking_rms_deg(traj: Trajectory, t0: float, t1: float, smooth_s: float = 0.1) -> float:
    """RMS over [t0, t1] of the canopy angle of attack less its running mean over
    ``smooth_s`` (the canopy's own rocking, without the slow swing), deg."""
    t = np.asarray(traj.t)
    a = np.asarray(traj["canopy_alpha_deg"])
    sel = (t >= t0) & (t <= t1)
    t, a = t[sel], a[sel]
    n = max(1, int(round(smooth_s / float(np.median(np.diff(t))))))
    kernel = np.ones(n) / n
    mean = np.convolve(a, kernel, mode="same")
    core = slice(n, len(a) - n)
    return float(np.sqrt(np.mean((a[core] - mean[core]) ** 2)))

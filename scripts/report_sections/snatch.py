"""Section 10 of the validation report: deployment and snatch (docs/model.md §5.3), the
12-DOF's flown pack and snatch against the closed-form pack deceleration and the spring-mass
peak, and the 9-DOF's estimate (the cases of ``tests/validation/snatch.py``, which
``tests/test_snatch.py`` asserts)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure
from validation.snatch import SnatchCase, damped_snatch_peak, fly_snatch, snatch_scenario

from chutesim import Scenario

from .markdown import Context, fnum, md_table

DAMPING = (0.0, 0.1, 0.2, 0.3, 0.45, 0.6)
SPEEDS = (30.0, 60.0, 120.0, 200.0)


def snatch_figure(ctx: Context, flown: SnatchCase, damped: Sequence[SnatchCase]) -> str:
    fig = Figure(figsize=(11, 4.4), layout="constrained")
    ax, bx = fig.subplots(1, 2)
    tr = flown.traj
    t = np.asarray(tr.t)
    t_ls = flown.stage["line_stretch_time_s"]
    sel = (t >= t_ls - 0.05) & (t <= t_ls + 0.2)
    f = np.asarray(tr["riser_force_n"])[sel] / 1e3
    ax.plot(t[sel] - t_ls, f, color="C1", lw=1.2, label="12-DOF riser force")
    ax.axhline(flown.force_closed_n / 1e3, color="0.5", ls=":", label="ΔV·√(k·m_red)")
    ax.set_xlabel("t − t_line stretch [s]")
    ax.set_ylabel("riser force [kN]")
    ax.set_title(
        f"undamped lines: flown peak {flown.force_n / 1e3:.3f} kN, "
        f"closed form {flown.force_closed_n / 1e3:.3f} kN",
        fontsize=9,
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    z = np.linspace(0.0, 0.8, 161)
    shape = [damped_snatch_peak(1.0, 1.0, 1.0, zz) for zz in z]
    bx.plot(z, shape, color="0.5", lw=2.5, label="damped spring–mass peak (closed form)")
    zs = [c.traj.scenario.stages[0].deployment.lines_damping_ratio for c in damped]
    base = damped[0].force_closed_n / damped_snatch_peak(1.0, 1.0, 1.0, zs[0])
    bx.plot(zs, [c.force_n / base for c in damped], "o", color="C1", label="12-DOF flown")
    bx.set_xlabel("lines_damping_ratio ζ")
    bx.set_ylabel("peak / (ΔV·√(k·m_red))")
    bx.set_title("damping lowers the peak up to ζ = 1/2", fontsize=9)
    bx.grid(True, alpha=0.3)
    bx.legend(fontsize=8)
    fig.suptitle(
        "Snatch: pack from a forebody at constant velocity, spring–mass at line stretch",
        fontsize=11,
    )
    return ctx.save(fig, "snatch.png")


def section_snatch(ctx: Context | None, base: Scenario) -> tuple[str, list[SnatchCase]]:
    flown = fly_snatch(snatch_scenario(base))
    damped = [fly_snatch(snatch_scenario(base, damping_ratio=z)) for z in DAMPING]
    speeds = [fly_snatch(snatch_scenario(base, speed_mps=v)) for v in SPEEDS]
    est = fly_snatch(snatch_scenario(base), "9dof")
    lines = [
        "## 10. Deployment and snatch",
        "",
        "The notional descent stage's pack deployed (`deploy`) from a forebody in level flight "
        "that keeps its velocity (10⁶ kg, its aerodynamics and gravity off), the canopy's own "
        "aerodynamics and added mass off after line stretch: the closed forms of "
        "[model.md](model.md) §5.3 hold exactly (`tests/validation/snatch.py`, asserted by "
        "`tests/test_snatch.py`). Line stretch against the closed-form pack deceleration "
        "(required 1e-6), the snatch peak against ΔV·√(k·m_red) (required 1 %) and, damped, "
        "against the damped spring–mass peak (required 1e-4); the 9-DOF's value is the "
        "undamped estimate by construction (`snatch_is_estimate` = 1).",
        "",
    ]
    if ctx is not None:
        lines += [f"![Snatch]({snatch_figure(ctx, flown, damped)})", ""]
    rows = []
    for c in speeds + damped[1:] + [est]:
        sc = c.traj.scenario
        rows.append(
            [
                c.model,
                fnum(sc.release.speed_mps, ".0f"),
                fnum(sc.stages[0].deployment.lines_damping_ratio, ".2f"),
                fnum(c.t_ls_s, ".6f"),
                fnum(c.t_ls_s / c.t_ls_closed_s - 1.0, ".1e"),
                fnum(c.force_n / 1e3, ".4f"),
                fnum(c.force_n / c.force_closed_n - 1.0, ".1e"),
            ]
        )
    lines += [
        md_table(
            [
                "model",
                "V0 [m/s]",
                "ζ",
                "t_ls [s]",
                "t_ls error",
                "snatch [kN]",
                "snatch error",
            ],
            rows,
        ),
        "",
        "(The 9-DOF row: its estimate and its line stretch are the closed forms, to rounding.)",
        "",
    ]
    return "\n".join(lines), [flown, *damped, *speeds, est]

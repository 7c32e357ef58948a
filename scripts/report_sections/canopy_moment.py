"""Section 8 of the validation report: the 12-DOF canopy as an aerodynamic body
(docs/model.md §12.1-§12.3). The weathercock pendulum against its closed-form linearisation
and the apparent-mass tensor's energy are the figures ``rust/core/tests/canopy_pendulum.rs``
records; the notional 12-DOF with a damping Cmq against today's undamped canopies is flown
here (``tests/validation/canopy_moment.py``, which ``tests/test_canopy_moment.py`` asserts).
§8.1, the canopy–payload pendulum, is ``report_sections.canopy_payload``; §8.2, the tensor on a
rotating Earth and in wind, ``report_sections.apparent_mass_earth``."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure
from validation.canopy_moment import CMQ_PER_RAD, DampedPair, fly_damped, rocking_rms_deg

from chutesim import Scenario

from .apparent_mass_earth import section_apparent_mass_earth
from .canopy_payload import section_canopy_payload
from .figures import FigureSet, checks_table, missing
from .markdown import Context, fnum

PENDULUM_CASES = (
    ("canopy_pendulum.moment", "Cm(α) and Cmq, no tensor"),
    ("canopy_pendulum.tensor", "With the apparent-mass tensor (1.0, 0.5, 0.1)"),
)
ENERGY_CASES = (
    ("canopy_pendulum.energy_full", "tensor constant (full canopy)"),
    ("canopy_pendulum.energy_filling", "tensor growing (fill from 0.3 over 0.5 s)"),
)


def stage_windows(pair: DampedPair) -> list[tuple[str, float, float]]:
    """Each stage's flight window (line stretch to cut-away or the end), from today's run."""
    tr = pair.today
    t_end = float(np.asarray(tr.t)[-1])
    ls1 = tr.event("stage1_line_stretch").t_s
    cut = tr.event("stage1_cut_away").t_s
    ls2 = tr.event("stage2_line_stretch").t_s
    return [("lifting", ls1, cut), ("descent", ls2, t_end)]


def damping_figure(ctx: Context, pair: DampedPair) -> str:
    fig = Figure(figsize=(11, 6.2), layout="constrained")
    axes = fig.subplots(2, 2)
    zooms = [(0.9, 1.3), (5.5, 5.9)]
    for row, ((name, t0, t1), (z0, z1)) in enumerate(zip(stage_windows(pair), zooms)):
        # (Up to just before the cut-away: with no canopy the channel is 0.)
        for col, (lo, hi) in enumerate([(t0, t1 - 0.01), (z0, z1)]):
            ax = axes[row][col]
            for tr, label, style in [
                (pair.today, "today (no canopy moment)", dict(color="0.55", lw=1.4)),
                (pair.damped, f"Cmq = {CMQ_PER_RAD:g} /rad", dict(color="C0", lw=0.9)),
            ]:
                t = np.asarray(tr.t)
                sel = (t >= lo) & (t <= hi)
                ax.plot(t[sel], np.asarray(tr["canopy_alpha_deg"])[sel], label=label, **style)
            ax.set_xlabel("t [s]")
            ax.set_ylabel(f"{name} canopy α [deg]")
            ax.grid(True, alpha=0.3)
            if col == 1:
                ax.set_title(f"{name}: zoom", fontsize=8)
            else:
                ax.set_title(f"{name} stage, line stretch at {t0:.2f} s", fontsize=8)
    axes[0][0].legend(fontsize=7, loc="upper right")
    fig.suptitle(
        "Notional 12-DOF: the canopy's angle of attack with and without a damping Cmq",
        fontsize=11,
    )
    return ctx.save(fig, "canopy_moment_damping.png")


def swing_rate_rms_dps(traj: Any, t0: float, t1: float) -> float:
    """RMS of the riser's pitch rate (the canopy-payload swing) over [t0, t1], deg/s."""
    t = np.asarray(traj.t)
    sel = (t >= t0) & (t <= t1)
    return float(np.sqrt(np.mean(np.asarray(traj["eta_dot_dps"])[sel] ** 2)))


def rocking_rows(pair: DampedPair) -> list[dict[str, Any]]:
    """The rocking RMS of each stage in its first second after line stretch and over the rest
    of its flight, today's and damped."""
    rows = []
    for name, t0, t1 in stage_windows(pair):
        for lo, hi, what in [(t0, t0 + 1.0, "first second"), (t0 + 1.0, t1, "after")]:
            today = rocking_rms_deg(pair.today, lo, hi)
            damped = rocking_rms_deg(pair.damped, lo, hi)
            rows.append(
                {
                    "stage": name,
                    "window": what,
                    "lo": lo,
                    "hi": hi,
                    "today": today,
                    "damped": damped,
                }
            )
    return rows


def section_canopy_moment(
    ctx: Context | None, figs: FigureSet, base: Scenario
) -> tuple[str, dict[str, Any]]:
    lines = [
        "## 8. The 12-DOF canopy as an aerodynamic body",
        "",
        "The canopy's moment `stages[k].aero_moment` (Cm(α), Cmq) and apparent-mass tensor "
        "`stages[k].apparent_mass` ([model.md](model.md) §12.1–§12.2). The weathercock "
        "pendulum (the notional descent canopy with its forces off, turned 0.5° in a 40 m/s "
        "stream, riser at its CM) is flown on the full 12-DOF equations and fitted (period "
        "from the up-crossings, damping ratio from the logarithmic decrement) against the "
        "closed-form linearisation of the same equations (§12.3); "
        "`rust/core/tests/canopy_pendulum.rs` asserts both within 1 %.",
        "",
    ]
    for case, label in PENDULUM_CASES:
        fig = figs.get(case)
        if fig is None:
            lines += [missing(case), ""]
            continue
        d = fig.data
        lines += [
            f"**{label}:** period {d['period_s']:.5f} s (closed form "
            f"{d['period_closed_form_s']:.5f} s), damping ratio {d['zeta']:.5f} "
            f"({d['zeta_closed_form']:.5f}).",
            "",
            checks_table(fig),
            "",
        ]
    trim = figs.get("canopy_pendulum.trim")
    lines += [
        "A statically unstable solid canopy (Cm = 0, 0.03, 0, −0.1, 0 at α = 0, 10, 20, 40, "
        "180°; Cmq = −0.5), started 2° off axial flow in the same stream, leaves it and "
        "settles at its 20° trim, in the plane it was first turned in:",
        "",
        checks_table(trim) if trim is not None else missing("canopy_pendulum.trim"),
        "",
    ]
    lines += [
        "With every external load off (gravity, the forebody's aerodynamics, the canopy's "
        "forces and moment; undamped riser and torsion) the energy with the air's kinetic "
        "energy is constant while the tensor is, and falls by exactly the growth's "
        "½(w·Ȧw + ω·Ȧ_r ω) while it grows (energy residual relative to the start, 0.4 s of "
        "RK4 at 20 µs):",
        "",
    ]
    for case, label in ENERGY_CASES:
        fig = figs.get(case)
        if fig is None:
            lines += [missing(case), ""]
            continue
        lines += [f"**{label}:**", "", checks_table(fig), ""]
    pair = fly_damped(base)
    rows = rocking_rows(pair)
    lines += [
        f"The notional case flown by the 12-DOF with a damping Cmq = {CMQ_PER_RAD:g} /rad on "
        "both canopies and a zero Cm table (trim unchanged), against today's canopies, which "
        "no air turns and which rock on their risers undamped:",
        "",
    ]
    if ctx is not None:
        lines += [f"![Canopy damping]({damping_figure(ctx, pair)})", ""]
    lines += [
        "| stage | window | from [s] | to [s] | rocking RMS today [deg] | with Cmq [deg] | ratio |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['stage']} | {r['window']} | {r['lo']:.2f} | {r['hi']:.2f} | "
            f"{fnum(r['today'], '.3g')} | {fnum(r['damped'], '.3g')} | "
            f"{fnum(r['damped'] / r['today'], '.3f')} |"
        )
    s9, s12 = pair.today.summary(), pair.damped.summary()
    _, t_desc, t_end = stage_windows(pair)[1]
    swing = [swing_rate_rms_dps(tr, t_desc + 1.0, t_end) for tr in (pair.today, pair.damped)]
    lines += [
        "",
        "Rocking RMS: the canopy angle of attack less its 0.1 s running mean. The lifting "
        "canopy's 36 Hz rocking on its riser is gone within a second of line stretch. With "
        "Cm = 0 only the riser aligns the descent canopy, and the damping, which resists the "
        "canopy turning with the slow canopy–payload swing, lets its axis lag that swing (α "
        "up to 9° at 8.5 s, back to trailing by impact); the swing itself is damped too: the "
        f"riser pitch-rate RMS after the descent's first second is {swing[1]:.1f} °/s against "
        f"{swing[0]:.1f} °/s today. Impact speed today {s9['impact_speed_mps']:.4f} m/s, with "
        f"Cmq {s12['impact_speed_mps']:.4f} m/s (here at rtol 1e-8, output every 0.5 ms); "
        f"steps {s9['n_steps']} and {s12['n_steps']}.",
        "",
    ]
    lines += section_canopy_payload(ctx, figs)
    lines += section_apparent_mass_earth(figs)
    return "\n".join(lines), {"rows": rows}

"""Section 1 of the validation report: 9-DOF vs 12-DOF on the notional laydown case."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from validation.nine_twelve import (
    Pair,
    canopy_tilt_deg,
    pendulum_stats,
    riser_constants,
    stages_end,
    summary_rows,
    summary_values,
    transverse_inertia,
)
from validation.signals import dominant_frequency, trapezoid

from chutesim import Trajectory
from chutesim.plots.flight import mark_events, plot_comparison_set

from .markdown import Context, fnum, md_table


def comparison_table(
    t9: Trajectory, t12: Trajectory, stiff12: Trajectory | None = None
) -> tuple[str, dict[str, tuple[float, float]]]:
    """Markdown table of the summaries and their differences; returns (table, {key: (v9, v12)})."""
    a, b = summary_values(t9), summary_values(t12)
    c = summary_values(stiff12) if stiff12 is not None else None
    rows = []
    values = {}
    for label, key, spec in summary_rows(t9):
        v9, v12 = a.get(key, math.nan), b.get(key, math.nan)
        values[key] = (v9, v12)
        d = v12 - v9
        # A percentage only for magnitudes (not for times, angles or near-zero values).
        relative = not (key.endswith(("_time_s", "_deg")) or key == "impact_crossrange_m")
        rel = 100.0 * d / abs(v9) if relative and abs(v9) > 1e-9 else math.nan
        row = [label, fnum(v9, spec), fnum(v12, spec), fnum(d, "+" + spec), fnum(rel, "+.2f")]
        if c is not None:
            row.append(fnum(c.get(key, math.nan) - v9, "+" + spec))
        rows.append(row)
    headers = ["quantity", "9-DOF", "12-DOF", "12 − 9", "12 − 9 [%]"]
    if c is not None:
        headers.append("12-DOF with 100×EA − 9")
    return md_table(headers, rows), values


def nine_twelve_figures(ctx: Context, pair: Pair) -> dict[str, str]:
    t9, t12 = pair.t9, pair.t12
    figs: dict[str, str] = {}
    fig = plot_comparison_set(t9, others=[("12-DOF", t12)], label="9-DOF")
    fig.suptitle(
        "Notional laydown case: 9-DOF vs 12-DOF (seed paper Fig. 2 set): velocity, dynamic "
        "pressure, axial acceleration, trajectory",
        fontsize=11,
    )
    figs["set"] = ctx.save(fig, "nine_vs_twelve_comparison_set.png")

    # Riser force: whole flight, and the two openings (riser force and axial acceleration).
    fig = Figure(figsize=(11, 11), layout="constrained")
    gs = fig.add_gridspec(3, 2, height_ratios=[1.0, 1.0, 0.8])
    ax = fig.add_subplot(gs[0, :])
    models = ((t9, "9-DOF", "C0", 1.4), (t12, "12-DOF", "C1", 1.0))
    for tr, lab, col, lw in models:
        ax.plot(tr.t, np.asarray(tr["riser_force_n"]) / 1e3, color=col, lw=lw, label=lab)
    ax.set_xlabel("time since release [s]")
    ax.set_ylabel("riser force [kN]")
    ax.set_title("whole flight", fontsize=10)
    ax.grid(True, alpha=0.3)
    mark_events(ax, t9)
    ax.legend(fontsize=8)
    windows = []
    for i, st in enumerate(t9.scenario.stages if t9.scenario else ()):
        c = riser_constants(t9, i)
        t_pk = t9.summary()["stages"][i]["peak_riser_force_time_s"]
        span = max(0.3, 2.2 * (t_pk - c["t_ls"]))
        windows.append((st.name, c["t_ls"] - 0.02 * span, c["t_ls"] + span))
    for j, (name, a, b) in enumerate(windows[:2]):
        top = fig.add_subplot(gs[1, j])
        bottom = fig.add_subplot(gs[2, j], sharex=top)
        for tr, lab, col, lw in models:
            m = (tr.t >= a) & (tr.t <= b)
            top.plot(tr.t[m], np.asarray(tr["riser_force_n"])[m] / 1e3, color=col, lw=lw, label=lab)
            bottom.plot(tr.t[m], np.asarray(tr["axial_g"])[m], color=col, lw=lw, label=lab)
        top.set_ylabel("riser force [kN]")
        top.set_title(f"{name} canopy opening", fontsize=10)
        bottom.set_ylabel("forebody axial acceleration [g]")
        bottom.set_xlabel("time since release [s]")
        for axx in (top, bottom):
            axx.grid(True, alpha=0.3)
            axx.legend(fontsize=8, loc="best")
    fig.suptitle("Riser force: rigid link (9-DOF) vs elastic riser (12-DOF)", fontsize=11)
    figs["riser"] = ctx.save(fig, "nine_vs_twelve_riser_force.png")

    # Attitude and canopy angles.
    tilt = canopy_tilt_deg(t12)
    fig = Figure(figsize=(11, 8), layout="constrained")
    axs = fig.subplots(2, 2, sharex=True)
    panels = [
        ("theta_deg", "forebody pitch θ [deg]"),
        ("eta_deg", "canopy pitch η relative to the forebody [deg]"),
        ("canopy_alpha_deg", "canopy angle of attack [deg]"),
    ]
    for ax, (ch, ylab) in zip(axs.ravel()[:3], panels):
        ax.plot(t9.t, t9[ch], color="C0", lw=1.4, label="9-DOF")
        ax.plot(t12.t, t12[ch], color="C1", lw=0.8, label="12-DOF")
        ax.set_ylabel(ylab)
        ax.grid(True, alpha=0.3)
        mark_events(ax, t9, labels=(ch == "theta_deg"))
        ax.legend(fontsize=8)
    ax = axs[1, 1]
    ax.plot(t12.t, tilt, color="C1", lw=0.6, label="12-DOF")
    ax.axhline(0.0, color="C0", lw=1.4, label="9-DOF (canopy axis = riser)")
    ax.set_ylabel("canopy tilt: axis vs CM-to-base line [deg]")
    ax.grid(True, alpha=0.3)
    mark_events(ax, t9, labels=False)
    ax.legend(fontsize=8)
    for ax in axs[1]:
        ax.set_xlabel("time since release [s]")
    fig.suptitle("Attitude: forebody pitch, canopy pitch, canopy angle of attack, canopy tilt")
    figs["attitude"] = ctx.save(fig, "nine_vs_twelve_attitude.png")
    return figs


def section_nine_twelve(ctx: Context, pair: Pair) -> str:
    t9, t12 = pair.t9, pair.t12
    lines = [
        "## 1. 9-DOF vs 12-DOF on the notional laydown case",
        "",
        "The seed paper checked its 9-DOF hybrid code against the 12-DOF digital code SANAF on "
        "the laydown case of its Fig. 2 (release at Mach 0.95 from 60 m, stage-1 line stretch "
        "at 0.7 s, stage-2 at 5.1 s, roll control off, both canopies unreefed, 1090 kg). "
        "chutesim carries that check inside the project: the embedded notional laydown scenario "
        '(`Scenario.default()`) flown with `model="9dof"` (canopy a point mass on a rigid '
        'riser of constant length) and `model="12dof"` (forebody and canopy two 6-DOF rigid '
        "bodies, joined by a tension-only spring-damper riser from the base to the canopy's "
        "confluence point). Both at `rtol = 1e-8`, output every 0.5 ms.",
        "",
    ]
    figs = nine_twelve_figures(ctx, pair)
    table, vals = comparison_table(t9, t12, pair.stiff12)
    lines += [
        f"![9-DOF vs 12-DOF comparison set]({figs['set']})",
        "",
        f"![riser force]({figs['riser']})",
        "",
        f"![attitude]({figs['attitude']})",
        "",
        table,
        "",
        "The last column flies the 12-DOF with a riser 100 times stiffer (EA × 100, both "
        "stages): the riser-load and trajectory differences shrink toward the rigid-link "
        "9-DOF, as they must; the impact-attitude difference does not (it comes from the "
        "canopy's rotational inertia, below).",
        "",
        "### What the differences are",
        "",
    ]
    lines += explain_nine_twelve(pair, vals)
    return "\n".join(lines)


def explain_nine_twelve(pair: Pair, vals: Mapping[str, tuple[float, float]]) -> list[str]:
    """Bullet points explaining the 9/12 differences with numbers read off the histories."""
    t9, t12 = pair.t9, pair.t12
    assert t9.scenario is not None
    out: list[str] = []
    t = t12.t
    f12 = np.asarray(t12["riser_force_n"])
    f9_on12 = np.asarray(t9.interp("riser_force_n", t))
    strain = np.asarray(t12["riser_strain"])
    stages = t9.scenario.stages
    names = [st.name for st in stages]
    for i, name in enumerate(names[:2]):
        c = riser_constants(t12, i)
        t_ls = c["t_ls"]
        t_end = stages_end(t12, i)
        pk9 = vals[f"{name}.peak_riser_force_kn"][0]
        pk12 = vals[f"{name}.peak_riser_force_kn"][1]
        tp9 = vals[f"{name}.peak_riser_force_time_s"][0]
        tp12 = vals[f"{name}.peak_riser_force_time_s"][1]
        m_stage = (t > t_ls) & (t < t_end)
        # Slack interval right after line stretch.
        taut = np.flatnonzero(m_stage & (f12 > 0.0))
        t_taut = float(t[taut[0]]) if len(taut) else math.nan
        ev9 = t9.event(f"line_stretch:{name}")
        f9_ls = ev9["riser_force_n"]
        # Lag before the peak, overshoot at it, undershoot after it.
        rise = m_stage & (t <= tp9)
        d = f12 - f9_on12
        k_lag = int(np.argmin(np.where(rise, d, np.inf)))
        after = m_stage & (t > tp12) & (t < tp12 + 1.5 / c["f_hz"])
        k_under = int(np.argmin(np.where(after, d, np.inf))) if np.any(after) else -1
        i_pk = int(np.argmin(np.abs(t - tp12)))
        stretch = strain[i_pk] * c["l"]
        zeta_tot = c["zeta"] + c["zeta_aero"]
        # Impulse difference over the stage and the speed it is worth.
        m_f = t12.event(f"line_stretch:{name}")["forebody_mass_kg"]
        dj = trapezoid(d[m_stage], t[m_stage])
        text = (
            f"- **{name} canopy (stage {i + 1}) opening — elastic riser.** The 9-DOF riser "
            f"force is the constraint force of a rigid link: it follows the drag area from "
            f"line stretch on (it even starts slightly negative, {fnum(f9_ls, '.0f')} N, a "
            f"push, because the canopy has no drag yet while the forebody decelerates). The "
            f"12-DOF riser is a spring, k = EA/l = {fnum(c['k'], '.3g')} N/m, that carries "
            f"nothing until it is stretched"
        )
        n_slack = int(np.sum(m_stage & (t < t_taut) & (f12 <= 0.0)))
        if n_slack >= 2:
            text += f" (slack for the first {fnum(1e3 * (t_taut - t_ls), '.1f')} ms)"
        rise = tp9 - t_ls
        periods = rise * c["f_hz"]
        text += (
            f"; during the rise its force lags the 9-DOF's by up to "
            f"{fnum(-d[k_lag] / 1e3, '.2f')} kN (at t = {fnum(t[k_lag], '.4f')} s); the peak "
            f"is {fnum(pk12, '.1f')} kN vs {fnum(pk9, '.1f')} kN "
            f"({fnum(100 * (pk12 - pk9) / pk9, '+.1f')} %), {fnum(1e3 * (tp12 - tp9), '+.1f')} "
            f"ms later, with the riser stretched {fnum(stretch, '.3f')} m "
            f"({fnum(100 * strain[i_pk], '.2f')} % strain). The axial riser mode (canopy "
            f"{stages[i].mass_kg:g} kg against the forebody, reduced mass "
            f"{fnum(c['m_red'], '.2f')} kg) has f = √(k/m_red)/2π = {fnum(c['f_hz'], '.1f')} Hz "
            f"(period {fnum(1e3 / c['f_hz'], '.0f')} ms); its damping is the riser's ζ = "
            f"{fnum(c['zeta'], '.2f')} plus the canopy drag's own ρVC_DS/(2√(k m_red)) = "
            f"{fnum(c['zeta_aero'], '.2f')} at line stretch, ζ ≈ {fnum(zeta_tot, '.2f')} in all; "
            f"the load rises in {fnum(1e3 * rise, '.0f')} ms, {fnum(periods, '.1f')} periods"
        )
        if zeta_tot < 0.9 and periods < 4.0 and k_under >= 0 and d[k_under] < 0:
            text += (
                f" — fast enough to excite the mode: a snatch. The spring first lags, then "
                f"overshoots the rigid link's force, then undershoots it "
                f"({fnum(d[k_under] / 1e3, '+.2f')} kN at t = {fnum(t[k_under], '.4f')} s) and "
                f"settles; too damped to ring."
            )
        else:
            f9p = float(t9.interp("inflation_fraction", tp9))
            f12p = float(t12.interp("inflation_fraction", tp12))
            q9p = float(t9.interp("canopy_q_pa", tp9)) / ev9["q_pa"]
            q12p = float(t12.interp("canopy_q_pa", tp12)) / ev9["q_pa"]
            text += (
                f" — slow compared with the mode, which is moreover (near-)critically damped: "
                f"no snatch and no ringing. The elastic riser mainly delays the load, and the "
                f"later peak sits where the canopy is further open (drag-area "
                f"fraction {fnum(f12p, '.3f')} vs {fnum(f9p, '.3f')}) but its dynamic pressure "
                f"has fallen further ({fnum(q12p, '.3f')} vs {fnum(q9p, '.3f')} of q at line "
                f"stretch); the product is what makes the small difference in the peak."
            )
        if dj:
            text += (
                f" Over the whole stage the 12-DOF riser transmits "
                f"{fnum(dj, '+.0f')} N·s more impulse to the forebody than the 9-DOF "
                f"(Δv ≈ {fnum(-dj / m_f, '+.3f')} m/s on {fnum(m_f, '.0f')} kg)."
            )
        out.append(text)

    # Canopy rotational inertia: the rocking mode.
    tilt = canopy_tilt_deg(t12)
    t_ls1 = riser_constants(t12, 0)["t_ls"]
    t_end1 = stages_end(t12, 0)
    tilt0 = np.nan_to_num(tilt)
    windows = [(t_ls1 + 0.3, t_ls1 + 1.3), (t_ls1 + 1.3, t_end1)]
    modes = []
    for a, b in windows:
        m = (t >= a) & (t <= b)
        modes.append(
            {
                "a": a,
                "b": b,
                "f": dominant_frequency(t, tilt0, a, b, 5.0),
                "amp": float(np.sqrt(2.0) * np.std(tilt0[m] - np.mean(tilt0[m]))),
                "tension": float(np.mean(f12[m])),
                "f_ripple": dominant_frequency(t, f12 - f9_on12, a, b, 5.0),
                "rms_ripple": float(np.std((f12 - f9_on12)[m])),
            }
        )
    i_t = transverse_inertia(stages[0])
    e, l8 = modes
    sqrt_ratio = math.sqrt(e["tension"] / l8["tension"]) if l8["tension"] > 0 else math.nan
    text = (
        f"- **Canopy rotational inertia.** The 9-DOF canopy is a point mass whose axis *is* "
        f"the riser. The 12-DOF canopy is a rigid body (transverse inertia "
        f"{fnum(i_t, '.3g')} kg·m² for the lifting canopy, the core's default m(0.35 D0)²) "
        f"pulled at its confluence point, ahead of its CM, so it can rock about its CM "
        f"relative to the riser (bottom-right panel of the attitude figure; the thick band "
        f"around −30° in the 12-DOF canopy angle of attack is the same motion). Under the "
        f"lifting canopy it rocks at {fnum(e['f'], '.1f')} Hz, ±{fnum(e['amp'], '.2f')}° "
        f"(t = {fnum(e['a'], '.1f')}–{fnum(e['b'], '.1f')} s, mean riser tension "
        f"{fnum(e['tension'] / 1e3, '.0f')} kN) and {fnum(l8['f'], '.1f')} Hz, "
        f"±{fnum(l8['amp'], '.2f')}° (t = {fnum(l8['a'], '.1f')}–{fnum(l8['b'], '.1f')} s, "
        f"{fnum(l8['tension'] / 1e3, '.0f')} kN): a tension-stiffened mode whose frequency "
        f"falls with the tension (frequency ratio {fnum(e['f'] / l8['f'], '.2f')}, "
        f"√(tension ratio) {fnum(sqrt_ratio, '.2f')}). It persists until the release because "
        f"nothing but the riser damps it: the canopy's aerodynamics are a force at its CM, "
        f"with no moment and no rate damping. It shakes the riser force at the same "
        f"frequency ({fnum(l8['f_ripple'], '.1f')} Hz, RMS {fnum(l8['rms_ripple'], '.0f')} N "
        f"in the second window) — a load component the 9-DOF cannot have."
    )
    out.append(text)

    # Descent pendulum.
    if len(names) >= 2:
        t_ls2 = riser_constants(t12, 1)["t_ls"]
        t_from = t_ls2 + 1.4
        p9 = pendulum_stats(t9, t_from)
        p12 = pendulum_stats(t12, t_from)
        th9, th12 = vals["impact_theta_deg"]
        al9, al12 = vals["impact_alpha_total_deg"]
        text = (
            f"- **Oscillation under the descent canopy and the impact attitude.** After the "
            f"stage-2 opening the system swings as a pendulum (canopy pitch η relative to the "
            f"forebody, upper right of the attitude figure): period "
            f"{fnum(p9['period_s'], '.3f')} s (9-DOF) vs {fnum(p12['period_s'], '.3f')} s "
            f"(12-DOF), amplitude ratio per cycle {fnum(p9['decay'], '.3f')} vs "
            f"{fnum(p12['decay'], '.3f')}: the 12-DOF swing is slightly slower and less damped, "
            f"and its last swing peak before impact is {fnum(p12['last_peak'], '.1f')}° "
            f"against {fnum(p9['last_peak'], '.1f')}°. The impact catches the two swings at "
            f"slightly different amplitudes and phases: impact pitch {fnum(th9, '.2f')}° vs "
            f"{fnum(th12, '.2f')}°, total angle of attack {fnum(al9, '.2f')}° vs "
            f"{fnum(al12, '.2f')}° — the only difference of a few percent in the table besides "
            f"the peak riser loads."
        )
        if pair.stiff12 is not None and pair.light12 is not None:
            ps = pendulum_stats(pair.stiff12, t_from)
            pl = pendulum_stats(pair.light12, t_from)
            ths = pair.stiff12.summary()["impact_theta_deg"]
            thl = pair.light12.summary()["impact_theta_deg"]
            i_t2 = transverse_inertia(stages[1])
            text += (
                f" The cause is the canopy's rotational inertia, not the riser's elasticity: "
                f"with a 100× stiffer riser the 12-DOF swing is unchanged (period "
                f"{fnum(ps['period_s'], '.3f')} s, ratio {fnum(ps['decay'], '.3f')}, impact "
                f"pitch {fnum(ths, '.2f')}°), while with a tenth of the canopies' transverse "
                f"inertia (the descent canopy's is {fnum(i_t2, '.0f')} kg·m² by default) it "
                f"falls back onto the 9-DOF's (period {fnum(pl['period_s'], '.3f')} s, ratio "
                f"{fnum(pl['decay'], '.3f')}, impact pitch {fnum(thl, '.2f')}°). In the 12-DOF "
                f"the canopy has to be turned with every swing by the riser's pull at the "
                f"confluence point: its inertia adds to the pendulum's and its axis lags the "
                f"riser, and the restoring normal force is computed from the canopy's own angle "
                f"of attack (the mechanism is inferred from this sensitivity, not derived)."
            )
        out.append(text)
    a9, a12 = vals["apex_alt_m"]
    x9, x12 = vals["impact_downrange_m"]
    ti9, ti12 = vals["impact_time_s"]
    v9, v12 = vals["impact_speed_mps"]
    out.append(
        f"- **Trajectory.** The mean forces are the same in both models (same aerodynamics, "
        f"same inflation, same masses), and the elastic and rotational effects above last "
        f"tens of milliseconds or average out over a swing, so the integrated trajectory "
        f"agrees closely: apex {fnum(a12 - a9, '+.2f')} m, impact point "
        f"{fnum(x12 - x9, '+.2f')} m downrange, impact time "
        f"{fnum(1e3 * (ti12 - ti9), '+.1f')} ms, impact speed {fnum(v12 - v9, '+.3f')} m/s. "
        f"The velocity, dynamic-pressure, axial-acceleration and trajectory curves of the "
        f"comparison set lie on top of each other at that scale; the differences show in the "
        f"opening zooms of the riser-force figure, where the forebody's axial acceleration "
        f"(riser force plus its own drag, over its mass) carries the riser's snatch "
        f"(peak axial deceleration {fnum(vals['peak_axial_g'][0], '.2f')} g vs "
        f"{fnum(vals['peak_axial_g'][1], '.2f')} g)."
    )
    out.append(
        "- As in the seed paper's 9-DOF vs SANAF comparison, the reduced model reproduces the "
        "trajectory and the loads' shapes; it does not carry the riser's elastic snatch "
        "(peak loads a few percent low for the nominal riser stiffness) nor the canopy's own "
        "rocking mode. Use the 12-DOF for the opening-load peak and for slack-riser cases."
    )
    out.append("")
    return out

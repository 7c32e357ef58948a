"""Section 8.1 of the validation report: the canopy–payload pendulum in steady vertical descent
against the closed-form linearisation of the same model (docs/model.md §12.4). The figures are
the ones ``rust/core/tests/canopy_payload_pendulum.rs`` records (the flown and the linear
histories with them); nothing is flown here."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .figures import CaseFigures, FigureSet, checks_table, missing
from .markdown import Context, fnum, md_table

CASES = (
    ("canopy_payload.notional", "notional canopy"),
    ("canopy_payload.notional_tensor", "notional canopy + tensor"),
    ("canopy_payload.ribbon", "ribbon drogue"),
    ("canopy_payload.ribbon_tensor", "ribbon drogue + tensor"),
)
#: The recorded angles: key stem, label.
ANGLES = (("phi", "riser φ"), ("theta", "canopy θ"), ("psi", "payload ψ"))


def slowest(data: dict[str, Any]) -> float:
    """The closed form's slowest decay rate σ (the largest real part), 1/s."""
    return max(float(p["re"]) for p in data["closed_form"])


def envelope(t: np.ndarray, x: np.ndarray, sigma: float) -> np.ndarray:
    """A e^{σ t} touching the largest late peak of |x| (its second half)."""
    late = t >= 0.5 * t[-1]
    amp = float(np.max(np.abs(x[late]) * np.exp(-sigma * t[late])))
    return amp * np.exp(sigma * t)


def pendulum_figure(ctx: Context, cases: list[tuple[str, CaseFigures]]) -> str:
    fig = Figure(figsize=(13, 6.4), layout="constrained")
    axes = fig.subplots(2, len(cases), squeeze=False)
    for col, (label, f) in enumerate(cases):
        d = f.data
        t = np.asarray(d["t_s"], dtype=float)
        top, bottom = axes[0][col], axes[1][col]
        scale = float(np.max(np.abs(np.asarray(d["linear_phi_rad"], dtype=float))))
        for k, (key, name) in enumerate(ANGLES):
            flown = np.degrees(np.asarray(d[f"flown_{key}_rad"], dtype=float))
            lin = np.degrees(np.asarray(d[f"linear_{key}_rad"], dtype=float))
            top.plot(t, flown, color=f"C{k}", lw=1.3, label=f"{name} flown")
            top.plot(t, lin, color="k", lw=0.7, ls="--", label="linearised" if k == 0 else None)
            diff = np.abs(flown - lin) / math.degrees(scale)
            bottom.semilogy(t, np.maximum(diff, 1e-12), color=f"C{k}", lw=0.8, label=name)
        sigma = slowest(d)
        psi = np.degrees(np.asarray(d["linear_psi_rad"], dtype=float))
        env = envelope(t, psi, sigma)
        lab = f"±A e^(σt), the slowest pole's σ = {sigma:.3f} /s"
        top.plot(t, env, color="0.5", lw=0.8, ls=":", label=lab)
        top.plot(t, -env, color="0.5", lw=0.8, ls=":")
        top.set_title(f"{label}: V = {d['speed_mps']:.1f} m/s", fontsize=9)
        top.set_xlabel("t [s]")
        top.set_ylabel("angle from the vertical [deg]")
        top.grid(True, alpha=0.3)
        top.legend(fontsize=6.5, loc="upper right")
        bottom.set_xlabel("t [s]")
        bottom.set_ylabel("|flown − linearised| / initial swing")
        bottom.set_ylim(1e-9, 1e-2)
        bottom.grid(True, alpha=0.3, which="both")
        bottom.legend(fontsize=6.5, loc="lower right")
    fig.suptitle(
        "Canopy–payload pendulum in steady descent, riser swung 0.5°: the 12-DOF flown against "
        "its closed-form linearisation",
        fontsize=11,
    )
    return ctx.save(fig, "canopy_payload_pendulum.png")


def pole_cells(p: dict[str, Any]) -> tuple[str, str]:
    if p["im"] > 0.0:
        return f"{fnum(p['period_s'], '.5f')} s", fnum(p["zeta"], ".5f")
    return f"real, {fnum(p['re'], '.5f')} /s", "–"


def modes_table(f: CaseFigures) -> str:
    rows = []
    for k, (c, fl) in enumerate(zip(f.data["closed_form"], f.data["flown"])):
        ct, cz = pole_cells(c)
        ft, fz = pole_cells(fl)
        rows.append([str(k), ct, cz, ft, fz])
    return md_table(
        ["mode", "closed form: period", "ζ", "flown (pencil fit): period", "ζ"], rows, "lrrrr"
    )


def wrong_table(cases: list[tuple[str, CaseFigures]]) -> str:
    terms: list[str] = []
    for _, f in cases:
        for w in f.data["wrong"]:
            if w["term"] not in terms:
                terms.append(w["term"])
    rows = []
    for term in terms:
        row = [term]
        for _, f in cases:
            vals = [w["largest_error"] for w in f.data["wrong"] if w["term"] == term]
            v = vals[0] if vals else None
            row.append("no such mode" if vals and v is None else fnum(v, ".3g"))
        rows.append(row)
    return md_table(["closed form with", *[label for label, _ in cases]], rows)


def section_canopy_payload(ctx: Context | None, figs: FigureSet) -> list[str]:
    """The lines of §8.1."""
    lines = [
        "### 8.1 The canopy–payload pendulum in steady descent",
        "",
        "A payload (the notional store's rigid body, its aerodynamics off, the riser at its "
        "base 1.95 m behind its CM) hangs under the canopy (a rigid body on the elastic riser "
        "with its drag, normal force, Cm(α) and Cmq, optionally the apparent-mass tensor) in "
        "steady vertical descent through still air of constant density (a sounding of constant "
        "temperature and pressure) under constant gravity on the flat Earth. The riser is "
        "swung 0.5° and the full 12-DOF equations are flown (RK4); the three angles' modes "
        "are fitted by a matrix pencil (damped sines sharing their poles) and set against the "
        "eigenvalues of the hand-written linearisation of the same model about the steady "
        "descent ([model.md](model.md) §12.4). `rust/core/tests/canopy_payload_pendulum.rs` "
        "asserts every mode's period and damping ratio within 1 %, the fit itself on the "
        "linear model's own response within 1e-6, and the flown history within 1 % of the "
        "linear one. Each case has two slow oscillatory modes (the canopy and the payload "
        "swinging together, and the payload pitching on its attachment; they mix where their "
        "periods are close, as in the ribbon cases), an aperiodic one and the fast pitching of "
        "the canopy on its riser. The envelope in the figure is the slowest pole's, touching "
        "the payload angle's late peaks.",
        "",
    ]
    present: list[tuple[str, CaseFigures]] = []
    for case, label in CASES:
        f = figs.get(case)
        if f is None:
            lines += [missing(case), ""]
            continue
        present.append((label, f))
        d = f.data
        lines += [
            f"**{d['label']}** (steady descent {d['speed_mps']:.3f} m/s, confluence point "
            f"{d['confluence_m']:g} m ahead of the canopy CM, stretched riser "
            f"{d['riser_d_m']:.4f} m; over the flight the tension stays within "
            f"{fnum(d['tension_dev'], '.2g')} and the descent rate within "
            f"{fnum(d['heave_dev'], '.2g')} of steady, relative):",
            "",
            modes_table(f),
            "",
            checks_table(f),
            "",
        ]
    if not present:
        return lines
    if ctx is not None:
        lines += [f"![Canopy–payload pendulum]({pendulum_figure(ctx, present)})", ""]
    lines += [
        "The check can fail: the same comparison with one term of the closed form wrong "
        "(largest relative error in a mode's period or damping ratio, flown against the wrong "
        "closed form; 'no such mode' where the wrong form turns an oscillatory mode "
        "aperiodic):",
        "",
        wrong_table(present),
        "",
        "The riser's stretch decouples from the swing at first order (the stretch and the "
        "heave are even in the swing, the lateral motion odd); the steady stretch itself "
        "does not: taking the unstretched length instead of the stretched one moves the modes "
        "by 0.15–1.2 %, as much as the tolerance: the linearisation takes the steady "
        "stretched length.",
        "",
    ]
    return lines

"""Section 9.1 of the validation report: the 12-DOF's independent cluster (each canopy its own
body on its own riser; docs/systems.md "Clusters") against the composite it must equal and
with one canopy skipping its reef (the cases of ``tests/validation/independent.py``, which
``tests/test_independent_cluster.py`` asserts)."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure
from validation import cluster as c
from validation import independent as ind

from .markdown import Context, fnum, md_table

COUNTS = (2, 3, 4)


def _max_rel(a: Any, b: Any) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


def _cases() -> dict[str, Any]:
    pairs = {n: tuple(ind.fly_tight(s) for s in ind.equivalent_pair(n)) for n in COUNTS}
    comp, indep = ind.skip_reef_pair(1)
    return {"pairs": pairs, "skip": (comp, indep)}


def independent_figure(ctx: Context, cases: dict[str, Any]) -> str:
    fig = Figure(figsize=(11, 7.5), layout="constrained")
    ax = fig.subplots(2, 2)
    comp, indep = cases["skip"]
    t_ls = indep.summary()["stages"][ind.STAGE]["line_stretch_time_s"]
    win = (2.6, 4.0)

    def window(tr: Any) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(tr.t) - t_ls
        on = (np.asarray(tr["stage"]) == ind.STAGE) & (t > -0.05) & (t < win[1])
        return t, on

    a = ax[0, 0]
    t, on = window(indep)
    tc, onc = window(comp)
    for k in range(3):
        label = "canopy 1 (reef skipped)" if k == 1 else f"canopy {k} (reefed to 0.25)"
        ls = "--" if k == 2 else "-"
        f = np.asarray(indep[f"canopy{k}_riser_force_n"]) / 1e3
        a.plot(t[on], f[on], color=f"C{k}", lw=1.2, ls=ls, label=f"independent: {label}")
        fc = np.asarray(comp[f"canopy{k}_riser_force_n"]) / 1e3
        a.plot(tc[onc], fc[onc], color=f"C{k}", lw=2.5, alpha=0.3)
    a.plot([], [], color="0.5", lw=2.5, alpha=0.3, label="composite's split (wide, pale)")
    a.axvline(c.REEF_TIME_S, color="0.5", lw=0.6, ls=":")
    a.set(
        xlabel="t − line stretch [s]",
        ylabel="riser force [kN]",
        title="each canopy's own riser (12-DOF, 3 canopies, one skips its reef)",
    )
    a.legend(fontsize=7)
    a = ax[0, 1]
    a.plot(
        tc[onc], np.asarray(comp["riser_force_n"])[onc] / 1e3, color="0.6", lw=3, label="composite"
    )
    a.plot(
        t[on],
        np.asarray(indep["riser_force_n"])[on] / 1e3,
        color="C3",
        lw=1,
        label="independent, |Σ T_k u_k|",
    )
    a.axvline(c.REEF_TIME_S, color="0.5", lw=0.6, ls=":")
    a.set(
        xlabel="t − line stretch [s]",
        ylabel="stage riser force [kN]",
        title="the stage's riser force",
    )
    a.legend(fontsize=8)
    a = ax[1, 0]
    for k, n in enumerate(COUNTS):
        comp_n, ind_n = cases["pairs"][n]
        d = np.abs(np.asarray(ind_n["riser_force_n"]) - np.asarray(comp_n["riser_force_n"]))
        d /= float(np.max(comp_n["riser_force_n"]))
        a.semilogy(comp_n.t, np.maximum(d, 1e-18), color=f"C{k}", lw=0.7, label=f"{n} canopies")
    a.axhline(1e-9, color="k", lw=0.6, ls="--")
    a.set(
        xlabel="t [s]",
        ylabel="|Δ riser force| / peak (0 at 1e-18)",
        title="identical canopies − equivalent composite (rtol 1e-11)",
    )
    a.legend(fontsize=8)
    a = ax[1, 1]
    for k, n in enumerate(COUNTS):
        comp_n, ind_n = cases["pairs"][n]
        d = np.abs(np.asarray(ind_n["alt_m"]) - np.asarray(comp_n["alt_m"]))
        a.semilogy(comp_n.t, np.maximum(d, 1e-16), color=f"C{k}", lw=0.7, label=f"{n} canopies")
    a.set(
        xlabel="t [s]",
        ylabel="|Δ altitude| [m] (0 at 1e-16)",
        title="the forebody's altitude, same pairs",
    )
    a.legend(fontsize=8)
    for x in ax.ravel():
        x.grid(True, alpha=0.3)
    fig.suptitle("the 12-DOF's independent cluster: each canopy a body on its own riser")
    return ctx.save(fig, "cluster_independent.png")


def section_independent(ctx: Context | None) -> tuple[str, dict[str, Any]]:
    cases = _cases()
    rows = []
    for n in COUNTS:
        comp, indep = cases["pairs"][n]
        y_c, y_i = comp.states[:, :13], indep.states[:, :13]
        state = max(_max_rel(y_i[:, i], y_c[:, i]) for i in range(13) if np.any(y_c[:, i]))
        rows.append(
            [
                str(n),
                str(indep.states.shape[1]),
                fnum(state, ".1e"),
                fnum(_max_rel(indep["riser_force_n"], comp["riser_force_n"]), ".1e"),
                fnum(comp.summary()["impact_speed_mps"], ".10f"),
                fnum(indep.summary()["impact_speed_mps"], ".10f"),
            ]
        )
    comp, indep = cases["skip"]
    skip_rows = []
    for name, tr in (("composite (split by drag)", comp), ("independent (own risers)", indep)):
        st = tr.summary()["stages"][ind.STAGE]
        skip_rows.append(
            [name, fnum(st["peak_riser_force_n"] / 1e3, ".2f")]
            + [fnum(x["peak_riser_force_n"] / 1e3, ".2f") for x in st["canopies"]]
            + [fnum(tr.summary()["impact_speed_mps"], ".3f")]
        )
    lines = [
        "### 9.1 Independent canopies (12-DOF)",
        "",
        'With `cluster_model = "independent"` the 12-DOF flies each canopy of a cluster as its '
        "own rigid body on its own elastic riser from the forebody's attachment point "
        '(docs/systems.md, "Clusters"; `tests/validation/independent.py`, asserted by '
        "`tests/test_independent_cluster.py` and `rust/core/tests/independent.rs`). "
        "**Equivalence**: n identical canopies started coincident stay together, so they must "
        "fly as the composite of n times each one's mass, drag area, inertias, riser EA and "
        "torsion constants (the worked example's reefed canopies, η = 0.93, DOPRI5 rtol 1e-11; "
        "required 1e-9 relative on every forebody state and the riser force):",
        "",
        md_table(
            [
                "canopies",
                "state size",
                "largest Δ forebody state (rel.)",
                "largest Δ riser force (rel.)",
                "impact, composite [m/s]",
                "independent [m/s]",
            ],
            rows,
        ),
        "",
        "**A canopy skipping its reef** (the worked example, canopy 1): peak riser forces "
        "[kN], the composite's split in proportion to the canopies' drag areas against each "
        "independent canopy's own riser:",
        "",
        md_table(["model", "stage", "canopy 0", "canopy 1", "canopy 2", "impact [m/s]"], skip_rows),
        "",
        "The overloaded canopy's own riser peaks at its full opening while its neighbours are "
        "reefed, close to its drag share of the composite (the quasi-static split is a good "
        "estimate here, the bodies' dynamics change it by a few per cent); the totals agree "
        "to that order. In the free system (no aerodynamics or gravity, undamped risers, "
        "three canopies of different mass, size and riser thrown apart so that each "
        "riser snaps slack and taut) linear and angular momentum hold to 2e-14 and the energy "
        "audit's mechanical energy to 1e-11 (required 1e-10, 1e-9, 1e-8); the flight before "
        "the independent stage's line stretch is the 12-DOF's bit for bit (the dormant "
        "canopy blocks change no step); permuting the canopies permutes their outputs "
        "(hypothesis), and a turned flight is the same flight turned.",
        "",
    ]
    if ctx is not None:
        lines += [f"![independent cluster]({independent_figure(ctx, cases)})", ""]
    return "\n".join(lines), cases

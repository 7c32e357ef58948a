"""Section 9 of the validation report: clusters of canopies (docs/systems.md, "Clusters")
against the single canopy they reduce to and against closed forms (the cases of
``tests/validation/cluster.py``, which ``tests/test_cluster.py`` asserts)."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure
from validation import cluster as c

from chutesim import simulate

from .independent import section_independent
from .markdown import Context, fnum, md_table

MODELS = ("9dof", "12dof", "3dof")
LAG_S = 0.6


def _max_rel(a: Any, b: Any) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-30))


def _cases() -> dict[str, Any]:
    pairs = {
        m: (simulate(c.single(m), dt_out=0.01), simulate(c.equal_cluster(m), dt_out=0.01))
        for m in MODELS
    }
    lag = c.fly(c.descent_cluster(lag=(1, LAG_S)))
    skip = c.fly(c.descent_cluster(skip_reef=1))
    return {"pairs": pairs, "lag": lag, "lag_cf": c.lag_closed_form(lag, LAG_S), "skip": skip}


def cluster_figure(ctx: Context, cases: dict[str, Any]) -> str:
    fig = Figure(figsize=(11, 7.5), layout="constrained")
    ax = fig.subplots(2, 2)
    one, three = cases["pairs"]["9dof"]
    a = ax[0, 0]
    a.plot(one.t, np.asarray(one["riser_force_n"]) / 1e3, color="0.6", lw=3, label="one canopy")
    a.plot(
        three.t,
        np.asarray(three["riser_force_n"]) / 1e3,
        color="C0",
        lw=1,
        label="3 equal canopies, η = 1",
    )
    a.set(xlabel="t [s]", ylabel="riser force [kN]", title="9-DOF: cluster = single canopy")
    a.legend(fontsize=8)
    a = ax[0, 1]
    for k, m in enumerate(MODELS):
        o, t3 = cases["pairs"][m]
        d = np.abs(np.asarray(t3["alt_m"]) - np.asarray(o["alt_m"]))
        a.semilogy(o.t, np.maximum(d, 1e-16), color=f"C{k}", lw=0.8, label=m)
    a.set(
        xlabel="t [s]",
        ylabel="|Δ altitude| [m] (0 at 1e-16)",
        title="cluster − single canopy, each model",
    )
    a.legend(fontsize=8)
    d = cases["lag_cf"]
    a = ax[1, 0]
    a.plot(d["t"] - d["t_ls"], d["closed_form"], color="0.6", lw=3, label="closed form")
    a.plot(d["t"] - d["t_ls"], d["ratio"], color="C0", lw=1, label="canopy 1 / canopy 0 drag area")
    err = a.twinx()
    err.semilogy(
        d["t"] - d["t_ls"],
        np.maximum(np.abs(d["ratio"] - d["closed_form"]), 1e-18),
        color="C3",
        lw=0.6,
    )
    err.set_ylim(1e-18, 1e-10)
    err.set_ylabel("|difference| (0 at 1e-18)", color="C3")
    a.set(
        xlabel="t − line stretch [s]",
        ylabel="f_1 / f_0",
        title=f"a canopy lagging {LAG_S} s (reefed phase)",
    )
    a.legend(fontsize=8, loc="center right")
    a = ax[1, 1]
    tr = cases["skip"]
    st = tr.summary()["stages"][1]
    t = np.asarray(tr.t) - st["line_stretch_time_s"]
    cds = c.canopy_channels(tr, "drag_area_m2")
    w = (t > 0.05) & (t < c.REEF_TIME_S - 1e-6)
    a.plot(t[w], cds[1][w], color="C1", lw=1.2, label="canopy 1 (reef skipped)")
    a.plot(t[w], cds[0][w], color="C0", lw=1.2, label="canopy 0 (reefed to 0.25)")
    err = a.twinx()
    gap = np.abs(cds[0][w] / cds[1][w] - c.REEF_FRACTION)
    err.semilogy(t[w], np.maximum(gap, 1e-18), color="C3", lw=0.6)
    err.set_ylim(1e-18, 1e-10)
    err.set_ylabel("|ratio − 0.25| (0 at 1e-18)", color="C3")
    a.set(
        xlabel="t − line stretch [s]",
        ylabel="drag area CdS [m²]",
        title="canopy 1 skips its reef (until the disreef)",
    )
    a.legend(fontsize=8, loc="center right")
    for x in ax.ravel():
        x.grid(True, alpha=0.3)
    fig.suptitle("clusters: reduction to the single canopy and per-canopy closed forms")
    return ctx.save(fig, "cluster_validation.png")


def section_cluster(ctx: Context | None) -> tuple[str, dict[str, Any]]:
    cases = _cases()
    rows = []
    for m in MODELS:
        one, three = cases["pairs"][m]
        s1, s3 = one.summary(), three.summary()
        rows.append(
            [
                m,
                fnum(s1["impact_speed_mps"], ".10f"),
                fnum(s3["impact_speed_mps"], ".10f"),
                fnum(_max_rel(three["riser_force_n"], one["riser_force_n"]), ".1e"),
                fnum(_max_rel(three["alt_m"], one["alt_m"]), ".1e"),
            ]
        )
    d = cases["lag_cf"]
    lag_err = float(np.max(np.abs(d["ratio"] - d["closed_form"])))
    lines = [
        "## 9. Clusters",
        "",
        "A cluster flies as one composite canopy whose drag area is η Σ_k CT S0_k f_k(t) "
        '(docs/systems.md, "Clusters"; `tests/validation/cluster.py`, asserted by '
        "`tests/test_cluster.py`). **Reduction**: the default descent stage against three equal "
        "canopies of a third of its area and mass, D0/√3 and the fill constant ×√3 (the same "
        "fill time), η = 1: every model flies the same trajectory to rounding (required 1e-9 "
        "relative; the 3-DOF released at 1000 m so that its descent stage flies).",
        "",
        md_table(
            [
                "model",
                "impact speed, one canopy [m/s]",
                "three canopies [m/s]",
                "largest Δ riser force (rel.)",
                "largest Δ altitude (rel.)",
            ],
            rows,
        ),
        "",
        "**Efficiency**: η = 0.85 and 0.93 fly as the single canopy of η S0 (drag area equal to "
        "1e-9, the per-canopy drag areas summing to it to 1e-12). **Lagging canopy**: the "
        f"worked example's canopy 1 stretched {LAG_S} s late; in its reefed phase its drag "
        "area over a lead canopy's is the inflation shape at (t − t_ls − delay)/t_fill, "
        f"largest difference {lag_err:.1g} (required 1e-12). **Skipped reef**: the canopy whose "
        "reef fails and a reefed neighbour fill along the same shape, so their drag areas' "
        "ratio is the reefed fraction 0.25 exactly until the disreef (1e-12). A hypothesis "
        "test permutes three canopies of different diameters, masses and delays: the "
        "trajectory and each canopy's peak follow the permutation (1e-9). A study drawing "
        "`skip_reef` of one canopy with probability 0.5 sets its column "
        "`failure.skip_reef.descent.canopy1`, and every sample that drew it peaks 1.3 times "
        "above every one that did not. The energy audit stays quiet for lagging and skipping "
        "clusters in the 9- and 12-DOF.",
        "",
    ]
    if ctx is not None:
        lines += [f"![cluster validation]({cluster_figure(ctx, cases)})", ""]
    lines += [section_independent(ctx)[0]]
    return "\n".join(lines), cases

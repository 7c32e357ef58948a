"""Figures and numbers of docs/design-studies.md (optimisation and calibration).

Run: ``python scripts/design_studies_optimize_figures.py [--out docs/img] [--threads 2]``.
Prints the numbers the document quotes (as JSON lines) and writes:

- ``design_opt_1d.png``: impact speed over the descent canopy's drag scale, the 22 m/s limit,
  the nominal optimum and the robust (p99 over the default dispersion set) optimum;
- ``design_opt_2d.png``: the descent canopy's peak riser force over its drag scale and filling
  constant, the two constraint boundaries, the feasible region, the optimiser's path;
- ``design_fit_residuals.png``: ``FitResult.plot`` of the synthetic flight test;
- ``design_fit_params.png``: the fitted parameters' 95 % joint confidence ellipse, the truth
  and the start;
- ``design_fit_stage2.png``: the seed's question, stage-2 drag from a measured apex and range.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "tests") not in sys.path:
    sys.path.insert(0, str(ROOT / "tests"))

from design_examples import (  # noqa: E402
    DESCENT,
    FILL,
    LIFTING,
    OPTIMIZE_2D,
    TRUTH,
    synthetic_flight_test,
)

import chutesim  # noqa: E402
from chutesim.design._eval import INTEGRATOR_DEFAULTS, evaluate, parse_quantity  # noqa: E402
from chutesim.design.optimize import OptimizeResult  # noqa: E402
from chutesim.mc.dispersions import Dispersions  # noqa: E402


def say(name: str, **values: object) -> None:
    print(json.dumps({"figure": name, **values}, default=float))
    sys.stdout.flush()


def say_optimum(name: str, res: OptimizeResult, t0: float, **values: object) -> None:
    """Quotes an optimisation started at ``t0``: its optimum, ``values``, its number of flights,
    wall time and success."""
    say(
        name,
        x=res.x,
        **values,
        n=res.n_evaluations,
        wall=time.perf_counter() - t0,
        success=res.success,
    )


def outputs(sc: chutesim.Scenario, x: dict, names: list[str]) -> dict[str, float]:
    qs = [parse_quantity(n, "x", sc, False) for n in names]
    return evaluate(sc, x, qs, integrator=INTEGRATOR_DEFAULTS).values


def smallest_descent(
    sc: chutesim.Scenario,
    hi: float,
    speed: str,
    *,
    dispersions: Dispersions | None = None,
    n: int | None = None,
    seed: int = 0,
    threads: int | None = None,
    n_start: int | None = None,
) -> tuple[OptimizeResult, float]:
    """The smallest descent-canopy drag scale in [0.6, ``hi``] whose ``speed`` (an output or a
    statistic of one over the dispersion study of the keyword arguments, as
    ``chutesim.optimize`` takes them) stays at or below 22 m/s, and the
    ``time.perf_counter()`` it started at."""
    t0 = time.perf_counter()
    res = chutesim.optimize(
        sc,
        vary={DESCENT: (0.6, hi)},
        objective=("min", DESCENT),
        constraints=[(speed, "<=", 22.0)],
        dispersions=dispersions,
        n=n,
        seed=seed,
        threads=threads,
        n_start=n_start,
    )
    return res, t0


def mark_optimum(
    ax: Axes, res: OptimizeResult, value: float, what: str, marker: str, color: str, text_y: float
) -> None:
    """Marks ``res``'s drag scale at ``value`` and points to it on the 22 m/s line from a label
    ``what`` at height ``text_y``."""
    x = res.x[DESCENT]
    ax.plot(x, value, marker, color=color, ms=8)
    ax.annotate(
        f"{what} optimum ct_scale = {x:.4f}",
        (x, 22.0),
        (x + 0.05, text_y),
        arrowprops={"arrowstyle": "->"},
        fontsize=8,
    )


def fig_1d(out: Path, threads: int) -> None:
    sc = chutesim.Scenario.default()
    nominal, t0 = smallest_descent(sc, 1.4, "impact_speed_mps")
    say_optimum("1d_nominal", nominal, t0, speed=nominal.summary["impact_speed_mps"])
    robust, t0 = smallest_descent(
        sc,
        1.6,
        "p99:impact_speed_mps",
        dispersions=Dispersions.default(),
        n=400,
        seed=1,
        threads=threads,
        n_start=4,
    )
    say_optimum(
        "1d_robust",
        robust,
        t0,
        p99=robust.constraints[0]["value"],
        nominal_speed=robust.summary["impact_speed_mps"],
        failed_samples=robust.robust,
    )
    grid = np.linspace(0.6, 1.6, 41)
    v = [outputs(sc, {DESCENT: g}, ["impact_speed_mps"])["impact_speed_mps"] for g in grid]
    fig = Figure(figsize=(7.0, 4.0), constrained_layout=True)
    ax = fig.subplots()
    ax.plot(grid, v, color="C0", label="nominal impact speed")
    rx = [h["x"][DESCENT] for h in robust.history]
    rv = [h["values"]["p99:impact_speed_mps"] for h in robust.history]
    order = np.argsort(rx)
    ax.plot(
        np.asarray(rx)[order],
        np.asarray(rv)[order],
        ".-",
        color="C2",
        ms=4,
        lw=0.8,
        label="p99 over the default dispersion set (n = 400, seed 1): the optimiser's points",
    )
    ax.axhline(22.0, color="C3", ls="--", lw=1, label="requirement: 22 m/s")
    mark_optimum(ax, nominal, nominal.summary["impact_speed_mps"], "nominal", "o", "C0", 24.5)
    mark_optimum(ax, robust, robust.constraints[0]["value"], "robust", "s", "C2", 23.5)
    ax.set_xlabel("stages.descent.ct_scale (drag scale of the descent canopy)")
    ax.set_ylabel("impact speed [m/s]")
    ax.set_title("Smallest descent canopy landing at or below 22 m/s", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(out / "design_opt_1d.png", dpi=110)


def fig_2d(out: Path) -> None:
    sc = chutesim.Scenario.default()
    t0 = time.perf_counter()
    res = chutesim.optimize(sc, **OPTIMIZE_2D)
    say_optimum("2d", res, t0, force=res.objective["value"], constraints=res.constraints)
    cts = np.linspace(0.6, 1.4, 25)
    fcs = np.linspace(4.0, 16.0, 25)
    names = ["descent.peak_riser_force_n", "impact_speed_mps", "impact_downrange_m"]
    grid = {n: np.empty((fcs.size, cts.size)) for n in names}
    for i, fc in enumerate(fcs):
        for j, ct in enumerate(cts):
            v = outputs(sc, {DESCENT: ct, FILL: fc}, names)
            for n in names:
                grid[n][i, j] = v[n]
    feasible = (grid["impact_speed_mps"] <= 22.0) & (grid["impact_downrange_m"] <= 1040.0)
    k = np.argmin(np.where(feasible, grid[names[0]], np.inf))
    say("2d_grid_best", ct=cts[k % cts.size], fc=fcs[k // cts.size], force=grid[names[0]].flat[k])
    fig = Figure(figsize=(7.0, 5.0), constrained_layout=True)
    ax = fig.subplots()
    cs = ax.contourf(cts, fcs, grid[names[0]] / 1e3, levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="descent canopy peak riser force [kN]")
    for name, limit in (("impact_speed_mps", 22.0), ("impact_downrange_m", 1040.0)):
        ax.contourf(cts, fcs, grid[name], levels=[limit, np.inf], colors="white", alpha=0.4)
    c1 = ax.contour(cts, fcs, grid["impact_speed_mps"], levels=[22.0], colors="C3")
    c2 = ax.contour(cts, fcs, grid["impact_downrange_m"], levels=[1040.0], colors="C1")
    ax.clabel(c1, fmt={22.0: "impact 22 m/s"}, fontsize=8)
    ax.clabel(c2, fmt={1040.0: "downrange 1040 m"}, fontsize=8)
    colors = {"explore": "0.85", "cobyla": "C0", "slsqp": "C6", "feasible": "C2"}
    for stage, color in colors.items():
        pts = [(h["x"][DESCENT], h["x"][FILL]) for h in res.history if h["stage"] == stage]
        if pts:
            a = np.asarray(pts)
            ax.plot(a[:, 0], a[:, 1], "o", ms=4, color=color, mec="k", mew=0.3, label=stage)
    ax.plot(
        res.x[DESCENT], res.x[FILL], "*", ms=16, color="C3", mec="k", label="optimum", clip_on=False
    )
    ax.set_xlabel("stages.descent.ct_scale")
    ax.set_ylabel("stages.descent.inflation.fill_constant")
    ax.set_title(
        "Least descent opening load with impact ≤ 22 m/s and downrange ≤ 1040 m\n"
        "(shaded: infeasible)",
        fontsize=10,
    )
    ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    fig.savefig(out / "design_opt_2d.png", dpi=110)


def fig_fit(out: Path, tmp: Path) -> None:
    csv = synthetic_flight_test(tmp / "flight_test.csv")
    t0 = time.perf_counter()
    res = chutesim.fit(chutesim.Scenario.default(), csv, params=[DESCENT, LIFTING])
    say(
        "fit",
        params=res.params,
        corr=res.correlation[0, 1],
        rms=res.residual_rms,
        n=res.n_evaluations,
        wall=time.perf_counter() - t0,
    )
    res.plot(out / "design_fit_residuals.png")
    fig = Figure(figsize=(5.5, 4.5), constrained_layout=True)
    ax = fig.subplots()
    mean = np.array([res.params[DESCENT]["value"], res.params[LIFTING]["value"]])
    cov = res.covariance
    w, v = np.linalg.eigh(cov)
    k95 = np.sqrt(5.991)  # chi2(2) 95 %
    angle = np.degrees(np.arctan2(v[1, 1], v[0, 1]))
    ax.add_patch(
        Ellipse(
            mean,
            2 * k95 * np.sqrt(w[1]),
            2 * k95 * np.sqrt(w[0]),
            angle=angle,
            fc="C0",
            alpha=0.25,
            label="95 % joint confidence region",
        )
    )
    ax.plot(*mean, "o", color="C0", label="fit")
    truth = (TRUTH[DESCENT], TRUTH[LIFTING])
    ax.plot(*truth, "*", color="C3", ms=12, label=f"truth ({truth[0]:.2f}, {truth[1]:.2f})")
    ax.set_xlabel(DESCENT)
    ax.set_ylabel(LIFTING)
    ax.ticklabel_format(useOffset=False)
    pad = 4 * np.sqrt(np.diag(cov))
    ax.set_xlim(mean[0] - pad[0], mean[0] + pad[0])
    ax.set_ylim(mean[1] - pad[1], mean[1] + pad[1])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(
        f"Synthetic flight test: correlation {res.correlation[0, 1]:+.2f}\n"
        "(start: 1.0, 1.0, off this chart)",
        fontsize=10,
    )
    fig.savefig(out / "design_fit_params.png", dpi=110)


def fig_stage2(out: Path) -> None:
    """The seed's question on the notional case: a flight test lands short and peaks low of the
    prediction; how much stage-2 (descent canopy) drag explains the measured apex and range?"""
    sc = chutesim.Scenario.default()
    hidden = chutesim.simulate(sc.with_values({DESCENT: 1.25})).summary()
    rng = np.random.default_rng(7)
    measured = {
        "apex_alt_m": (hidden["apex_alt_m"] + rng.normal(0, 0.5), 0.5),
        "impact_downrange_m": (hidden["impact_downrange_m"] + rng.normal(0, 3.0), 3.0),
    }
    pred = chutesim.simulate(sc).summary()
    res = chutesim.fit(sc, measured, params=[DESCENT])
    apex_only = chutesim.fit(sc, {"apex_alt_m": measured["apex_alt_m"]}, params=[DESCENT])
    range_only = chutesim.fit(
        sc, {"impact_downrange_m": measured["impact_downrange_m"]}, params=[DESCENT]
    )
    say(
        "stage2",
        predicted={k: pred[k] for k in measured},
        measured=measured,
        both=res.params[DESCENT],
        apex_only=apex_only.params[DESCENT],
        range_only=range_only.params[DESCENT],
        chi2=2 * res.cost,
        n=res.n_evaluations + apex_only.n_evaluations + range_only.n_evaluations,
    )
    grid = np.linspace(0.8, 1.6, 33)
    vals = [outputs(sc, {DESCENT: g}, list(measured)) for g in grid]
    fig = Figure(figsize=(8.5, 3.6), constrained_layout=True)
    axes = fig.subplots(1, 2)
    for ax, name, label in zip(axes, measured, ("apex altitude [m]", "impact downrange [m]")):
        y = [v[name] for v in vals]
        m, s = measured[name]
        ax.plot(grid, y, color="C0", label="simulated")
        ax.axhspan(m - 2 * s, m + 2 * s, color="C3", alpha=0.2, label="measured ± 2σ")
        ax.axhline(m, color="C3", lw=1)
        p = res.params[DESCENT]
        ax.axvspan(*p["ci95"], color="C2", alpha=0.3, label="fitted stage-2 drag, 95 % CI")
        ax.axvline(1.0, color="0.4", ls=":", lw=1, label="nominal")
        ax.set_xlabel(DESCENT)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("How much stage-2 drag explains a measured apex and range?", fontsize=10)
    fig.savefig(out / "design_fit_stage2.png", dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", default=None)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        jobs = {
            "1d": lambda: fig_1d(args.out, args.threads),
            "2d": lambda: fig_2d(args.out),
            "fit": lambda: fig_fit(args.out, Path(tmp)),
            "stage2": lambda: fig_stage2(args.out),
        }
        for name, job in jobs.items():
            if args.only is None or name in args.only.split(","):
                job()


if __name__ == "__main__":
    main()

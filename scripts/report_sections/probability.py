"""Section 5 of the validation report: rare-event probabilities (``chutesim.probability``).
Subset simulation on limit states of known probability (``tests/validation/probability.py``,
which ``tests/test_probability_analytic.py`` asserts at d = 30) at d = 2, 10 and 30, and the
hard-landing flight case against its stored brute-force reference
(``tests/reference/probability_hard_landing.json``, ``scripts/probability_reference.py``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from validation import openturns_subset as ot_cases
from validation import probability as cases

import chutesim

from .markdown import Context, fnum, md_table

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "tests" / "data" / "probability_hard_landing.toml"
REFERENCE = ROOT / "tests" / "reference" / "probability_hard_landing.json"
DIMS = (2, 10, 30)


def _figure(ctx: Context, rows: list[cases.Coverage], ref: dict, ests: list) -> str:
    fig = Figure(figsize=(13, 4.4), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(1, 3)
    names = [c.name for c in cases.cases(2)]
    x = np.arange(len(names))
    for k, d in enumerate(DIMS):
        sel = [r for r in rows if r.case.d == d]
        ax1.bar(x + 0.27 * (k - 1), [r.hits / r.reps for r in sel], 0.27, label=f"d = {d}")
        ax2.bar(
            x + 0.27 * (k - 1),
            [r.cov_actual / r.cov_reported for r in sel],
            0.27,
            label=f"d = {d}",
        )
    ax1.axhline(0.9, color="r", lw=1, label="test: ≥ 90 % (d = 30)")
    ax1.axhline(0.954, color="k", lw=0.8, ls="--", label="normal 2σ: 95.4 %")
    ax1.set_ylim(0.5, 1.14)
    ax1.set_ylabel("share of 50 seeds within 2 cov of the truth")
    ax2.axhline(1.0, color="k", lw=0.8, ls="--")
    ax2.set_ylim(0.0, 2.1)
    ax2.set_ylabel("actual spread / mean reported cov (Au & Beck)")
    for ax in (ax1, ax2):
        ax.set_xticks(x, names, rotation=20, fontsize=8)
        ax.legend(fontsize=7, loc="upper center", ncols=3)
    ax1.set_title("subset simulation: coverage")
    ax2.set_title("its coefficient of variation")
    row = next(r for r in ref["thresholds"] if r["threshold_mps"] == 22.7)
    lo, hi = row["ci95"]
    ax3.axhspan(lo, hi, color="0.8", label=f"{ref['n']} Monte Carlo flights, 95 % (exact)")
    ax3.axhline(row["p"], color="k", lw=1)
    for i, r in enumerate(ests):
        ax3.errorbar(
            i + 1,
            r.p,
            yerr=[[r.p - r.ci95[0]], [r.ci95[1] - r.p]],
            fmt="o",
            color="C0",
            capsize=3,
            label="subset simulation, 95 % (lognormal)" if i == 0 else None,
        )
        ax3.annotate(f"{r.n_flights}", (i + 1, r.ci95[1]), ha="center", va="bottom", fontsize=7)
    ax3.set_xlabel("seed (number: flights)")
    ax3.set_ylabel("P[impact speed > 22.7 m/s]")
    ax3.set_title("flight case against brute force")
    ax3.legend(fontsize=7, loc="lower right")
    ax3.set_xlim(0.3, len(ests) + 0.7)
    return ctx.save(fig, "probability.png")


def section_probability(ctx: Context) -> str:
    rows = [cases.coverage(c) for d in DIMS for c in cases.cases(d)]
    ref = json.loads(REFERENCE.read_text())
    ests = [
        chutesim.probability(
            None,
            CASE,
            "impact_speed_mps>22.7",
            seed=seed,
            threads=2,
            target_cov=0.1,
            max_flights=10_000,
        )
        for seed in range(1, 6)
    ]
    img = _figure(ctx, rows, ref, ests)
    against_ot = _against_openturns()
    row = next(r for r in ref["thresholds"] if r["threshold_mps"] == 22.7)
    table = md_table(
        [
            "d",
            "limit state",
            "truth",
            "within 2 cov (of 50)",
            "mean / truth",
            "cov reported",
            "cov actual",
            "flights per run",
        ],
        [
            [
                r.case.d,
                r.case.name,
                fnum(r.case.truth, ".3e"),
                r.hits,
                fnum(r.mean_ratio, ".3f"),
                fnum(r.cov_reported, ".3f"),
                fnum(r.cov_actual, ".3f"),
                fnum(r.flights, ".0f"),
            ]
            for r in rows
        ],
    )
    flights = md_table(
        ["seed", "p", "95 % (lognormal)", "cov", "flights"],
        [
            [
                i + 1,
                fnum(r.p, ".4g"),
                f"[{r.ci95[0]:.3g}, {r.ci95[1]:.3g}]",
                fnum(r.cov, ".3f"),
                r.n_flights,
            ]
            for i, r in enumerate(ests)
        ],
    )
    lines = [
        "## 7. Rare-event probabilities (`chutesim.probability`)",
        "",
        "Subset simulation (Au & Beck 2001, p0 = 0.1, 1000 samples per level, modified "
        "Metropolis) is run through the same sampler code as flights "
        "(`chutesim.reliability.estimate`) on limit states of known probability in "
        "standard-normal space (`tests/validation/probability.py`): linear, "
        "g = β − aᵀu with |a| = 1 and P = Φ(−β), and the sphere g = c − |u|² with "
        "P = chi2.sf(c, d) (|u|² is chi-square with d degrees of freedom). Each row is 50 "
        "seeded runs (seeds 0–49, one run each): how many lie within two reported "
        "coefficients of variation of the truth (|p̂ − p| ≤ 2 cov p̂), the mean estimate over "
        "the truth, the mean reported coefficient of variation (Au & Beck's, with the chain "
        "correlation factor γ) and the actual one (the runs' spread over the truth). "
        "`tests/test_probability_analytic.py` asserts ≥ 45 of 50 at d = 30 for every row.",
        "",
        table,
        "",
        "The estimator is unbiased within its noise everywhere. Its reported coefficient of "
        "variation is right at d = 30 (within 10 %) and optimistic in few dimensions: at "
        "d = 10 the runs scatter up to 1.5 times more than reported, at d = 2 1.2–1.7 times, "
        "where only 70–90 % of them fall within two reported coefficients. Au & Beck's "
        "estimate neglects the correlation between the levels (each level's chains start from "
        "the previous level's samples), which grows as the chains mix more slowly. What "
        "counts is the number of inputs that matter, not of coordinates: the default set's "
        "hard landing (27 coordinates, two of them dominant; "
        "[design-studies.md](design-studies.md#rare-events-the-probability-of-a-hard-landing)) "
        "scatters 2.2 times more than reported. Read `cov` as a lower bound; with three or more "
        "runs the result also gives `cov_runs`, the coefficient of variation from the runs' own "
        "spread, and importance sampling is an independent check.",
        "",
        "**A flight against brute force.** The hard-landing case "
        "(`tests/data/probability_hard_landing.toml`: the descent canopy's CT scale, "
        "N(1, 0.05), and the structure mass, temperature and release Mach; 4 coordinates), "
        f"P[impact speed > 22.7 m/s]: {ref['n']} plain Monte Carlo flights of the study's own "
        f"sampling (`chutesim.mc.MonteCarlo`, seed {ref['seed']}; `{ref['command']}`, "
        f"{ref['wall_time_s']} s) give {row['k']} failures, p = {row['p']:.4g}, exact 95 % "
        f"[{row['ci95'][0]:.4g}, {row['ci95'][1]:.4g}]. Subset simulation, target cov 0.1 "
        "within 10⁴ flights (the budget stops it first), seeds 1–5:",
        "",
        flights,
        "",
        f"![subset simulation: coverage, coefficient of variation, flight case]({img})",
        "",
        "`tests/test_probability_flight.py` asserts seed 1 against the stored reference (within "
        "1.96 times their combined standard deviations), after checking that the reference's "
        "study hash (scenario, dispersions, seed, integrator, core version) is the test's "
        "study; and a rare landing, P[impact speed > 23.5 m/s] ≈ 1e-5 (no failure in the 10⁵ "
        "flights), at cov ≤ 0.3 within 3·10⁴ flights, in agreement with importance sampling "
        "around the design point.",
        "",
        against_ot,
        "",
    ]
    return "\n".join(lines)


def _against_openturns() -> str:
    rows = [ot_cases.compare(c) for c in ot_cases.CASES]

    def est(mean_se: tuple[float, float]) -> str:
        return f"{mean_se[0]:.4g} ± {mean_se[1]:.2g}"

    table = md_table(
        [
            "limit state",
            "d",
            "brute force (10⁷)",
            "chutesim: mean ± s.e.",
            "flights per run",
            "OpenTURNS: mean ± s.e.",
            "evaluations per run",
            "difference / combined s.e.",
        ],
        [
            [
                r.case.name,
                r.case.d,
                est((r.truth, r.truth_se)),
                est(r.ours_mean_se),
                fnum(r.ours_flights, ".0f"),
                est(r.theirs_mean_se),
                fnum(r.theirs_evals, ".0f"),
                fnum(r.z(r.ours_mean_se, r.theirs_mean_se), ".2f"),
            ]
            for r in rows
        ],
    )
    n = rows[0].ours.size
    return "\n".join(
        [
            "**Against OpenTURNS.** The same estimator against an implementation chutesim did "
            "not write, OpenTURNS 1.28's `SubsetSampling` (conditional probability 0.1, 1000 "
            "samples a level; `openturns` is in the `test` extra), on two limit states with no "
            "closed form whose truth is a seeded plain Monte Carlo of 10⁷ samples "
            "(`tests/validation/openturns_subset.py`): the four-branch series system with "
            "k = 7 (published P = 2.233e-3, Echard et al. 2011) and a saddle over ten inputs, "
            f"g = 3.6 − u₁ − u₂²/4 + u₃²/4 − 0.1 Σᵢ₌₄¹⁰ uᵢ. {n} seeded runs of each; the "
            "standard errors are the runs' spread over √n. "
            "`tests/test_probability_openturns.py` asserts that each mean is within three "
            "combined standard errors of the other and of the brute force, and that a 20 % "
            "bias would not be.",
            "",
            table,
        ]
    )

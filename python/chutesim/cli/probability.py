"""``chutesim probability``: the probability that a dispersed flight fails a requirement.

::

    chutesim probability [SCENARIO.toml] --dispersions FILE --fail "impact_speed_mps>30"
                         [--method subset|importance|mc] [--target-cov C] [--seed S]
                         [--threads T] [--max-flights N] [--status-ok] [--json] [--plots DIR]

Prints the estimate, its 95 % interval, its coefficient of variation and the flights flown
(with ``--json`` one JSON object: ``p``, ``ci95``, ``cov``, ``n_flights``, ``levels``...).
``--plots DIR`` writes ``probability.png`` (levels, samples, convergence). Exit status 2 with
one line for a user error.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from chutesim.cli import options
from chutesim.formatting import json_safe

__all__ = ["add_parser", "run"]

DESCRIPTION = """\
Estimate the probability that a flight of the scenario (default: the embedded notional
laydown), dispersed by the dispersion set (default: the default set), fails a
requirement, e.g. --fail "impact_speed_mps>30": subset simulation (default), importance
sampling around the design point, or plain Monte Carlo."""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Registers ``probability`` on an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        "probability",
        help="probability of a rare failure (subset simulation)",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    options.add_scenario_argument(p)
    p.add_argument("--dispersions", default=None, metavar="FILE", help="dispersion TOML file")
    p.add_argument(
        "--fail",
        default="impact_speed_mps>30",
        metavar="OUTPUT>VALUE",
        help='the failure: OUTPUT op VALUE, op one of > < >= <= (default "impact_speed_mps>30")',
    )
    p.add_argument(
        "--method", dest="estimator", choices=("subset", "importance", "mc"), default="subset"
    )
    p.add_argument("--target-cov", type=float, default=0.1, help="target coefficient of variation")
    p.add_argument("--seed", type=options.seed, default=0, help="random seed (default 0)")
    p.add_argument("--threads", type=options.positive_int, default=None, help="worker threads")
    p.add_argument(
        "--max-flights", type=options.positive_int, default=100_000, help="flight budget"
    )
    p.add_argument(
        "--status-ok",
        action="store_true",
        help="a flight that does not reach the ground does not fail the requirement",
    )
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--plots", default=None, metavar="DIR", help="write DIR/probability.png")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from chutesim.reliability import probability

    t0 = time.perf_counter()
    res = probability(
        args.scenario,
        args.dispersions,
        args.fail,
        method=args.estimator,
        target_cov=args.target_cov,
        seed=args.seed,
        threads=args.threads,
        max_flights=args.max_flights,
        status_fails=not args.status_ok,
    )
    wall = time.perf_counter() - t0
    if args.plots:
        out = Path(args.plots)
        out.mkdir(parents=True, exist_ok=True)
        res.plot(out / "probability.png")
    if args.json:
        doc = res.to_dict()
        doc["seed"] = args.seed
        doc["wall_time_s"] = round(wall, 3)
        print(json.dumps(json_safe(doc)))
        return 0
    lo, hi = res.ci95
    print(f"P[{res.failure}] = {res.p:.4g}  (95 % {res.ci_method}: [{lo:.4g}, {hi:.4g}])")
    print(f"coefficient of variation {res.cov:.3f}, {res.n_flights} flights, {wall:.1f} s")
    if res.doubtful_by_warning:
        codes = ", ".join(f"{k}: {v}" for k, v in res.doubtful_by_warning.items())
        print(f"warning: flights with a warning that puts their result in doubt ({codes})")
    if res.cov_runs is not None:
        n_runs = len(res.parts[0][2])
        print(f"  from the spread of its {n_runs} runs: {res.cov_runs:.3f}")
    for i, lv in enumerate(res.levels):
        print(
            f"  level {i}: threshold g <= {lv.threshold:.4g}, p = {lv.p_cond:.4g}, "
            f"cov {lv.cov:.3f}, gamma {lv.gamma:.2f}"
        )
    return 0

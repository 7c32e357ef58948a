"""The core's speed figures of docs/performance.md, for one or more source trees side by side
(not a test: figures are printed, never asserted).

Each tree is ``NAME=SRC:EXAMPLES[:LANES]``: ``SRC`` its source root (for its own data files),
``EXAMPLES`` the folder of its release examples (``cargo build --release --examples -p
chutesim-core`` with that tree's ``CARGO_TARGET_DIR``, then ``$CARGO_TARGET_DIR/release/examples``),
``LANES`` (a tree with the lane driver, 0.3.0's sixth round on) the samples a worker flies at
once in the Monte Carlo figures (``profile_batch``'s last argument; the single-trajectory
figures are the tree's either way).

Measured, per tree:
- instructions per default 9-DOF trajectory, with and without the energy audit: callgrind's
  count of ``profile_loop 20 scaled`` less that of ``profile_loop 1 scaled``, over 19 (the
  count repeats exactly from run to run, unlike wall times on a VM);
- instructions per dispersed sample of the default study: ``profile_batch ... 200 1`` less
  ``... 20 1``, over 180 (sampling, compiling and flying);
- wall time per default trajectory (``profile_loop 1000 scaled``): the best of ``--repeat``;
- Monte Carlo samples per second of the core's batch (``profile_batch ... 6000 {1,2}``): the
  median of ``--repeat`` rounds, the trees interleaved in each round so that a change in the
  machine's load falls on every tree alike.

Run: ``python benches/core_figures.py base=/work/base:/work/target-base/release/examples
main=.:target/release/examples [--repeat 5] [--no-callgrind] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

STUDY = (
    "rust/core/tests/data/mc_default_scenario.json",
    "rust/core/tests/data/mc_default_dispersions.json",
)


@dataclass(frozen=True)
class Tree:
    name: str
    src: Path
    examples: Path
    lanes: int | None = None

    def loop(self, *args: str) -> list[str]:
        return [str(self.examples / "profile_loop"), *args]

    def batch(self, n: int, threads: int) -> list[str]:
        files = [str(self.src / f) for f in STUDY]
        lanes = [] if self.lanes is None else [str(self.lanes)]
        return [str(self.examples / "profile_batch"), *files, str(n), str(threads), *lanes]


def parse_tree(spec: str) -> Tree:
    name, sep, rest = spec.partition("=")
    src, sep2, examples = rest.partition(":")
    examples, _, lanes = examples.partition(":")
    if not (sep and sep2 and name) or (lanes and not lanes.isdigit()):
        raise SystemExit(f"tree {spec!r}: expected NAME=SRC:EXAMPLES[:LANES]")
    lanes_n = int(lanes) if lanes else None
    tree = Tree(name, Path(src).resolve(), Path(examples).resolve(), lanes_n)
    for exe in ("profile_loop", "profile_batch"):
        if not (tree.examples / exe).is_file():
            raise SystemExit(f"tree {name}: no {tree.examples / exe} (build its examples first)")
    return tree


def instructions(cmd: list[str]) -> int:
    """callgrind's total instruction count of one run of ``cmd``."""
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/cg.out", *cmd],
            capture_output=True,
            text=True,
            check=True,
        )
    m = re.search(r"Collected\s*:\s*([\d,]+)", out.stderr)
    if m is None:
        raise RuntimeError(f"no instruction count from {cmd}: {out.stderr[-400:]}")
    return int(m.group(1).replace(",", ""))


def per_unit(short: list[str], long: list[str], units: int) -> float:
    return (instructions(long) - instructions(short)) / units


def first_number(cmd: list[str]) -> float:
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    m = re.search(r"([\d.]+)", out)
    if m is None:
        raise RuntimeError(f"no figure in the output of {cmd}: {out!r}")
    return float(m.group(1))


def measure(trees: list[Tree], repeat: int, callgrind: bool) -> dict[str, dict[str, float]]:
    figures: dict[str, dict[str, float]] = {t.name: {} for t in trees}
    if callgrind:
        for t in trees:
            f = figures[t.name]
            print(f"[{t.name}] callgrind ...", file=sys.stderr, flush=True)
            f["instr_per_trajectory"] = per_unit(t.loop("1", "scaled"), t.loop("20", "scaled"), 19)
            f["instr_per_trajectory_noaudit"] = per_unit(
                t.loop("1", "scaled", "noaudit"), t.loop("20", "scaled", "noaudit"), 19
            )
            f["instr_per_sample"] = per_unit(t.batch(20, 1), t.batch(200, 1), 180)
    wall: dict[str, list[float]] = {t.name: [] for t in trees}
    rate: dict[tuple[str, int], list[float]] = {(t.name, k): [] for t in trees for k in (1, 2)}
    for r in range(repeat):
        print(f"round {r + 1}/{repeat} ...", file=sys.stderr, flush=True)
        for t in trees:
            # "N us per trajectory, ..."
            wall[t.name].append(first_number(t.loop("1000", "scaled")) / 1e3)
            for k in (1, 2):
                rate[(t.name, k)].append(first_number(t.batch(6000, k)))
    for t in trees:
        f = figures[t.name]
        f["ms_per_trajectory_best"] = min(wall[t.name])
        for k in (1, 2):
            runs = rate[(t.name, k)]
            f[f"mc_{k}t_per_s_median"] = statistics.median(runs)
            f[f"mc_{k}t_per_s_min"] = min(runs)
            f[f"mc_{k}t_per_s_max"] = max(runs)
        f["mc_speedup_medians"] = f["mc_2t_per_s_median"] / f["mc_1t_per_s_median"]
    return figures


ROWS = (
    ("instructions per default 9-DOF trajectory", "instr_per_trajectory", "{:,.0f}"),
    ("the same, energy audit off", "instr_per_trajectory_noaudit", "{:,.0f}"),
    ("instructions per dispersed sample", "instr_per_sample", "{:,.0f}"),
    ("wall time per trajectory, best (ms)", "ms_per_trajectory_best", "{:.3f}"),
    ("Monte Carlo, 1 thread, median (/s)", "mc_1t_per_s_median", "{:,.0f}"),
    ("Monte Carlo, 2 threads, median (/s)", "mc_2t_per_s_median", "{:,.0f}"),
    ("speed-up, 2 threads over 1 (medians)", "mc_speedup_medians", "{:.2f}x"),
)


def table(figures: dict[str, dict[str, float]]) -> str:
    names = list(figures)
    lines = ["| figure | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
    for label, key, fmt in ROWS:
        if all(key in figures[n] for n in names):
            lines.append(
                f"| {label} | " + " | ".join(fmt.format(figures[n][key]) for n in names) + " |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("trees", nargs="+", help="NAME=SRC:EXAMPLES")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--no-callgrind", action="store_true")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    trees = [parse_tree(s) for s in args.trees]
    figures = measure(trees, args.repeat, not args.no_callgrind)
    print(json.dumps(figures, indent=1) if args.json else table(figures))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

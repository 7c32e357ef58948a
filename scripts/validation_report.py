#!/usr/bin/env python
"""Regenerates ``docs/validation.md`` and its figures under ``docs/img/validation/``.

Run from anywhere::

    python scripts/validation_report.py                  # writes docs/validation.md
    python scripts/validation_report.py --out DIR        # DIR/validation.md, DIR/img/validation/
    python scripts/validation_report.py --figures DIR    # keep the tests' figure files in DIR
    python scripts/validation_report.py --figures DIR --no-cargo   # render DIR as it is

The Rust tests record the figures they measure, each with the interval it must lie in, as JSON
files when ``CHUTESIM_FIGURES_DIR`` is set (``rust/core/tests/common/figures.rs``). This script
runs ``cargo test -p chutesim-core --tests`` with that variable pointed at a directory (a
temporary one unless ``--figures`` names one) and renders the files: nothing is parsed from the
test output. It runs ``tests/test_validation_cases.py`` and ``tests/test_three_dof.py`` the
same way (the cases flown through the Python API record ``py.*`` files). Marks are recomputed
from each value and its bounds (``scripts/report_sections/figures.py``). Sections 1, 3, 4, 5
and 6 (the 9-DOF vs 12-DOF comparison, Knacke, ``chutesim compare``, CPAS, the 3-DOF) plot
trajectories, so they fly them here through the helpers in ``tests/validation/``, which
``tests/test_validation_cases.py`` and ``tests/test_three_dof.py`` also assert; the reference
data is ``tests/reference/`` (its README names the sources).

Sections: 1. 9-DOF vs 12-DOF (``report_sections.nine_twelve``); 2. core validations
(``report_sections.core``); 3. opening loads against Knacke (``report_sections.knacke``);
4. comparison with measurements (``report_sections.measured``); 5. the CPAS inflation law
(``report_sections.cpas``); 6. the 3-DOF sizing mode (``report_sections.three_dof``);
7. rare-event probabilities (``report_sections.probability``); 8. the 12-DOF canopy as an
aerodynamic body (``report_sections.canopy_moment``); 9. clusters (``report_sections.cluster``);
10. deployment and snatch (``report_sections.snatch``).
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT / "tests", ROOT / "scripts"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

from report_sections.canopy_moment import section_canopy_moment  # noqa: E402
from report_sections.cluster import section_cluster  # noqa: E402
from report_sections.core import section_core  # noqa: E402
from report_sections.cpas import section_cpas  # noqa: E402
from report_sections.figures import FigureSet  # noqa: E402
from report_sections.jsbsim import section_jsbsim  # noqa: E402
from report_sections.knacke import section_knacke  # noqa: E402
from report_sections.markdown import Context  # noqa: E402
from report_sections.measured import section_measured  # noqa: E402
from report_sections.nine_twelve import section_nine_twelve  # noqa: E402
from report_sections.probability import section_probability  # noqa: E402
from report_sections.snatch import section_snatch  # noqa: E402
from report_sections.three_dof import section_three_dof  # noqa: E402
from validation.nine_twelve import fly_pair  # noqa: E402

import chutesim  # noqa: E402
from chutesim import Scenario  # noqa: E402

FIGURES_ENV = "CHUTESIM_FIGURES_DIR"
#: The test runs whose figures the report renders: the Rust core's tests, and the Python-side
#: validation cases (flown through the API).
TEST_COMMANDS = [
    ["cargo", "test", "-p", "chutesim-core", "--tests", "--no-fail-fast"],
    [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
    + ["tests/test_validation_cases.py", "tests/test_three_dof.py"],
]


@dataclass
class TestRun:
    """How one test run went (its output is not read, only its exit status)."""

    cmd: list[str]
    returncode: int | None
    elapsed_s: float
    error: str = ""

    def note(self) -> str:
        shown = ["python" if a == sys.executable else a for a in self.cmd]
        cmd = f"`{FIGURES_ENV}=DIR {' '.join(shown)}`"
        if self.error:
            return f"{cmd} could not be run: {self.error}"
        status = "passed" if self.returncode == 0 else f"**failed** (exit {self.returncode})"
        return f"{cmd}, run by this script in {self.elapsed_s:.0f} s: {status}."


def run_tests(cmd: list[str], figures: Path, timeout_s: float) -> TestRun:
    """Runs one test command with its figures going to ``figures``."""
    env = dict(os.environ, **{FIGURES_ENV: str(figures)})
    t0 = time.monotonic()
    try:
        proc = subprocess.run(
            cmd,
            cwd=ROOT,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            timeout=timeout_s,
            check=False,
        )
    except FileNotFoundError:
        return TestRun(cmd, None, 0.0, f"{cmd[0]} is not installed (not on PATH)")
    except subprocess.TimeoutExpired:
        return TestRun(cmd, None, timeout_s, f"did not finish within {timeout_s:g} s")
    return TestRun(cmd, proc.returncode, time.monotonic() - t0)


def git(*args: str) -> str:
    """The output of ``git ARGS`` in the repository, stripped (OSError if git cannot run)."""
    return subprocess.run(
        ["git", *args], cwd=ROOT, capture_output=True, text=True, check=False
    ).stdout.strip()


def git_commit() -> str:
    """The short HEAD commit, flagged if tracked files differ from it."""
    try:
        commit = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except OSError:
        return "?"
    return (commit or "?") + (" (with uncommitted changes)" if dirty else "")


def stamp(commit: str, elapsed_s: float) -> str:
    def version(mod: str) -> str:
        try:
            return str(__import__(mod).__version__)
        except Exception:  # noqa: BLE001
            return "?"

    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return (
        f"Generated {now} on `{platform.node()}` ({platform.platform()}, "
        f"{platform.machine()}), Python {platform.python_version()}, chutesim "
        f"{chutesim.__version__}, numpy {version('numpy')}, matplotlib "
        f"{version('matplotlib')}; git {commit}; script run time {elapsed_s:.0f} s."
    )


def build_report(
    out: Path,
    *,
    figures: Path | None = None,
    run_cargo: bool = True,
    cargo_timeout_s: float = 900.0,
) -> Path:
    """Regenerates OUT/validation.md and OUT/img/validation/*.png from the Rust tests' figures
    (run into ``figures``, or a temporary directory; read as they are if ``run_cargo`` is
    false) and the Python-side cases. Returns the Markdown path."""
    t0 = time.monotonic()
    commit = git_commit()  # before anything is written
    if not run_cargo and figures is None:
        raise ValueError("without the cargo run, name the figures directory")
    with tempfile.TemporaryDirectory(prefix="chutesim-figures-") as tmp:
        fig_dir = figures if figures is not None else Path(tmp)
        if run_cargo:
            if fig_dir.exists():
                for old in fig_dir.glob("*.json"):
                    old.unlink()
            fig_dir.mkdir(parents=True, exist_ok=True)
            runs = [run_tests(cmd, fig_dir, cargo_timeout_s) for cmd in TEST_COMMANDS]
            note = "\n".join(f"- {r.note()}" for r in runs)
        else:
            note = f"Rendered from the figure files in `{fig_dir}` (the tests were not run)."
        figs = FigureSet.load(fig_dir)
        text = render(out, figs, note)
    head = [
        "# chutesim validation",
        "",
        "> **Generated file — do not edit.** Written by `scripts/validation_report.py`; "
        "regenerate with `python scripts/validation_report.py`. Section 2's figures are the "
        "ones the tests record (`CHUTESIM_FIGURES_DIR`: the Rust core's tests and "
        "`tests/test_validation_cases.py`), each with the requirement its test asserts; "
        "sections 1, 3–10 and §2.7 fly the cases of `tests/validation/`.",
        ">",
        f"> {stamp(commit, time.monotonic() - t0)}",
        "",
        "Contents: [1. 9-DOF vs 12-DOF](#1-9-dof-vs-12-dof-on-the-notional-laydown-case) · "
        "[2. Core validations](#2-core-validations) · "
        "[3. Opening loads vs Knacke](#3-opening-loads-against-knackes-estimate) · "
        "[4. Comparison with measurements](#4-comparison-with-measurements-chutesim-compare) · "
        "[5. CPAS inflation](#5-the-cpas-inflation-law) · "
        "[6. The 3-DOF sizing mode](#6-the-3-dof-sizing-mode) · "
        "[7. Rare-event probabilities](#7-rare-event-probabilities-chutesimprobability) · "
        "[8. The 12-DOF canopy as an aerodynamic body]"
        "(#8-the-12-dof-canopy-as-an-aerodynamic-body) · "
        "[9. Clusters](#9-clusters) · "
        "[10. Deployment and snatch](#10-deployment-and-snatch)",
        "",
        "The model is described in [model.md](model.md).",
        "",
    ]
    text = "\n".join(head) + "\n" + text
    text = re.sub(r"\n{3,}", "\n\n", text)
    path = out / "validation.md"
    path.write_text(text, encoding="utf-8")
    return path


def render(out: Path, figs: FigureSet, cargo_note: str) -> str:
    """The report's sections (figures written under OUT/img/validation/)."""
    ctx = Context.at(out)
    for old in ctx.img.glob("*.png"):
        old.unlink()
    pair = fly_pair(Scenario.default())
    s1 = section_nine_twelve(ctx, pair)
    s2, _ = section_core(ctx, figs, cargo_note)
    s2 = s2.rstrip() + "\n\n" + section_jsbsim(ctx)
    trajs = [pair.t9, pair.t12]
    s3, _ = section_knacke(ctx, trajs)
    s4, _ = section_measured(ctx)
    s5, _ = section_cpas(ctx, Scenario.default())
    s6, _ = section_three_dof(ctx)
    s7 = section_probability(ctx)
    s8, _ = section_canopy_moment(ctx, figs, Scenario.default())
    s9, _ = section_cluster(ctx)
    s10, _ = section_snatch(ctx, Scenario.default())
    return "\n\n".join([s1, s2, s3, s4, s5, s6, s7, s8, s9, s10]).rstrip() + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument(
        "--out",
        type=Path,
        default=ROOT / "docs",
        help="directory for validation.md (figures go to OUT/img/validation/); default docs/",
    )
    ap.add_argument(
        "--figures",
        type=Path,
        default=None,
        help="directory of the tests' JSON figure files (default: a temporary directory)",
    )
    ap.add_argument(
        "--no-cargo",
        action="store_true",
        help="do not run the tests: render the figure files already in --figures",
    )
    ap.add_argument(
        "--cargo-timeout",
        type=float,
        default=900.0,
        help="seconds to wait for each test run (cargo's build included); default 900",
    )
    args = ap.parse_args(argv)
    if args.no_cargo and args.figures is None:
        ap.error("--no-cargo needs --figures DIR")
    if args.figures is not None and args.no_cargo and not args.figures.is_dir():
        ap.error(f"--figures {args.figures}: no such directory")
    path = build_report(
        args.out,
        figures=args.figures,
        run_cargo=not args.no_cargo,
        cargo_timeout_s=args.cargo_timeout,
    )
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

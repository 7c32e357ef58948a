"""``chutesim mc``: run a Monte Carlo dispersion study from the command line.

::

    chutesim mc [SCENARIO.toml] -n N --seed S --threads T --out FILE_OR_DIR
                [--dispersions FILE] [--chunk-size C] [--plots DIR] [--report FILE.html]
                [--tornado OUTPUT ...] [--require NAME<=VALUE ...] [--json]

Without a scenario the embedded notional laydown scenario is used, without ``--dispersions``
the default dispersion set. Each change the dispersion set's ``[setup]`` makes to the scenario
is printed first, one line ``chutesim mc: setup: PATH: SCENARIO_VALUE -> SETUP_VALUE`` each
(on stderr with ``--json``, whose object lists them as ``setup_changes``); a long one (a
replaced atmosphere profile) as a summary of at most 240 characters, arrays by length and
range, the manifest and ``--json`` holding it in full. A tqdm progress
bar (samples/s, ETA) goes to stderr when it is a terminal (not with ``--json``); then a
summary table, or with ``--json`` the statistics as one JSON object on stdout. Exit status 0
on success (failed samples are results, not errors), 2 with a one-line message for user
errors (bad path, bad distribution parameters, a resume with different inputs, an output
folder in use by another run, results that cannot be verified). A damaged chunk found when
resuming is named on stderr (``chutesim mc: warning: damaged Monte Carlo results file ...``),
deleted and run again before anything new runs.

``--require "impact_speed_mps<=25"`` (repeatable; ``<=``, ``>=``, ``<``, ``>``) prints the
probability that a sample meets every requirement and ended in status ``impact``, with its
Clopper–Pearson 95 % interval, overall and per failure mode
(:meth:`~chutesim.mc.result.MonteCarloResult.success_probability`); ``--json`` carries it as
``p_success``. P(margin of safety < 0) per stage with a rated strength is printed, and in
``--json`` is ``p_negative_margin``, whenever a stage has one.

The main CLI (``chutesim.cli.app``) registers this subcommand with :func:`add_parser` and calls
:func:`run`; :func:`main` runs it on its own.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from chutesim.cli import options
from chutesim.formatting import json_safe as _json_safe

__all__ = ["add_parser", "main", "run"]

PROG = "chutesim mc"


def configure(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Adds the ``mc`` arguments to a parser."""
    options.add_scenario_argument(p)
    p.add_argument(
        "-n",
        "--samples",
        dest="n",
        type=options.positive_int,
        default=1000,
        help="number of samples (default 1000)",
    )
    p.add_argument("--seed", type=options.seed, default=0, help="random seed (default 0)")
    p.add_argument(
        "--out",
        default=None,
        metavar="FILE_OR_DIR",
        help="stream results to a directory, or a .parquet/.npz file "
        "(resumes a stopped run with the same inputs)",
    )
    p.add_argument(
        "--dispersions",
        default=None,
        metavar="FILE",
        help="dispersion TOML file (default: the default set)",
    )
    p.add_argument(
        "--plots",
        default=None,
        metavar="DIR",
        help="write footprint.png, histograms.png and tornado.png into DIR",
    )
    p.add_argument(
        "--report",
        default=None,
        metavar="FILE.html",
        help="write a self-contained HTML report (statistics with confidence intervals, "
        "footprint, sensitivities, histograms, dispersions, inputs)",
    )
    p.add_argument(
        "--tornado",
        action="append",
        default=None,
        metavar="OUTPUT",
        help="the output whose sensitivities tornado.png and the report show, and that are "
        "printed (repeatable; default impact_downrange_m in the plots and report)",
    )
    p.add_argument(
        "--require",
        action="append",
        default=None,
        metavar="NAME<=VALUE",
        help="a requirement on an output (repeatable): print P(every requirement met and "
        "status impact) with its Clopper-Pearson 95%% interval, by failure mode",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print the statistics as one JSON object (no progress bar)",
    )
    p.add_argument(
        "--geojson",
        default=None,
        metavar="FILE",
        help="write the impacts, mean impact, 1/2/3-sigma ellipses, CEP50/90 circles and the "
        "nominal ground track as GeoJSON",
    )
    p.add_argument("--kml", default=None, metavar="FILE", help="write the same map as KML")
    options.add_batch_options(p, rows="samples")
    p.set_defaults(func=run)
    return p


#: ``chutesim mc --help``: plain text (the module docstring is reStructuredText).
DESCRIPTION = """\
Run a Monte Carlo dispersion study: fly N samples of the scenario (default: the
embedded notional laydown), each with its inputs drawn from the dispersion set
(default: the default set), and print the statistics."""
EPILOG = """\
The dispersion set's [setup] changes to the scenario are printed first, one line each.
A progress bar (samples/s, time left) goes to stderr when it is a terminal.

With --out the results are written chunk by chunk: a stopped run (Ctrl-C, a crash) keeps
the chunks it finished and says how many samples it kept. Run the same command again to
resume it; a larger -n extends the study with more samples (same seed: same samples);
--no-resume starts over.

Exit status: 0 on success (failed samples are results, not errors); 2 with one line for a
user error; 130 when interrupted."""


def _parser_kwargs() -> dict[str, Any]:
    return {
        "description": DESCRIPTION,
        "epilog": EPILOG,
        "formatter_class": argparse.RawDescriptionHelpFormatter,
    }


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Registers ``mc`` on an ``argparse`` subparsers object; returns its parser (whose
    ``func`` default is :func:`run`)."""
    p = subparsers.add_parser("mc", help="run a Monte Carlo dispersion study", **_parser_kwargs())
    return configure(p)


def _error(message: str) -> int:
    text = " ".join(str(message).split())
    print(f"{PROG}: error: {text}", file=sys.stderr)
    return 2


def _json_stats(result: Any) -> dict[str, Any]:
    from chutesim.formatting import json_safe

    s = result.statistics()
    keep = {
        "n": s["n"],
        "n_ok": s["n_ok"],
        "n_failed": s["n_failed"],
        "failed_by_status": s["failed_by_status"],
        "n_kept_out": s["n_kept_out"],
        "kept_out_by_warning": s["kept_out_by_warning"],
        "seed": s["seed"],
        "cep50_m": s["cep50_m"],
        "cep90_m": s["cep90_m"],
        "cep50_aim_m": s["cep50_aim_m"],
        "cep90_aim_m": s["cep90_aim_m"],
        "mean_miss_m": s["mean_miss_m"],
        "aim_m": s["aim_m"],
        "aim_basis": s["aim_basis"],
        "cep50_ci_m": s.get("cep50_ci_m"),
        "wall_time_s": s["wall_time_s"],
        "samples_per_s": s["samples_per_s"],
        "out": str(result.path) if result.path is not None else None,
        "setup_changes": [c.to_dict() for c in result.setup_changes],
    }
    for name in result.output_names:
        keep[name] = s[name]
    if "footprint" in s:
        keep["footprint"] = s["footprint"]
    return json_safe(keep)  # type: ignore[no-any-return]


#: A setup change longer than this is printed as a summary (a replaced atmosphere profile
#: is tens of thousands of characters); the manifest and --json keep it in full.
SETUP_LINE_CHARS = 240


def _brief(value: Any, depth: int = 0) -> str:
    """A compact text of a JSON value: arrays longer than 4 as their length and range."""
    if value is None:
        return "(unset)"
    if isinstance(value, list):
        nums = [v for v in value if isinstance(v, (int, float)) and not isinstance(v, bool)]
        if len(value) > 4 and len(nums) == len(value):
            return f"[{len(value)} values, {min(nums):.6g} .. {max(nums):.6g}]"
        if len(value) > 4 or depth > 1:
            return f"[{len(value)} items]"
        return "[" + ", ".join(_brief(v, depth + 1) for v in value) + "]"
    if isinstance(value, dict):
        if depth > 1:
            return f"{{{len(value)} keys}}"
        return "{" + ", ".join(f"{k}: {_brief(v, depth + 1)}" for k, v in value.items()) + "}"
    return json.dumps(value, allow_nan=True)


def setup_line(change: Any, limit: int = SETUP_LINE_CHARS) -> str:
    """What ``chutesim mc`` prints of a setup change: ``str(change)`` when at most ``limit``
    characters, else a one-line summary (arrays by length and range, cut at ``limit``)."""
    full = str(change)
    if len(full) <= limit:
        return full
    note = " (in full: setup_changes in the manifest and --json)"
    text = f"{change.path}: {_brief(change.scenario)} -> {_brief(change.setup)}"
    room = limit - len(note)
    if len(text) > room:
        text = text[: room - 3] + "..."
    return text + note


def run(args: argparse.Namespace) -> int:
    """Runs the study described by parsed arguments; returns the exit status."""
    # Damaged chunks found on resume are named, one line each, as they are repaired.
    with options.one_line_warnings(PROG):
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from chutesim.errors import ChutesimError

    try:
        from chutesim.mc.study import MonteCarlo

        mc = MonteCarlo(
            args.scenario,
            args.dispersions,
            args.seed,
            method=args.method,
            rtol=args.rtol,
        )
        for path in (args.geojson, args.kml):
            if path is not None and not Path(path).parent.is_dir():
                return _error(f"cannot write {path}: directory {Path(path).parent} does not exist")
        # A dispersion set's setup changes the scenario before dispersing it: say so, one
        # line per change, before anything runs (stderr with --json: stdout is the JSON).
        tornado = list(args.tornado or [])
        unknown = [o for o in tornado if o not in mc.output_names]
        if unknown:  # before anything runs
            return _error(
                f"--tornado {unknown[0]}: not an output of this study; outputs are: "
                f"{', '.join(mc.output_names)}"
            )
        from chutesim.mc.success import parse_requirement

        require = [parse_requirement(r) for r in args.require or []]
        missing = [r[0] for r in require if r[0] not in mc.output_names]
        if missing:  # before anything runs
            return _error(
                f"--require {missing[0]}: not an output of this study; outputs are: "
                f"{', '.join(mc.output_names)}"
            )
        if args.report is not None and not Path(args.report).parent.is_dir():
            return _error(
                f"cannot write {args.report}: directory {Path(args.report).parent} does not exist"
            )
        info = sys.stderr if args.json else sys.stdout
        for change in mc.setup_changes:
            print(f"{PROG}: setup: {setup_line(change)}", file=info, flush=True)
        progress = options.show_progress(args)
        track = _Tracker(args, info)
        try:
            result = mc.run(
                args.n,
                threads=args.threads,
                chunk_size=args.chunk_size,
                out=args.out,
                progress=progress,
                resume=not args.no_resume,
                fmt=args.fmt,
                on_start=track.start,
                on_chunk=track.chunk,
            )
        except KeyboardInterrupt:
            print(f"{PROG}: {track.interrupted()}", file=sys.stderr, flush=True)
            return 130
        shown = tornado or ["impact_downrange_m"]
        plots = result.save_plots(args.plots, tornado_output=shown) if args.plots else {}
        report = result.write_report(args.report, tornado=shown) if args.report else None
        sens = result.sensitivity(outputs=tornado) if tornado else None
        dirs = result.directions if tornado else []
        maps = _write_maps(mc, result, args)
        success = result.success_probability(require) if require else None
        margins = result.margin_probability()
    except BrokenPipeError:
        raise  # the caller stops quietly (chutesim.cli.app)
    except (ChutesimError, OSError, ValueError, ImportError) as exc:
        return _error(str(exc))
    if args.json:
        stats = _json_stats(result)
        if plots:
            stats["plots"] = {k: str(v) for k, v in plots.items()}
        if report is not None:
            stats["report"] = str(report)
        if sens is not None:
            stats["sensitivity"] = {o: {i: row[o] for i, row in sens.items()} for o in tornado}
            stats["sensitivity_directions"] = [d.describe() for d in dirs]
        if success is not None:
            stats["p_success"] = success
        if margins:
            stats["p_negative_margin"] = margins
        print(json.dumps(_json_safe(stats), allow_nan=False))
    else:
        print(result.summary_table())
        if sens is not None:
            print("\n" + _sensitivity_text(sens, tornado, [d.describe() for d in dirs]))
        if success is not None or margins:
            print("\n" + probability_text(success, margins))
        if result.path is not None:
            print(f"\nresults: {result.path}")
        for name, path in plots.items():
            print(f"plot {name}: {path}")
        if report is not None:
            print(f"report: {report}")
        for path in maps:
            print(f"map: {path}")
    return 0


class _Tracker:
    """Follows a run's progress for the resume and interrupt messages."""

    def __init__(self, args: argparse.Namespace, info: Any) -> None:
        self.args = args
        self.info = info
        self.kept = 0
        self.started = False

    def start(self, done: int, n: int) -> None:
        self.kept = done
        if self.started:  # a damaged chunk run again before the merge: said already
            return
        self.started = True
        if done and self.args.out is not None:
            what = (
                f"all {n} samples are there already: nothing to run"
                if done >= n
                else f"{done} of {n} samples are there already; running the other {n - done}"
            )
            print(f"{PROG}: resuming {self.args.out}: {what}", file=self.info, flush=True)

    def chunk(self, done: int, n: int) -> None:
        self.kept = done

    def interrupted(self) -> str:
        n = self.args.n
        if not self.started:
            again = "; run the same command again to start it" if self.args.out else ""
            return f"interrupted before any sample ran{again}"
        if self.args.out is None:
            return (
                "interrupted: no samples kept (results were in memory; with --out DIR the "
                "finished chunks are kept and the run can be resumed)"
            )
        return (
            f"interrupted: {self.kept} of {n} samples kept in {self.args.out}; run the same "
            f"command again to resume (a larger -n extends the study, --no-resume starts over)"
        )


def _p_line(label: str, e: dict[str, Any], width: int) -> str:
    lo, hi = e["ci95"]
    return f"  {label:<{width}}  {e['p']:.4f}  [{lo:.4f}, {hi:.4f}]  ({e['k']} of {e['n']})"


def probability_text(success: dict[str, Any] | None, margins: dict[str, Any]) -> str:
    """The probabilities ``chutesim mc`` prints: P(success) overall and by failure mode,
    P(margin of safety < 0) per stage; each with its Clopper-Pearson 95 % interval."""
    rows: list[tuple[str, dict[str, Any]] | str] = []
    if success is not None:
        req = " and ".join(f"{n} {op} {v:g}" for n, op, v in success["requirements"])
        rows.append(f"P(success: {req}, status impact)  p  [95% Clopper-Pearson]")
        rows.append(("all samples", success))
        rows += [(f"failure mode {m}", e) for m, e in success["by_failure_mode"].items()]
    if margins:
        rows.append("P(margin of safety < 0)  p  [95% Clopper-Pearson]")
        for stage, e in margins.items():
            rows.append((f"stage {stage}", e))
            if "snatch" in e:
                rows.append((f"stage {stage} snatch load", e["snatch"]))
    width = max((len(r[0]) for r in rows if isinstance(r, tuple)), default=10)
    return "\n".join(r if isinstance(r, str) else _p_line(r[0], r[1], width) for r in rows)


def _sensitivity_text(
    sens: dict[str, dict[str, float]], outputs: Sequence[str], directions: Sequence[str] = ()
) -> str:
    """The ten strongest rank correlations with each output, as text; ``directions``: how the
    study's directions are ranked (their components, :mod:`chutesim.mc.circular`)."""
    lines = [f"direction ranked by its components: {d}" for d in directions]
    for out in outputs:
        ranked = sorted(sens, key=lambda k: abs(sens[k][out]), reverse=True)[:10]
        width = max(len(k) for k in ranked)
        lines.append(f"sensitivity of {out} (Spearman rank correlation, strongest 10):")
        lines += [f"  {k:<{width}}  {sens[k][out]:+.3f}" for k in ranked]
    return "\n".join(lines)


def _write_maps(mc: Any, result: Any, args: argparse.Namespace) -> list[Any]:
    """The --geojson / --kml files: the footprint and the nominal's ground track."""
    if args.geojson is None and args.kml is None:
        return []
    from chutesim.flight.simulate import simulate
    from chutesim.geo.export import export_footprint

    # The aim's flight: with turbulence, the calm nominal (chutesim.mc.aim).
    nominal = simulate(mc.aim_scenario, method=args.method, rtol=args.rtol)
    return export_footprint(result, mc.scenario, nominal, geojson=args.geojson, kml=args.kml)


def main(argv: Sequence[str] | None = None) -> int:
    """Runs ``chutesim mc`` on its own: ``main(["-n", "100", "--json"])``."""
    parser = configure(argparse.ArgumentParser(prog=PROG, **_parser_kwargs()))
    args = parser.parse_args(argv)
    return run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

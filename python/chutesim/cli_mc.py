"""``chutesim mc``: run a Monte Carlo dispersion study from the command line.

::

    chutesim mc [SCENARIO.toml] -n N --seed S --threads T --out FILE_OR_DIR
                [--dispersions FILE] [--chunk-size C] [--plots DIR] [--json]

Without a scenario the embedded notional laydown scenario is used, without ``--dispersions``
the default dispersion set. Each change the dispersion set's ``[setup]`` makes to the scenario
is printed first, one line ``chutesim mc: setup: PATH: SCENARIO_VALUE -> SETUP_VALUE`` each
(on stderr with ``--json``, whose object lists them as ``setup_changes``). A tqdm progress
bar (samples/s, ETA) goes to stderr when it is a terminal (not with ``--json``); then a
summary table, or with ``--json`` the statistics as one JSON object on stdout. Exit status 0
on success (failed samples are results, not errors), 2 with a one-line message for user
errors (bad path, bad distribution parameters, a resume with different inputs, an output
folder in use by another run, results that cannot be verified). A damaged chunk found when
resuming is named on stderr (``chutesim mc: warning: damaged Monte Carlo results file ...``),
deleted and run again before anything new runs.

The main CLI (``chutesim.cli``) registers this subcommand with :func:`add_parser` and calls
:func:`run`; :func:`main` runs it on its own.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .errors import DamagedResultsWarning

__all__ = ["add_parser", "main", "run"]

PROG = "chutesim mc"


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= v < 2**64:
        raise argparse.ArgumentTypeError(f"must be in [0, 2**64), got {v}")
    return v


def configure(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Adds the ``mc`` arguments to a parser."""
    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO.toml",
        help="scenario file (default: the embedded notional laydown scenario)",
    )
    p.add_argument(
        "-n",
        "--samples",
        dest="n",
        type=_positive_int,
        default=1000,
        help="number of samples (default 1000)",
    )
    p.add_argument("--seed", type=_seed, default=0, help="random seed (default 0)")
    p.add_argument(
        "--threads", type=_positive_int, default=None, help="worker threads (default: one per core)"
    )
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
        "--chunk-size", type=_positive_int, default=1000, help="samples per chunk (default 1000)"
    )
    p.add_argument(
        "--plots",
        default=None,
        metavar="DIR",
        help="write footprint.png, histograms.png and tornado.png into DIR",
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
    p.add_argument(
        "--format",
        dest="fmt",
        choices=("parquet", "npz"),
        default=None,
        help="result file format (default: parquet if pyarrow is installed)",
    )
    p.add_argument(
        "--no-resume", action="store_true", help="overwrite results in --out instead of resuming"
    )
    p.add_argument(
        "--method", choices=("dopri5", "rk4"), default="dopri5", help="integrator (default dopri5)"
    )
    p.add_argument("--rtol", type=float, default=1e-6, help="dopri5 tolerance (default 1e-6)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Registers ``mc`` on an ``argparse`` subparsers object; returns its parser (whose
    ``func`` default is :func:`run`)."""
    p = subparsers.add_parser(
        "mc",
        help="run a Monte Carlo dispersion study",
        description=(__doc__ or "").split("\n\n")[0],
    )
    return configure(p)


def _error(message: str) -> int:
    text = " ".join(str(message).split())
    print(f"{PROG}: error: {text}", file=sys.stderr)
    return 2


def _json_stats(result: Any) -> dict[str, Any]:
    from .formatting import json_safe

    s = result.statistics()
    keep = {
        "n": s["n"],
        "n_ok": s["n_ok"],
        "n_failed": s["n_failed"],
        "failed_by_status": s["failed_by_status"],
        "seed": s["seed"],
        "cep50_m": s["cep50_m"],
        "cep90_m": s["cep90_m"],
        "cep50_aim_m": s["cep50_aim_m"],
        "cep90_aim_m": s["cep90_aim_m"],
        "mean_miss_m": s["mean_miss_m"],
        "aim_m": s["aim_m"],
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


def _warning_line(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """Shows a warning as one ``chutesim mc: warning: ...`` line on stderr."""
    text = " ".join(str(message).split())
    print(f"{PROG}: warning: {text}", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Runs the study described by parsed arguments; returns the exit status."""
    with warnings.catch_warnings():
        # Damaged chunks found on resume are named, one line each, as they are repaired.
        warnings.simplefilter("always", DamagedResultsWarning)
        warnings.showwarning = _warning_line
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from .errors import ChutesimError

    try:
        from .monte_carlo import MonteCarlo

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
        info = sys.stderr if args.json else sys.stdout
        for change in mc.setup_changes:
            print(f"{PROG}: setup: {change}", file=info, flush=True)
        progress = not args.json and not args.no_progress and sys.stderr.isatty()
        result = mc.run(
            args.n,
            threads=args.threads,
            chunk_size=args.chunk_size,
            out=args.out,
            progress=progress,
            resume=not args.no_resume,
            fmt=args.fmt,
        )
        plots = result.save_plots(args.plots) if args.plots else {}
        maps = _write_maps(mc, result, args)
    except (ChutesimError, OSError, ValueError, ImportError) as exc:
        return _error(str(exc))
    if args.json:
        stats = _json_stats(result)
        if plots:
            stats["plots"] = {k: str(v) for k, v in plots.items()}
        print(json.dumps(stats, allow_nan=False))
    else:
        print(result.summary_table())
        if result.path is not None:
            print(f"\nresults: {result.path}")
        for name, path in plots.items():
            print(f"plot {name}: {path}")
        for path in maps:
            print(f"map: {path}")
    return 0


def _write_maps(mc: Any, result: Any, args: argparse.Namespace) -> list[Any]:
    """The --geojson / --kml files: the footprint and the nominal's ground track."""
    if args.geojson is None and args.kml is None:
        return []
    from .geo_export import export_footprint
    from .simulate import simulate

    nominal = simulate(mc.scenario, method=args.method, rtol=args.rtol)
    return export_footprint(result, mc.scenario, nominal, geojson=args.geojson, kml=args.kml)


def main(argv: Sequence[str] | None = None) -> int:
    """Runs ``chutesim mc`` on its own: ``main(["-n", "100", "--json"])``."""
    parser = configure(
        argparse.ArgumentParser(prog=PROG, description=(__doc__ or "").split("\n\n")[0])
    )
    args = parser.parse_args(argv)
    return run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""``chutesim sweep``: a parameter sweep from the command line.

::

    chutesim sweep [SCENARIO.toml] --param PATH=LO:HI:N ... [--lhs N | --sobol N | --oat]
                   --out DIR [--json] [--plots DIR] [--require OUTPUT<=VALUE ...]
                   [--threads T] [--seed S] [--chunk-size C] [--format parquet|npz]
                   [--no-resume] [--method dopri5|rk4] [--rtol X]

``--param PATH=LO:HI:N`` sweeps PATH over N evenly spaced values from LO to HI (``PATH=V1,V2,...``
lists them); several ``--param`` make a full-factorial grid, or with ``--oat`` one line per
parameter about the nominal. With ``--lhs N`` or ``--sobol N`` the parameters are ranges
``PATH=LO:HI`` filled by N space-filling points (a Latin hypercube, a scrambled Sobol'
sequence; ``--seed``). Without a scenario the embedded notional laydown is swept. Results stream
to ``--out`` (Parquet chunks with checksums, merged into ``results.parquet``; a stopped sweep
resumes when run again). ``--plots DIR`` writes line plots and, for two or more parameters,
contour maps of the key outputs; ``--require impact_speed_mps<=22`` draws that requirement's
boundary (and counts the points that violate it). With ``--json`` the last line is one JSON
object with at least ``n``, ``n_failed`` and ``out``. Exit status 0 on success (points that
fail to reach the ground are results, not errors), 2 with one ``chutesim sweep: error: ...``
line for bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Sequence
from typing import Any

from chutesim.cli import options

__all__ = ["add_parser", "configure", "main", "parse_param", "parse_requirement", "run"]

PROG = "chutesim sweep"


class _Usage(Exception):
    """A command-line input problem (exit status 2)."""


def _number(text: str, what: str) -> float:
    v, problem = _number_or_problem(text)
    if problem:
        raise _Usage(f"{what}: {problem}")
    return v


def _number_or_problem(text: str, name: str = "") -> tuple[float, str]:
    """(value, "") or (nan, what is wrong with ``text``), ``name`` naming the part."""
    label = f"{name} " if name else ""
    try:
        v = float(text)
    except ValueError:
        return math.nan, f"{label}{text.strip()!r} is not a number"
    if not math.isfinite(v):
        return math.nan, f"{label}{text.strip()!r} is not finite"
    return v, ""


def _range_problems(spec: str) -> tuple[dict[str, Any], list[str]]:
    """The range ``LO:HI[:N]`` and every problem of it (all of them, not the first only)."""
    parts = spec.split(":")
    if len(parts) not in (2, 3):
        return {}, [f"expected LO:HI:N or LO:HI, got {spec!r}"]
    lo, p_lo = _number_or_problem(parts[0], "LO")
    hi, p_hi = _number_or_problem(parts[1], "HI")
    problems = [p for p in (p_lo, p_hi) if p]
    if not problems and not lo < hi:
        problems.append(f"LO must be below HI, got LO {lo:g} and HI {hi:g}")
    out: dict[str, Any] = {"range": (lo, hi)}
    if len(parts) == 3:
        try:
            n = int(parts[2])
        except ValueError:
            problems.append(f"N must be an integer >= 1, got {parts[2].strip()!r}")
        else:
            if n < 1:
                problems.append(f"N must be >= 1, got {n}")
            out["n"] = n
    return out, problems


def parse_param(text: str) -> tuple[str, dict[str, Any]]:
    """``PATH=LO:HI:N`` -> (path, {"range": (lo, hi), "n": N}); ``PATH=LO:HI`` -> no ``n``;
    ``PATH=V1,V2,...`` (or one value) -> {"values": [...]}. A bad spec is one error naming
    every problem it has."""
    path, sep, spec = text.partition("=")
    path, spec = path.strip(), spec.strip()
    if not sep or not path or not spec:
        raise _Usage(f"--param {text!r}: expected PATH=LO:HI:N, PATH=LO:HI or PATH=V1,V2,...")
    what = f"--param {path}"
    if ":" in spec:
        out, problems = _range_problems(spec)
        if problems:
            raise _Usage(f"{what}={spec}: " + "; ".join(problems))
        return path, out
    cells = [v for v in spec.split(",") if v.strip()]
    checked = [_number_or_problem(v) for v in cells]
    problems = [p for _, p in checked if p]
    if problems:
        raise _Usage(f"{what}={spec}: " + "; ".join(problems))
    if not checked:
        raise _Usage(f"{what}: no values")
    return path, {"values": [v for v, _ in checked]}


def parse_requirement(text: str) -> tuple[str, tuple[str, float]]:
    """``OUTPUT<=VALUE`` or ``OUTPUT>=VALUE`` -> (output, (op, value))."""
    m = re.fullmatch(r"\s*([^<>=\s]+)\s*(<=|>=)\s*(\S+)\s*", text)
    if not m:
        raise _Usage(f"--require {text!r}: expected OUTPUT<=VALUE or OUTPUT>=VALUE")
    return m.group(1), (m.group(2), _number(m.group(3), f"--require {m.group(1)}"))


def configure(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Adds the ``sweep`` arguments to a parser."""
    options.add_scenario_argument(p)
    p.add_argument(
        "--param",
        action="append",
        default=[],
        required=True,
        metavar="PATH=LO:HI:N",
        help="a swept parameter (repeatable): N values from LO to HI, PATH=V1,V2,... "
        "for a list, PATH=LO:HI for a range of --lhs / --sobol",
    )
    design = p.add_mutually_exclusive_group()
    design.add_argument(
        "--lhs",
        type=options.positive_int,
        metavar="N",
        help="N Latin-hypercube points in the ranges",
    )
    design.add_argument(
        "--sobol",
        type=options.positive_int,
        metavar="N",
        help="N scrambled Sobol' points in the ranges",
    )
    design.add_argument(
        "--oat", action="store_true", help="one parameter at a time about the nominal"
    )
    p.add_argument("--out", required=True, metavar="DIR", help="results directory (or .parquet)")
    p.add_argument("--json", action="store_true", help="end with one JSON line (no progress bar)")
    p.add_argument("--plots", default=None, metavar="DIR", help="write line/contour plots here")
    p.add_argument(
        "--require",
        action="append",
        default=[],
        metavar="OUTPUT<=VALUE",
        help="a requirement drawn on the plots and counted (repeatable; <= or >=)",
    )
    p.add_argument(
        "--plot-output",
        action="append",
        default=[],
        metavar="OUTPUT",
        help="outputs to plot (repeatable; default: the key outputs)",
    )
    p.add_argument(
        "--seed", type=options.seed, default=0, help="seed of --lhs / --sobol (default 0)"
    )
    options.add_batch_options(p, rows="points")
    p.set_defaults(func=run)
    return p


#: ``chutesim sweep --help``: plain text (the module docstring is reStructuredText).
DESCRIPTION = """\
Fly a parameter sweep of the scenario (default: the embedded notional laydown).

--param PATH=LO:HI:N sweeps PATH over N evenly spaced values from LO to HI
(PATH=V1,V2,... lists them); several --param make a full-factorial grid, or with
--oat one line per parameter about the nominal. With --lhs N or --sobol N the
parameters are ranges PATH=LO:HI filled by N space-filling points (a Latin
hypercube, a scrambled Sobol' sequence; --seed)."""
EPILOG = """\
Results stream to --out (Parquet chunks with checksums, merged into results.parquet);
a stopped sweep resumes when run again. --plots DIR writes line plots and, for two or
more parameters, contour maps of the key outputs; --require impact_speed_mps<=22 draws
that requirement's boundary and counts the points that violate it. With --json the
last line is one JSON object.

Exit status: 0 on success (points that fail to reach the ground are results, not
errors); 2 with one line for bad input."""


def _parser_kwargs() -> dict[str, Any]:
    return {
        "description": DESCRIPTION,
        "epilog": EPILOG,
        "formatter_class": argparse.RawDescriptionHelpFormatter,
    }


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Registers ``sweep`` on an ``argparse`` subparsers object; returns its parser."""
    p = subparsers.add_parser(
        "sweep",
        help="fly a parameter sweep (grid, one at a time, Latin hypercube, Sobol')",
        **_parser_kwargs(),
    )
    return configure(p)


def _design(args: argparse.Namespace) -> tuple[str, dict[str, Any], int | None]:
    """(mode, params, n) of the parsed ``--param`` / ``--lhs`` / ``--sobol`` / ``--oat``."""
    import numpy as np

    specs: dict[str, dict[str, Any]] = {}
    for text in args.param:
        path, spec = parse_param(text)
        if path in specs:
            raise _Usage(f"--param {path} given twice")
        specs[path] = spec
    if args.lhs or args.sobol:
        mode = "lhs" if args.lhs else "sobol"
        bounds = {}
        for path, spec in specs.items():
            if "range" not in spec or "n" in spec:
                raise _Usage(
                    f"--param {path}: --{mode} fills ranges: write {path}=LO:HI (the number "
                    f"of points is --{mode} N)"
                )
            bounds[path] = spec["range"]
        return mode, bounds, args.lhs or args.sobol
    params = {}
    for path, spec in specs.items():
        if "values" in spec:
            params[path] = spec["values"]
        elif "n" in spec:
            params[path] = np.linspace(spec["range"][0], spec["range"][1], spec["n"]).tolist()
        else:
            raise _Usage(
                f"--param {path}: a range needs its number of values, {path}=LO:HI:N "
                "(or use --lhs N / --sobol N)"
            )
    return ("oat" if args.oat else "grid"), params, None


def run(args: argparse.Namespace) -> int:
    """Runs the sweep described by parsed arguments; returns the exit status."""
    with options.one_line_warnings(PROG):
        return _run(args)


def _requirement_counts(
    res: Any, requirements: dict[str, tuple[str, float]]
) -> dict[str, dict[str, Any]]:
    import numpy as np

    out = {}
    for name, (op, value) in requirements.items():
        v = res[name][res.ok]
        v = v[np.isfinite(v)]
        bad = int(np.count_nonzero(v > value if op == "<=" else v < value))
        out[name] = {"op": op, "value": value, "n_violating": bad, "n_checked": int(v.size)}
    return out


def _run(args: argparse.Namespace) -> int:
    from chutesim.errors import ChutesimError

    try:
        mode, params, n = _design(args)
        requirements = dict(parse_requirement(t) for t in args.require)
        from chutesim.design.sweep import Sweep, design_points
        from chutesim.scenario.model import Scenario

        scenario = (
            Scenario.default() if args.scenario is None else Scenario.from_toml(args.scenario)
        )
        paths, points, design = design_points(
            scenario,
            params if mode in ("grid", "oat") else None,
            mode=mode,
            n=n,
            bounds=params if mode in ("lhs", "sobol") else None,
            seed=args.seed,
        )
        study = Sweep(scenario, paths, points, design=design, method=args.method, rtol=args.rtol)
        for name in [*requirements, *args.plot_output]:
            if name not in study.output_names:
                raise _Usage(f"{name!r} is not a summary output; outputs are {study.output_names}")
        res = study.run(
            threads=args.threads,
            out=args.out,
            resume=not args.no_resume,
            chunk_size=args.chunk_size,
            fmt=args.fmt,
            progress=options.show_progress(args),
        )
        plots = []
        if args.plots:
            plots = res.save_plots(
                args.plots, outputs=args.plot_output or None, requirements=requirements
            )
    except (ChutesimError, _Usage, OSError, ValueError, KeyError, ImportError) as exc:
        # A KeyError's str() is the repr of its message: show the message itself.
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        text = " ".join(str(message).split())
        print(f"{PROG}: error: {text}", file=sys.stderr)
        return 2
    counts = _requirement_counts(res, requirements)
    if args.json:
        from chutesim.formatting import json_safe

        doc = {
            "n": res.n,
            "n_ok": res.n - res.n_failed,
            "n_failed": res.n_failed,
            "failed_by_status": res.failed_by_status(),
            "warnings": res.warnings_by_code(),
            "out": str(res.path) if res.path is not None else None,
            "mode": res.mode,
            "params": res.params,
            "wall_time_s": res.wall_time_s,
            "samples_per_s": res.samples_per_s,
            "requirements": counts,
            "plots": [str(p) for p in plots],
        }
        print(json.dumps(json_safe(doc), allow_nan=False))
    else:
        print(res.summary_table())
        for name, c in counts.items():
            print(
                f"requirement {name} {c['op']} {c['value']:g}: {c['n_violating']} of "
                f"{c['n_checked']} points violate it"
            )
        if res.path is not None:
            print(f"\nresults: {res.path}")
        for p in plots:
            print(f"plot: {p}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Runs ``chutesim sweep`` on its own: ``main(["--param", "release.mach=0.8:0.95:4", ...])``."""
    parser = configure(argparse.ArgumentParser(prog=PROG, **_parser_kwargs()))
    args = parser.parse_args(argv)
    return run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

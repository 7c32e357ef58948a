"""``chutesim optimize`` and ``chutesim fit``: design optimisation and calibration from the
command line.

::

    chutesim optimize SPEC.toml [--json] [--plots DIR]
    chutesim fit SCENARIO.toml MEASURED.csv --param PATH [--param PATH ...]
                 [--channel CHANNEL ...] [--map MEASURED=CHANNEL ...] [--sigma CHANNEL=VALUE ...]
                 [--time-shift] [--json] [--plots DIR]

``optimize`` reads the spec file (format: :mod:`chutesim.design.spec`) and prints the optimum
(or, with ``--json``, one JSON object: ``success``, ``x``, ``objective``, ``constraints``,
``constraint_tol``, ``n_evaluations``, ``n_failed``, ``warnings``, ``summary``...); each of the
result's warnings (``robust_unused: ...``) also goes to stderr as one line
``chutesim optimize: warning: ...``. ``fit`` prints the fitted values with their
95 % intervals, the correlation matrix and the residual RMS per channel (``--json``: one
object with ``params``, ``correlation``, ``residual_rms``...); a warning that two parameters
cannot be told apart goes to stderr (``chutesim fit: warning: ...``).

``--plots DIR`` writes ``optimize_history.png`` and the optimum's standard plots, or
``fit_residuals.png``. Exit status: 0 success; 1 the optimisation found no feasible optimum /
the fit did not converge; 2 bad input (one ``chutesim: error: ...`` line).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Any

__all__ = ["add_parsers"]


def _pairs(items: list[str], flag: str, number: bool) -> dict[str, Any]:
    from chutesim.errors import DesignError

    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise DesignError.invalid(flag, item, "expected NAME=VALUE")
        if number:
            try:
                out[key.strip()] = float(value)
            except ValueError:
                raise DesignError.invalid(flag, item, "the value must be a number") from None
        else:
            out[key.strip()] = value.strip()
    return out


def _file(path: Path, what: str) -> Path:
    from chutesim.errors import DesignError

    if not path.is_file():
        raise DesignError.invalid(what, str(path), "no such file")
    return path


def add_parsers(sub: Any) -> None:
    """Registers ``optimize`` and ``fit`` on the main CLI's subparsers."""
    opt = sub.add_parser(
        "optimize",
        help="optimise design values to requirements (a spec file)",
        description="Optimise scenario values (the spec's [vary]) for an objective under "
        "constraints on flight outputs or Monte Carlo statistics. Spec format: see "
        "docs/design-studies.md (chutesim.design.spec).",
    )
    opt.add_argument("spec", type=Path, metavar="SPEC.toml")
    opt.add_argument("--json", action="store_true", help="print the result as one JSON object")
    opt.add_argument("--plots", type=Path, metavar="DIR", help="write the history and plots here")
    opt.set_defaults(func=_cmd_optimize)

    fit = sub.add_parser(
        "fit",
        help="calibrate scenario values to a measured flight (weighted least squares)",
        description="Fit scenario values (--param) so that the simulated channels match a "
        "measured-data CSV (the format of chutesim compare), with 95 % confidence intervals.",
    )
    fit.add_argument("scenario", type=Path, metavar="SCENARIO.toml")
    fit.add_argument("measured", type=Path, metavar="MEASURED.csv")
    fit.add_argument(
        "--param", action="append", required=True, metavar="PATH", help="a value to fit"
    )
    fit.add_argument(
        "--channel",
        action="append",
        default=None,
        metavar="CHANNEL",
        help="a channel to fit (default: every mapped measured column)",
    )
    fit.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="MEASURED=CHANNEL",
        help="map a measured column to a chutesim channel",
    )
    fit.add_argument(
        "--sigma",
        action="append",
        default=[],
        metavar="CHANNEL=VALUE",
        help="known measurement noise of a channel, in its unit (default: estimated)",
    )
    fit.add_argument(
        "--time-shift", action="store_true", help="also fit a time offset time_shift_s"
    )
    fit.add_argument("--json", action="store_true", help="print the result as one JSON object")
    fit.add_argument("--plots", type=Path, metavar="DIR", help="write fit_residuals.png here")
    fit.set_defaults(func=_cmd_fit)


def _print_result(res: Any, args: argparse.Namespace) -> None:
    """The result as one JSON object (``--json``) or as its text report."""
    print(json.dumps(res.to_dict(), allow_nan=False) if args.json else res.report())


def _exit_status(res: Any, prog: str) -> int:
    """0 when the solver converged, else 1 with one ``not converged`` line on stderr."""
    if res.success:
        return 0
    print(f"{prog}: not converged: {res.message}", file=sys.stderr)
    return 1


def _cmd_optimize(args: argparse.Namespace) -> int:
    from chutesim.design.optimize import optimize
    from chutesim.design.spec import load_spec
    from chutesim.errors import DesignWarning

    kwargs = load_spec(_file(args.spec, "spec"))
    with warnings.catch_warnings():
        # The result holds its warnings (coded texts): printed once, below, not by Python.
        warnings.simplefilter("ignore", DesignWarning)
        res = optimize(**kwargs)
    for w in res.warnings:
        print(f"chutesim optimize: warning: {w}", file=sys.stderr)
    _print_result(res, args)
    if args.plots is not None:
        from chutesim.plots.flight import save_all

        args.plots.mkdir(parents=True, exist_ok=True)
        path = args.plots / "optimize_history.png"
        res.plot_history().savefig(path, dpi=110)
        paths = [path, *save_all(res.trajectory, args.plots)]
        print(
            "wrote plots:\n" + "\n".join(f"  {p}" for p in paths),
            file=sys.stderr if args.json else sys.stdout,
        )
    return _exit_status(res, "chutesim optimize")


def _cmd_fit(args: argparse.Namespace) -> int:
    from chutesim.design.fit import fit
    from chutesim.errors import IdentifiabilityWarning
    from chutesim.scenario.model import Scenario

    scenario = Scenario.from_toml(_file(args.scenario, "scenario"))
    mapping = _pairs(args.map, "--map", number=False)
    sigma = _pairs(args.sigma, "--sigma", number=True)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IdentifiabilityWarning)
        res = fit(
            scenario,
            _file(args.measured, "measured"),
            params=args.param,
            channels=args.channel,
            time_shift=args.time_shift,
            mapping=mapping or None,
            sigma=sigma or None,
        )
    for w in caught:
        print(f"chutesim fit: warning: {w.message}", file=sys.stderr)
    _print_result(res, args)
    if args.plots is not None:
        args.plots.mkdir(parents=True, exist_ok=True)
        path = args.plots / "fit_residuals.png"
        res.plot(path)
        print(f"wrote {path}", file=sys.stderr if args.json else sys.stdout)
    return _exit_status(res, "chutesim fit")

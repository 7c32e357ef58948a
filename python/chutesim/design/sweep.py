"""Parameter sweeps: many flights of one scenario at explicit parameter points.

::

    import chutesim
    sc = chutesim.Scenario.default()
    res = chutesim.sweep(sc, {"stages.descent.ct_scale": np.linspace(0.7, 1.3, 13),
                              "release.mach": [0.8, 0.9, 0.95]}, threads=2)        # 39 points
    res["impact_speed_mps"], res["status"], res.to_pandas()
    res.plot_contour("impact_speed_mps", requirement=("<=", 22.0))
    chutesim.sweep(sc, bounds={"stages.descent.ct_scale": (0.7, 1.3)}, mode="lhs", n=200)

Modes (:func:`sweep`): ``grid`` (full factorial of the given values), ``oat`` (one at a time
about the nominal: row 0 is the nominal scenario, then each parameter's values with the others
at nominal), ``lhs`` and ``sobol`` (``n`` space-filling points in ``bounds``, a Latin hypercube
or a scrambled Sobol' sequence from ``scipy.stats.qmc``, reproducible by ``seed``) and
``points`` (the given columns zipped, one point per row: any design of your own).

Engine. The points are flown by the Monte Carlo batch engine of the core
(``rust/core/src/mc/batch.rs`` with ``mc::points::Points`` as its source, through
``chutesim._core.run_points``): inside Rust on rayon threads with the GIL released, a point's
row depending only on the scenario, the paths and its values, so results are bit-identical
for any ``threads`` and ``chunk_size``. With ``out`` the rows stream to the Monte Carlo store
(:mod:`chutesim.mc.store`: Parquet chunks with SHA-256 checksums in a manifest, a folder
lock, a merged ``results.parquet``), and a stopped sweep resumes where it stopped; a resume
with another scenario, other points or other integrator settings is refused. A point that
cannot be built or flown (a negative mass, a time limit) is a row with its status and message.

Each parameter value is written at its path (``absolute``) and stored as flown (snapped to a
fixed point of the core's JSON round trip, at most one ulp from the value given).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from chutesim import _core
from chutesim.design import points as dp
from chutesim.errors import ChutesimError, ScenarioError
from chutesim.flight.simulate import ScenarioLike, load_scenario
from chutesim.flight.solver import SolverOptions
from chutesim.flight.trajectory import Trajectory
from chutesim.mc.executor import run_into
from chutesim.mc.store import load_store, make_manifest, study_hash
from chutesim.mc.study import check_chunking, check_int
from chutesim.mc.table import KEY_OUTPUTS, ResultTable
from chutesim.mc.worker import STATUS_NAMES, WARNING_CODES, columns_from_raw
from chutesim.scenario.model import Scenario

__all__ = [
    "MODES",
    "Sweep",
    "SweepResult",
    "load_sweep",
    "monte_carlo_points",
    "run_points_chunk",
    "sweep",
]

#: Sweep modes.
MODES = ("grid", "oat", "lhs", "sobol", "points")

_META = ("index", "status", "message", "n_steps", "warning_flags")


def run_points_chunk(
    scenario_json: str,
    paths: Sequence[str],
    values: np.ndarray,
    start: int,
    threads: int | None = None,
    integrator: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Flies points ``start .. start + len(values)`` (rows of ``values``) and returns their
    columns as :func:`chutesim.mc.worker.run_chunk` does. Module level: picklable for any
    executor."""
    from chutesim import _core as core

    raw = core.run_points(
        scenario_json,
        list(paths),
        np.ascontiguousarray(values, dtype=np.float64),
        int(start),
        threads=threads,
        solver=dict(integrator or {}),
    )
    return columns_from_raw(raw)


class Sweep:
    """A sweep study: a scenario, parameter ``paths`` and a ``points`` matrix (one row per
    point, one column per path), flown with the integrator settings of
    :func:`chutesim.simulate`. ``design`` records how the points were made (mode, values or
    bounds, n, seed); :func:`sweep` builds it. Paths are checked here
    (:class:`~chutesim.errors.ScenarioError` naming the path)."""

    def __init__(
        self,
        scenario: ScenarioLike,
        paths: Sequence[str],
        points: Any,
        *,
        design: Mapping[str, Any] | None = None,
        solver: SolverOptions | Mapping[str, Any] | None = None,
        method: str | None = None,
        rtol: float | None = None,
        atol: float | None = None,
        h_max: float | None = None,
        h: float | None = None,
    ) -> None:
        self.scenario: Scenario = load_scenario(scenario)
        self.scenario_json = self.scenario.to_json()
        self.paths = [str(p) for p in paths]
        pts = np.array(points, dtype=np.float64, ndmin=2, order="C")
        if pts.ndim != 2 or pts.shape[1] != len(self.paths):
            raise ScenarioError.invalid(
                "points", pts.shape, f"must be an (n, {len(self.paths)}) matrix"
            )
        if pts.shape[0] == 0:
            raise ScenarioError.invalid("points", pts.shape, "a sweep needs at least one point")
        if not np.isfinite(pts).all():
            j = int(np.flatnonzero(~np.isfinite(pts).all(axis=0))[0])
            raise ScenarioError.invalid(self.paths[j], None, "sweep values must be finite")
        pts.setflags(write=False)
        self.points = pts
        self.design: dict[str, Any] = dict(design or {"mode": "points"})
        self.integrator: dict[str, Any] = SolverOptions.of(
            solver, method=method, rtol=rtol, atol=atol, h_max=h_max, h=h
        ).as_dict()
        names = _core.validate_points(self.scenario_json, self.paths)
        self.output_names: list[str] = list(names[1])
        clash = set(self.paths) & (set(self.output_names) | set(_META) | {"status_code"})
        if clash:
            raise ScenarioError.invalid(sorted(clash)[0], None, "clashes with an output column")
        self._nominal: list[float | None] | None = None

    def __repr__(self) -> str:
        return (
            f"Sweep(scenario={self.scenario.name!r}, mode={self.design.get('mode')!r}, "
            f"{len(self.points)} points of {', '.join(self.paths)})"
        )

    @property
    def n(self) -> int:
        return int(self.points.shape[0])

    @property
    def nominal(self) -> list[float | None]:
        """The scenario's values at the paths (None where unset)."""
        if self._nominal is None:
            vals = []
            for p in self.paths:
                v = self.scenario.get(p)
                vals.append(None if v is None else float(v))
            self._nominal = vals
        return self._nominal

    @property
    def points_sha256(self) -> str:
        return hashlib.sha256(self.points.tobytes()).hexdigest()

    @property
    def study_hash(self) -> str:
        """sha256 of (scenario, paths, points, integrator settings, core version)."""
        return study_hash(
            {
                "kind": "sweep",
                "scenario": self.scenario_json,
                "paths": self.paths,
                "points": self.points_sha256,
                "integrator": self.integrator,
            }
        )

    def _manifest(self) -> dict[str, Any]:
        return make_manifest(
            kind="sweep",
            hash=self.study_hash,
            seed=int(self.design.get("seed", 0)),
            design=self.design,
            integrator=self.integrator,
            input_names=self.paths,
            output_names=self.output_names,
            nominal=self.nominal,
            points_sha256=self.points_sha256,
            scenario_json=self.scenario_json,
        )

    # -- single points ----------------------------------------------------------------------

    def point_json(self, index: int) -> str:
        """Point ``index``'s scenario as the core's JSON."""
        row = self.points[check_int("index", index, 0)]
        return _core.point_scenario(self.scenario_json, self.paths, [float(v) for v in row])

    def point_scenario(self, index: int) -> Scenario:
        return Scenario.from_json(self.point_json(index))

    def rerun(self, index: int, **kwargs: Any) -> Trajectory:
        """Re-flies point ``index`` with :func:`chutesim.simulate` at the sweep's integrator
        settings (keywords such as ``dt_out`` go to ``simulate``): its full time history; its
        summary equals the row."""
        from chutesim.flight.simulate import simulate

        return simulate(self.point_scenario(index), **{**self.integrator, **kwargs})

    # -- running ----------------------------------------------------------------------------

    def run(
        self,
        *,
        threads: int | None = None,
        chunk_size: int = 1000,
        executor: Executor | None = None,
        out: str | Path | None = None,
        progress: bool = False,
        resume: bool = True,
        fmt: str | None = None,
        on_chunk: Callable[[int, int], Any] | None = None,
        max_pending: int | None = None,
    ) -> SweepResult:
        """Flies every point; the options are those of
        :meth:`chutesim.mc.study.MonteCarlo.run` (``out``: a directory or a ``.parquet`` /
        ``.npz`` file, resumed when it holds part of this same sweep)."""
        chunk_size, threads = check_chunking(chunk_size, threads)
        args = (self.scenario_json, self.paths)

        def job(start: int, count: int) -> tuple[Callable[..., Any], tuple[Any, ...]]:
            block = self.points[start : start + count]
            return run_points_chunk, (*args, block, start, threads, dict(self.integrator))

        manifest = self._manifest()
        reader, ran, wall, path = run_into(
            out,
            fmt,
            manifest,
            resume,
            self.n,
            job,
            chunk_size=chunk_size,
            executor=executor,
            max_pending=max_pending,
            progress=progress,
            label="chutesim sweep",
            on_chunk=on_chunk,
        )
        return SweepResult(reader, manifest, wall_time_s=wall, n_run=ran, path=path)


# ---------------------------------------------------------------------------------------------
# Building a sweep from a mode


def _params_values(params: Mapping[str, Any]) -> tuple[list[str], list[np.ndarray]]:
    if not isinstance(params, Mapping) or not params:
        raise ScenarioError.invalid("params", params, "give {path: values, ...}")
    paths = [str(p) for p in params]
    return paths, [dp.check_values(p, params[p]) for p in paths]


def _given(m: Mapping[str, Any] | None) -> bool:
    """Whether a params / bounds argument was given: an empty dict counts as not given."""
    return m is not None and not (isinstance(m, Mapping) and len(m) == 0)


def _as_bounds(params: Mapping[str, Any] | None, bounds: Mapping[str, Any] | None) -> Any:
    if _given(bounds) and _given(params):
        raise ScenarioError.invalid("bounds", None, "give the ranges as params or bounds, not both")
    return bounds if _given(bounds) else params


def design_points(
    scenario: Scenario,
    params: Mapping[str, Any] | None,
    *,
    mode: str,
    n: int | None,
    bounds: Mapping[str, Any] | None,
    seed: int,
) -> tuple[list[str], np.ndarray, dict[str, Any]]:
    """The paths, points and design record of a sweep ``mode`` (see :func:`sweep`)."""
    if mode not in MODES:
        raise ScenarioError.invalid("mode", mode, f"must be one of {', '.join(MODES)}")
    if mode in ("lhs", "sobol"):
        if n is None:
            raise ScenarioError.invalid("n", None, f"mode {mode!r} needs n= (number of points)")
        paths, lo, hi = dp.check_bounds(_as_bounds(params, bounds) or {})
        make = dp.lhs_points if mode == "lhs" else dp.sobol_points
        pts = make(lo, hi, n, seed)
        design = {
            "mode": mode,
            "n": int(n),
            "seed": int(seed),
            "bounds": {p: [float(a), float(b)] for p, a, b in zip(paths, lo, hi)},
        }
        return paths, pts, design
    if _given(bounds):
        raise ScenarioError.invalid("bounds", bounds, f"mode {mode!r} takes values, not bounds")
    if n is not None:
        raise ScenarioError.invalid("n", n, f"mode {mode!r} takes its points from the values")
    paths, values = _params_values(params or {})
    design = {"mode": mode, "values": {p: v.tolist() for p, v in zip(paths, values)}}
    if mode == "grid":
        return paths, dp.grid_points(values), design
    if mode == "points":
        lengths = {len(v) for v in values}
        if len(lengths) != 1:
            raise ScenarioError.invalid(
                "params", sorted(lengths), "mode 'points' needs columns of one length"
            )
        return paths, np.column_stack(values), design
    nominal = []
    for p in paths:
        v = scenario.get(p)
        if v is None or not isinstance(v, (int, float)):
            raise ScenarioError.invalid(
                p, v, "mode 'oat' needs a numeric nominal value at every path"
            )
        nominal.append(float(v))
    pts, _ = dp.oat_points(nominal, values)
    design["nominal"] = nominal
    return paths, pts, design


def sweep(
    scenario: ScenarioLike | None = None,
    params: Mapping[str, Any] | None = None,
    *,
    mode: str = "grid",
    n: int | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    seed: int = 0,
    threads: int | None = None,
    out: str | Path | None = None,
    resume: bool = True,
    chunk_size: int = 1000,
    fmt: str | None = None,
    progress: bool = False,
    executor: Executor | None = None,
    on_chunk: Callable[[int, int], Any] | None = None,
    solver: SolverOptions | Mapping[str, Any] | None = None,
    method: str | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    h_max: float | None = None,
    h: float | None = None,
) -> SweepResult:
    """Flies ``scenario`` (default: the embedded notional laydown) over parameter points.

    ``params`` is ``{path: values, ...}`` (paths as :meth:`chutesim.Scenario.get`, each
    ending on a number or an unset option). ``mode``:

    - ``"grid"``: every combination (``prod(len(values))`` points; the first path varies
      slowest, so :meth:`SweepResult.grid` reshapes an output to ``(len_1, len_2, ...)``);
    - ``"oat"``: one at a time about the nominal: point 0 is the scenario as given, then each
      path's values with every other path at its nominal value (``1 + sum(len(values))``
      points; column ``varied`` names the path a point varies);
    - ``"lhs"`` / ``"sobol"``: ``n`` space-filling points in ``bounds`` = ``{path: (lo, hi)}``
      (or ``params`` given as such ranges): a Latin hypercube, a scrambled Sobol' sequence
      (``scipy.stats.qmc``, reproducible by ``seed``; Sobol' is balanced for ``n`` a power
      of two);
    - ``"points"``: the columns of ``params`` zipped, one point per row.

    ``threads`` (None: one per core), ``out`` (stream to a directory or ``.parquet`` /
    ``.npz``; resumable), ``resume``, ``chunk_size``, ``fmt``, ``progress``, ``executor``,
    ``on_chunk`` and the integrator settings are those of
    :meth:`chutesim.mc.study.MonteCarlo.run` and :func:`chutesim.simulate`. Returns a
    :class:`SweepResult`.
    """
    sc = Scenario.default() if scenario is None else load_scenario(scenario)
    seed = check_int("seed", seed, 0)
    paths, pts, design = design_points(sc, params, mode=mode, n=n, bounds=bounds, seed=seed)
    options = SolverOptions.of(solver, method=method, rtol=rtol, atol=atol, h_max=h_max, h=h)
    study = Sweep(sc, paths, pts, design=design, solver=options)
    return study.run(
        threads=threads,
        chunk_size=chunk_size,
        executor=executor,
        out=out,
        progress=progress,
        resume=resume,
        fmt=fmt,
        on_chunk=on_chunk,
    )


def monte_carlo_points(result: Any) -> dict[str, np.ndarray]:
    """The samples of a Monte Carlo result as sweep columns ``{path: values}`` (for
    ``sweep(study.scenario, ..., mode="points")``): every dispersed value as the absolute value
    flown, a dispersion of several paths expanded into one column per path. A sweep of them
    re-flies the study's samples exactly (the same rows, bit for bit); change the scenario
    to ask how the same dispersed conditions fare under another design. Dispersions of
    tables, arrays or array-valued samples have no scalar value per path: a ValueError."""
    study = result.study()
    base = study.scenario
    cols: dict[str, np.ndarray] = {}
    for d in study.dispersions:
        col = np.asarray(result[d.name], dtype=float)
        for path in d.paths:
            nominal = base.get(path)
            if nominal is not None and not isinstance(nominal, (int, float)):
                raise ValueError(f"{path}: not a scalar, a sweep cannot set it")
            if len(d.paths) == 1 or d.apply == "absolute":
                cols[path] = col
            elif nominal is None:
                raise ValueError(f"{path}: unset in the scenario, only 'absolute' can set it")
            elif d.apply == "scale":
                cols[path] = float(nominal) * col
            else:
                cols[path] = float(nominal) + col
    return cols


# ---------------------------------------------------------------------------------------------
# Results


class SweepResult(ResultTable):
    """The rows of a sweep, as columns.

    Column access ``res[name]``: ``index``, each parameter path (the values flown), every
    summary output (``impact_speed_mps``, ``descent.peak_riser_force_n``, ...; NaN where a
    flight never got there), ``status`` (names: ``impact``, ``time_limit``, ...),
    ``status_code``, ``message`` ("" when it reached the ground), ``warnings`` (the warning
    codes of each point, comma-separated, "" when none), ``warning_flags`` (their bits),
    ``n_steps``, and for ``oat`` sweeps ``varied`` (the path a point varies, "" for the
    nominal). :meth:`to_pandas` has them all. :attr:`ok` masks the points that reached the
    ground; :meth:`grid` reshapes an output of a grid sweep; :meth:`plot_line`,
    :meth:`plot_contour` and :meth:`save_plots` draw it (:mod:`chutesim.design.plots`).
    """

    keeps_doubtful_out = False

    def __init__(self, reader: Any, manifest: Mapping[str, Any], **kwargs: Any) -> None:
        """``kwargs``: ``wall_time_s``, ``n_run``, ``path`` (:class:`ResultTable`)."""
        super().__init__(reader, manifest, **kwargs)
        self.params: list[str] = list(manifest["input_names"])
        self.design: dict[str, Any] = dict(manifest.get("design") or {})
        self.mode: str = str(self.design.get("mode", "points"))

    def __repr__(self) -> str:
        return (
            f"SweepResult(mode={self.mode!r}, n={self.n}, n_failed={self.n_failed}, "
            f"params={self.params})"
        )

    def __len__(self) -> int:
        return self.n

    # -- columns ----------------------------------------------------------------------------

    @property
    def columns(self) -> list[str]:
        extra = ["varied"] if self.mode == "oat" else []
        return [
            "index",
            *self.params,
            *extra,
            *self.output_names,
            "status",
            "status_code",
            "message",
            "warnings",
            "warning_flags",
            "n_steps",
        ]

    #: Stored as ``status``, shown as names in ``status`` and as codes in ``status_code``.
    status_code_column = "status_code"

    def _load(self, name: str) -> np.ndarray:
        if name == "status":
            codes = self.column("status_code")
            return np.array([STATUS_NAMES[int(c)] for c in codes], dtype=object)
        if name == "status_code":
            return super()._load("status").astype(np.uint8)
        if name == "warnings":
            flags = self.column("warning_flags")
            return np.array([_warning_text(int(f)) for f in flags], dtype=object)
        if name == "varied":
            return np.array([self.params[j] if j >= 0 else "" for j in self._oat_varied()], object)
        return super()._load(name)

    def _oat_varied(self) -> np.ndarray:
        values = self.design.get("values") or {}
        _, varied = dp.oat_points(
            self.design.get("nominal") or [0.0] * len(self.params),
            [np.asarray(values[p], dtype=float) for p in self.params],
        )
        return varied[: self.n]

    @property
    def points(self) -> np.ndarray:
        """The parameter values flown, ``(n, len(params))``."""
        return np.column_stack([self.column(p) for p in self.params])

    def row(self, index: int) -> dict[str, Any]:
        """Every column of one point."""
        return {k: _scalar(v[index]) for k, v in self.table.items()}

    def to_pandas(self) -> Any:
        """A pandas DataFrame of every column (``status`` categorical)."""
        try:
            import pandas as pd  # type: ignore[import-untyped,unused-ignore]
        except ImportError as exc:
            raise ImportError(
                "SweepResult.to_pandas() needs pandas, which is not installed: pip install pandas"
            ) from exc

        df = pd.DataFrame({k: np.array(v) for k, v in self.table.items()})
        df["status"] = pd.Categorical(df["status"].astype(str), categories=list(STATUS_NAMES))
        for k in ("message", "warnings", *(["varied"] if self.mode == "oat" else [])):
            df[k] = df[k].astype(str)
        return df

    # -- shapes -----------------------------------------------------------------------------

    def axes(self) -> dict[str, np.ndarray]:
        """The values of each parameter of a ``grid`` or ``oat`` sweep (as given)."""
        if self.mode not in ("grid", "oat"):
            raise ValueError(f"a {self.mode!r} sweep has no axes (its points are scattered)")
        values = self.design["values"]
        return {p: np.asarray(values[p], dtype=float) for p in self.params}

    def grid(self, output: str) -> np.ndarray:
        """Output ``output`` of a ``grid`` sweep shaped ``(len_1, len_2, ...)`` by the
        parameters' values (NaN where a point failed to reach the ground)."""
        if self.mode != "grid":
            raise ValueError(f"grid() needs a grid sweep, this one is {self.mode!r}")
        shape = tuple(len(v) for v in self.axes().values())
        if self.n != math.prod(shape):
            raise ValueError(f"the sweep holds {self.n} of its {math.prod(shape)} points")
        vals = np.where(self.ok, self.column(output), np.nan)
        return vals.reshape(shape)

    def oat(self, param: str, output: str) -> tuple[np.ndarray, np.ndarray]:
        """The values of ``param`` and ``output`` along its one-at-a-time line (nominal point
        included, sorted by the parameter)."""
        if self.mode != "oat":
            raise ValueError(f"oat() needs an oat sweep, this one is {self.mode!r}")
        if param not in self.params:
            raise KeyError(f"{param!r} is not a parameter of this sweep: {self.params}")
        sel = (self.column("varied") == param) | (self.column("varied") == "")
        x = self.column(param)[sel]
        y = np.where(self.ok, self.column(output), np.nan)[sel]
        order = np.argsort(x, kind="stable")
        return x[order], y[order]

    # -- plots ------------------------------------------------------------------------------

    def plot_line(self, output: str, param: str | None = None, **kwargs: Any) -> Any:
        """``output`` against one parameter (:func:`chutesim.design.plots.plot_line`)."""
        from chutesim.design.plots import plot_line

        return plot_line(self, output, param, **kwargs)

    def plot_contour(
        self, output: str, x: str | None = None, y: str | None = None, **kwargs: Any
    ) -> Any:
        """A contour map of ``output`` over two parameters
        (:func:`chutesim.design.plots.plot_contour`)."""
        from chutesim.design.plots import plot_contour

        return plot_contour(self, output, x, y, **kwargs)

    def save_plots(
        self,
        directory: str | Path,
        outputs: Sequence[str] | None = None,
        requirements: Mapping[str, tuple[str, float]] | None = None,
        dpi: int = 120,
    ) -> list[Path]:
        """Line plots (and, with two or more parameters, contour maps) of ``outputs`` (default:
        the key outputs) into ``directory``; ``requirements`` = ``{output: ("<=", value)}``
        draws each requirement's boundary. Returns the paths written."""
        from chutesim.design.plots import save_sweep_plots

        return save_sweep_plots(self, directory, outputs, requirements, dpi=dpi)

    # -- the study --------------------------------------------------------------------------

    def study(self) -> Sweep:
        """The :class:`Sweep` that made these results (its points from the stored columns)."""
        m = self.manifest
        integ = dict(m["integrator"])
        s = Sweep(
            Scenario.from_json(m["scenario_json"]),
            self.params,
            self.points,
            design=self.design,
            **integ,
        )
        return s

    def rerun(self, index: int, **kwargs: Any) -> Trajectory:
        """Re-flies point ``index`` for its full time history (see :meth:`Sweep.rerun`)."""
        return self.study().rerun(index, **kwargs)

    def summary_table(self, outputs: Sequence[str] | None = None) -> str:
        """Counts and the range of the key outputs over the points that reached the ground."""
        names = list(outputs) if outputs else [o for o in KEY_OUTPUTS if o in self.output_names]
        fails = self.failed_by_status()
        lines = [
            f"sweep ({self.mode}) of {', '.join(self.params)}: {self.n} points, "
            f"{self.n_failed} failed"
            + (" (" + ", ".join(f"{k}: {v}" for k, v in fails.items()) + ")" if fails else "")
        ]
        if self.wall_time_s:
            rate = self.samples_per_s
            lines.append(
                f"wall time {self.wall_time_s:.2f} s" + (f"   {rate:,.0f} points/s" if rate else "")
            )
        width = max((len(n) for n in names), default=10)
        lines.append("")
        lines.append(f"{'output':<{width}}  {'min':>12} {'max':>12}")
        ok = self.ok
        for name in names:
            v = self.column(name)[ok]
            v = v[np.isfinite(v)]
            if v.size == 0:
                lines.append(f"{name:<{width}}  {'(no data)':>12}")
            else:
                lines.append(f"{name:<{width}}  {v.min():>12.4g} {v.max():>12.4g}")
        return "\n".join(lines)


def _warning_text(flags: int) -> str:
    return ",".join(code for bit, code in enumerate(WARNING_CODES) if flags & (1 << bit))


def _scalar(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def load_sweep(path: str | Path) -> SweepResult:
    """Loads a sweep written with ``out=path`` (verified as Monte Carlo results are:
    :func:`chutesim.mc.result.load_results`)."""
    reader, manifest = load_store(path)
    if manifest.get("kind") != "sweep":
        raise ChutesimError(
            f"{path} holds {manifest.get('kind', 'monte_carlo')} results, not a sweep "
            "(load a Monte Carlo study with chutesim.mc.load_results)"
        )
    return SweepResult(reader, manifest, path=Path(path))

"""The results of a Monte Carlo study: :class:`MonteCarloResult` (columns read on demand from
memory or a results store, statistics, sensitivities, plots) and :func:`load_results`."""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from chutesim.geo.longitude import is_longitude, unwrap_about_mean
from chutesim.mc import statistics as st
from chutesim.mc.aim import AIM_BASES, aim_basis_of
from chutesim.mc.circular import DirectionInput, direction_inputs, with_components
from chutesim.mc.dispersions import SetupChange
from chutesim.mc.success import Requirement, failure_modes, margin_probability, success_probability
from chutesim.mc.table import KEY_OUTPUTS, ResultTable
from chutesim.mc.worker import META_COLUMNS, STATUS_NAMES
from chutesim.presentation import output_display

if TYPE_CHECKING:  # pragma: no cover
    from chutesim.mc.study import MonteCarlo

__all__ = ["MonteCarloResult"]


def _ranked(name: str, values: np.ndarray) -> np.ndarray:
    """Values as they are ranked for a rank correlation: a longitude across the
    antimeridian as one continuous range (179.9 just west of -179.9, not east of it)."""
    return unwrap_about_mean(values) if is_longitude(name) else values


def setup_changes_from(manifest: Mapping[str, Any]) -> list[SetupChange]:
    """What the dispersion set's setup changed in the scenario, as a manifest records it."""
    return [SetupChange.from_dict(d) for d in manifest.get("setup_changes") or []]


class MonteCarloResult(ResultTable):
    """The rows of a Monte Carlo run, as columns (loaded from memory or file on demand).

    ``table`` (all columns), ``[name]`` / :meth:`column` (one), ``ok`` (mask of the samples the
    statistics use: they reached the ground with no warning that puts the result in doubt),
    ``reached_ground``, ``kept_out``, ``n``, ``n_failed``, ``n_kept_out``,
    :meth:`failed_by_status`, :meth:`statistics`, :meth:`footprint`, :meth:`sensitivity`,
    plots, :meth:`to_pandas`, :meth:`rerun`.
    """

    def __init__(
        self,
        reader: Any,
        manifest: Mapping[str, Any],
        *,
        study: Callable[[], MonteCarlo],
        **kwargs: Any,
    ) -> None:
        """``study``: makes the :class:`MonteCarlo` that these results came from (given by the
        study module, which sits above this one); ``kwargs``: ``wall_time_s``, ``n_run``,
        ``path`` (:class:`ResultTable`)."""
        super().__init__(reader, manifest, **kwargs)
        self._study = study
        self.seed: int = int(manifest["seed"])
        self.input_names: list[str] = list(manifest["input_names"])
        #: What the dispersion set's setup changed in the scenario before dispersing it.
        self.setup_changes: list[SetupChange] = setup_changes_from(manifest)
        self.convergence: dict[str, Any] | None = None
        self._directions: list[DirectionInput] | None = None

    def __repr__(self) -> str:
        return f"MonteCarloResult(n={self.n}, n_failed={self.n_failed}, seed={self.seed})"

    def _repr_html_(self) -> str:
        """Compact HTML for notebooks (:func:`chutesim.plots.report.result_html`)."""
        from chutesim.plots.report import result_html

        return result_html(self)

    def write_report(
        self, path: str | Path, *, tornado: str | Sequence[str] = "impact_downrange_m"
    ) -> Path:
        """Writes the self-contained HTML report of the study (statistics with confidence
        intervals, footprint, sensitivities of ``tornado``, histograms, dispersions, inputs;
        :func:`chutesim.plots.report.write_study_report`)."""
        from chutesim.plots.report import write_study_report

        return write_study_report(self, path, tornado=tornado)

    # -- columns ----------------------------------------------------------------------------

    @property
    def columns(self) -> list[str]:
        """``index``, ``status``, ``message``, ``n_steps``, ``warning_flags``, inputs, outputs,
        ``failure_mode`` (derived from the failure inputs:
        :func:`chutesim.mc.success.failure_modes`)."""
        return [*META_COLUMNS, *self.input_names, *self.output_names, "failure_mode"]

    def _load(self, name: str) -> np.ndarray:
        if name == "failure_mode":
            return failure_modes(self.input_names, self.column, self.n)
        return super()._load(name)

    @property
    def aim_basis(self) -> str:
        """Which flight the aim point is, a stable code (:mod:`chutesim.mc.aim`): ``nominal``,
        ``calm_nominal`` (turbulence off) or ``gust_realisation`` (results stored before the
        calm aim, with turbulence)."""
        return aim_basis_of(self.manifest)

    @property
    def aim_text(self) -> str:
        """:attr:`aim_basis` in words: ``calm nominal flight (turbulence off)``."""
        return AIM_BASES.get(self.aim_basis, self.aim_basis)

    @property
    def aim(self) -> tuple[float, float] | None:
        """Nominal impact point (the aim point; in calm air when the study has turbulence,
        :attr:`aim_basis`), or None if the nominal failed."""
        nom = self.manifest.get("nominal") or {}
        if nom.get("status") != "impact":
            return None
        return (float(nom["impact_downrange_m"]), float(nom["impact_crossrange_m"]))

    def inputs(self, ok_only: bool = False) -> dict[str, np.ndarray]:
        mask = self.ok if ok_only else slice(None)
        return {k: self.column(k)[mask] for k in self.input_names}

    def outputs(self, ok_only: bool = False) -> dict[str, np.ndarray]:
        mask = self.ok if ok_only else slice(None)
        return {k: self.column(k)[mask] for k in self.output_names}

    def _ok_values(
        self, name: str, ok: np.ndarray | None = None, *, cache: bool = True
    ) -> np.ndarray:
        """The finite values of column ``name`` over the successful samples (mask ``ok``,
        default :attr:`ok`): the column itself, not a copy, when every entry qualifies."""
        col = self.column(name) if cache else self._peek(name)
        if ok is None:
            ok = self.ok
        v = col if ok.all() else col[ok]
        finite = np.isfinite(v)
        return v if finite.all() else v[finite]

    # -- statistics -------------------------------------------------------------------------

    def footprint(self, aim: Sequence[float] | None = None) -> dict[str, Any]:
        """:func:`chutesim.mc.statistics.footprint_summary` of the successful impacts about the
        aim point (default: the nominal impact): ellipses, CEP50/90 about the mean and the
        aim."""
        x, y = self._impacts(self.ok)
        if aim is None:
            aim = self.aim or (0.0, 0.0)
        return st.footprint_summary(x, y, aim=aim)

    def _impacts(self, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Impact downrange and crossrange of the samples in ``ok`` (views if all are)."""
        x, y = self.column("impact_downrange_m"), self.column("impact_crossrange_m")
        return (x, y) if ok.all() else (x[ok], y[ok])

    def statistics(
        self,
        *,
        percentiles: Sequence[float] = (1, 5, 50, 95, 99),
        ci: Sequence[str] = (
            "impact_downrange_m",
            "impact_crossrange_m",
            "impact_speed_mps",
            "apex_alt_m",
        ),
        level: float = 0.95,
        n_resamples: int | None = None,
    ) -> dict[str, Any]:
        """Statistics of the samples that reached the ground with no warning that puts their
        result in doubt (:attr:`ok`): ``n``, ``n_ok`` (those), ``n_failed`` (a status other than
        ``impact``), ``failed_by_status``, ``n_kept_out`` and ``kept_out_by_warning`` (samples
        that reached the ground but are kept out by a warning such as ``table_clamped``:
        :meth:`kept_out_by_warning`), ``warnings`` (samples with each warning code, all
        samples; :meth:`warnings_by_code`); ``cep50_m`` / ``cep90_m`` (about the mean impact),
        ``cep50_aim_m`` / ``cep90_aim_m`` and ``mean_miss_m`` (about the aim point = the
        nominal impact, ``aim_m``, in calm air when the study has turbulence: ``aim_basis``,
        :mod:`chutesim.mc.aim`), ``cep50_ci_m`` (``level`` confidence interval of CEP50: the exact
        distribution-free order-statistic interval of the median radial miss,
        :func:`~chutesim.mc.statistics.quantile_ci`), ``footprint`` (with the 1/2/3-sigma
        ellipses); per output ``{n, mean, std, min, max, p1 ... p99}`` (a longitude, such
        as ``impact_lon_deg``, taken across the antimeridian: ``describe(longitude=True)``,
        so that 179.9 and -179.9 average to 180, not 0) with ``mean_ci``
        (Student t, ``level``: :func:`~chutesim.mc.statistics.mean_ci`) for the outputs in
        ``ci``; ``wall_time_s``, ``samples_per_s``. Values are plain floats (NaN where
        undefined). Every interval is analytic, O(n): no resampling, no seed.

        ``n_resamples`` is accepted for compatibility and ignored (the intervals used to be
        bootstrapped); passing it warns (``DeprecationWarning``). For a bootstrap of another
        statistic use :func:`chutesim.mc.statistics.bootstrap_ci`."""
        if n_resamples is not None:
            warnings.warn(
                "MonteCarloResult.statistics(n_resamples=...) is ignored: the confidence "
                "intervals are analytic (order statistics for CEP50, Student t for means)",
                DeprecationWarning,
                stacklevel=2,
            )
        out: dict[str, Any] = {
            "n": self.n,
            "n_ok": int(np.count_nonzero(self.ok)),
            "n_failed": self.n_failed,
            "failed_by_status": self.failed_by_status(),
            "n_kept_out": self.n_kept_out,
            "kept_out_by_warning": self.kept_out_by_warning(),
            "warnings": self.warnings_by_code(),
            "seed": self.seed,
            "aim_m": list(self.aim) if self.aim else None,
            "aim_basis": self.aim_basis,
        }
        ok = self.ok
        n_ok = int(np.count_nonzero(ok))
        if n_ok >= 2:
            fp = self.footprint()
            for k in ("cep50_m", "cep90_m", "cep50_aim_m", "cep90_aim_m", "mean_miss_m"):
                out[k] = fp[k]
            x, y = self._impacts(ok)
            r = np.hypot(x - fp["mean_x_m"], y - fp["mean_y_m"])
            if np.ptp(r) > 0.0:
                out["cep50_ci_m"] = list(st.quantile_ci(r, 0.5, level))
            del x, y, r
            out["footprint"] = fp
        else:
            for k in ("cep50_m", "cep90_m", "cep50_aim_m", "cep90_aim_m", "mean_miss_m"):
                out[k] = math.nan
        for name in self.output_names:
            # One output at a time, not cached: the pass never holds every column at once.
            v = self._ok_values(name, ok, cache=False)
            if v.size == 0:
                out[name] = {"n": 0}
                continue
            lon = is_longitude(name)  # averaged across +-180, not through 0
            d = st.describe(v, percentiles, longitude=lon)
            if name in ci and v.size >= 2 and np.ptp(v) > 0.0:
                d["mean_ci"] = list(st.mean_ci(v, level, longitude=lon))
            out[name] = d
        out["wall_time_s"] = self.wall_time_s
        out["samples_per_s"] = self.samples_per_s
        return out

    def success_probability(
        self,
        requirements: Sequence[Requirement | str],
        *,
        statuses_fail: bool = True,
        level: float = 0.95,
    ) -> dict[str, Any]:
        """P(every requirement holds), e.g. ``[("impact_speed_mps", "<=", 25.0)]`` or
        ``["impact_speed_mps<=25"]``, with its Clopper–Pearson interval, overall and per
        failure mode (:func:`chutesim.mc.success.success_probability`): ``{"p", "ci95", "n",
        "k", "by_failure_mode": {mode: {"n", "k", "p", "ci95"}}}``. A sample that did not
        end in status ``impact`` fails unless ``statuses_fail=False``."""
        return success_probability(self, requirements, statuses_fail=statuses_fail, level=level)

    def margin_probability(self, *, level: float = 0.95) -> dict[str, Any]:
        """P(margin of safety < 0) per stage with a rated strength, with its Clopper–Pearson
        interval (:func:`chutesim.mc.success.margin_probability`)."""
        return margin_probability(self, level=level)

    @property
    def directions(self) -> list[DirectionInput]:
        """The dispersed inputs that are directions (:mod:`chutesim.mc.circular`), which
        :meth:`sensitivity` ranks through their north and east components."""
        if self._directions is None:
            from chutesim.scenario.model import Scenario

            doc = json.loads(self.manifest.get("dispersions_json") or "{}")
            sc_json = self.manifest.get("scenario_json")
            self._directions = (
                direction_inputs(Scenario.from_json(sc_json), doc.get("dispersions", []))
                if sc_json
                else []
            )
        return self._directions

    def sensitivity(
        self,
        outputs: Sequence[str] | None = None,
        inputs: Sequence[str] | None = None,
        max_n: int | None = 200_000,
    ) -> dict[str, dict[str, float]]:
        """Spearman rank correlation ``[input][output]`` of every dispersed input with every
        output over the successful samples (the first ``max_n`` of them; None: all).
        Outputs default to those finite for every successful sample.

        A direction (:attr:`directions`: the wind's ``toward_deg``, a heading) is not ranked
        as an angle on [0, 360), where the rank depends on where the circle is cut, but
        through its components ``<name>:north`` and ``<name>:east`` (times its vector's
        length, e.g. the wind speed, where that is dispersed too: the wind's north and east
        components): those two keys replace its name (:mod:`chutesim.mc.circular`)."""
        ok = np.flatnonzero(self.ok)
        if max_n is not None:
            ok = ok[:max_n]
        if ok.size < 3:
            raise ValueError(f"sensitivity needs at least 3 successful samples, got {ok.size}")
        names_in = list(inputs) if inputs is not None else self.input_names
        if not names_in:
            raise ValueError("no dispersed inputs")
        # The first max_n rows of each column, read without caching the whole column: at
        # n = 10^6 caching every input would hold 8 MB per column for 1.6 MB used.
        outs = {}
        for name in outputs if outputs is not None else self.output_names:
            v = self._peek(name)[ok]
            if np.isfinite(v).all():
                outs[name] = _ranked(name, v)
            elif outputs is not None:
                raise ValueError(f"output {name!r} is not finite for every successful sample")
        ins = {name: _ranked(name, self._peek(name)[ok]) for name in names_in}
        ins = with_components(ins, self.directions, lambda name: self._peek(name)[ok])
        return st.rank_correlation(ins, outs)

    # -- plots ------------------------------------------------------------------------------

    def plot_footprint(self, **kwargs: Any) -> Any:
        """Impact footprint with 1/2/3-sigma ellipses and CEP circles (a matplotlib Figure)."""
        from chutesim.plots.mc import plot_footprint

        ok = self.ok
        kwargs.setdefault("aim", self.aim or (0.0, 0.0))
        kwargs.setdefault("aim_label", "aim: " + self.aim_text.split(" (")[0])
        fig = plot_footprint(
            self.column("impact_downrange_m")[ok], self.column("impact_crossrange_m")[ok], **kwargs
        )
        return fig

    def plot_histograms(self, outputs: Sequence[str] | None = None, **kwargs: Any) -> Any:
        """Histograms of outputs (default: the key outputs present) over successful samples."""
        from chutesim.plots.mc import plot_histograms

        names = (
            list(outputs)
            if outputs is not None
            else [o for o in KEY_OUTPUTS if o in self.output_names]
        )
        data = {name: self._ok_values(name) for name in names}
        data = {k: v for k, v in data.items() if v.size} if outputs is None else data
        kwargs.setdefault("labels", {name: output_display(name) for name in data})
        return plot_histograms(data, **kwargs)

    def tornado_outputs(self, output: str | Sequence[str]) -> list[str]:
        """The outputs of a tornado chart (one name or several) as a list, each checked to be
        an output of this study (a ValueError naming the first that is not)."""
        outs = [output] if isinstance(output, str) else list(output)
        unknown = [o for o in outs if o not in self.output_names]
        if unknown:
            raise ValueError(
                f"tornado output {unknown[0]!r} is not an output of this study; outputs are: "
                f"{', '.join(self.output_names)}"
            )
        return outs

    def plot_tornado(
        self, output: str | Sequence[str] = "impact_downrange_m", *, top: int = 15
    ) -> Any:
        """Tornado chart of the rank correlation of every input with ``output`` (or, for a
        sequence of outputs, one chart per output); directions by their north and east
        components (:meth:`sensitivity`)."""
        from chutesim.plots.mc import plot_tornado

        outs = self.tornado_outputs(output)
        labels = {o: output_display(o) for o in outs}
        return plot_tornado(self.sensitivity(outputs=outs), outs, top=top, labels=labels)

    def save_plots(
        self,
        directory: str | Path,
        *,
        tornado_output: str | Sequence[str] = "impact_downrange_m",
        dpi: int = 120,
    ) -> dict[str, Path]:
        """Writes ``footprint.png``, ``histograms.png`` and ``tornado.png`` (the sensitivities
        of ``tornado_output``, one output or several) into ``directory``; returns their
        paths."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        paths = {}
        for name, fig in (
            ("footprint", self.plot_footprint()),
            ("histograms", self.plot_histograms()),
            ("tornado", self.plot_tornado(tornado_output)),
        ):
            p = d / f"{name}.png"
            fig.savefig(p, dpi=dpi)
            paths[name] = p
        return paths

    # -- other views ------------------------------------------------------------------------

    def to_pandas(self) -> Any:
        """A pandas DataFrame of every column (plus ``status_name``, categorical)."""
        try:
            import pandas as pd  # type: ignore[import-untyped,unused-ignore]
        except ImportError as exc:
            raise ImportError(
                "MonteCarloResult.to_pandas() needs pandas, which is not installed: "
                "pip install pandas"
            ) from exc

        df = pd.DataFrame(self.table)
        df["message"] = df["message"].astype(str)
        df.insert(
            2,
            "status_name",
            pd.Categorical.from_codes(df["status"].astype(int), categories=list(STATUS_NAMES)),
        )
        return df

    def summary_table(self, outputs: Sequence[str] | None = None) -> str:
        """A plain-text summary: counts, CEPs and mean/std/p1/p99 of the key outputs."""
        s = self.statistics(ci=())
        lines = [
            f"samples {s['n']}   ok {s['n_ok']}   failed {s['n_failed']}"
            + (
                "   (" + ", ".join(f"{k}: {v}" for k, v in s["failed_by_status"].items()) + ")"
                if s["failed_by_status"]
                else ""
            ),
        ]
        if s["n_kept_out"]:
            codes = ", ".join(f"{k}: {v}" for k, v in s["kept_out_by_warning"].items())
            lines.append(
                f"kept out of the statistics: {s['n_kept_out']} samples that reached the "
                f"ground with a warning that puts the result in doubt ({codes})"
            )
        if self.wall_time_s is not None:
            rate = self.samples_per_s
            lines.append(
                f"wall time {self.wall_time_s:.2f} s"
                + (f"   {rate:,.0f} samples/s" if rate else "")
            )
        aim = s["aim_m"]
        lines.append(
            f"CEP50 {s['cep50_m']:.2f} m   CEP90 {s['cep90_m']:.2f} m   (about the mean impact)"
        )
        if aim is not None:
            lines.append(
                f"CEP50 {s['cep50_aim_m']:.2f} m   CEP90 {s['cep90_aim_m']:.2f} m   "
                f"(about the aim {aim[0]:.1f}, {aim[1]:.1f} m; "
                f"mean miss {s['mean_miss_m']:.2f} m)"
            )
            warn = "warning: " if self.aim_basis == "gust_realisation" else ""
            lines.append(f"{warn}aim: {self.aim_text}")
        names = (
            list(outputs)
            if outputs is not None
            else [o for o in KEY_OUTPUTS if o in self.output_names]
        )
        width = max(len(n) for n in names) if names else 10
        lines.append("")
        lines.append(
            f"{'output':<{width}}  {'unit':<5} {'mean':>12} {'std':>12} {'p1':>12} {'p99':>12}"
        )
        for name in names:
            d = s[name]
            shown = output_display(name)  # as every other view shows it (forces in kN)
            if not d.get("n"):
                lines.append(f"{name:<{width}}  {shown.unit:<5} {'(no data)':>12}")
                continue
            cells = " ".join(shown.format(d[k], 12) for k in ("mean", "std", "p1", "p99"))
            lines.append(f"{name:<{width}}  {shown.unit:<5} {cells}")
        return "\n".join(lines)

    def study(self) -> MonteCarlo:
        """The :class:`MonteCarlo` study that made these results (from the manifest)."""
        return self._study()

    def rerun(self, index: int, **kwargs: Any) -> Any:
        """Re-flies sample ``index`` (see :meth:`MonteCarlo.rerun`; a warning if it is no row
        of these results)."""
        return self.study().rerun(index, n=self.n, **kwargs)

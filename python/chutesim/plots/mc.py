"""Plots of Monte Carlo dispersion results.

Every function builds a :class:`matplotlib.figure.Figure` directly (never
pyplot), so it works headless, under the Agg backend and from worker threads;
nothing is shown. Save the result with ``fig.savefig("footprint.png")``.

The statistics drawn (ellipses, CEP, percentiles) come from
:mod:`chutesim.mc.statistics`, so plots and reports agree by construction.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from chutesim.geo.longitude import is_longitude, unwrap_about_mean
from chutesim.mc import statistics as st
from chutesim.presentation import DISTANCE

if TYPE_CHECKING:  # pragma: no cover - annotations only (this module needs no extension)
    from chutesim.presentation import Display

__all__ = ["plot_footprint", "plot_histograms", "plot_tornado"]


def _root_figure(ax: Axes) -> Figure:
    """The top-level Figure holding ``ax`` (``ax.figure`` may be a SubFigure)."""
    fig = ax.figure
    while not isinstance(fig, Figure):
        fig = fig.figure
    return fig


def _circle(cx: float, cy: float, r: float, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 2.0 * np.pi, n)
    return cx + r * np.cos(t), cy + r * np.sin(t)


def plot_footprint(
    x: np.ndarray,
    y: np.ndarray,
    *,
    aim: Sequence[float] = (0.0, 0.0),
    ellipses: Sequence[float] = (1, 2, 3),
    cep: bool = True,
    ax: Axes | None = None,
    aim_label: str = "aim",
) -> Figure:
    """Impact footprint: scatter of impact points with dispersion ellipses and CEP circles.

    Parameters
    ----------
    x, y:
        Downrange and crossrange impact coordinates, metres (at least 2 samples).
    aim:
        Aim point ``(x0, y0)``, metres, drawn as a marker.
    ellipses:
        ``n_sigma`` of the covariance ellipses to draw (empty: none).
    cep:
        Draw the CEP50 and CEP90 circles about the mean impact point.
    ax:
        Axes to draw into; by default a new Figure with one Axes is created.
    aim_label:
        The aim point's legend label (followed by its miss distance).

    Returns
    -------
    Figure
        The figure holding the axes, a map: north (downrange ``x``) up, east (crossrange
        ``y``) to the right, so artists hold ``(y, x)``. Artists added to the axes: one
        scatter collection; one line per ellipse, two CEP circle lines (if ``cep``), the
        mean-point and aim-point markers; and a legend.
    """
    # Validate here so errors name x / y even when no ellipse or CEP is requested.
    fp = st.footprint_summary(x, y, aim=aim)
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if ax is None:
        fig = Figure(figsize=(8.0, 6.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = _root_figure(ax)

    n = xa.size
    # A map: east (crossrange, y) to the right, north (downrange, x) up; x right and y up
    # was its mirror image.
    ax.scatter(
        ya,
        xa,
        s=6.0 if n <= 2000 else 2.0,
        alpha=min(1.0, max(0.15, math.sqrt(500.0 / n))),
        color="0.35",
        linewidths=0,
        rasterized=n > 5000,
        label=f"impacts (n={n})",
        zorder=1,
    )
    for i, k in enumerate(ellipses):
        e = st.covariance_ellipse(xa, ya, k)
        ex, ey = e.points()
        ax.plot(
            ey,
            ex,
            color=f"C{i % 10}",
            lw=1.5,
            label=f"{e.n_sigma:g}σ ellipse ({e.probability:.1%})",
            zorder=3,
        )
    mx, my = fp["mean_x_m"], fp["mean_y_m"]
    if cep:
        for r, style, name in ((fp["cep50_m"], "--", "CEP50"), (fp["cep90_m"], ":", "CEP90")):
            ax.plot(*_circle(my, mx, r), color="k", ls=style, lw=1.2, label=f"{name} = {r:.3g} m")
    ax.plot(my, mx, ls="none", marker="x", ms=9, mew=2, color="tab:blue", label="mean", zorder=4)
    ax0, ay0 = fp["aim_m"]
    ax.plot(
        ay0,
        ax0,
        ls="none",
        marker="+",
        ms=14,
        mew=2,
        color="tab:red",
        label=f"{aim_label} (miss {fp['mean_miss_m']:.3g} m)",
        zorder=4,
    )

    unit = DISTANCE.unit  # the footprint's distances, as the reports show them
    ax.set_xlabel(f"crossrange y, east [{unit}]")
    ax.set_ylabel(f"downrange x, north [{unit}]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.5, alpha=0.5)
    ax.set_title(f"Impact footprint (n={n})")
    # Outside the axes: never hides impacts, and avoids loc="best" (slow on big scatters).
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize="small")
    return fig


def _axis(d: Display | None, name: str) -> tuple[str, str, float, str]:
    """(title, x label, scale, unit) of an output shown with display ``d`` (None: its raw
    name, unit unknown)."""
    if d is None:
        return name, name, 1.0, ""
    unit = d.unit if d.unit not in ("", "-") else ""
    return d.label, d.axis_label, d.scale, unit


def stat_decimals(lo: float, hi: float) -> int:
    """Decimals that show the spread ``hi - lo`` of an output to 3 significant digits (or,
    with no spread, a value of magnitude ``|hi|`` to 4): one precision for all its values."""
    span = abs(hi - lo)
    if not math.isfinite(span):
        return 0
    if span > 0.0:
        return min(8, max(0, 2 - math.floor(math.log10(span))))
    mag = abs(hi)
    return (
        0
        if mag == 0.0 or not math.isfinite(mag)
        else min(8, max(0, 3 - math.floor(math.log10(mag))))
    )


#: Headroom above the tallest bar of a histogram: its legend sits there, over no bar.
_HEADROOM = 1.6


def plot_histograms(
    outputs: dict[str, np.ndarray],
    *,
    bins: int | str | Sequence[float] = 50,
    labels: Mapping[str, Display] | None = None,
) -> Figure:
    """Grid of histograms, one per output, with mean and p1 / p99 lines.

    Parameters
    ----------
    outputs:
        Output name -> one value per sample.
    bins:
        Passed to :meth:`matplotlib.axes.Axes.hist` (count, rule name or edges).
    labels:
        Output name -> :class:`chutesim.presentation.Display` (words, unit and display scale, e.g.
        N shown as kN); an output without one is titled by its name. ``MonteCarloResult``
        passes the core's names and units (:func:`chutesim.presentation.output_display`).

    Returns
    -------
    Figure
        One Axes per output, in the order of ``outputs``, up to 3 per row, each titled with
        the output's words and its x axis labelled with its unit. Each holds the histogram
        bars and three vertical lines: mean, p1, p99 (in the display unit), keyed in a legend
        above the tallest bar with their unit and one precision (:func:`stat_decimals`).
    """
    if not outputs:
        raise ValueError("outputs: empty (nothing to plot)")
    arrays = {name: st._as_samples(v, f"outputs[{name!r}]") for name, v in outputs.items()}
    n = len(outputs)
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(4.6 * ncols, 3.3 * nrows), layout="constrained")
    for i, (name, values) in enumerate(arrays.items()):
        ax = fig.add_subplot(nrows, ncols, i + 1)
        title, xlabel, scale, unit = _axis((labels or {}).get(name), name)
        shown = np.asarray(values, dtype=float) * scale
        if is_longitude(name) and scale == 1.0:
            # A footprint across +-180 is one clump, not two at the ends of a 360 deg axis.
            unwrapped = unwrap_about_mean(shown)
            if unwrapped is not shown:
                shown, xlabel = unwrapped, f"{xlabel} (continuous across ±180)"
        d = st.describe(shown, percentiles=(1, 99))
        counts, _, _ = ax.hist(shown, bins=bins, color="C0", alpha=0.75)
        dec = stat_decimals(d["p1"], d["p99"])
        u = f" {unit}" if unit else ""
        for key, color, ls, lw in (
            ("mean", "k", "-", 1.5),
            ("p1", "tab:red", "--", 1.0),
            ("p99", "tab:red", ":", 1.0),
        ):
            ax.axvline(d[key], color=color, ls=ls, lw=lw, label=f"{key} {d[key]:.{dec}f}{u}")
        ax.set_ylim(0.0, _HEADROOM * max(float(np.max(counts)), 1.0))
        ax.set_title(title, fontsize="medium")
        ax.set_xlabel(xlabel, fontsize="small")
        ax.set_ylabel("count")
        # At most 5 x ticks, never in offset / scientific notation: labels cannot collide.
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5))
        ax.ticklabel_format(axis="x", style="plain", useOffset=False)
        ax.legend(loc="upper right", fontsize="x-small", handlelength=1.6, framealpha=0.9)
    return fig


def plot_tornado(
    sensitivity: dict[str, dict[str, float]],
    output: str | Sequence[str],
    *,
    top: int = 15,
    labels: Mapping[str, Display] | None = None,
) -> Figure:
    """Tornado chart: rank correlation of each input with one output (or, for a sequence of
    outputs, one chart per output, stacked).

    Parameters
    ----------
    sensitivity:
        ``sensitivity[input_name][output_name]``, as returned by
        :func:`chutesim.mc.statistics.rank_correlation`.
    output:
        The output (or outputs) to show.
    top:
        Show only the ``top`` inputs with the largest ``|correlation|``, per output.
    labels:
        Output name -> :class:`chutesim.presentation.Display`, for the titles (default: the name).

    Returns
    -------
    Figure
        One Axes per output with one horizontal bar per shown input, largest ``|value|`` on
        top (positive red, negative blue), annotated with the value.
    """
    outs = [output] if isinstance(output, str) else list(output)
    if not sensitivity:
        raise ValueError("sensitivity: empty (no inputs)")
    if not outs:
        raise ValueError("output: no output given")
    if int(top) < 1:
        raise ValueError(f"top: must be >= 1, got {top}")
    ranked_by: dict[str, list[tuple[str, float]]] = {}
    for out in outs:
        missing = [name for name, row in sensitivity.items() if out not in row]
        if missing:
            available = sorted({o for row in sensitivity.values() for o in row})
            raise ValueError(
                f"output: {out!r} not in sensitivity for input(s) {missing}; "
                f"available outputs: {available}"
            )
        values = {name: float(row[out]) for name, row in sensitivity.items()}
        bad = [name for name, v in values.items() if not math.isfinite(v)]
        if bad:
            raise ValueError(f"sensitivity: non-finite correlation for input(s) {bad}")
        ranked_by[out] = sorted(values.items(), key=lambda kv: abs(kv[1]), reverse=True)[: int(top)]

    heights = [0.9 + 0.36 * len(r) for r in ranked_by.values()]
    fig = Figure(figsize=(9.0, 0.4 + sum(heights)), layout="constrained")
    axs = fig.subplots(len(outs), 1, squeeze=False, height_ratios=heights)[:, 0]
    for ax, (out, ranked) in zip(axs, ranked_by.items()):
        names = [k for k, _ in ranked][::-1]  # barh draws bottom-up: largest last = on top
        vals = np.array([v for _, v in ranked][::-1])
        bars = ax.barh(names, vals, color=np.where(vals >= 0.0, "tab:red", "tab:blue"))
        ax.bar_label(bars, fmt="%+.2f", padding=3, fontsize="small")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlim(-1.15, 1.15)
        d = (labels or {}).get(out)
        words = d.label if d is not None else out
        ax.set_xlabel(f"Spearman rank correlation with {words}")
        # Left-aligned: long input names make the axes narrow, and a title centred over
        # them would run off the figure.
        ax.set_title(
            f"Sensitivity of {words} (top {len(names)} of {len(sensitivity)} inputs)",
            loc="left",
            fontsize="medium",
        )
        ax.grid(True, axis="x", lw=0.5, alpha=0.5)
    return fig

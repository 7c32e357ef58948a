"""Plots of design studies: sweeps (1-D lines, 2-D contour maps with requirement boundaries)
and Sobol' indices.

Every function builds a :class:`matplotlib.figure.Figure` directly (never pyplot), so it works
headless and from worker threads. A *requirement* is ``(op, value)`` with ``op`` ``"<="`` or
``">="`` (e.g. ``("<=", 22.0)`` for the impact speed): lines draw it as a level with the
violating side shaded, contour maps as a thick contour at that value with the violating region
hatched. Points that did not reach the ground are drawn as red crosses.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from chutesim.flight.trajectory import STAGE_UNITS, SUMMARY_UNITS

if TYPE_CHECKING:  # pragma: no cover
    from chutesim.design.sobol import SobolResult
    from chutesim.design.sweep import SweepResult

__all__ = ["plot_contour", "plot_line", "plot_sobol", "save_sweep_plots"]

#: Outputs drawn by :func:`save_sweep_plots` when none are named (those present).
DEFAULT_OUTPUTS = (
    "impact_speed_mps",
    "impact_downrange_m",
    "apex_alt_m",
    "peak_axial_g",
    "descent.peak_riser_force_n",
)


def _unit(output: str) -> str:
    if output in SUMMARY_UNITS:
        return SUMMARY_UNITS[output]
    return STAGE_UNITS.get(output.rsplit(".", 1)[-1], "")


def _label(output: str) -> str:
    u = _unit(output)
    return f"{output} [{u}]" if u and u != "-" else output


#: Units of a scenario path by the suffix of its last name (the scenario's naming rule);
#: a name without one is a dimensionless number (a Mach number, a scale factor).
_PATH_UNITS = (
    ("_deg", "deg"),
    ("_dps", "deg/s"),
    ("_mps", "m/s"),
    ("_kgm2", "kg m^2"),
    ("_m2", "m^2"),
    ("_m", "m"),
    ("_s", "s"),
    ("_kg", "kg"),
    ("_pa", "Pa"),
    ("_k", "K"),
    ("_n", "N"),
    ("_hz", "Hz"),
)


def param_unit(path: str) -> str:
    """The unit of a swept scenario path, from its name (``-``: dimensionless)."""
    leaf = path.rsplit(".", 1)[-1]
    return next((unit for suffix, unit in _PATH_UNITS if leaf.endswith(suffix)), "-")


def param_label(path: str) -> str:
    """An axis label of a swept parameter: its path and unit, ``release.mach [-]``."""
    return f"{path} [{param_unit(path)}]"


def _check_requirement(req: Any) -> tuple[str, float] | None:
    if req is None:
        return None
    try:
        op, value = req
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"a requirement is (op, value), e.g. ('<=', 22.0); got {req!r}") from None
    if op not in ("<=", ">="):
        raise ValueError(f"a requirement's op must be '<=' or '>=', got {op!r}")
    return str(op), value


def _req_text(output: str, req: tuple[str, float]) -> str:
    u = _unit(output)
    return f"requirement {output} {req[0]} {req[1]:g}" + (f" {u}" if u and u != "-" else "")


def _new_axes(ax: Axes | None, size: tuple[float, float] = (6.4, 4.4)) -> tuple[Figure, Axes]:
    if ax is not None:
        fig = ax.figure
        while not isinstance(fig, Figure):
            fig = fig.figure
        return fig, ax
    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.add_subplot()


def _nearest(values: np.ndarray, target: float | None) -> int:
    if target is None or not np.isfinite(target):
        return len(values) // 2
    return int(np.argmin(np.abs(values - target)))


def _nominal(res: SweepResult) -> dict[str, float | None]:
    nom = res.manifest.get("nominal") or [None] * len(res.params)
    return dict(zip(res.params, nom))


def _slice_text(fixed: Mapping[str, float]) -> str:
    return ", ".join(f"{p} = {v:g}" for p, v in fixed.items())


def _draw_failures(ax: Axes, x: np.ndarray, y: np.ndarray | None = None) -> None:
    if x.size == 0:
        return
    if y is None:
        ax.plot(
            x,
            np.zeros_like(x),
            "x",
            color="red",
            transform=ax.get_xaxis_transform(),
            clip_on=False,
            label=f"did not reach the ground ({x.size})",
        )
    else:
        ax.plot(x, y, "x", color="red", label=f"did not reach the ground ({x.size})")


def _draw_level(ax: Axes, output: str, req: tuple[str, float]) -> None:
    op, value = req
    ax.axhline(value, color="black", lw=1.6, ls="--", label=_req_text(output, req))
    lo, hi = ax.get_ylim()
    lo, hi = min(lo, value), max(hi, value)
    pad = 0.05 * (hi - lo or 1.0)
    lo, hi = lo - pad, hi + pad
    # The violating side to the edge of the axes whatever the final limits (shared axes).
    far = value + (1.0 if op == "<=" else -1.0) * 1e6 * (abs(value) + hi - lo)
    ax.fill_between(
        [0.0, 1.0], value, far, color="red", alpha=0.08, lw=0, transform=ax.get_yaxis_transform()
    )
    ax.set_ylim(lo, hi)


def plot_line(
    res: SweepResult,
    output: str,
    param: str | None = None,
    *,
    requirement: tuple[str, float] | None = None,
    ax: Axes | None = None,
    title: str | None = None,
) -> Figure:
    """``output`` against ``param`` (default: the first parameter).

    A grid sweep draws one line per value of the next parameter (further parameters held at
    the grid value nearest their nominal, named in the title); an ``oat`` sweep the line of
    ``param`` about the nominal (marked); a scattered (``lhs`` / ``sobol`` / ``points``) sweep
    a scatter. ``requirement`` = ``("<=", value)`` or ``(">=", value)``; ``title`` replaces
    the default title ("" for none). A family of more than six lines is keyed by a colour
    bar."""
    req = _check_requirement(requirement)
    param = param or res.params[0]
    if param not in res.params:
        raise KeyError(f"{param!r} is not a parameter of this sweep: {res.params}")
    fig, ax = _new_axes(ax)
    text = f"{output} vs {param}"
    if res.mode == "grid":
        axes = res.axes()
        z = res.grid(output)
        order = res.params
        j = order.index(param)
        nominal = _nominal(res)
        others = [p for p in order if p != param]
        family = others[0] if others else None
        fixed = {p: axes[p][_nearest(axes[p], nominal.get(p))] for p in others[1:]}
        index: list[Any] = []
        for p in order:
            if p == param or p == family:
                index.append(slice(None))
            else:
                index.append(_nearest(axes[p], nominal.get(p)))
        sub = z[tuple(index)]
        if family is not None and order.index(family) < j:
            sub = sub.T  # axis 0: param
        x = axes[param]
        if family is None:
            ax.plot(x, sub, "o-", color="C0", label=output)
        else:
            fv = axes[family]
            colors = _colors(len(fv))
            many = len(fv) > 6
            for k, v in enumerate(fv):
                unit = "" if param_unit(family) == "-" else f" {param_unit(family)}"
                label = None if many else f"{family} = {v:g}{unit}"
                ax.plot(x, sub[:, k], "o-", ms=3, color=colors[k], label=label)
            if many:
                _family_colorbar(fig, ax, family, fv)
        if fixed:
            text += f"\n({_slice_text(fixed)})"
        ok_x = x[np.isnan(sub).all(axis=1)] if sub.ndim == 2 else x[np.isnan(sub)]
        _draw_failures(ax, ok_x)
    elif res.mode == "oat":
        x, y = res.oat(param, output)
        ax.plot(x[np.isfinite(y)], y[np.isfinite(y)], "o-", color="C0", label=output)
        nom = _nominal(res).get(param)
        if nom is not None:
            row0 = float(res[output][0]) if res.ok[0] else np.nan
            ax.plot([nom], [row0], "s", color="black", ms=7, label="nominal")
        _draw_failures(ax, x[~np.isfinite(y)])
        text += " (one at a time about the nominal)"
    else:
        ok = res.ok & np.isfinite(res[output])
        x = res[param]
        ax.plot(x[ok], res[output][ok], ".", color="C0", alpha=0.7, label=f"{res.mode} points")
        _draw_failures(ax, x[~res.ok])
        text += f" ({res.mode}, {res.n} points)"
    if req is not None:
        _draw_level(ax, output, req)
    ax.set_xlabel(param_label(param))
    ax.set_ylabel(_label(output))
    ax.set_title(text if title is None else title, fontsize=10)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best")
    return fig


_CMAP_SPAN = (0.0, 0.9)


def _colors(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(t) for t in np.linspace(*_CMAP_SPAN, max(n, 1))]


def _family_colorbar(fig: Figure, ax: Axes, family: str, values: np.ndarray) -> None:
    """A colour bar keying a family of lines coloured by :func:`_colors`."""
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import ListedColormap, Normalize

    lo, hi = float(values.min()), float(values.max())
    cmap = ListedColormap(colormaps["viridis"](np.linspace(*_CMAP_SPAN, 256)))
    sm = ScalarMappable(norm=Normalize(lo, hi), cmap=cmap)
    fig.colorbar(sm, ax=ax, label=param_label(family))


def plot_contour(
    res: SweepResult,
    output: str,
    x: str | None = None,
    y: str | None = None,
    *,
    requirement: tuple[str, float] | None = None,
    levels: int = 14,
    ax: Axes | None = None,
) -> Figure:
    """A filled contour map of ``output`` over parameters ``x`` and ``y`` (default: the
    first two), contour lines labelled; further parameters of a grid are held at the grid
    value nearest their nominal (named in the title). A scattered sweep of two parameters is
    triangulated; of more, its points are drawn coloured by the output (the others vary too,
    so no contour is drawn through them).
    ``requirement`` = ``(op, value)`` draws the boundary at ``value`` as a thick line and
    hatches the side that violates it."""
    from matplotlib.tri import Triangulation

    req = _check_requirement(requirement)
    if len(res.params) < 2:
        raise ValueError("a contour map needs a sweep of at least two parameters")
    if res.mode == "oat":
        raise ValueError("a one-at-a-time sweep covers lines, not an area: no contour map")
    x = x or res.params[0]
    y = y or next(p for p in res.params if p != x)
    for p in (x, y):
        if p not in res.params:
            raise KeyError(f"{p!r} is not a parameter of this sweep: {res.params}")
    if x == y:
        raise ValueError("x and y must be different parameters")
    if res.mode != "grid" and len(res.params) > 2:
        return _scatter_map(res, output, x, y, req, ax)
    fig, ax = _new_axes(ax, (6.6, 5.0))
    title = output
    if res.mode == "grid":
        axes = res.axes()
        nominal = _nominal(res)
        index: list[Any] = []
        fixed = {}
        for p in res.params:
            if p in (x, y):
                index.append(slice(None))
            else:
                k = _nearest(axes[p], nominal.get(p))
                index.append(k)
                fixed[p] = axes[p][k]
        z = res.grid(output)[tuple(index)]
        if res.params.index(x) < res.params.index(y):
            z = z.T  # rows: y, columns: x
        xx, yy = np.meshgrid(axes[x], axes[y])
        if np.isfinite(z).sum() < 4:
            raise ValueError(f"too few points of {output} reached the ground to draw a map")
        zm = np.ma.masked_invalid(z)
        cf: Any = ax.contourf(xx, yy, zm, levels=levels, cmap="viridis")
        cs: Any = ax.contour(xx, yy, zm, levels=_every_other(cf), colors="white", linewidths=0.6)
        ax.plot(xx.ravel(), yy.ravel(), ".", color="white", ms=1.5, alpha=0.6)
        bad = ~np.isfinite(z)
        _draw_failures_2d(ax, xx[bad], yy[bad])
        if fixed:
            title += f"  ({_slice_text(fixed)})"
        zz = zm

        def draw(*a: Any, **k: Any) -> Any:
            return ax.contour(xx, yy, zz, *a, **k)

        def fill(*a: Any, **k: Any) -> Any:
            return ax.contourf(xx, yy, zz, *a, **k)

    else:
        ok = res.ok & np.isfinite(res[output])
        px, py, pz = res[x][ok], res[y][ok], res[output][ok]
        if pz.size < 4:
            raise ValueError(f"too few points of {output} reached the ground to draw a map")
        # Delaunay in coordinates scaled to the design box, so that parameters of very
        # different units do not give sliver triangles.
        sx, sy = (np.ptp(px) or 1.0), (np.ptp(py) or 1.0)
        topo = Triangulation((px - px.min()) / sx, (py - py.min()) / sy)
        tri = Triangulation(px, py, triangles=topo.triangles)
        cf = ax.tricontourf(tri, pz, levels=levels, cmap="viridis")
        cs = ax.tricontour(tri, pz, levels=_every_other(cf), colors="white", linewidths=0.6)
        ax.plot(px, py, ".", color="white", ms=2, alpha=0.7)
        _draw_failures_2d(ax, res[x][~res.ok], res[y][~res.ok])
        title += f"  ({res.mode}, {res.n} points, triangulated)"

        def draw(*a: Any, **k: Any) -> Any:
            return ax.tricontour(tri, pz, *a, **k)

        def fill(*a: Any, **k: Any) -> Any:
            return ax.tricontourf(tri, pz, *a, **k)

    ax.clabel(cs, fontsize=7, fmt="%.4g")
    fig.colorbar(cf, ax=ax, label=_label(output))
    nominal = _nominal(res)
    nx, ny = nominal.get(x), nominal.get(y)
    if nx is not None and ny is not None:
        ax.plot([nx], [ny], "*", color="white", mec="black", ms=13, label="nominal")
    if req is not None:
        op, value = req
        lv = np.asarray(cf.levels, dtype=float)
        lo, hi = float(np.nanmin(lv)), float(np.nanmax(lv))
        if lo < value < hi:
            bound = draw(levels=[value], colors="red", linewidths=2.4)
            ax.clabel(bound, fmt=lambda v: f"{v:g} {_unit(output)}", fontsize=8)
            span = [value, hi + 1.0] if op == "<=" else [lo - 1.0, value]
            fill(levels=span, colors="none", hatches=["//"])
            from matplotlib.lines import Line2D

            handles, labels = ax.get_legend_handles_labels()
            ax.legend(
                handles=[*handles, Line2D([], [], color="red", lw=2.4)],
                labels=[*labels, _req_text(output, req) + " (hatched: violated)"],
                fontsize=7,
                loc="lower right",
                framealpha=0.9,
            )
        else:
            met = (hi <= value) if op == "<=" else (lo >= value)
            title += f"\n{_req_text(output, req)}: {'met' if met else 'violated'} everywhere"
            ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    elif ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    ax.set_xlabel(param_label(x))
    ax.set_ylabel(param_label(y))
    ax.set_title(title, fontsize=10)
    return fig


def _scatter_map(
    res: SweepResult,
    output: str,
    x: str,
    y: str,
    req: tuple[str, float] | None,
    ax: Axes | None,
) -> Figure:
    """The points of a scattered design of more than two parameters over two of them,
    coloured by ``output``: a contour map would blend the other parameters' effects into
    false structure. Points violating ``req`` are ringed in red."""
    fig, ax = _new_axes(ax, (6.6, 5.0))
    ok = res.ok & np.isfinite(res[output])
    px, py, pz = res[x][ok], res[y][ok], res[output][ok]
    sc = ax.scatter(px, py, c=pz, cmap="viridis", s=28, edgecolors="none")
    fig.colorbar(sc, ax=ax, label=_label(output))
    if req is not None:
        op, value = req
        bad = pz > value if op == "<=" else pz < value
        ax.scatter(
            px[bad], py[bad], s=70, facecolors="none", edgecolors="red", lw=1.2,
            label=f"violates {_req_text(output, req)} ({int(bad.sum())})",
        )  # fmt: skip
    _draw_failures_2d(ax, res[x][~res.ok], res[y][~res.ok])
    nominal = _nominal(res)
    nx, ny = nominal.get(x), nominal.get(y)
    if nx is not None and ny is not None:
        ax.plot([nx], [ny], "*", color="white", mec="black", ms=13, label="nominal")
    others = [p for p in res.params if p not in (x, y)]
    ax.set_title(
        f"{output}  ({res.mode}, {res.n} points; {', '.join(others)} also vary)", fontsize=9
    )
    ax.set_xlabel(param_label(x))
    ax.set_ylabel(param_label(y))
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    return fig


def _panels(res: SweepResult, output: str, req: tuple[str, float] | None) -> Figure:
    """``output`` against each parameter, one panel each (one y scale for an ``oat`` sweep,
    so that the panels compare the parameters' effects)."""
    k = len(res.params)
    cols = 2 if k in (2, 4) else min(k, 3)
    rows = -(-k // cols)
    fig = Figure(figsize=(4.8 * cols, 3.4 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, sharey=res.mode == "oat")
    for i, param in enumerate(res.params):
        plot_line(res, output, param, ax=axes.flat[i], title="")
    for extra in axes.flat[k:]:
        extra.set_visible(False)
    if req is not None:
        # After every panel has its data, so that shared limits cover them all.
        for ax in axes.flat[:k]:
            ax.relim()
            ax.autoscale_view()
        for ax in axes.flat[:k]:
            _draw_level(ax, output, req)
            ax.legend(fontsize=7, loc="best")
    what = "one at a time about the nominal" if res.mode == "oat" else f"{res.mode} sweep"
    fig.suptitle(f"{output}: {what}, {res.n} points", fontsize=11)
    return fig


def _every_other(cf: Any) -> np.ndarray:
    return np.asarray(cf.levels, dtype=float)[::2]


def _draw_failures_2d(ax: Axes, x: np.ndarray, y: np.ndarray) -> None:
    if x.size:
        ax.plot(x, y, "x", color="red", ms=6, label=f"did not reach the ground ({x.size})")


def _file_name(kind: str, output: str) -> str:
    return f"{kind}_{re.sub(r'[^A-Za-z0-9_]+', '_', output)}.png"


def save_sweep_plots(
    res: SweepResult,
    directory: str | Path,
    outputs: Sequence[str] | None = None,
    requirements: Mapping[str, tuple[str, float]] | None = None,
    *,
    dpi: int = 120,
) -> list[Path]:
    """For each output (default: :data:`DEFAULT_OUTPUTS` present): ``line_<output>.png``
    (one panel per parameter for ``oat`` and scattered sweeps) and, for a grid or scattered
    sweep of two or more parameters, ``contour_<output>.png`` over the first two. Returns
    the paths."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    reqs = dict(requirements or {})
    names = list(outputs) if outputs else [o for o in DEFAULT_OUTPUTS if o in res.output_names]
    for o in list(names) + list(reqs):
        if o not in res.output_names:
            raise KeyError(f"{o!r} is not an output of this sweep")
    paths: list[Path] = []
    for o in names:
        req = reqs.get(o)
        if res.mode == "grid" or len(res.params) == 1:
            fig = plot_line(res, o, requirement=req)
        else:
            fig = _panels(res, o, req)
        path = d / _file_name("line", o)
        fig.savefig(path, dpi=dpi)
        paths.append(path)
        if len(res.params) >= 2 and res.mode != "oat":
            try:
                fig = plot_contour(res, o, requirement=req)
            except ValueError:
                continue  # too few successful points for a map of this output
            path = d / _file_name("contour", o)
            fig.savefig(path, dpi=dpi)
            paths.append(path)
    return paths


def plot_sobol(
    res: SobolResult, outputs: Sequence[str] | None = None, *, level_label: bool = True
) -> Figure:
    """Bars of the first-order (S1) and total (ST) indices per parameter with their bootstrap
    intervals, one panel per output."""
    names = list(outputs) if outputs else list(res.first)
    k = len(names)
    # At most two panels a row, each about as wide as its bars need: three outputs of five
    # parameters were one 25-inch strip 3.8 inches high.
    cols = min(k, 2)
    rows = -(-k // cols)
    npar = len(res.params)
    fig = Figure(figsize=(max(5.0, 0.95 * npar + 2.0) * cols, 3.6 * rows), layout="constrained")
    x = np.arange(npar)
    w = 0.38
    for i, o in enumerate(names):
        ax = fig.add_subplot(rows, cols, i + 1)
        s1 = np.array([res.first[o][p] for p in res.params])
        st = np.array([res.total[o][p] for p in res.params])
        e1 = np.array([res.first_ci[o][p] for p in res.params]).T
        et = np.array([res.total_ci[o][p] for p in res.params]).T
        err1 = np.abs(np.vstack([s1 - e1[0], e1[1] - s1]))
        errt = np.abs(np.vstack([st - et[0], et[1] - st]))
        ax.bar(x - w / 2, s1, w, yerr=err1, capsize=3, color="C0", label="first order S1")
        ax.bar(x + w / 2, st, w, yerr=errt, capsize=3, color="C1", label="total ST")
        ax.axhline(0.0, color="black", lw=0.6)
        ax.set_xticks(x, res.params, rotation=25, ha="right", fontsize=8)
        ax.set_ylim(*_sobol_ylim(np.r_[e1[0], et[0]], np.r_[e1[1], et[1]]))
        ax.set_ylabel("Sobol' index")
        pct = round(res.level * 100)
        ax.set_title(
            f"{o}  (n = {res.n_used[o]}"
            + (f", {pct}% bootstrap intervals)" if level_label else ")"),
            fontsize=9,
        )
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=7)
    return fig


def _sobol_ylim(lo: np.ndarray, hi: np.ndarray) -> tuple[float, float]:
    """[0, 1] and a margin, widened to hold every interval's whisker (an estimate near 1
    has an interval above it: the whisker was clipped at 1.05)."""
    lo_f, hi_f = lo[np.isfinite(lo)], hi[np.isfinite(hi)]
    bottom = min(-0.05, float(lo_f.min()) - 0.02) if lo_f.size else -0.05
    top = max(1.05, float(hi_f.max()) + 0.03) if hi_f.size else 1.05
    return bottom, top

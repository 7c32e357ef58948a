"""Plots of one trajectory (and overlays of others, or of measured data).

Every function builds a :class:`matplotlib.figure.Figure` directly (never pyplot), so it works
headless, under the Agg backend and from threads; nothing is shown. Save a figure with
``fig.savefig("x.png")`` or write the standard set with :func:`save_all`.

Conventions (see :mod:`chutesim.presentation`): riser force in kN, as in the summary; the axial
acceleration drawn as the **axial deceleration** ``-axial_g`` (positive while the forebody
slows), the sign of the summary's "peak axial deceleration"; speed is the inertial speed |V|
(airspeed is drawn beside it when a wind makes them differ); dynamic pressure in kPa on a log
scale (tens of kPa at release, tenths in the descent). Paths over the ground are drawn to scale
(equal axes), never stretched; the ground track is a map, north up and east to the right. The
canopy's channels (its angles, drag area, riser force) are not drawn while no canopy is
attached, and break at each change of stage: no line joins two canopies.

Time histories carry the trajectory's events as numbered tags above the plotting area (never
over a curve) on dotted vertical lines, keyed below the figure (``1 stage1_line_stretch
0.700 s``, ...); the paths mark them with the same numbers. Panels whose data are zero
throughout (yaw and roll in a planar flight) are not drawn; the figure says which.

``others`` overlays more data: a sequence of ``(label, obj)`` where ``obj`` is a
:class:`~chutesim.flight.trajectory.Trajectory`, a :class:`~chutesim.flight.compare.Measured`,
or any mapping / object with a time (``t_s``, ``t`` or ``time``) and channels by chutesim name
(``obj["alt_m"]``, SI units); channels it lacks are skipped::

    t9 = chutesim.simulate(s, model="9dof")
    t12 = chutesim.simulate(s, model="12dof")
    fig = plot_comparison_set(t9, others=[("12-DOF", t12)], label="9-DOF")
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from chutesim.presentation import Display, channel_display

if TYPE_CHECKING:  # pragma: no cover - annotations only: trajectory imports this module
    from chutesim.flight.trajectory import Trajectory

__all__ = [
    "CANOPY_CHANNELS",
    "PNG_NAMES",
    "by_canopy",
    "event_groups",
    "mark_events",
    "plot_attitude",
    "plot_canopy",
    "plot_comparison_set",
    "plot_flight",
    "plot_flight_path",
    "plot_loads",
    "save_all",
]

Others = Optional[Sequence[tuple[str, Any]]]

#: File names written by :func:`save_all`, by plot.
PNG_NAMES: dict[str, str] = {
    "comparison_set": "trajectory.png",
    "flight_path": "flight_path.png",
    "flight": "flight.png",
    "attitude": "attitude.png",
    "canopy": "canopy.png",
    "loads": "loads.png",
}

_TIME_LABEL = "time since release [s]"
_GROUND = "#e8dcc8"
#: Height of the ground-track map at most, inches (a straight flight's map is square).
_TRACK_MAX_IN = 5.0

#: Channels of the attached canopy and its riser. The core's ``stage`` channel is -1 while
#: no canopy is attached (before the first line stretch): they are not drawn there (the core
#: gives them as 0), nor is a line drawn from one canopy's values to the next one's at a
#: change of stage (a cut-away).
CANOPY_CHANNELS = frozenset(
    {
        "sigma_deg",
        "eta_deg",
        "xi_deg",
        "sigma_dot_dps",
        "eta_dot_dps",
        "xi_dot_dps",
        "swing_deg",
        "canopy_downrange_m",
        "canopy_crossrange_m",
        "canopy_alt_m",
        "canopy_mach",
        "canopy_q_pa",
        "canopy_alpha_deg",
        "drag_area_m2",
        "inflation_fraction",
        "riser_force_n",
        "riser_strain",
        *(f"canopy{k}_{q}" for k in range(4) for q in ("drag_area_m2", "riser_force_n")),
    }
)


def _display(channel: str) -> Display:
    """The channel's display; dynamic pressure in kPa (tens of kPa at release, a few tenths
    in the descent: Pa ticks read as 60000)."""
    d = channel_display(channel)
    if channel in ("q_pa", "canopy_q_pa") and d.unit == "Pa":
        return Display(d.name, d.label, "kPa", d.scale * 1e-3)
    return d


def by_canopy(t: Any, y: Any, stage: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)`` of a canopy channel to draw: NaN where no canopy is attached (``stage``
    < 0) and a NaN point inserted at each change of ``stage``, so that no line joins the
    values of two canopies."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    st = np.asarray(stage, dtype=float)
    y = np.where(st < 0, np.nan, y)
    cut = np.flatnonzero(np.diff(st) != 0) + 1
    return np.insert(t, cut, t[cut]), np.insert(y, cut, np.nan)


def _drawn(obj: Any, channel: str, t: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)`` as drawn: a canopy channel of an object with a ``stage`` channel is broken
    by canopy (:func:`by_canopy`)."""
    if channel in CANOPY_CHANNELS:
        stage = _series(obj, "stage")
        if stage is not None and stage[1].shape == np.shape(y):
            return by_canopy(t, y, stage[1])
    return np.asarray(t, dtype=float), np.asarray(y, dtype=float)


def _is_trajectory(obj: Any) -> bool:
    """A chutesim Trajectory (checked by its shape, so that this module need not import
    :mod:`chutesim.flight.trajectory`, which imports it)."""
    return hasattr(obj, "events") and hasattr(obj, "channels") and hasattr(obj, "t")


def _series(obj: Any, channel: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(t, y) of ``channel`` in ``obj`` (SI), or None if it lacks the channel."""
    if _is_trajectory(obj):
        return (obj.t, obj[channel]) if channel in obj.channels else None
    as_channels = getattr(obj, "as_channels", None)  # compare.Measured
    if callable(as_channels):
        data = as_channels()
        return (data["t_s"], data[channel]) if channel in data else None
    t = None
    for name in ("t_s", "t", "time"):
        try:
            t = obj[name] if isinstance(obj, Mapping) else getattr(obj, name, None)
        except (KeyError, IndexError):
            t = None
        if t is not None:
            break
    if t is None:
        return None
    try:
        y = obj[channel]
    except (KeyError, IndexError, TypeError):
        return None
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.shape != y.shape:
        return None
    return t, y


# ---------------------------------------------------------------------------------------------
# Events


@dataclass(frozen=True)
class EventGroup:
    """Events at one time (after the aircraft release at t = 0), numbered from 1."""

    number: int
    t_s: float
    names: tuple[str, ...]

    @property
    def text(self) -> str:
        return " + ".join(self.names)


def event_groups(traj: Trajectory) -> list[EventGroup]:
    """The trajectory's events after release, simultaneous ones grouped, numbered 1, 2, ..."""
    groups: list[tuple[float, list[str]]] = []
    for ev in traj.events:
        if ev.kind == "release" and ev.t_s == 0.0:
            continue
        if groups and abs(groups[-1][0] - ev.t_s) < 1e-9:
            groups[-1][1].append(ev.name)
        else:
            groups.append((ev.t_s, [ev.name]))
    return [EventGroup(k + 1, t, tuple(n)) for k, (t, n) in enumerate(groups)]


def event_key(traj: Trajectory) -> list[str]:
    """One line per event group: ``1  stage1_line_stretch  t = 0.700 s``."""
    return [f"{g.number}  {g.text}  t = {g.t_s:.3f} s" for g in event_groups(traj)]


def _tag_positions(groups: Sequence[EventGroup], span: float) -> list[tuple[float, str]]:
    """Tags ``(t, "1")``; groups closer than 2.5 % of the time span share one tag ("2,3")."""
    out: list[tuple[list[float], list[str]]] = []
    for g in groups:
        if out and span > 0 and g.t_s - out[-1][0][-1] < 0.025 * span:
            out[-1][0].append(g.t_s)
            out[-1][1].append(str(g.number))
        else:
            out.append(([g.t_s], [str(g.number)]))
    return [(float(np.mean(ts)), ",".join(ns)) for ts, ns in out]


def mark_events(ax: Axes, traj: Trajectory, labels: bool = True) -> None:
    """Draws the trajectory's events on a time axis as dotted vertical lines, with their
    numbers (see :func:`event_key`) just above the plotting area if ``labels``."""
    groups = event_groups(traj)
    for g in groups:
        ax.axvline(g.t_s, color="0.5", lw=0.8, ls=":", zorder=0.5)
    if not labels or not groups:
        return
    t = np.asarray(traj.t, dtype=float)
    span = float(t[-1] - t[0]) if t.size > 1 else 1.0
    for x, text in _tag_positions(groups, span):
        ax.text(
            x,
            1.0,
            text,
            transform=ax.get_xaxis_transform(),
            ha="center",
            va="bottom",
            fontsize=7,
            color="0.25",
            clip_on=False,
            bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "0.6"},
        )


def _event_legend(fig: Figure, traj: Trajectory) -> None:
    """The key of the event numbers, as a legend below the axes."""
    lines = event_key(traj)
    if not lines:
        return
    handles = [Line2D([], [], ls="none") for _ in lines]
    fig.legend(
        handles,
        lines,
        loc="outside lower center",
        ncols=min(len(lines), 3),
        fontsize=8,
        handlelength=0,
        handletextpad=0,
        frameon=False,
        title="events",
        title_fontsize=8,
    )


# ---------------------------------------------------------------------------------------------
# Panels


@dataclass(frozen=True)
class Panel:
    """One time-history panel: channels drawn (first solid, then dashed ...) and its y label
    (default: the first channel's)."""

    channels: tuple[str, ...]
    ylabel: str | None = None
    event_labels: bool = True
    log: bool = False

    def label(self) -> str:
        text = self.ylabel or _display(self.channels[0]).axis_label
        return text + ", log scale" if self.log else text


#: Dynamic pressure on a log scale: the descent's few tenths of a kPa read beside the tens
#: of kPa at release.
Q_PANEL = Panel(("q_pa",), log=True)


def _all_zero(traj: Trajectory, panel: Panel, others: Others) -> bool:
    """Whether every series the panel would draw is zero throughout (or absent)."""
    for ch in panel.channels:
        series = [traj[ch]] if ch in traj.channels else []
        for _, obj in others or ():
            s = _series(obj, ch)
            if s is not None:
                series.append(s[1])
        for y in series:
            y = np.asarray(y, dtype=float)
            if np.any((y != 0.0) & ~np.isnan(y)):
                return False
    return True


def _history(ax: Axes, traj: Trajectory, panel: Panel, label: str, others: Others) -> None:
    """Draws the panel's channels vs time for the trajectory and the overlays."""
    styles = ["-", "--", "-.", ":"]
    several = len(panel.channels) > 1
    for k, ch in enumerate(panel.channels):
        if ch not in traj.channels:
            continue
        d = _display(ch)
        suffix = f" {d.label}" if several else ""
        t, y = _drawn(traj, ch, traj.t, d.values(traj[ch]))
        # Several channels of one trajectory alone: a colour each (the canopies of a cluster).
        color = f"C{k}" if several and not others else "C0"
        ax.plot(t, y, ls=styles[k % 4], color=color, lw=1.4, label=f"{label}{suffix}")
        for j, (olabel, obj) in enumerate(others or ()):
            s = _series(obj, ch)
            if s is None:
                continue
            color = f"C{j + 1}"
            t, y = _drawn(obj, ch, s[0], d.values(s[1]))
            if _is_trajectory(obj):
                ax.plot(t, y, ls=styles[k % 4], color=color, lw=1.1, label=f"{olabel}{suffix}")
            else:
                ax.plot(t, y, ls="none", marker=".", ms=2.5, color=color, label=f"{olabel}{suffix}")
    ax.set_xlabel(_TIME_LABEL)
    ax.set_ylabel(panel.label())
    if panel.log:
        _log_axis(ax)
    ax.grid(True, alpha=0.3)
    mark_events(ax, traj, labels=panel.event_labels)
    if others or several:
        ax.legend(fontsize=7, loc="best")


def _log_axis(ax: Axes) -> None:
    """A log y axis labelled in plain numbers (0.1, 1, 10, 100), values <= 0 left out."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    ax.set_yscale("log", nonpositive="mask")
    ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())


def _differs(traj: Trajectory, a: str, b: str) -> bool:
    if a not in traj.channels or b not in traj.channels:
        return False
    x, y = np.asarray(traj[a]), np.asarray(traj[b])
    scale = max(1.0, float(np.nanmax(np.abs(x))) if x.size else 1.0)
    return bool(x.size) and float(np.nanmax(np.abs(x - y))) > 1e-6 * scale


def _speed_panel(traj: Trajectory) -> Panel:
    """Inertial speed; with airspeed beside it when a wind makes them differ."""
    unit = channel_display("speed_mps").unit
    if _differs(traj, "speed_mps", "airspeed_mps"):
        return Panel(("speed_mps", "airspeed_mps"), f"speed: inertial |V| and airspeed [{unit}]")
    return Panel(("speed_mps",), f"inertial speed |V| (= airspeed: no wind) [{unit}]")


def _grid(
    traj: Trajectory,
    panels: Sequence[Panel | str],
    label: str | None,
    others: Others,
    what: str,
    *,
    width: float = 11.0,
) -> Figure:
    """A figure of the panels (a channel's name: its panel) whose data are not all zero,
    sharing the time axis; the others are named in the title."""
    every = [Panel((p,)) if isinstance(p, str) else p for p in panels]
    shown = [p for p in every if not _all_zero(traj, p, others)]
    dropped = [p for p in every if p not in shown]
    n = max(1, len(shown))
    ncols = 2 if n >= 4 else 1
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(width, 2.7 * nrows + 1.6), layout="constrained")
    axs = np.atleast_1d(fig.subplots(nrows, ncols, sharex=True, squeeze=False)).ravel()
    lab = _label(traj, label)
    for ax, panel in zip(axs, shown):
        _history(ax, traj, panel, lab, others)
    for ax in axs[len(shown) :]:
        ax.set_visible(False)
    for i, ax in enumerate(axs[: len(shown)]):
        if i < len(shown) - ncols:
            ax.set_xlabel("")
    note = ""
    if dropped:
        names = ", ".join(channel_display(p.channels[0]).label for p in dropped)
        note = f"\nnot drawn, zero throughout: {names}"
    _title(fig, traj, what + note)
    _event_legend(fig, traj)
    return fig


def _title(fig: Figure, traj: Trajectory, what: str) -> None:
    status = "" if traj.ok else f" — status {traj.status}"
    head, _, rest = what.partition("\n")
    fig.suptitle(
        f"{traj.name} ({traj.model}): {head}{status}" + (f"\n{rest}" if rest else ""), fontsize=11
    )


def _label(traj: Trajectory, label: str | None) -> str:
    return label if label is not None else f"chutesim {traj.model}"


# ---------------------------------------------------------------------------------------------
# Paths over the ground, to scale


def _span_limits(lo: float, hi: float, pad: float) -> tuple[float, float]:
    return lo - pad, hi + pad


def _scaled_limits(
    x: np.ndarray, y: np.ndarray, *, ground: bool, min_ratio: float = 0.12, max_ratio: float = 1.0
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Limits with equal metres on both axes whose height/width ratio lies in
    [min_ratio, max_ratio]: the shorter side is widened (altitude upward from the ground with
    ``ground``, otherwise about its middle), never the data squeezed."""
    xs, ys = x[np.isfinite(x)], y[np.isfinite(y)]
    x0, x1 = (float(xs.min()), float(xs.max())) if xs.size else (0.0, 1.0)
    y0, y1 = (float(ys.min()), float(ys.max())) if ys.size else (0.0, 1.0)
    if ground:
        y0 = min(y0, 0.0)
    w = max(x1 - x0, 1.0)
    h = max(y1 - y0, 1e-9)
    pad = 0.04 * max(w, h)
    x0, x1 = _span_limits(x0, x1, pad)
    y0, y1 = (y0 - 0.5 * pad, y1 + pad) if ground else _span_limits(y0, y1, pad)
    w, h = x1 - x0, y1 - y0
    if h < min_ratio * w:
        extra = min_ratio * w - h
        y0, y1 = (y0, y1 + extra) if ground else (y0 - extra / 2, y1 + extra / 2)
    elif h > max_ratio * w:
        extra = h / max_ratio - w
        x0, x1 = x0 - extra / 2, x1 + extra / 2
    return (x0, x1), (y0, y1)


def _path_panel(
    ax: Axes,
    traj: Trajectory,
    ych: str,
    label: str,
    others: Others,
    *,
    xlim: tuple[float, float] | None = None,
    xch: str = "downrange_m",
) -> None:
    """``ych`` against ``xch`` (downrange), to scale, with the events numbered along the
    path."""
    ground = ych == "alt_m"
    x, y = np.asarray(traj[xch]), np.asarray(traj[ych])
    ax.plot(x, y, color="C0", lw=1.4, label=label)
    for j, (olabel, obj) in enumerate(others or ()):
        xs, ys = _series(obj, xch), _series(obj, ych)
        if xs is None or ys is None:
            continue
        if _is_trajectory(obj):
            ax.plot(xs[1], ys[1], color=f"C{j + 1}", lw=1.1, label=olabel)
        else:
            ax.plot(xs[1], ys[1], ls="none", marker=".", ms=2.5, color=f"C{j + 1}", label=olabel)
    ax.plot([x[0]], [y[0]], marker="s", ms=4, color="k", zorder=3)
    ax.annotate(
        "release", (x[0], y[0]), xytext=(4, 4), textcoords="offset points", fontsize=7, color="0.3"
    )
    for g in event_groups(traj):
        x0, y0 = traj.interp(xch, g.t_s), traj.interp(ych, g.t_s)
        if not (math.isfinite(x0) and math.isfinite(y0)):
            continue
        ax.plot([x0], [y0], marker="o", ms=4, color="k", zorder=3)
        ax.annotate(
            str(g.number),
            (x0, y0),
            xytext=(5, 5),
            textcoords="offset points",
            fontsize=7,
            color="0.25",
            bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "0.6"},
        )
    xl, yl = _scaled_limits(x, y, ground=ground)
    if xlim is not None:
        xl = xlim
        _, yl = _scaled_limits(np.array(xlim), y, ground=ground)
    ax.set_xlim(*xl)
    ax.set_ylim(*yl)
    ax.set_aspect("equal", adjustable="box")
    if ground:
        ax.add_artist(
            Rectangle(
                (0.0, yl[0]),
                1.0,
                -yl[0],
                transform=ax.get_yaxis_transform(),
                facecolor=_GROUND,
                edgecolor="none",
                zorder=0,
            )
        )
        ax.axhline(0.0, color="0.45", lw=0.8, zorder=0.6)
    ax.set_xlabel(channel_display(xch).axis_label)
    ax.set_ylabel(channel_display(ych).axis_label)
    ax.grid(True, alpha=0.3)
    if others:
        ax.legend(fontsize=7, loc="best")


def plot_comparison_set(
    traj: Trajectory, *, others: Others = None, label: str | None = None
) -> Figure:
    """The seed paper's comparison set: inertial speed, dynamic pressure and axial
    deceleration histories (top row), and the trajectory, altitude against downrange drawn to
    scale (bottom)."""
    fig = Figure(figsize=(14, 8), layout="constrained")
    gs = fig.add_gridspec(2, 3, height_ratios=[1.15, 1.0])
    lab = _label(traj, label)
    top = [fig.add_subplot(gs[0, k]) for k in range(3)]
    _history(top[0], traj, _speed_panel(traj), lab, others)
    _history(top[1], traj, Q_PANEL, lab, others)
    _history(top[2], traj, Panel(("axial_g",)), lab, others)
    _path_panel(fig.add_subplot(gs[1, :]), traj, "alt_m", lab, others)
    _title(fig, traj, "velocity, dynamic pressure, axial deceleration, trajectory (to scale)")
    _event_legend(fig, traj)
    return fig


def plot_flight_path(
    traj: Trajectory, *, others: Others = None, label: str | None = None
) -> Figure:
    """The path over the ground, to scale: the side view (altitude against downrange) above
    the ground track as a map (north up, east to the right: downrange is north, crossrange
    east), with the impact point's drift."""
    lab = _label(traj, label)
    x = np.asarray(traj["downrange_m"])
    (x0, x1), (a0, a1) = _scaled_limits(x, np.asarray(traj["alt_m"]), ground=True)
    (e0, e1), (n0, n1) = _scaled_limits(
        np.asarray(traj["crossrange_m"]), x, ground=False, min_ratio=0.25
    )
    side_in = 9.6 * (a1 - a0) / (x1 - x0)  # the side view spans the width (about 9.6 in)
    track_in = min(_TRACK_MAX_IN, 9.6 * (n1 - n0) / (e1 - e0))
    fig = Figure(figsize=(11, 1.8 + side_in + track_in + 1.6), layout="constrained")
    axs = fig.subplots(2, 1, height_ratios=[side_in, track_in])
    _path_panel(axs[0], traj, "alt_m", lab, others, xlim=(x0, x1))
    _path_panel(axs[1], traj, "downrange_m", lab, others, xch="crossrange_m")
    axs[1].set_xlim(e0, e1)
    axs[1].set_ylim(n0, n1)
    axs[1].set_xlabel("crossrange, east [m]")
    axs[1].set_ylabel("downrange, north [m]")
    axs[0].set_title("side view", fontsize=9, loc="left")
    axs[1].set_title("ground track, a map: north up, east right", fontsize=9, loc="left")
    s = traj.summary()
    drift = ""
    if math.isfinite(s["impact_downrange_m"]):
        drift = (
            f": impact {s['impact_downrange_m']:.1f} m downrange, "
            f"{s['impact_crossrange_m']:.1f} m crossrange"
        )
    _title(fig, traj, "flight path to scale" + drift)
    _event_legend(fig, traj)
    return fig


# ---------------------------------------------------------------------------------------------
# Time histories


def plot_flight(traj: Trajectory, *, others: Others = None, label: str | None = None) -> Figure:
    """Flight condition against time: altitude, Mach number, flight-path angle and dynamic
    pressure."""
    panels: list[Panel | str] = ["alt_m", "mach", "flight_path_deg", Q_PANEL]
    return _grid(traj, panels, label, others, "altitude, Mach, flight-path angle, dynamic pressure")


def plot_attitude(traj: Trajectory, *, others: Others = None, label: str | None = None) -> Figure:
    """Forebody attitude: pitch θ, yaw ψ, roll φ and angle of attack α (with total α); panels
    zero throughout are left out."""
    deg = channel_display("alpha_deg").unit
    panels: list[Panel | str] = [
        "theta_deg",
        "psi_deg",
        "phi_deg",
        Panel(("alpha_deg", "alpha_total_deg"), f"angle of attack [{deg}]"),
    ]
    return _grid(traj, panels, label, others, "forebody attitude")


def plot_canopy(traj: Trajectory, *, others: Others = None, label: str | None = None) -> Figure:
    """Canopy orientation relative to the forebody: yaw σ, pitch η, relative roll ξ, and the
    swing angle from the trailing position; panels zero throughout are left out."""
    panels = ["sigma_deg", "eta_deg", "xi_deg", "swing_deg"]
    return _grid(traj, panels, label, others, "canopy angles")


def cluster_canopies(traj: Trajectory) -> int:
    """How many canopies the trajectory's largest cluster has (1: no cluster flew): the
    per-canopy channels that are not zero throughout."""
    n = 1
    for k in range(1, 4):
        ch = f"canopy{k}_drag_area_m2"
        if ch in traj.channels and np.any(np.asarray(traj[ch], dtype=float) != 0.0):
            n = k + 1
    return n


def plot_loads(traj: Trajectory, *, others: Others = None, label: str | None = None) -> Figure:
    """Loads: riser force (kN), canopy drag area and axial deceleration histories; for a
    trajectory that flew a cluster, each canopy's drag area and riser force too."""
    panels: list[Panel | str] = [
        "riser_force_n",
        Panel(("drag_area_m2",), event_labels=False),
        Panel(("axial_g",), event_labels=False),
    ]
    n = cluster_canopies(traj)
    if n > 1:
        for q, what in (("drag_area_m2", "drag area CdS"), ("riser_force_n", "riser force")):
            unit = channel_display(f"canopy0_{q}").unit
            chans = tuple(f"canopy{k}_{q}" for k in range(n))
            panels.append(Panel(chans, f"each canopy's {what} [{unit}]", event_labels=False))
    return _grid(traj, panels, label, others, "loads", width=9.0)


#: The plot of each :data:`PNG_NAMES` key.
PLOTS = {
    "comparison_set": plot_comparison_set,
    "flight_path": plot_flight_path,
    "flight": plot_flight,
    "attitude": plot_attitude,
    "canopy": plot_canopy,
    "loads": plot_loads,
}


def save_all(
    traj: Trajectory,
    directory: str | Path,
    *,
    others: Others = None,
    label: str | None = None,
    dpi: int = 110,
) -> list[Path]:
    """Writes the :data:`PNG_NAMES` figures (``trajectory.png`` is the comparison set) into
    ``directory`` (created if needed); returns their paths."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for key, make in PLOTS.items():
        fig = make(traj, others=others, label=label)
        path = out / PNG_NAMES[key]
        fig.savefig(path, dpi=dpi)
        paths.append(path)
    return paths

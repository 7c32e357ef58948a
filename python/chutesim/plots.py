"""Plots of one trajectory (and overlays of others, or of measured data).

Every function builds a :class:`matplotlib.figure.Figure` directly (never pyplot), so it works
headless, under the Agg backend and from threads; nothing is shown. Save a figure with
``fig.savefig("x.png")`` or write the standard set with :func:`save_all`.

Time histories carry the trajectory's events as labelled vertical lines (line stretch, stage
release, impact). ``others`` overlays more data: a sequence of ``(label, obj)`` where ``obj`` is
a :class:`~chutesim.trajectory.Trajectory`, a :class:`~chutesim.compare.Measured`, or any
mapping / object with a time (``t_s``, ``t`` or ``time``) and channels by chutesim name
(``obj["alt_m"]``); channels it lacks are skipped::

    t9 = chutesim.simulate(s, model="9dof")
    t12 = chutesim.simulate(s, model="12dof")
    fig = plot_comparison_set(t9, others=[("12-DOF", t12)], label="9-DOF")
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

if TYPE_CHECKING:  # pragma: no cover - annotations only: trajectory imports this module
    from .trajectory import Trajectory

__all__ = [
    "PNG_NAMES",
    "plot_attitude",
    "plot_canopy",
    "plot_comparison_set",
    "plot_loads",
    "save_all",
]

Others = Optional[Sequence[tuple[str, Any]]]

#: File names written by :func:`save_all`, by plot.
PNG_NAMES: dict[str, str] = {
    "comparison_set": "trajectory.png",
    "attitude": "attitude.png",
    "canopy": "canopy.png",
    "loads": "loads.png",
}

_LABELS: dict[str, str] = {
    "speed_mps": "speed",
    "airspeed_mps": "airspeed",
    "q_pa": "dynamic pressure q",
    "axial_g": "axial acceleration",
    "alt_m": "altitude",
    "downrange_m": "downrange",
    "theta_deg": "pitch θ",
    "psi_deg": "yaw ψ",
    "phi_deg": "roll φ",
    "alpha_deg": "angle of attack α",
    "alpha_total_deg": "total angle of attack",
    "sigma_deg": "canopy yaw σ",
    "eta_deg": "canopy pitch η",
    "xi_deg": "canopy relative roll ξ",
    "swing_deg": "canopy swing from trailing",
    "riser_force_n": "riser force",
    "drag_area_m2": "canopy drag area CdS",
    "canopy_q_pa": "canopy dynamic pressure",
}


def _is_trajectory(obj: Any) -> bool:
    """A chutesim Trajectory (checked by its shape, so that this module need not import
    :mod:`chutesim.trajectory`, which imports it)."""
    return hasattr(obj, "events") and hasattr(obj, "channels") and hasattr(obj, "t")


def _series(obj: Any, channel: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(t, y) of ``channel`` in ``obj``, or None if it lacks the channel."""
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


def _ylabel(traj: Trajectory, channel: str) -> str:
    unit = traj.units.get(channel, "")
    return f"{_LABELS.get(channel, channel)} [{unit}]" if unit else _LABELS.get(channel, channel)


def _event_groups(traj: Trajectory) -> list[tuple[float, str]]:
    """Event times (after release at t = 0) with the names of the events at each."""
    groups: list[tuple[float, list[str]]] = []
    for ev in traj.events:
        if ev.kind == "release" and ev.t_s == 0.0:
            continue
        if groups and abs(groups[-1][0] - ev.t_s) < 1e-9:
            groups[-1][1].append(ev.name)
        else:
            groups.append((ev.t_s, [ev.name]))
    return [(t, " / ".join(names)) for t, names in groups]


def mark_events(ax: Axes, traj: Trajectory, labels: bool = True) -> None:
    """Draws the trajectory's events on a time axis as labelled vertical lines."""
    for t, text in _event_groups(traj):
        ax.axvline(t, color="0.5", lw=0.8, ls=":", zorder=0.5)
        if labels:
            ax.text(
                t,
                0.98,
                f" {text}",
                transform=ax.get_xaxis_transform(),
                rotation=90,
                va="top",
                ha="right",
                fontsize=7,
                color="0.35",
            )


def _history(
    ax: Axes,
    traj: Trajectory,
    channels: Sequence[str],
    label: str,
    others: Others,
    event_labels: bool = True,
) -> None:
    """Draws channels vs time for the trajectory and the overlays."""
    styles = ["-", "--", "-.", ":"]
    for k, ch in enumerate(channels):
        if ch not in traj.channels:
            continue
        suffix = f" {_LABELS.get(ch, ch)}" if len(channels) > 1 else ""
        ax.plot(traj.t, traj[ch], ls=styles[k % 4], color="C0", lw=1.4, label=f"{label}{suffix}")
        for j, (olabel, obj) in enumerate(others or ()):
            s = _series(obj, ch)
            if s is None:
                continue
            color = f"C{j + 1}"
            if _is_trajectory(obj):
                ax.plot(*s, ls=styles[k % 4], color=color, lw=1.1, label=f"{olabel}{suffix}")
            else:
                ax.plot(*s, ls="none", marker=".", ms=2.5, color=color, label=f"{olabel}{suffix}")
    ax.set_xlabel("time since release [s]")
    ax.set_ylabel(_ylabel(traj, channels[0]))
    ax.grid(True, alpha=0.3)
    mark_events(ax, traj, labels=event_labels)
    if others or len(channels) > 1:
        ax.legend(fontsize=7, loc="best")


def _trajectory_panel(ax: Axes, traj: Trajectory, label: str, others: Others) -> None:
    ax.plot(traj["downrange_m"], traj["alt_m"], color="C0", lw=1.4, label=label)
    for j, (olabel, obj) in enumerate(others or ()):
        x, z = _series(obj, "downrange_m"), _series(obj, "alt_m")
        if x is None or z is None:
            continue
        if _is_trajectory(obj):
            ax.plot(x[1], z[1], color=f"C{j + 1}", lw=1.1, label=olabel)
        else:
            ax.plot(x[1], z[1], ls="none", marker=".", ms=2.5, color=f"C{j + 1}", label=olabel)
    for t, text in _event_groups(traj):
        x0, z0 = traj.interp("downrange_m", t), traj.interp("alt_m", t)
        ax.plot([x0], [z0], marker="o", ms=4, color="k", zorder=3)
        ax.annotate(
            text,
            (x0, z0),
            xytext=(4, 4),
            textcoords="offset points",
            fontsize=7,
            color="0.3",
        )
    ax.set_xlabel("downrange [m]")
    ax.set_ylabel("altitude above ground [m]")
    ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    ax.grid(True, alpha=0.3)
    if others:
        ax.legend(fontsize=7, loc="best")


def _outer(axs: Any) -> None:
    """Drops the x labels of all but the bottom row (shared time axis)."""
    rows = np.atleast_2d(np.asarray(axs, dtype=object).reshape(len(axs), -1))
    for ax in np.ravel(rows[:-1]):
        ax.set_xlabel("")


def _title(fig: Figure, traj: Trajectory, what: str) -> None:
    status = "" if traj.ok else f" — status {traj.status}"
    fig.suptitle(f"{traj.name} ({traj.model}): {what}{status}", fontsize=11)


def _label(traj: Trajectory, label: str | None) -> str:
    return label if label is not None else f"chutesim {traj.model}"


def plot_comparison_set(
    traj: Trajectory, *, others: Others = None, label: str | None = None
) -> Figure:
    """The seed paper's comparison set (2×2): velocity, dynamic pressure and axial acceleration
    histories, and the trajectory (altitude vs downrange)."""
    fig = Figure(figsize=(11, 8), layout="constrained")
    axs = fig.subplots(2, 2)
    lab = _label(traj, label)
    _history(axs[0, 0], traj, ["speed_mps"], lab, others)
    _history(axs[0, 1], traj, ["q_pa"], lab, others)
    _history(axs[1, 0], traj, ["axial_g"], lab, others)
    _trajectory_panel(axs[1, 1], traj, lab, others)
    _title(fig, traj, "velocity, dynamic pressure, axial acceleration, trajectory")
    return fig


def plot_attitude(traj: Trajectory, *, others: Others = None, label: str | None = None) -> Figure:
    """Forebody attitude: pitch θ, yaw ψ, roll φ and angle of attack α (with total α)."""
    fig = Figure(figsize=(11, 8), layout="constrained")
    axs = fig.subplots(2, 2, sharex=True)
    lab = _label(traj, label)
    _history(axs[0, 0], traj, ["theta_deg"], lab, others)
    _history(axs[0, 1], traj, ["psi_deg"], lab, others)
    _history(axs[1, 0], traj, ["phi_deg"], lab, others)
    _history(axs[1, 1], traj, ["alpha_deg", "alpha_total_deg"], lab, others)
    _outer(axs)
    _title(fig, traj, "forebody attitude")
    return fig


def plot_canopy(traj: Trajectory, *, others: Others = None, label: str | None = None) -> Figure:
    """Canopy orientation relative to the forebody: yaw σ, pitch η, relative roll ξ, and the
    swing angle from the trailing position."""
    fig = Figure(figsize=(11, 8), layout="constrained")
    axs = fig.subplots(2, 2, sharex=True)
    lab = _label(traj, label)
    _history(axs[0, 0], traj, ["sigma_deg"], lab, others)
    _history(axs[0, 1], traj, ["eta_deg"], lab, others)
    _history(axs[1, 0], traj, ["xi_deg"], lab, others)
    _history(axs[1, 1], traj, ["swing_deg"], lab, others)
    _outer(axs)
    _title(fig, traj, "canopy angles")
    return fig


def plot_loads(traj: Trajectory, *, others: Others = None, label: str | None = None) -> Figure:
    """Loads: riser force, canopy drag area and axial acceleration histories."""
    fig = Figure(figsize=(9, 9), layout="constrained")
    axs = fig.subplots(3, 1, sharex=True)
    lab = _label(traj, label)
    _history(axs[0], traj, ["riser_force_n"], lab, others)
    _history(axs[1], traj, ["drag_area_m2"], lab, others, event_labels=False)
    _history(axs[2], traj, ["axial_g"], lab, others, event_labels=False)
    _outer(axs)
    _title(fig, traj, "loads")
    return fig


def save_all(
    traj: Trajectory,
    directory: str | Path,
    *,
    others: Others = None,
    label: str | None = None,
    dpi: int = 110,
) -> list[Path]:
    """Writes ``trajectory.png`` (the comparison set), ``attitude.png``, ``canopy.png`` and
    ``loads.png`` into ``directory`` (created if needed); returns their paths."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    makers = {
        "comparison_set": plot_comparison_set,
        "attitude": plot_attitude,
        "canopy": plot_canopy,
        "loads": plot_loads,
    }
    paths = []
    for key, make in makers.items():
        fig = make(traj, others=others, label=label)
        path = out / PNG_NAMES[key]
        fig.savefig(path, dpi=dpi)
        paths.append(path)
    return paths

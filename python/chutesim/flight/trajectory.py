"""One simulated trajectory: time histories of every output channel, the fired events and the
summary (apex, impact, peak loads, per-stage loads).

A :class:`Trajectory` is what :func:`chutesim.simulate` returns::

    traj = chutesim.simulate(chutesim.Scenario.default())
    traj.t                      # time, s
    traj["alt_m"]               # any channel by name (traj.channels, traj.units)
    traj.event("stage2_line_stretch").values["speed_mps"]
    traj.summary()["impact_speed_mps"]
    traj.all_info()             # event table and summary, printed
    traj.to_csv("run.csv"); df = traj.to_pandas()

A trajectory that did not reach the ground (``traj.status != "impact"``) is still returned, with
its history up to where it ended; ``traj.ok`` is False and ``traj.message`` says why.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from chutesim import _core
from chutesim.formatting import json_safe as _json_safe
from chutesim.geo.longitude import is_longitude, unwrap, wrap

# The summary's keys and units are declared with their display (re-exported here, where
# users of a Trajectory look for them).
from chutesim.presentation import (
    CANOPY_UNITS,
    EVENT_CHANNELS,
    STAGE_KEYS,
    STAGE_UNITS,
    SUMMARY_KEYS,
    SUMMARY_UNITS,
    TIME,
    channel_display,
    output_display,
)

if TYPE_CHECKING:  # pragma: no cover
    import pandas  # type: ignore[import-untyped,unused-ignore]

    from chutesim.scenario.model import Scenario

__all__ = [
    "FiredEvent",
    "Trajectory",
    "SUMMARY_KEYS",
    "SUMMARY_UNITS",
    "STAGE_KEYS",
    "STAGE_UNITS",
    "WARNING_CODES",
]

#: Warning codes by flag bit (bit k of a ``warning_flags`` value is code k).
WARNING_CODES: tuple[str, ...] = tuple(_core.warning_names())


_TIME_NAMES = ("t_s", "t", "time")


@functools.lru_cache(maxsize=1)
def channel_units() -> dict[str, str]:
    """Unit of every output channel of the core, by name (in the core's order)."""
    from chutesim import _core

    return {name: unit for name, unit in _core.channels()}


#: The name suffix of each unit (chutesim's names carry their units: ``alt_m``, ``q_pa``).
_UNIT_SUFFIX: dict[str, str] = {
    "s": "_s",
    "m": "_m",
    "m/s": "_mps",
    "m/s^2": "_mps2",
    "m^2": "_m2",
    "deg": "_deg",
    "deg/s": "_dps",
    "Pa": "_pa",
    "N": "_n",
    "kg": "_kg",
    "g": "_g",
}


def _csv_name(name: str, unit: str) -> str:
    """A CSV header cell: the name, and the unit in brackets only if the name lacks it."""
    if unit in ("", "-") or name.endswith(_UNIT_SUFFIX.get(unit, "\0")):
        return name
    return f"{name} [{unit}]"


def _float(x: Any) -> float:
    return float(x) if x is not None else math.nan


_V = TypeVar("_V")


def lookup(table: Mapping[str, _V], key: str, missing: str) -> _V:
    """``table[key]``; a missing key raises a KeyError whose message is ``missing`` formatted
    with ``key`` and ``known`` (the keys there are, comma-separated)."""
    try:
        return table[key]
    except KeyError:
        raise KeyError(missing.format(key=key, known=", ".join(table))) from None


@dataclass(frozen=True)
class FiredEvent:
    """An event that fired: ``name`` (as declared, or ``release`` / ``impact`` / ...),
    ``kind`` (``line_stretch:descent``, ``release:lifting``, ``impact``, ...), time ``t_s``,
    every channel's value right after its action (``values``) and the raw ``state``."""

    name: str
    kind: str
    t_s: float
    values: dict[str, float] = field(default_factory=dict)
    state: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __getitem__(self, channel: str) -> float:
        """A channel's value at the event."""
        return lookup(self.values, channel, "no channel {key!r}; channels are: {known}")

    def __repr__(self) -> str:
        return f"FiredEvent(name={self.name!r}, kind={self.kind!r}, t_s={self.t_s!r})"


def _titled_table(
    title: str, corner: str, heads: list[str], rows: list[tuple[str, list[str]]]
) -> list[str]:
    """A titled text table: the row labels left-aligned under ``corner``, a right-aligned
    column under each of ``heads``, each as wide as its widest cell (after a blank line)."""
    wl = max(len(corner), *(len(label) for label, _ in rows))
    wc = [max(len(h), *(len(cells[j]) for _, cells in rows)) for j, h in enumerate(heads)]
    lines = ["", title, f"  {corner:<{wl}}" + "".join(f"  {h:>{x}}" for h, x in zip(heads, wc))]
    lines += [
        f"  {label:<{wl}}" + "".join(f"  {c:>{x}}" for c, x in zip(cells, wc))
        for label, cells in rows
    ]
    return lines


def _stage_lines(stages: list[dict[str, Any]]) -> list[str]:
    """The "Stages" table: one column a stage (the stage fields' labels are too long for one
    column each), a row each stage field; none without stages."""
    if not stages:
        return []
    fields = [output_display(k) for k in STAGE_KEYS[1:]]
    rows = [(d.axis_label, [d.format(st[d.name]) for st in stages]) for d in fields]
    return _titled_table("Stages", "stage", [st["name"] for st in stages], rows)


def _canopy_lines(stages: list[dict[str, Any]]) -> list[str]:
    """A "Canopies" table of each cluster stage's canopies (two or more), one row a canopy and
    a column each canopy field, as the Monte Carlo columns ``<stage>.canopy<i>.<field>`` show
    them; none without a cluster."""
    fields = [output_display(k) for k in CANOPY_UNITS]
    rows = [
        (f"{st['name']} canopy {i}", [d.format(c[d.name]) for d in fields])
        for st in stages
        if len(st.get("canopies", [])) >= 2
        for i, c in enumerate(st["canopies"])
    ]
    if not rows:
        return []
    return _titled_table("Canopies", "canopy", [d.axis_label for d in fields], rows)


class Trajectory:
    """Results of one flight: channels, states, events, status and summary.

    Built by :func:`chutesim.simulate` from the core's result dict (``_core.simulate``)."""

    def __init__(
        self,
        result: Mapping[str, Any],
        scenario: Scenario | None = None,
        *,
        options: Mapping[str, Any] | None = None,
    ) -> None:
        self._raw_summary: dict[str, Any] = dict(result.get("summary", {}))
        self.status: str = str(result.get("status", "unknown"))
        self.status_code: int = int(result.get("status_code", -1))
        self.message: str = str(result.get("message", ""))
        self.scenario = scenario
        self.options: dict[str, Any] = dict(options or {})
        t = result.get("t_s")
        self._t = np.asarray(t if t is not None else [], dtype=float)
        self._t.setflags(write=False)
        units = channel_units()
        raw_channels: Mapping[str, Any] = result.get("channels") or {}
        self._channels: dict[str, np.ndarray] = {}
        for name in list(units) + [n for n in raw_channels if n not in units]:
            if name in raw_channels:
                arr = np.asarray(raw_channels[name], dtype=float)
                arr.setflags(write=False)
                self._channels[name] = arr
        self._units = {name: units.get(name, "") for name in self._channels}
        states = result.get("states")
        self._states = (
            np.asarray(states, dtype=float) if states is not None else np.zeros((len(self._t), 0))
        )
        self._states.setflags(write=False)
        self.state_names: list[str] = list(result.get("state_names") or [])
        self.events: list[FiredEvent] = [
            FiredEvent(
                name=str(e["name"]),
                kind=str(e["kind"]),
                t_s=float(e["t_s"]),
                values={k: float(v) for k, v in dict(e.get("values", {})).items()},
                state=np.asarray(e.get("state", []), dtype=float),
            )
            for e in result.get("events", [])
        ]

    # -- identity ------------------------------------------------------------------------------

    @property
    def ok(self) -> bool:
        """True if the flight ended normally, by ground impact."""
        return self.status == "impact"

    @property
    def name(self) -> str:
        """The scenario's name (``"trajectory"`` if there is no scenario)."""
        return self.scenario.name if self.scenario is not None else "trajectory"

    @property
    def model(self) -> str:
        """``"9dof"``, ``"12dof"`` or ``"3dof"`` (the model actually flown)."""
        if "model" in self.options:
            return str(self.options["model"])
        if self.scenario is not None:
            return self.scenario.model
        return {6: "3dof", 19: "9dof"}.get(len(self.state_names), "12dof")

    def __repr__(self) -> str:
        return (
            f"<Trajectory {self.name!r} {self.model} status={self.status!r} "
            f"{len(self._t)} points, t = 0..{self.end_time_s:.3f} s>"
        )

    # -- channels ------------------------------------------------------------------------------

    @property
    def t(self) -> np.ndarray:
        """Output times, s (event times appear once per event)."""
        return self._t

    @property
    def channels(self) -> list[str]:
        """Names of the output channels (``traj[name]``)."""
        return list(self._channels)

    @property
    def units(self) -> dict[str, str]:
        """Unit of each channel by name (and ``t_s``: ``s``)."""
        return {"t_s": "s", **self._units}

    @property
    def states(self) -> np.ndarray:
        """Raw integrator states at the output times, shape (n, N) (see :attr:`state_names`)."""
        return self._states

    def state(self, name: str) -> np.ndarray:
        """One state component's history by its name in :attr:`state_names`."""
        try:
            return self._states[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(
                f"no state {name!r}; states are: {', '.join(self.state_names)}"
            ) from None

    def __getitem__(self, name: str) -> np.ndarray:
        """A channel's history (``"t_s"`` or ``"t"``: the time)."""
        if name in _TIME_NAMES:
            return self._t
        return lookup(self._channels, name, "no channel {key!r}; available: t_s, {known}")

    def __contains__(self, name: object) -> bool:
        return name in _TIME_NAMES or name in self._channels

    def __iter__(self) -> Iterator[str]:
        return iter(["t_s", *self._channels])

    def __len__(self) -> int:
        return len(self._t)

    def keys(self) -> list[str]:
        """``t_s`` and the channel names."""
        return ["t_s", *self._channels]

    def interp(self, name: str, t: float | Sequence[float] | np.ndarray) -> Any:
        """A channel linearly interpolated at time(s) ``t`` (NaN outside the flight); a
        longitude (``lon_deg``) the shorter way across +-180 deg, in [-180, 180]."""
        y = self[name]
        lon = is_longitude(name)
        if lon:  # between 179.99 and -179.99 is 180, not 0
            y = unwrap(y)
        out = np.interp(np.asarray(t, dtype=float), self._t, y, left=np.nan, right=np.nan)
        if lon:
            out = wrap(out)
        return float(out) if np.ndim(out) == 0 else out

    def at(self, t: float) -> dict[str, float]:
        """Every channel interpolated at one time ``t``."""
        return {name: float(self.interp(name, t)) for name in self._channels}

    # -- events --------------------------------------------------------------------------------

    def event(self, name: str) -> FiredEvent:
        """The fired event of that name (or, failing that, the first of that kind)."""
        for ev in self.events:
            if ev.name == name:
                return ev
        for ev in self.events:
            if ev.kind == name:
                return ev
        raise KeyError(
            f"no event {name!r} fired; events are: {', '.join(e.name for e in self.events)}"
        )

    # -- summary -------------------------------------------------------------------------------

    @property
    def end_time_s(self) -> float:
        """Time the trajectory ended, s."""
        if "end_time_s" in self._raw_summary:
            return _float(self._raw_summary["end_time_s"])
        return float(self._t[-1]) if len(self._t) else math.nan

    def summary(self) -> dict[str, Any]:
        """The summary as plain Python values: the :data:`SUMMARY_KEYS` (floats, NaN where not
        reached, e.g. impact values of a trajectory that did not impact), ``status``,
        ``message``, ``model``, ``n_steps``, ``n_rhs`` (every right-hand-side evaluation),
        ``n_rhs_peaks`` (those of them spent locating peak loads on the continuous solution),
        ``warnings`` (a list of strings, each starting with a stable code such as
        ``table_clamped:``; see :data:`WARNING_CODES`), ``warning_flags`` (their bits),
        ``energy_rise`` (the energy audit's largest rise over its stretch's energy) and
        ``stages`` (one dict per stage with the :data:`STAGE_KEYS` and ``canopies``, a list
        with each canopy's ``peak_riser_force_n`` and ``peak_riser_force_time_s``: one entry
        for a single canopy, one per canopy of a cluster)."""
        raw = self._raw_summary
        out: dict[str, Any] = {k: _float(raw.get(k)) for k in SUMMARY_KEYS}
        out["status"] = self.status
        out["message"] = self.message
        out["model"] = self.model
        out["n_steps"] = int(raw.get("n_steps", 0))
        out["n_rhs"] = int(raw.get("n_rhs", 0))
        out["n_rhs_peaks"] = int(raw.get("n_rhs_peaks", 0))
        out["warnings"] = [str(w) for w in raw.get("warnings", [])]
        out["warning_flags"] = int(raw.get("warning_flags", 0))
        out["energy_rise"] = _float(raw.get("energy_rise"))
        stages = []
        for st in raw.get("stages", []):
            d: dict[str, Any] = {"name": str(st.get("name", ""))}
            for k in STAGE_KEYS[1:]:
                d[k] = _float(st.get(k))
            d["canopies"] = [{k: _float(v) for k, v in c.items()} for c in st.get("canopies", [])]
            stages.append(d)
        out["stages"] = stages
        return out

    def summary_json(self, **kwargs: Any) -> str:
        """:meth:`summary` as strict JSON (NaN written as ``null``)."""
        return json.dumps(_json_safe(self.summary()), allow_nan=False, **kwargs)

    # -- text ----------------------------------------------------------------------------------

    def event_table(self) -> str:
        """The fired events as a text table (units in the header; the channels of
        :data:`chutesim.presentation.EVENT_CHANNELS`, shown as declared there)."""
        shown = [channel_display(c) for c in EVENT_CHANNELS]
        wn = max([len("event"), *(len(e.name) for e in self.events)])
        wk = max([len("kind"), *(len(e.kind) for e in self.events)])
        widths = [max(len(d.column_label), 8) for d in shown]
        head = f"  {'event':<{wn}}  {'kind':<{wk}}  {TIME.column_label:>8}" + "".join(
            f"  {d.column_label:>{w}}" for d, w in zip(shown, widths)
        )
        lines = [head]
        for e in self.events:
            row = f"  {e.name:<{wn}}  {e.kind:<{wk}}  {TIME.format(e.t_s, 8)}"
            for d, w in zip(shown, widths):
                row += "  " + d.format(e.values.get(d.name, math.nan), w)
            lines.append(row)
        return "\n".join(lines)

    def summary_text(self) -> str:
        """The summary as readable text: every summary field and, per stage, every stage field,
        as :mod:`chutesim.presentation` shows them (units in the labels)."""
        s = self.summary()
        rows: list[tuple[str, str]] = [
            ("status", s["status"] + (f" ({s['message']})" if s["message"] else ""))
        ]
        rows += [
            (output_display(k).axis_label, output_display(k).format(s[k])) for k in SUMMARY_KEYS
        ]
        rows.append(("integrator steps / RHS calls", f"{s['n_steps']} / {s['n_rhs']}"))
        w = max(len(k) for k, _ in rows)
        lines = [f"  {k:<{w}}  {v}" for k, v in rows]
        lines += _stage_lines(s["stages"])
        lines += _canopy_lines(s["stages"])
        return "\n".join(lines)

    def report(self) -> str:
        """Header, event table and summary: what :meth:`all_info` prints."""
        opts = self.options
        method = opts.get("method", "dopri5")
        detail = f"rtol={opts['rtol']:g}" if method == "dopri5" and "rtol" in opts else ""
        if method == "rk4" and "h" in opts:
            detail = f"h={opts['h']:g} s"
        head = f"chutesim trajectory {self.name!r}: {self.model}, {method}"
        head += f" ({detail})" if detail else ""
        parts = [head, "", "Events", self.event_table(), "", "Summary", self.summary_text()]
        warnings = self.summary()["warnings"]
        if warnings:
            parts += ["", f"Warnings ({len(warnings)})", *(f"  {w}" for w in warnings)]
        return "\n".join(parts)

    def __str__(self) -> str:
        return self.report()

    def _repr_html_(self) -> str:
        """Compact HTML for notebooks (:func:`chutesim.plots.report.trajectory_html`)."""
        from chutesim.plots.report import trajectory_html

        return trajectory_html(self)

    def write_report(self, path: str | Path) -> Path:
        """Writes the self-contained HTML report of this run (summary, warnings, events,
        figures, scenario inputs; :func:`chutesim.plots.report.write_run_report`)."""
        from chutesim.plots.report import write_run_report

        return write_run_report(self, path)

    def info(self) -> None:
        """Prints the summary."""
        print(self.summary_text())

    def all_info(self) -> None:
        """Prints the event table and the summary (RocketPy's ``all_info`` style)."""
        print(self.report())

    # -- export --------------------------------------------------------------------------------

    def to_dict(self, *, lists: bool = False) -> dict[str, Any]:
        """Everything as a dict: status, message, summary, events, units, ``t_s``, channels,
        states and state names. Arrays are numpy copies, or lists with ``lists=True`` (then
        ``json.dumps(..)`` works, with NaN as ``null``)."""

        def arr(a: np.ndarray) -> Any:
            return a.tolist() if lists else np.array(a)

        out: dict[str, Any] = {
            "name": self.name,
            "model": self.model,
            "status": self.status,
            "status_code": self.status_code,
            "message": self.message,
            "summary": self.summary(),
            "events": [
                {
                    "name": e.name,
                    "kind": e.kind,
                    "t_s": e.t_s,
                    "values": dict(e.values),
                    "state": arr(e.state),
                }
                for e in self.events
            ],
            "units": self.units,
            "t_s": arr(self._t),
            "channels": {k: arr(v) for k, v in self._channels.items()},
            "states": arr(self._states),
            "state_names": list(self.state_names),
        }
        return _json_safe(out) if lists else out

    def to_csv(self, path: str | Path, channels: Sequence[str] | None = None) -> Path:
        """Writes ``t_s`` and the channels (default: all) as CSV with a header line of the
        channel names, which carry their units (``t_s,alt_m,speed_mps,...``; a name that did
        not would be written ``name [unit]``); returns the path."""
        names = list(channels) if channels is not None else self.channels
        for n in names:
            self[n]  # KeyError naming the available channels
        names = [n for n in names if n not in _TIME_NAMES]
        p = Path(path)
        data = np.column_stack([self._t, *(self._channels[n] for n in names)])
        units = self.units
        header = ",".join(_csv_name(n, units[n]) for n in ["t_s", *names])
        np.savetxt(p, data, delimiter=",", header=header, comments="", fmt="%.12g")
        return p

    def to_pandas(self) -> pandas.DataFrame:
        """A pandas DataFrame: column ``t_s`` and one per channel (units in ``df.attrs``)."""
        try:
            import pandas as pd
        except ImportError as exc:
            raise ImportError(
                "Trajectory.to_pandas() needs pandas, which is not installed: pip install pandas"
            ) from exc
        df = pd.DataFrame(
            {"t_s": np.array(self._t), **{k: np.array(v) for k, v in self._channels.items()}}
        )
        df.attrs["units"] = self.units
        df.attrs["status"] = self.status
        df.attrs["scenario"] = self.name
        return df

    def save_plots(self, directory: str | Path) -> list[Path]:
        """Writes the standard PNGs (see :func:`chutesim.plots.flight.save_all`)."""
        from chutesim.plots.flight import save_all

        return save_all(self, directory)

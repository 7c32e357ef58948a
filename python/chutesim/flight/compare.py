"""Comparison of a trajectory with measured data (a flight test, another code), as the seed paper
compared its 9-DOF results with a full-scale flight test.

Measured data is a CSV file: optional ``#`` comment lines, one header line, then numbers. One
column is the time (``time``, ``t_s``, ``t``, ``time [s]``, ``time_ms``, ...); the others are
any quantities, their units named in the header as ``name [unit]`` (or ``name (unit)``) or as a
``name_unit`` suffix (``alt_ft``, ``speed_ft_s``, ``dynamicPressure_lbf_ft2``; a trailing
component such as ``_X`` or ``_Yaw`` after the unit is allowed). Values are converted to
chutesim's units (ft, ft/s, kt, g, lbf, psf, psi, deg, rad, ... see :mod:`chutesim.units`).

A measured column is compared with the chutesim channel (``traj.channels``) of the same name
(``alt_m``, ``alt_m [ft]``), or of the same base name and physical dimension (``alt [ft]`` and
``alt_ft`` → ``alt_m``; ``q [psf]`` → ``q_pa``), or as an explicit ``mapping`` says
(``{"altitudeMsl_ft": "alt_m"}``; a leading ``-`` negates: ``{"decel_g": "-axial_g"}``)::

    measured = load_measured("flight_test.csv", mapping={"V_fps": "speed_mps"})
    report = compare(traj, measured)
    print(report.to_markdown())
    fig = plot_comparison(traj, measured, report)

Differences are ``simulated - measured``, on the measured times inside the time span both cover
(the trajectory interpolated linearly onto them), and at each of the trajectory's event times
(both interpolated).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from chutesim import units as _units
from chutesim.files import InputFileError, excerpt, read_input_text
from chutesim.flight.trajectory import Trajectory, channel_units, lookup
from chutesim.formatting import format_number as _fmt
from chutesim.formatting import json_safe as _json_safe
from chutesim.geo.longitude import is_longitude, unwrap, wrap
from chutesim.presentation import channel_display
from chutesim.units import UnitError, parse_column_name, unit_info

__all__ = [
    "ChannelComparison",
    "ComparisonReport",
    "Measured",
    "MeasuredColumn",
    "MeasuredDataError",
    "compare",
    "convert",
    "load_measured",
    "plot_comparison",
    "plot_comparison_pages",
]

_TIME_NAMES = ("time", "t_s", "t", "time_s", "t_sec", "time_sec", "elapsed_time")


class MeasuredDataError(UnitError):
    """A measured-data file or a mapping cannot be used (names the column or line)."""


def convert(values: Any, from_unit: str, to_unit: str) -> np.ndarray:
    """:func:`chutesim.units.convert`, raising :class:`MeasuredDataError` for an unknown unit or
    a dimension mismatch (what the measured-data readers report)."""
    try:
        return _units.convert(values, from_unit, to_unit)
    except UnitError as exc:
        raise MeasuredDataError(str(exc)) from None


@dataclass(frozen=True)
class MeasuredColumn:
    """One measured column: its header ``name``, ``base`` name, ``unit`` as written (None if
    not given) and raw ``values`` (in that unit)."""

    name: str
    base: str
    unit: str | None
    values: np.ndarray = field(repr=False)

    @property
    def dimension(self) -> str | None:
        """Physical dimension of the unit (``length``, ``speed``, ...), None if unknown."""
        info = unit_info(self.unit) if self.unit is not None else None
        return info[0] if info else None

    def to(self, unit: str) -> np.ndarray:
        """The values converted to ``unit`` (as they are if the column gives no unit)."""
        if self.unit is None or self.unit == unit:
            return np.asarray(self.values, dtype=float)
        try:
            return convert(self.values, self.unit, unit)
        except MeasuredDataError as exc:
            raise MeasuredDataError(f"column {self.name!r}: {exc}") from None


def _channel_dimension(channel: str) -> str | None:
    info = unit_info(channel_units().get(channel, ""))
    return info[0] if info else None


def _infer_channel(col: MeasuredColumn) -> str | None:
    """The chutesim channel a measured column matches by name, or None."""
    units = channel_units()
    if col.name in units:
        return col.name
    if col.base in units:
        return col.base
    dim = col.dimension
    if dim is None:
        return None
    cands = [
        c
        for c in units
        if c.startswith(col.base + "_")
        and "_" not in c[len(col.base) + 1 :]
        and _channel_dimension(c) == dim
    ]
    return cands[0] if len(cands) == 1 else None


class Measured:
    """Measured time histories: time ``t`` (s), ``columns`` by header name, and the ``mapping``
    of measured column names to chutesim channels (inferred, updated by an explicit one)."""

    def __init__(
        self,
        t: Any,
        columns: Mapping[str, MeasuredColumn],
        mapping: Mapping[str, str] | None = None,
        *,
        source: str | Path | None = None,
        time_column: str = "t_s",
    ) -> None:
        self.t = np.asarray(t, dtype=float)
        self.columns: dict[str, MeasuredColumn] = dict(columns)
        self.source = Path(source) if source is not None else None
        self.time_column = time_column
        self.mapping: dict[str, str] = self.resolve_mapping(mapping)

    @property
    def names(self) -> list[str]:
        """Names of the measured (non-time) columns."""
        return list(self.columns)

    def __getitem__(self, name: str) -> np.ndarray:
        """A column's raw values by its name, or a mapped chutesim channel (converted)."""
        if name in ("t", "t_s", "time", self.time_column):
            return self.t
        if name in self.columns:
            return self.columns[name].values
        data = self.as_channels()
        if name in data:
            return data[name]
        raise KeyError(
            f"no measured column or mapped channel {name!r}; columns: {', '.join(self.columns)}"
        )

    def __contains__(self, name: object) -> bool:
        return name in self.columns or name in self.as_channels()

    @property
    def unmatched(self) -> list[str]:
        """Measured columns that map to no chutesim channel (so are not compared), in file
        order."""
        return [n for n in self.columns if n not in self.mapping]

    def __repr__(self) -> str:
        src = f" from {self.source.name}" if self.source else ""
        return f"<Measured{src}: {len(self.t)} rows, columns {self.names}, mapping {self.mapping}>"

    def resolve_mapping(self, mapping: Mapping[str, str] | None = None) -> dict[str, str]:
        """Measured column → channel (``-channel`` for negated): the inferred matches, updated
        by ``mapping`` (checked: known column, known channel, compatible units)."""
        out: dict[str, str] = {}
        for name, col in self.columns.items():
            ch = _infer_channel(col)
            if ch is not None:
                out[name] = ch
        units = channel_units()
        for key, target in (mapping or {}).items():
            col = self._column(key)
            ch = target.strip()
            bare = ch[1:] if ch.startswith("-") else ch
            if bare not in units:
                raise MeasuredDataError(
                    f"mapping {key}={target}: unknown chutesim channel {bare!r}; "
                    f"channels are: {', '.join(units)}"
                )
            col.to(units[bare])  # raises for incompatible units
            out[col.name] = ch
        return out

    def _column(self, key: str) -> MeasuredColumn:
        if key in self.columns:
            return self.columns[key]
        for col in self.columns.values():
            if key in (col.base, f"{col.name} [{col.unit}]"):
                return col
        raise MeasuredDataError(
            f"no measured column {key!r}; columns are: {', '.join(self.columns)}"
        )

    def as_channels(self, mapping: Mapping[str, str] | None = None) -> dict[str, np.ndarray]:
        """``{"t_s": t, channel: values in the channel's unit, ...}`` for the mapped columns
        (``mapping`` as in :meth:`resolve_mapping`; default: :attr:`mapping`)."""
        m = self.mapping if mapping is None else self.resolve_mapping(mapping)
        units = channel_units()
        out: dict[str, np.ndarray] = {"t_s": self.t}
        for name, ch in m.items():
            sign = -1.0 if ch.startswith("-") else 1.0
            bare = ch.lstrip("-")
            out[bare] = sign * self.columns[name].to(units[bare])
        return out


def _num(v: float) -> str:
    """A statistic for a table: 4 significant digits, trailing zeros kept (5.000, 0.1234)."""
    if not math.isfinite(v):
        return "-"
    if v == 0.0:
        return "0"
    if 1e-3 <= abs(v) < 1e5:
        text = format(v, "#.4g").rstrip(".")
    else:
        text = format(v, ".4g")
    return text


def _split(line: str, delim: str | None) -> list[str]:
    if delim is None:
        return line.split()
    return next(csv.reader([line], delimiter=delim))


def _names(names: Sequence[str], limit: int = 12) -> str:
    """Column names of a file for a message, at most ``limit``: each as it is if short and
    printable, else as a short escaped excerpt."""
    shown = ", ".join(n if len(n) <= 40 and n.isprintable() else excerpt(n) for n in names[:limit])
    return shown + (f", ... ({len(names)} in all)" if len(names) > limit else "")


def load_measured(
    path: str | Path,
    mapping: Mapping[str, str] | None = None,
    *,
    time_column: str | None = None,
) -> Measured:
    """Reads a measured-data CSV (see the module docstring); ``mapping`` adds or overrides
    measured column → chutesim channel matches; ``time_column`` names the time column if it
    is not one of ``time``, ``t_s``, ``t``, ``time_s`` (with any time unit)."""
    p = Path(path)
    try:
        text = read_input_text(p)
    except InputFileError as exc:
        raise MeasuredDataError(f"cannot read measured data {str(p)!r}: {exc}") from None
    try:
        return _parse_measured(p, text, mapping, time_column)
    except csv.Error as exc:
        raise MeasuredDataError(f"{p}: not a CSV file ({exc})") from None


def _parse_measured(
    p: Path, text: str, mapping: Mapping[str, str] | None, time_column: str | None
) -> Measured:
    lines = [
        (i + 1, ln)
        for i, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not lines:
        raise MeasuredDataError(f"{p}: no header line (the file is empty or all comments)")
    header_no, header = lines[0]
    delim = next((d for d in (",", ";", "\t") if d in header), None)
    heads = [h.strip() for h in _split(header, delim)]
    if any(not h for h in heads):
        raise MeasuredDataError(f"{p}:{header_no}: empty column name in the header")
    parsed = []
    seen: dict[str, int] = {}
    for h in heads:  # a repeated name becomes name.1, name.2, ... (as pandas does)
        n, b, u = parse_column_name(h)
        if n in seen:
            seen[n] += 1
            n = f"{n}.{seen[n]}"
        else:
            seen[n] = 0
        parsed.append((n, b, u))
    names = [n for n, _, _ in parsed]

    ti = None
    if time_column is not None:
        want = [i for i, (n, b, _) in enumerate(parsed) if time_column in (n, b, heads[i])]
        if not want:
            raise MeasuredDataError(
                f"{p}: no time column {time_column!r}; columns are: {_names(names)}"
            )
        ti = want[0]
    else:
        for i, (n, b, u) in enumerate(parsed):
            if n.lower() in _TIME_NAMES or (
                b.lower() in ("time", "t") and (u is None or (unit_info(u) or ("",))[0] == "time")
            ):
                ti = i
                break
    if ti is None:
        raise MeasuredDataError(
            f"{p}: no time column (expected `time` or `t_s`, e.g. `time [s]`); "
            f"columns are: {_names(names)}"
        )

    rows: list[list[float]] = []
    for no, ln in lines[1:]:
        cells = _split(ln, delim)
        if len(cells) != len(heads):
            raise MeasuredDataError(
                f"{p}:{no}: {len(cells)} fields, but the header has {len(heads)}"
            )
        row = []
        for j, c in enumerate(cells):
            c = c.strip()
            if c == "" or c.lower() in ("nan", "na", "null"):
                row.append(math.nan)
                continue
            try:
                row.append(float(c))
            except ValueError:
                raise MeasuredDataError(
                    f"{p}:{no}: column {excerpt(names[j])}: not a number: {excerpt(c)}"
                ) from None
        rows.append(row)
    if not rows:
        raise MeasuredDataError(f"{p}: no data rows after the header")
    data = np.array(rows, dtype=float)

    tname, _, tunit = parsed[ti]
    t = data[:, ti]
    if tunit is not None:
        info = unit_info(tunit)
        if info is None or info[0] != "time":
            raise MeasuredDataError(
                f"{p}: time column {excerpt(tname)} has a non-time unit {excerpt(tunit)}"
            )
        t = t * info[1]
    if not np.all(np.isfinite(t)):
        bad = int(np.flatnonzero(~np.isfinite(t))[0])
        raise MeasuredDataError(f"{p}:{lines[1 + bad][0]}: time {tname!r} is missing")
    if np.any(np.diff(t) < 0):
        bad = int(np.flatnonzero(np.diff(t) < 0)[0]) + 1
        raise MeasuredDataError(f"{p}:{lines[1 + bad][0]}: time {tname!r} decreases")

    columns = {
        n: MeasuredColumn(n, b, u, data[:, j]) for j, (n, b, u) in enumerate(parsed) if j != ti
    }
    return Measured(t, columns, mapping, source=p, time_column=tname)


# ---------------------------------------------------------------------------------------------
# Comparison


@dataclass
class ChannelComparison:
    """Differences (simulated - measured) of one channel, in the channel's ``unit``."""

    channel: str
    measured_name: str
    unit: str
    n: int
    t_start_s: float
    t_end_s: float
    rms: float
    max_abs: float
    t_max_abs_s: float
    mean: float
    events: dict[str, dict[str, float]]
    t: np.ndarray = field(repr=False)
    simulated: np.ndarray = field(repr=False)
    measured: np.ndarray = field(repr=False)

    @property
    def diff(self) -> np.ndarray:
        """simulated - measured at the compared times :attr:`t`."""
        return np.asarray(self.simulated - self.measured, dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python statistics (no arrays)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        out = {k: v for k, v in values.items() if not isinstance(v, np.ndarray)}
        out["events"] = {k: dict(v) for k, v in self.events.items()}
        return out


@dataclass
class ComparisonReport:
    """Per-channel comparison of a trajectory with measured data."""

    scenario: str
    source: str | None
    overlap_s: tuple[float, float]
    channels: dict[str, ChannelComparison]
    event_times: dict[str, float]
    #: Measured columns not compared: they match no chutesim channel (map them with
    #: ``mapping`` / ``--map MEASURED=CHANNEL``).
    ignored: list[str] = field(default_factory=list)

    def __getitem__(self, channel: str) -> ChannelComparison:
        return lookup(self.channels, channel, "channel {key!r} not compared; compared: {known}")

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python report (JSON-serialisable; NaN as None)."""
        out: dict[str, Any] = _json_safe(
            {
                "scenario": self.scenario,
                "source": self.source,
                "overlap_s": list(self.overlap_s),
                "event_times_s": dict(self.event_times),
                "channels": {k: v.to_dict() for k, v in self.channels.items()},
                "ignored_columns": list(self.ignored),
            }
        )
        return out

    def to_markdown(self) -> str:
        """The report as Markdown tables (statistics, then differences at the events)."""
        src = self.source or "measured data"
        lines = [
            f"## {self.scenario} vs {src}",
            "",
            f"Differences are simulated - measured, on the measured times in "
            f"t = {_fmt(self.overlap_s[0], '.3f')}..{_fmt(self.overlap_s[1], '.3f')} s.",
            "",
            "| channel | measured column | unit | n | RMS | max abs | at t [s] | mean |",
            "|---|---|---|---:|---:|---:|---:|---:|",
        ]
        for c in self.channels.values():
            lines.append(
                f"| {c.channel} | {c.measured_name} | {c.unit} | {c.n} | {_num(c.rms)} | "
                f"{_num(c.max_abs)} | {_fmt(c.t_max_abs_s, '.3f')} | {_num(c.mean)} |"
            )
        if self.event_times and self.channels:
            lines += ["", "Differences at the events:", ""]
            chans = list(self.channels.values())
            lines.append(
                "| event | t [s] | " + " | ".join(f"{c.channel} [{c.unit}]" for c in chans) + " |"
            )
            lines.append("|---|---:|" + "---:|" * len(chans))
            for ev, t in self.event_times.items():
                cells = [_num(c.events.get(ev, {}).get("diff", math.nan)) for c in chans]
                lines.append(f"| {ev} | {_fmt(t, '.3f')} | " + " | ".join(cells) + " |")
        if self.ignored:
            lines += [
                "",
                f"Measured columns not compared ({len(self.ignored)}: no matching chutesim "
                "channel; map one with --map MEASURED=CHANNEL): " + ", ".join(self.ignored),
            ]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_markdown()


def _difference(channel: str, simulated: Any, measured: Any) -> np.ndarray:
    """``simulated - measured``; for a longitude the shorter way round, in [-180, 180]
    (179.99 - -179.99 is -0.02 deg, not 359.98)."""
    d = np.asarray(simulated, dtype=float) - np.asarray(measured, dtype=float)
    return wrap(d) if is_longitude(channel) else d


def _interp(channel: str, t: float, tm: np.ndarray, ym: np.ndarray) -> float:
    """The measured channel at time ``t`` (a longitude the shorter way across +-180)."""
    if is_longitude(channel):
        return float(wrap(np.interp(t, tm, unwrap(ym))))
    return float(np.interp(t, tm, ym))


def compare(
    traj: Trajectory, measured: Measured, mapping: Mapping[str, str] | None = None
) -> ComparisonReport:
    """Compares ``traj`` with ``measured`` channel by channel (see the module docstring);
    ``mapping`` overrides the measured data's own mapping for this comparison. Raises
    :class:`MeasuredDataError` if nothing maps to a channel or the times do not overlap."""
    m = measured.mapping if mapping is None else measured.resolve_mapping(mapping)
    if not m:
        raise MeasuredDataError(
            "no measured column matches a chutesim channel; give a mapping "
            f"(measured=channel). Columns: {', '.join(measured.names)}"
        )
    if len(traj.t) < 2:
        raise MeasuredDataError("the trajectory has no time history to compare")
    t0 = max(float(traj.t[0]), float(measured.t[0]))
    t1 = min(float(traj.t[-1]), float(measured.t[-1]))
    if not t1 > t0:
        raise MeasuredDataError(
            f"no time overlap: trajectory t = {traj.t[0]:g}..{traj.t[-1]:g} s, measured "
            f"t = {measured.t[0]:g}..{measured.t[-1]:g} s"
        )
    data = measured.as_channels(m)
    events = {e.name: e.t_s for e in traj.events}
    units = traj.units
    out: dict[str, ChannelComparison] = {}
    for name, ch in m.items():
        bare = ch.lstrip("-")
        y = data[bare]
        keep = (measured.t >= t0) & (measured.t <= t1) & np.isfinite(y)
        tm, ym = measured.t[keep], y[keep]
        ys = np.asarray(traj.interp(bare, tm), dtype=float)
        d = _difference(bare, ys, ym)
        if len(d):
            k = int(np.argmax(np.abs(d)))
            rms, mx, tmx, mean = (
                float(np.sqrt(np.mean(d * d))),
                float(abs(d[k])),
                float(tm[k]),
                float(np.mean(d)),
            )
        else:
            rms = mx = tmx = mean = math.nan
        ev: dict[str, dict[str, float]] = {}
        eps = 1e-6 * max(1.0, abs(t1))  # an event at the very end of both records counts
        for en, te in events.items():
            # Only inside the measured samples actually used: never hold a value flat.
            if len(tm) and tm[0] - eps <= te <= tm[-1] + eps:
                s = float(traj.interp(bare, te))
                mv = _interp(bare, te, tm, ym)
                ev[en] = {
                    "t_s": te,
                    "simulated": s,
                    "measured": mv,
                    "diff": float(_difference(bare, s, mv)),
                }
            else:
                ev[en] = {"t_s": te, "simulated": math.nan, "measured": math.nan, "diff": math.nan}
        out[bare] = ChannelComparison(
            channel=bare,
            measured_name=name if not ch.startswith("-") else f"-{name}",
            unit=units.get(bare, ""),
            n=len(d),
            t_start_s=float(tm[0]) if len(tm) else math.nan,
            t_end_s=float(tm[-1]) if len(tm) else math.nan,
            rms=rms,
            max_abs=mx,
            t_max_abs_s=tmx,
            mean=mean,
            events=ev,
            t=tm,
            simulated=ys,
            measured=ym,
        )
    return ComparisonReport(
        scenario=traj.name,
        source=str(measured.source) if measured.source is not None else None,
        overlap_s=(t0, t1),
        channels=out,
        event_times=events,
        ignored=[n for n in measured.names if n not in m],
    )


#: Channels (rows of two panels) per page of :func:`plot_comparison_pages`.
CHANNELS_PER_PAGE = 3


def plot_comparison_pages(
    traj: Trajectory,
    measured: Measured,
    report: ComparisonReport | None = None,
    *,
    channels: Sequence[str] | None = None,
    per_page: int = CHANNELS_PER_PAGE,
) -> list[Figure]:
    """:func:`plot_comparison` paged: at most ``per_page`` channels (``2 * per_page``
    panels) a figure, titled ``page k of n``."""
    if int(per_page) < 1:
        raise ValueError(f"per_page: must be >= 1, got {per_page}")
    rep = report if report is not None else compare(traj, measured)
    chans = [c for c in (channels or rep.channels) if c in rep.channels]
    if not chans:
        raise MeasuredDataError("nothing to plot: no compared channels")
    size = int(per_page)
    pages = [chans[i : i + size] for i in range(0, len(chans), size)]
    return [
        plot_comparison(traj, measured, rep, channels=page, page=(k + 1, len(pages)))
        for k, page in enumerate(pages)
    ]


def plot_comparison(
    traj: Trajectory,
    measured: Measured,
    report: ComparisonReport | None = None,
    *,
    channels: Sequence[str] | None = None,
    page: tuple[int, int] | None = None,
) -> Figure:
    """One row per compared channel: simulated and measured histories (left) and their
    difference simulated - measured (right), with the trajectory's events marked. All the
    channels in one figure: for many, see :func:`plot_comparison_pages`."""
    from chutesim.plots.flight import event_key, mark_events

    rep = report if report is not None else compare(traj, measured)
    chans = [c for c in (channels or rep.channels) if c in rep.channels]
    if not chans:
        raise MeasuredDataError("nothing to plot: no compared channels")
    fig = Figure(figsize=(11, 2.6 * len(chans) + 0.8), layout="constrained")
    axs = np.atleast_2d(fig.subplots(len(chans), 2, sharex=True, squeeze=False))
    data = measured.as_channels()
    for row, ch in enumerate(chans):
        c = rep.channels[ch]
        d = channel_display(ch)  # the other plots' unit and sign (kN, deceleration)
        left, right = axs[row, 0], axs[row, 1]
        left.plot(traj.t, d.values(traj[ch]), color="C0", lw=1.4, label=f"chutesim {traj.model}")
        y = data.get(ch)
        tm, ym = (c.t, c.measured) if y is None else (measured.t, y)  # None: mapped for rep
        left.plot(tm, d.values(ym), ls="none", marker=".", ms=3, color="C3", label="measured")
        unit = f" [{d.unit}]" if d.unit not in ("", "-") else ""
        left.set_ylabel(d.axis_label)
        left.legend(fontsize=7, loc="best")
        right.plot(c.t, d.values(c.diff), color="C2", lw=1.0)
        right.axhline(0.0, color="0.6", lw=0.8)
        right.set_ylabel(f"sim - measured{unit}")
        k = abs(d.scale)
        right.text(
            0.01,
            0.97,
            f"RMS {_fmt(k * c.rms, '.3g')}, max |d| {_fmt(k * c.max_abs, '.3g')}",
            transform=right.transAxes,
            va="top",
            fontsize=8,
            bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 1.5},
        )
        for ax in (left, right):
            ax.grid(True, alpha=0.3)
            mark_events(ax, traj, labels=(row == 0))
    for ax in axs[-1]:
        ax.set_xlabel("time since release [s]")
    src = measured.source.name if measured.source is not None else "measured data"
    of = f", page {page[0]} of {page[1]}" if page is not None and page[1] > 1 else ""
    key = "   ".join(event_key(traj))
    fig.suptitle(
        f"{traj.name} ({traj.model}) vs {src}{of}" + (f"\nevents: {key}" if key else ""),
        fontsize=10,
    )
    return fig

"""Self-contained HTML reports of a run and of a Monte Carlo study, and the compact HTML
tables notebooks show (``_repr_html_`` of :class:`~chutesim.Scenario`,
:class:`~chutesim.Trajectory` and :class:`~chutesim.mc.result.MonteCarloResult`).

A report is one HTML file that opens offline: the figures are PNGs embedded as ``data:``
URIs, the style is inline, and nothing refers to another file or to the network. The page is
a :class:`string.Template` filled with sections built here (every text escaped)::

    write_run_report(traj, "run.html")          # chutesim run --report run.html
    write_study_report(result, "study.html")    # chutesim mc ... --report study.html

A run's report holds the summary and its warnings, the per-stage loads, the event sequence,
every standard figure (:mod:`chutesim.plots.flight`) and the scenario's inputs. A study's holds the
counts, failures and warnings, the statistics of every output with the confidence interval of
its mean, the footprint (CEP50 with its interval, the dispersion ellipses), the sensitivities
(rank correlations, tornado), the histograms, the dispersions and the nominal scenario.
Quantities are shown as :mod:`chutesim.presentation` declares them (forces in kN, coordinates
to 7 decimals), as the console and the figures show them.
"""

from __future__ import annotations

import base64
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from string import Template
from typing import TYPE_CHECKING, Any

from chutesim._core import __version__
from chutesim.formatting import format_cell
from chutesim.html_tables import Raw as _Raw
from chutesim.html_tables import escape as _e
from chutesim.html_tables import number as _num
from chutesim.html_tables import table as _table
from chutesim.mc.aim import AIM_BASES
from chutesim.mc.dispersions import TARGET_KEYS, unnested
from chutesim.presentation import (
    DISTANCE,
    EVENT_CHANNELS,
    STAGE_KEYS,
    SUMMARY_KEYS,
    TIME,
    Display,
    channel_display,
    output_display,
)
from chutesim.scenario.html import compact as _compact
from chutesim.scenario.html import scenario_html

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from chutesim.flight.trajectory import Trajectory
    from chutesim.mc.result import MonteCarloResult
    from chutesim.scenario.model import Scenario

__all__ = [
    "result_html",
    "run_report",
    "scenario_html",
    "study_report",
    "trajectory_html",
    "write_run_report",
    "write_study_report",
]

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 1.5em auto;
       max-width: 84em; padding: 0 1em; color: #222; line-height: 1.35; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.2em; margin-top: 1.6em;
     border-bottom: 1px solid #ccc; } h3 { font-size: 1.0em; }
table.cs { border-collapse: collapse; margin: 0.4em 0; font-size: 0.9em; }
table.cs th, table.cs td { border: 1px solid #ddd; padding: 0.2em 0.55em; }
table.cs th { background: #f3f3f3; text-align: left; }
table.cs td.n { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.id { color: #777; font-size: 0.8em; font-family: ui-monospace, monospace; }
.meta { color: #555; } .warn { color: #8a4b00; } .bad { color: #a00000; }
figure { margin: 0.8em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #555; }
nav a { margin-right: 1em; } details summary { cursor: pointer; color: #335; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.8em; }
"""

_PAGE = Template(
    """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>$title</title>
<style>$css</style>
</head>
<body>
<h1>$title</h1>
<p class="meta">$meta</p>
<nav>$nav</nav>
$body
<p class="meta">Written by chutesim $version. Self-contained: figures embedded, no links.</p>
</body>
</html>
"""
)


# ---------------------------------------------------------------------------------------------
# Building blocks


def _shown(d: Display, v: Any) -> str:
    """``v`` (SI) as ``d`` shows it: display unit and sign, declared decimals; "–" if none."""
    return "–" if v is None else format_cell(d.value(v), d.fmt, _e)


def _png(fig: Figure, dpi: int = 90) -> str:
    """The figure as a base64 PNG ``data:`` URI."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _figure(fig: Figure, caption: str, dpi: int = 90) -> str:
    return (
        f'<figure><img alt="{_e(caption)}" src="{_png(fig, dpi)}">'
        f"<figcaption>{_e(caption)}</figcaption></figure>"
    )


def _section(anchor: str, title: str, body: str) -> str:
    return f'<section id="{_e(anchor)}"><h2>{_e(title)}</h2>\n{body}\n</section>'


def _page(title: str, meta: str, sections: Sequence[tuple[str, str, str]]) -> str:

    nav = " ".join(f'<a href="#{_e(a)}">{_e(t)}</a>' for a, t, _ in sections)
    body = "\n".join(_section(a, t, b) for a, t, b in sections)
    return _PAGE.substitute(
        title=_e(title), css=_CSS, meta=meta, nav=nav, body=body, version=_e(__version__)
    )


def _write(text: str, path: str | Path) -> Path:
    p = Path(path)
    if not p.parent.is_dir():
        raise FileNotFoundError(2, "directory does not exist", str(p.parent))
    p.write_text(text, encoding="utf-8")
    return p


def _warnings(items: Sequence[str]) -> str:
    if not items:
        return "<p>No warnings.</p>"
    return '<ul class="warn">' + "".join(f"<li>{_e(w)}</li>" for w in items) + "</ul>"


# ---------------------------------------------------------------------------------------------
# Scenario inputs


def _is_table(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, (int, float)) for x in v)


def _is_matrix(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(_is_table(r) for r in v)


def _describe_array(v: list[Any]) -> str:
    if _is_matrix(v):
        flat = [x for r in v for x in r]
        return f"table {len(v)}×{len(v[0])}, {_num(min(flat))} … {_num(max(flat))}"
    if len(v) <= 10:
        return "[" + ", ".join(_num(x) for x in v) + "]"
    return f"{len(v)} values, {_num(min(v))} … {_num(max(v))}"


def _flatten(value: Any, path: str = "") -> Iterable[tuple[str, str]]:
    """(dotted path, shown value) of a scenario document, list items by ``name`` where they
    have one (the syntax of ``Scenario.get``)."""
    if isinstance(value, Mapping):
        for k, v in value.items():
            yield from _flatten(v, f"{path}.{k}" if path else str(k))
    elif isinstance(value, list) and value and all(isinstance(x, Mapping) for x in value):
        for i, item in enumerate(value):
            key = item.get("name") if isinstance(item.get("name"), str) else None
            yield from _flatten(item, f"{path}.{key}" if key else f"{path}[{i}]")
    elif _is_table(value) or _is_matrix(value):
        yield path, _describe_array(value)
    elif isinstance(value, list):
        yield path, "[]" if not value else json.dumps(value)
    elif value is None:
        yield path, "(unset)"
    elif isinstance(value, float):
        yield path, _num(value, ".10g")
    else:
        yield path, str(value)


def _scenario_inputs(scenario: Scenario) -> str:
    doc = scenario.to_core_dict()
    rows = [(p, v) for p, v in _flatten(doc) if p not in ("name",)]
    full = json.dumps(doc, indent=1)
    return (
        _table(("input", "value"), rows)
        + "<details><summary>the whole scenario document (JSON, as the core reads it)"
        + f"</summary><pre>{_e(full)}</pre></details>"
    )


# ---------------------------------------------------------------------------------------------
# A run


def _events(traj: Trajectory) -> str:
    shown = [channel_display(c) for c in EVENT_CHANNELS]
    heads = ["#", "event", "kind", TIME.column_label] + [d.axis_label for d in shown]
    rows = []
    number = 0
    last_t = None
    for ev in traj.events:
        if not (ev.kind == "release" and ev.t_s == 0.0) and ev.t_s != last_t:
            number += 1
        last_t = ev.t_s
        tag = "" if ev.kind == "release" and ev.t_s == 0.0 else str(number)
        rows.append(
            [tag, ev.name, ev.kind, _shown(TIME, ev.t_s)]
            + [_shown(d, ev.values.get(d.name, math.nan)) for d in shown]
        )
    return _table(heads, rows, [False, False, False, True] + [True] * len(shown))


def _summary_rows(traj: Trajectory) -> list[tuple[str, str]]:
    s = traj.summary()
    rows = [("status", s["status"] + (f" ({s['message']})" if s["message"] else ""))]
    for key in SUMMARY_KEYS:
        d = output_display(key)
        rows.append((d.axis_label, _shown(d, s[key])))
    rows.append(("integrator steps / right-hand-side calls", f"{s['n_steps']} / {s['n_rhs']}"))
    return rows


def _stages(traj: Trajectory) -> str:
    stages = traj.summary()["stages"]
    if not stages:
        return "<p>No stage deployed.</p>"
    keys = list(STAGE_KEYS[1:])
    heads = ["stage"] + [output_display(k).axis_label for k in keys]
    rows = [[st["name"]] + [_shown(output_display(k), st[k]) for k in keys] for st in stages]
    return _table(heads, rows, [False] + [True] * len(keys))


def trajectory_html(traj: Trajectory) -> str:
    """Compact HTML of a trajectory (its notebook view): status, key summary values, the event
    sequence."""
    s = traj.summary()
    keys = (
        "impact_downrange_m",
        "impact_crossrange_m",
        "impact_speed_mps",
        "impact_time_s",
        "apex_alt_m",
        "peak_axial_g",
        "peak_q_pa",
    )
    rows = [(output_display(k).axis_label, _shown(output_display(k), s[k])) for k in keys]
    cls = "" if traj.ok else ' class="bad"'
    warn = f'<p class="warn">{len(s["warnings"])} warning(s)</p>' if s["warnings"] else ""
    return (
        f"<div><p{cls}><b>Trajectory {_e(traj.name)}</b> ({_e(traj.model)}): status "
        f"{_e(traj.status)}, {len(traj.t)} points, t = 0…{_shown(TIME, traj.end_time_s)} s</p>"
        + _table(("summary", "value"), rows, [False, True])
        + _events(traj)
        + warn
        + "</div>"
    )


def run_report(traj: Trajectory, *, dpi: int = 90) -> str:
    """The self-contained HTML report of one run (see the module docstring)."""
    from chutesim.plots.flight import PLOTS, PNG_NAMES

    opts = traj.options
    method = opts.get("method", "dopri5")
    detail = f", rtol {opts['rtol']:g}" if method == "dopri5" and "rtol" in opts else ""
    status = _e(traj.status) if traj.ok else f'<span class="bad">{_e(traj.status)}</span>'
    meta = (
        f"{_e(traj.model)}, {_e(method)}{_e(detail)}; status {status}"
        + (f": {_e(traj.message)}" if traj.message else "")
        + f"; {len(traj.t)} output points"
    )
    s = traj.summary()
    captions = {
        "comparison_set": "The seed paper's comparison set: inertial speed, dynamic pressure, "
        "axial deceleration, and the trajectory to scale.",
        "flight_path": "The flight path to scale: side view and ground track.",
        "flight": "Altitude, Mach number, flight-path angle and dynamic pressure.",
        "attitude": "Forebody attitude.",
        "canopy": "Canopy angles relative to the forebody.",
        "loads": "Riser force, canopy drag area and axial deceleration.",
    }
    figures = "\n".join(
        _figure(make(traj), f"{PNG_NAMES[key]}: {captions[key]}", dpi)
        for key, make in PLOTS.items()
    )
    sections = [
        (
            "summary",
            "Summary",
            _table(("quantity", "value"), _summary_rows(traj), [False, True])
            + "<h3>Stages</h3>"
            + _stages(traj),
        ),
        ("warnings", f"Warnings ({len(s['warnings'])})", _warnings(s["warnings"])),
        ("events", "Event sequence", _events(traj)),
        ("figures", "Figures", figures),
    ]
    if traj.scenario is not None:
        sections.append(("inputs", "Scenario inputs", _scenario_inputs(traj.scenario)))
    return _page(f"chutesim run: {traj.name}", meta, sections)


def write_run_report(traj: Trajectory, path: str | Path, *, dpi: int = 90) -> Path:
    """Writes :func:`run_report` to ``path`` (its directory must exist); returns the path."""
    return _write(run_report(traj, dpi=dpi), path)


# ---------------------------------------------------------------------------------------------
# A scenario


# ---------------------------------------------------------------------------------------------
# A study

_KEY_STATS = ("mean", "std", "p1", "p5", "p50", "p95", "p99")


def _stat_rows(result: MonteCarloResult, stats: Mapping[str, Any]) -> list[list[Any]]:
    rows = []
    for name in result.output_names:
        d = stats.get(name) or {}
        disp = output_display(name)
        label = _Raw(f'{_e(disp.axis_label)}<br><span class="id">{_e(name)}</span>')
        if not d.get("n"):
            rows.append([label, 0] + ["–"] * (len(_KEY_STATS) + 1))
            continue
        ci = d.get("mean_ci")
        lo, hi = (sorted(disp.value(v) for v in ci)) if ci else (math.nan, math.nan)
        # the interval's ends are already shown values (sorted: a sign flip swaps them)
        ci_text = f"{_num(lo, disp.fmt)} … {_num(hi, disp.fmt)}" if ci else "–"
        rows.append(
            [label, d["n"], _shown(disp, d["mean"]), ci_text]
            + [_shown(disp, d[k]) for k in _KEY_STATS[1:]]
        )
    return rows


def _footprint_section(result: MonteCarloResult, stats: Mapping[str, Any], dpi: int) -> str:
    fp = stats.get("footprint")
    if not fp:
        return "<p>Fewer than two samples reached the ground: no footprint.</p>"
    ci = stats.get("cep50_ci_m")
    m = DISTANCE
    ci_text = f"{_shown(m, ci[0])} … {_shown(m, ci[1])}" if ci else "–"
    aim = stats.get("aim_m")
    rows = [
        (
            "mean impact (downrange, crossrange) [m]",
            f"{_shown(m, fp['mean_x_m'])}, {_shown(m, fp['mean_y_m'])}",
        ),
        (
            "standard deviation (downrange, crossrange) [m]",
            f"{_shown(m, fp['std_x_m'])}, {_shown(m, fp['std_y_m'])}",
        ),
        ("correlation downrange–crossrange", _num(fp["corr_xy"], ".3f")),
        ("CEP50 about the mean impact [m]", _shown(m, stats["cep50_m"])),
        ("CEP50 95 % confidence interval [m]", ci_text),
        ("CEP90 about the mean impact [m]", _shown(m, stats["cep90_m"])),
    ]
    basis = stats.get("aim_basis", "nominal")
    note = (
        f'<p class="warn">warning: {_e(basis)}: the aim is the {_e(AIM_BASES[basis])}.</p>'
        if aim and basis == "gust_realisation"
        else ""
    )
    if aim:
        rows += [
            (
                f"aim = impact of the {AIM_BASES.get(basis, basis)} (downrange, crossrange) [m]",
                f"{_shown(m, aim[0])}, {_shown(m, aim[1])}",
            ),
            ("mean miss from the aim [m]", _shown(m, stats["mean_miss_m"])),
            (
                "CEP50 / CEP90 about the aim [m]",
                f"{_shown(m, stats['cep50_aim_m'])} / {_shown(m, stats['cep90_aim_m'])}",
            ),
        ]
    ell = _table(
        ("ellipse", "probability", "semi-major [m]", "semi-minor [m]", "angle [deg]"),
        [
            (
                k,
                _num(e["probability"], ".3f"),
                _shown(m, e["semi_major_m"]),
                _shown(m, e["semi_minor_m"]),
                _num(e["angle_deg"], ".2f"),
            )
            for k, e in fp["ellipses"].items()
        ],
        [False, True, True, True, True],
    )
    return (
        note
        + _table(("quantity", "value"), rows, [False, True])
        + ell
        + _figure(
            result.plot_footprint(),
            "Impact footprint: impacts, dispersion ellipses, CEP50 and CEP90 circles, aim point.",
            dpi,
        )
    )


def _sensitivity_section(result: MonteCarloResult, outputs: Sequence[str], dpi: int) -> str:
    try:
        sens = result.sensitivity(outputs=list(outputs))
        fig = result.plot_tornado(list(outputs))
    except ValueError as exc:  # too few samples reached the ground, or constant outputs
        return f'<p class="warn">No sensitivities: {_e(exc)}</p>'
    parts = []
    for out in outputs:
        ranked = sorted(sens, key=lambda k: abs(sens[k][out]), reverse=True)[:10]
        parts.append(f"<h3>{_e(output_display(out).label)} ({_e(out)})</h3>")
        parts.append(
            _table(
                ("input", "Spearman rank correlation"),
                [(k, _num(sens[k][out], "+.3f")) for k in ranked],
                [False, True],
            )
        )
    dirs = result.directions
    circ = (
        "<p>A direction is a value on a circle, whose rank would depend on where 0/360° is cut: "
        "it is ranked through its north and east components instead ("
        + "; ".join(_e(d.describe()) for d in dirs)
        + ").</p>"
        if dirs
        else ""
    )
    return (
        "<p>Spearman rank correlation of each dispersed input with the output, over the "
        "samples that reached the ground (the ten strongest listed).</p>"
        + circ
        + "".join(parts)
        + _figure(fig, "Tornado: rank correlations, strongest on top.", dpi)
    )


def _histograms(result: MonteCarloResult, stats: Mapping[str, Any], dpi: int) -> str:
    if stats["n_ok"] < 2:
        return "<p>Fewer than two samples are in the statistics: no histograms.</p>"
    return _figure(
        result.plot_histograms(),
        "Histograms of the key outputs, with the mean and the 1st and 99th percentiles.",
        dpi,
    )


def _dispersions(result: MonteCarloResult) -> str:
    doc = json.loads(result.manifest.get("dispersions_json") or "{}")
    rows = []
    for entry in doc.get("dispersions", []):
        d = unnested(entry)  # a stored version 1 document nests the distribution
        target = d.get("path") or ", ".join(d.get("paths", []))
        dist = {k: v for k, v in d.items() if k not in TARGET_KEYS}
        rows.append((d.get("name", target), target, d.get("apply", ""), _compact(dist)))
    return _table(("name", "path(s)", "applied as", "distribution"), rows)


def study_report(
    result: MonteCarloResult,
    *,
    tornado: str | Sequence[str] = "impact_downrange_m",
    level: float = 0.95,
    dpi: int = 90,
) -> str:
    """The self-contained HTML report of a Monte Carlo study (see the module docstring);
    ``tornado``: the output(s) whose sensitivities are shown."""
    from chutesim.scenario.model import Scenario

    outs = result.tornado_outputs(tornado)
    stats = result.statistics(ci=result.output_names, level=level)
    rate = result.samples_per_s
    meta = (
        f"{stats['n']} samples, seed {stats['seed']}: {stats['n_ok']} in the statistics, "
        f"{stats['n_failed']} failed"
        + (f", {stats['n_kept_out']} kept out by warnings" if stats["n_kept_out"] else "")
        + (f"; {result.wall_time_s:.2f} s wall time, {rate:,.0f} samples/s" if rate else "")
        + (f"; results in {_e(result.path)}" if result.path is not None else "")
    )
    counts = _table(
        ("samples", "in the statistics", "failed", "kept out by a warning"),
        [(stats["n"], stats["n_ok"], stats["n_failed"], stats["n_kept_out"])],
        [True, True, True, True],
    )
    failed = stats["failed_by_status"]
    fail_html = (
        _table(("status", "samples"), list(failed.items()), [False, True])
        + _table(("sample", "status", "message"), result.failures(limit=20))
        if failed
        else "<p>No sample failed.</p>"
    )
    warn = stats["warnings"]
    warn_html = (
        "<p>Samples with each warning (a warning does not fail a sample; one that puts the "
        "result in doubt keeps the sample out of the statistics):</p>"
        + _table(
            ("warning", "samples", "kept out of the statistics"),
            [(k, v, stats["kept_out_by_warning"].get(k, 0)) for k, v in warn.items()],
            [False, True, True],
        )
        if warn
        else "<p>No warnings.</p>"
    )
    setup = (
        "<ul>" + "".join(f"<li>{_e(c)}</li>" for c in result.setup_changes) + "</ul>"
        if result.setup_changes
        else "<p>The dispersion set changed nothing in the scenario before dispersing it.</p>"
    )
    pct = f"{level:.0%}"
    stat_table = _table(
        ["output", "n", "mean", f"mean {pct} CI", *_KEY_STATS[1:]],
        _stat_rows(result, stats),
        [False, True, True, True] + [True] * (len(_KEY_STATS) - 1),
    )
    sections = [
        ("counts", "Samples", counts + "<h3>Failures</h3>" + fail_html),
        ("warnings", "Warnings", warn_html),
        (
            "statistics",
            "Statistics",
            f"<p>Over the samples that reached the ground; the confidence interval is that of "
            f"the mean (Student t, {pct}).</p>" + stat_table,
        ),
        ("footprint", "Footprint", _footprint_section(result, stats, dpi)),
        ("sensitivities", "Sensitivities", _sensitivity_section(result, outs, dpi)),
        ("histograms", "Histograms", _histograms(result, stats, dpi)),
        ("dispersions", "Dispersions", setup + _dispersions(result)),
    ]
    scenario_json = result.manifest.get("scenario_json")
    if scenario_json:
        sections.append(
            (
                "inputs",
                "Scenario inputs (nominal)",
                _scenario_inputs(Scenario.from_json(scenario_json)),
            )
        )
    title = "chutesim Monte Carlo study"
    if scenario_json:
        title += f": {json.loads(scenario_json).get('name', '')}"
    return _page(title, meta, sections)


def write_study_report(
    result: MonteCarloResult,
    path: str | Path,
    *,
    tornado: str | Sequence[str] = "impact_downrange_m",
    dpi: int = 90,
) -> Path:
    """Writes :func:`study_report` to ``path`` (its directory must exist); returns the path."""
    return _write(study_report(result, tornado=tornado, dpi=dpi), path)


def result_html(result: MonteCarloResult) -> str:
    """Compact HTML of Monte Carlo results (their notebook view): counts, CEPs, and mean, std,
    p1 and p99 of the key outputs."""
    from chutesim.mc.table import KEY_OUTPUTS

    s = result.statistics(ci=())
    head = (
        f"<p><b>Monte Carlo results</b>: {s['n']} samples, seed {s['seed']}, "
        f"{s['n_ok']} in the statistics, {s['n_failed']} failed"
        + (f", {s['n_kept_out']} kept out by warnings" if s["n_kept_out"] else "")
        + "; CEP50 "
        f"{_shown(DISTANCE, s['cep50_m'])} m, CEP90 {_shown(DISTANCE, s['cep90_m'])} m "
        "(about the mean impact)</p>"
    )
    rows = []
    for name in [o for o in KEY_OUTPUTS if o in result.output_names]:
        d, disp = s[name], output_display(name)
        if d.get("n"):
            rows.append(
                [disp.axis_label] + [_shown(disp, d[k]) for k in ("mean", "std", "p1", "p99")]
            )
    return (
        "<div>"
        + head
        + _table(("output", "mean", "std", "p1", "p99"), rows, [False, True, True, True, True])
        + "</div>"
    )

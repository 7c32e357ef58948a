"""The explorer's model: a baseline scenario, its controls, and flights as JSON payloads.

:meth:`Explorer.fly` takes the controls' values (text or numbers, by path), applies them
with :meth:`chutesim.Scenario.with_values`, flies the scenario with :func:`chutesim.simulate`
and returns what the page draws: the plotted channels (float32, base64, so that encoding
takes well under a millisecond), the fired events, the summary with its warnings, the
status. A bad value raises the same typed error (:class:`chutesim.errors.ScenarioError` and
its subclasses, with ``.field``) that the Python API raises; :func:`error_payload` turns it
into the JSON the page shows.
"""

from __future__ import annotations

import base64
import json
import math
import threading
import time
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from chutesim.errors import ScenarioError
from chutesim.explore.params import Parameter
from chutesim.flight.simulate import MODELS, simulate
from chutesim.flight.trajectory import STAGE_UNITS, SUMMARY_UNITS, Trajectory
from chutesim.formatting import json_safe
from chutesim.scenario.model import Scenario

__all__ = ["CHANNELS", "PLOTS", "SUMMARY_ROWS", "Explorer", "error_payload"]

#: The page's plots: id, title, the channels drawn (against time, or against ``x`` for a path
#: drawn to scale), for a path the legend of its one curve, ``floor`` (the lowest y shown: a
#: tension is never negative) and ``canopy`` (the curves exist only while a canopy is attached
#: and break at each change of stage). How each channel is shown
#: (words, unit, scale) is :mod:`chutesim.presentation`'s, served at ``/api/display``.
PLOTS: tuple[dict[str, Any], ...] = (
    {"id": "traj", "title": "Trajectory", "x": "downrange_m", "series": ["alt_m"],
     "legend": "forebody CM"},
    {"id": "track", "title": "Ground track (north up, east right)", "x": "crossrange_m",
     "series": ["downrange_m"], "legend": "forebody CM"},
    {"id": "speed", "title": "Speed", "series": ["speed_mps", "airspeed_mps"]},
    {"id": "q", "title": "Dynamic pressure", "series": ["q_pa"]},
    {"id": "decel", "title": "Deceleration (= \u2212axial acceleration)", "series": ["axial_g"]},
    {"id": "riser", "title": "Riser force", "series": ["riser_force_n"], "floor": 0.0,
     "canopy": True},
    {"id": "att", "title": "Forebody attitude",
     "series": ["theta_deg", "psi_deg", "phi_deg", "alpha_total_deg"]},
    {"id": "canopy", "title": "Canopy angles", "canopy": True,
     "series": ["sigma_deg", "eta_deg", "xi_deg", "swing_deg", "canopy_alpha_deg"]},
)  # fmt: skip

#: Channels the page plots (those a model does not produce are left out).
CHANNELS: tuple[str, ...] = tuple(
    dict.fromkeys(c for p in PLOTS for c in (p.get("x"), *p["series"]) if c is not None)
)

#: Summary fields the page's summary table shows, in its order.
SUMMARY_ROWS: tuple[str, ...] = (
    "impact_downrange_m",
    "impact_crossrange_m",
    "impact_lat_deg",
    "impact_lon_deg",
    "impact_time_s",
    "impact_speed_mps",
    "impact_path_angle_deg",
    "impact_heading_deg",
    "impact_pitch_deg",
    "impact_bank_deg",
    "impact_alpha_total_deg",
    "apex_alt_m",
    "apex_time_s",
    "peak_axial_g",
    "peak_q_pa",
    "end_time_s",
)

#: Fewest samples per flight the plots aim at (see :func:`_display_dt`).
POINTS = 600

#: Flights kept for repeated values (a slider moved back), most recent first out last.
CACHE_SIZE = 64


def _b64(values: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f4").tobytes()).decode("ascii")


def _number(path: str, value: Any) -> Any:
    """A control's value as a float when it reads as one; otherwise as given, so that the
    scenario's own check names the field ("must be a number")."""
    if isinstance(value, str):
        try:
            return float(value.strip())
        except ValueError:
            return value
    return value


def flight_payload(traj: Trajectory) -> dict[str, Any]:
    """What the page draws of one flight (strict JSON: NaN as null)."""
    summary = traj.summary()
    channels = {name: _b64(traj[name]) for name in CHANNELS if name in traj}
    return {
        "status": traj.status,
        "ok": traj.ok,
        "message": traj.message,
        "model": traj.model,
        "n": len(traj.t),
        "t_s": _b64(traj.t),
        "channels": channels,
        "events": [{"name": e.name, "kind": e.kind, "t_s": e.t_s} for e in traj.events],
        "summary": json_safe(summary),
        "impact": {
            "downrange_m": json_safe(summary["impact_downrange_m"]),
            "crossrange_m": json_safe(summary["impact_crossrange_m"]),
        },
    }


def error_payload(exc: BaseException) -> dict[str, Any]:
    """The page's view of an error: its type, message and, for field errors, the field."""
    out: dict[str, Any] = {"type": type(exc).__name__, "message": str(exc)}
    for attr in ("field", "reason"):
        v = getattr(exc, attr, None)
        if v is not None:
            out[attr] = str(v)
    value = getattr(exc, "value", None)
    if value is not None:
        out["value"] = value if isinstance(value, (str, int, float)) else repr(value)
    return json_safe(out)  # type: ignore[no-any-return]


def _display_dt(scenario: Scenario) -> float:
    """An output spacing giving at least :data:`POINTS` samples over the baseline flight (a
    1-2-5 number of seconds, 0.001 to 1 s): finer than a pixel of the plots, and no more data
    than they need. The summary (peaks, impact) does not depend on it."""
    end = simulate(scenario, dt_out=None).end_time_s
    raw = min(max(end / POINTS, 1e-3), 1.0) if math.isfinite(end) and end > 0 else 0.01
    exp = math.floor(math.log10(raw))
    for m in (5.0, 2.0, 1.0):
        if m * 10.0**exp <= raw * (1 + 1e-9):
            return m * 10.0**exp
    return 10.0**exp  # pragma: no cover


class Explorer:
    """A baseline scenario, the controls, and a small cache of flights (thread-safe)."""

    def __init__(
        self,
        scenario: Scenario,
        parameters: Sequence[Parameter],
        *,
        dt_out: float | None = None,
    ) -> None:
        self.scenario = scenario
        self.parameters = list(parameters)
        self.paths = frozenset(p.path for p in self.parameters)
        self.dt_out = dt_out if dt_out is not None else _display_dt(scenario)
        self._cache: OrderedDict[str, dict[str, Any]] = OrderedDict()
        self._lock = threading.Lock()
        self.baseline = self.fly({}, None)

    def config(self) -> dict[str, Any]:
        """The page's start-up document: controls, plots, summary rows, units, models,
        baseline flight (how quantities are shown: ``/api/display``)."""
        return {
            "scenario": self.scenario.name,
            "model": self.scenario.model,
            "models": list(MODELS),
            "parameters": [p.to_json() for p in self.parameters],
            "plots": list(PLOTS),
            "summary_rows": list(SUMMARY_ROWS),
            "summary_units": SUMMARY_UNITS,
            "stage_units": STAGE_UNITS,
            "baseline": self.baseline,
        }

    def scenario_for(self, values: Mapping[str, Any], model: str | None) -> Scenario:
        """The baseline with ``values`` (by control path) and ``model`` applied."""
        unknown = sorted(set(values) - self.paths)
        if unknown:
            raise ScenarioError.invalid(unknown[0], values[unknown[0]], "not an explorer control")
        changes: dict[str, Any] = {p: _number(p, v) for p, v in values.items()}
        if model is not None and model != self.scenario.model:
            if model not in MODELS:
                raise ScenarioError.invalid("model", model, f"must be one of {', '.join(MODELS)}")
            changes["model"] = model
        return self.scenario.with_values(changes) if changes else self.scenario

    def fly(self, values: Mapping[str, Any], model: str | None) -> dict[str, Any]:
        """Flies the baseline with ``values`` applied; the payload of :func:`flight_payload`
        plus ``timing`` (ms). Raises the scenario's typed errors."""
        key = json.dumps([sorted((k, repr(v)) for k, v in values.items()), model])
        with self._lock:
            hit = self._cache.get(key)
            if hit is not None:
                self._cache.move_to_end(key)
                return {**hit, "cached": True}
        t0 = time.perf_counter()
        scenario = self.scenario_for(values, model)
        t1 = time.perf_counter()
        traj = simulate(scenario, dt_out=self.dt_out)
        t2 = time.perf_counter()
        payload = flight_payload(traj)
        t3 = time.perf_counter()
        payload["timing"] = {
            "scenario_ms": (t1 - t0) * 1e3,
            "simulate_ms": (t2 - t1) * 1e3,
            "encode_ms": (t3 - t2) * 1e3,
        }
        with self._lock:
            self._cache[key] = payload
            while len(self._cache) > CACHE_SIZE:
                self._cache.popitem(last=False)
        return {**payload, "cached": False}

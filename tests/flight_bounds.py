"""Physical bounds on a flight's summary from its scenario alone (a test helper, no chutesim
internals): used by the generated-scenario suite and the reproducer corpus.

Energy bound. Gravity is conservative and every aerodynamic force of the model opposes the
air-relative velocity or is normal to it (forebody: CA cos(alpha) + CN sin(alpha) >= 0 for
the tables used; canopy: CT along its axis, which trails), so in the frame of the air the
mechanical energy of the system can only fall. Per unit mass, with the air-relative speed
v_a, e = v_a^2/2 + g h. Hence, for a calm or uniform wind W:

    v_a(t)^2 <= v_a0^2 + 2 g h0          (h0: release altitude above ground)

and the ground speed at impact |v| <= |v_a| + |W|. Release conditions are air-relative
(``release.mach`` at the release altitude's speed of sound, or ``release.speed_mps``).

A wind that changes with altitude (shear) is not an inertial frame: d/dt(v_a^2/2 + g h) <=
|v_a| |dW/dt|, so sqrt(2 e) grows by at most the change of the wind vector met along the
path, |dW/dh| integrated over the altitudes flown. A flight that climbs to its apex and then
descends meets each altitude at most twice: we allow twice the wind profile's total
variation TV (the sum of |W(h_i+1) - W(h_i)| over its nodes; outside them it is constant).

Further, smaller, terms: the rotational energy at release (rates p, q, r; it can be turned
into translation through the riser), and the packed/attached canopies, which carry part of
the system's energy the forebody alone could pick up: the forebody's specific energy is
bounded by k times the system's, k = (structure + all stage masses) / structure, plus the
canopies' potential energy down to one riser length below the ground.

So, with 2 e_eff = k (v_a0^2 + 2 g h0) + 2 E_rot / m_structure + 2 g L_riser (k - 1):

    impact speed <= (sqrt(2 e_eff) + 2 TV + |W|max) (1 + REL) + ABS_SPEED
    apex altitude <= (sqrt(2 e_eff) + TV)^2 / (2 g_min) (1 + REL) + ABS_ALT

(calm air: apex <= k (h0 + v0^2 / (2 g)) + small terms). g is ``g_mps2`` for constant
gravity; for inverse-square gravity the surface value for the fall and 0.96 of it (flights
below 100 km) for the climb. The margins REL, ABS_* cover integration and event-location
error and the simplifications above; a flight beyond them has gained energy from nowhere.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from chutesim.flight.trajectory import SUMMARY_KEYS

#: Relative and absolute margins of the bounds.
REL = 0.02
ABS_SPEED = 2.0
ABS_ALT = 5.0

#: US76 constants (as the core: R* / M0, gamma, effective radius of the geopotential).
R_AIR = 8314.32 / 28.9644
GAMMA = 1.4
R0_GEOPOTENTIAL = 6_356_766.0
#: (geopotential base m, base temperature K, lapse K/m) of the seven US76 layers.
_LAYERS = (
    (0.0, 288.15, -6.5e-3),
    (11e3, 216.65, 0.0),
    (20e3, 216.65, 1e-3),
    (32e3, 228.65, 2.8e-3),
    (47e3, 270.65, 0.0),
    (51e3, 270.65, -2.8e-3),
    (71e3, 214.65, -2e-3),
)

#: Top-level summary outputs (the Monte Carlo columns) that must be finite after an impact:
#: the core's one list.
SUMMARY_OUTPUTS = SUMMARY_KEYS


def temperature_k(z_msl: float) -> float:
    """US76 temperature at a geometric altitude MSL (clamped to [-5, 86] km, as the core)."""
    z = min(max(z_msl, -5000.0), 86000.0)
    h = R0_GEOPOTENTIAL * z / (R0_GEOPOTENTIAL + z)
    base = _LAYERS[0]
    for layer in _LAYERS:
        if h >= layer[0]:
            base = layer
    return base[1] + base[2] * (h - base[0])


def release_air_speed(sc: Mapping[str, Any]) -> float:
    """Air-relative speed at release, m/s, of a core scenario document."""
    r, env = sc["release"], sc["environment"]
    if r.get("body_state") is not None:
        u, v, w = r["body_state"][:3]
        return math.sqrt(u * u + v * v + w * w) + wind_stats(sc)[0]
    if r.get("speed_mps") is not None:
        return float(r["speed_mps"])
    t = temperature_k(env["ground_alt_msl_m"] + r["alt_m"]) + env["temperature_offset_k"]
    return float(r["mach"]) * math.sqrt(GAMMA * R_AIR * max(t, 0.0))


def wind_stats(sc: Mapping[str, Any]) -> tuple[float, float]:
    """(largest wind speed, total variation of the wind vector over the profile), m/s."""
    w = sc["environment"].get("wind")
    if not w:
        return 0.0, 0.0
    k = w.get("speed_scale", 1.0)
    pts = list(zip(w["north_mps"], w["east_mps"]))
    w_max = k * max(math.hypot(n, e) for n, e in pts)
    tv = k * sum(math.hypot(n1 - n0, e1 - e0) for (n0, e0), (n1, e1) in zip(pts, pts[1:]))
    return w_max, tv


def gravity(sc: Mapping[str, Any]) -> tuple[float, float]:
    """(g for falling to the ground, g for climbing), m/s^2."""
    g = sc["environment"].get("gravity") or {"kind": "constant", "g_mps2": 9.80665}
    if g["kind"] == "constant":
        return g["g_mps2"], g["g_mps2"]
    # Left-out parameters take the core's defaults (Earth).
    r = g.get("radius_m", 6_371_007.1809) + sc["environment"]["ground_alt_msl_m"]
    g0 = g.get("mu_m3_s2", 3.986004418e14) / (r * r)
    return g0, 0.96 * g0


@dataclass(frozen=True)
class Bounds:
    speed_mps: float
    apex_alt_m: float
    release_alt_m: float


def energy_bounds(sc: Mapping[str, Any]) -> Bounds:
    """The impact-speed and apex bounds of the module docstring for a core scenario document."""
    r, fb = sc["release"], sc["forebody"]
    v0 = release_air_speed(sc)
    h0 = float(r["alt_m"])
    g_fall, g_climb = gravity(sc)
    w_max, tv = wind_stats(sc)
    m_s = fb["structure_mass_kg"]
    k = (m_s + sum(s["mass_kg"] for s in sc["stages"])) / m_s
    if r.get("body_state") is not None:
        p, q, rr = r["body_state"][7:10]
    else:
        p, q, rr = (math.radians(r[n]) for n in ("p_dps", "q_dps", "r_dps"))
    e_rot = 0.5 * (fb["ixx_kgm2"] * p * p + fb["iyy_kgm2"] * q * q + fb["izz_kgm2"] * rr * rr)
    riser = max((s["riser_length_m"] for s in sc["stages"]), default=0.0)
    two_e = k * (v0 * v0 + 2.0 * g_fall * h0) + 2.0 * e_rot / m_s + 2.0 * g_fall * riser * (k - 1)
    root = math.sqrt(two_e)
    speed = (root + 2.0 * tv + w_max) * (1.0 + REL) + ABS_SPEED
    apex = math.inf if g_climb <= 0 else (root + tv) ** 2 / (2.0 * g_climb) * (1 + REL) + ABS_ALT
    return Bounds(speed, apex, h0)


def impact_problems(
    sc: Mapping[str, Any], summary: Mapping[str, Any], stage_values: Mapping[str, Any] = {}
) -> list[str]:
    """What is wrong with an ``impact`` result's summary (empty: nothing): a non-finite output,
    a speed or apex beyond the energy bounds, an apex below the release altitude, an impact
    after the time limit, angles out of their ranges, an infinite per-stage output."""
    out: list[str] = []
    for name in SUMMARY_OUTPUTS:
        v = float(summary[name])
        if not math.isfinite(v):
            out.append(f"{name} = {v} is not finite")
    if out:
        return out
    b = energy_bounds(sc)
    v, apex = float(summary["impact_speed_mps"]), float(summary["apex_alt_m"])
    if v > b.speed_mps:
        out.append(f"impact_speed_mps = {v:.6g} above the energy bound {b.speed_mps:.6g}")
    if apex > b.apex_alt_m:
        out.append(f"apex_alt_m = {apex:.6g} above the energy bound {b.apex_alt_m:.6g}")
    if apex < b.release_alt_m * (1 - 1e-9) - 1e-6:
        out.append(f"apex_alt_m = {apex:.6g} below the release altitude {b.release_alt_m:.6g}")
    t_imp, t_end = float(summary["impact_time_s"]), float(summary["end_time_s"])
    t_max = float(sc["end"]["t_max_s"])
    if not 0.0 <= t_imp <= t_max * (1 + 1e-12) or t_end != t_imp:
        out.append(f"impact_time_s = {t_imp} / end_time_s = {t_end} with t_max_s = {t_max}")
    if not -90.0 <= float(summary["impact_path_angle_deg"]) <= 90.0:
        out.append(f"impact_path_angle_deg = {summary['impact_path_angle_deg']}")
    if not 0.0 <= float(summary["impact_alpha_total_deg"]) <= 180.0:
        out.append(f"impact_alpha_total_deg = {summary['impact_alpha_total_deg']}")
    for name, value in stage_values.items():
        if math.isinf(float(value)):
            out.append(f"{name} = {value}")
    return out


#: Fields tied by one rule of the core: an edit of one may be refused naming another.
COUPLED_FIELDS: tuple[frozenset[str], ...] = (
    # The triangle inequality of the principal inertias.
    frozenset({"forebody.ixx_kgm2", "forebody.iyy_kgm2", "forebody.izz_kgm2"}),
)


def refusal_problem(exc: BaseException, edits: Mapping[str, Any], event_names: list[str]) -> str:
    """Why a refusal of `edits` is not the expected one ('' if it is): a typed
    :class:`~chutesim.errors.ScenarioError` whose field is one of the edited values, inside one,
    or (for an edited event) the event sequence; anything else (another error class, an
    unrelated field, no field) would let a regression that refuses valid input pass."""
    from chutesim.errors import ScenarioError

    if not isinstance(exc, ScenarioError):
        return f"refused with {type(exc).__name__}, not a ScenarioError: {exc}"
    field = exc.field or ""
    for path in edits:
        # Edits name events by name; the core's paths by index.
        parts = path.split(".")
        if parts[0] == "events" and len(parts) > 1 and parts[1] in event_names:
            path = f"events[{event_names.index(parts[1])}]" + "".join("." + p for p in parts[2:])
        if path.startswith("events") and field.startswith("events"):
            return ""  # an edited event may break the order of the sequence anywhere
        if field == path or field.startswith((path + ".", path + "[")):
            return ""
        if path.startswith((field + ".", field + "[")):
            return ""
        if any(path in group and field in group for group in COUPLED_FIELDS):
            return ""
    return f"refused naming {field!r}, which no edit touched ({sorted(edits)}): {exc}"


def stage_values(summary: Mapping[str, Any]) -> dict[str, Any]:
    """A summary's per-stage fields as ``{"<stage>.<field>": value}`` (the canopies' list
    left out), the form :func:`impact_problems` takes."""
    return {
        f"{st['name']}.{k}": v
        for st in summary["stages"]
        for k, v in st.items()
        if k not in ("name", "canopies")
    }


def set_path(doc: Any, path: str, value: Any) -> None:
    """Sets a dotted path (index form; list items such as events also by name) in a core
    document, creating nothing."""
    cur = doc
    parts = path.replace("]", "").replace("[", ".").split(".")
    for i, part in enumerate(parts):
        key: Any = int(part) if part.isdigit() else part
        if isinstance(cur, list) and isinstance(key, str):
            key = [item["name"] for item in cur].index(key)
        if i == len(parts) - 1:
            cur[key] = value
        else:
            cur = cur[key]

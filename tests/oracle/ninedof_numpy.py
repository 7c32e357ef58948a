"""TEST ORACLE and SPEED BASELINE -- not for users.

A pure NumPy/SciPy implementation of chutesim's 9-DOF model (the seed paper's forebody 6-DOF
+ canopy swing gamma2/gamma3 + relative roll; derivation in docs/model.md), written
independently of the Rust core from the same equations, to

- check the Rust core (tests/test_oracle.py compares the state at impact), and
- give a speed baseline: what a straightforward NumPy + ``scipy.integrate.solve_ivp``
  implementation of the same physics costs per trajectory.

It is deliberately plain and slow. Use ``chutesim`` (the Rust core) for real work.

Input: the scenario dict of the core's JSON schema (rust/core/src/config/; the notional case
is rust/core/tests/data/notional_laydown.json). Supported: constant / inverse-square gravity,
US76 to 32 km geopotential (enough for this use) with a temperature offset at fixed pressure,
wind profiles, forebody tables (bilinear, clamped), lifting and axisymmetric canopies,
shape (tau) and time inflation, reefing with timers or disreef events, roll control,
``time`` and ``after_event`` triggers (state-crossing triggers are not implemented), ground
impact of the CM or the nose, and the canopy swing limit.

``fly(scenario)`` integrates piecewise between the time events with
``scipy.integrate.solve_ivp`` (DOP853 by default), ground impact and the swing limit being
terminal ``events``, and applies the same line-stretch initialisation as nine.rs.

Conventions (as the core's frames.rs): inertial x north, y east, z down, origin on the ground
below the release point; forebody F at the CM, attitude quaternion q_IF (w, x, y, z); canopy
direction e = (gamma1, gamma2, gamma3) from the base toward the canopy in F, gamma1 < 0.
State (19): x y z, u v w (inertial velocity in F), qw qx qy qz, p q r, gamma2 gamma3,
gamma2_dot gamma3_dot, xi, canopy spin rate about x_P.
"""

from __future__ import annotations

import bisect
import json
import math
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

# State indices.
X, Y, Z, U, V, W, QW, QX, QY, QZ, P, Q, R = range(13)
G2, G3, G2D, G3D, XI, SPIN = range(13, 19)
NSTATE = 19

G0 = 9.80665
MIN_G1_SQ = 1e-12
MIN_AIRSPEED = 1e-6

# ----------------------------------------------------------------------------------------
# Small vector helpers (np.cross is slow on 3-vectors).


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def quat_axis_angle(axis: int, angle: float) -> np.ndarray:
    q = np.zeros(4)
    q[0] = math.cos(0.5 * angle)
    q[1 + axis] = math.sin(0.5 * angle)
    return q


def dcm_from_quat(q) -> np.ndarray:
    """C_IF (body to inertial) of q_IF, normalised first."""
    w, x, y, z = np.asarray(q) / math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rot_x(a):
    s, c = math.sin(a), math.cos(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def rot_y(a):
    s, c = math.sin(a), math.cos(a)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def rot_z(a):
    s, c = math.sin(a), math.cos(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def wrap_pi(a: float) -> float:
    w = a - 2 * math.pi * round(a / (2 * math.pi))
    return w + 2 * math.pi if w <= -math.pi else w


# ----------------------------------------------------------------------------------------
# Atmosphere: US Standard Atmosphere 1976, layers to 32 km geopotential, written from the
# standard's defining constants (base pressures by hydrostatic integration here).

R_STAR = 8314.32  # J/(kmol K), the 1976 value
M0 = 28.9644  # kg/kmol
R_AIR = R_STAR / M0
GAMMA_AIR = 1.4
R0_EARTH = 6356766.0  # m, geopotential radius
GMR = G0 * M0 / R_STAR  # K/m


def _us76_layers():
    bases = [0.0, 11000.0, 20000.0, 32000.0]
    lapses = [-0.0065, 0.0, 0.001]
    t, p = 288.15, 101325.0
    layers = []
    for i, lapse in enumerate(lapses):
        layers.append((bases[i], t, p, lapse))
        dh = bases[i + 1] - bases[i]
        if lapse == 0.0:
            p *= math.exp(-GMR * dh / t)
        else:
            t_top = t + lapse * dh
            p *= (t / t_top) ** (GMR / lapse)
            t = t_top
    return layers


US76_LAYERS = _us76_layers()


class Atmosphere:
    def __init__(self, dt_k: float = 0.0, ground_msl_m: float = 0.0):
        self.dt_k = dt_k
        self.ground = ground_msl_m

    def sample(self, alt_agl_m: float):
        """(density, speed of sound) at an altitude above ground."""
        z = max(alt_agl_m + self.ground, -5000.0)
        h = R0_EARTH * z / (R0_EARTH + z)
        if h > 32000.0:
            raise ValueError(f"oracle atmosphere only to 32 km geopotential (got {h:.0f} m)")
        hb, tb, pb, lapse = US76_LAYERS[0]
        for layer in US76_LAYERS[1:]:
            if h >= layer[0]:
                hb, tb, pb, lapse = layer
        if lapse == 0.0:
            t, p = tb, pb * math.exp(-GMR * (h - hb) / tb)
        else:
            t = tb + lapse * (h - hb)
            p = pb * (tb / t) ** (GMR / lapse)
        t += self.dt_k
        return p / (R_AIR * t), math.sqrt(GAMMA_AIR * R_AIR * t)


# ----------------------------------------------------------------------------------------
# Tables: linear / bilinear, clamped outside the grid.


class Table1:
    def __init__(self, x, y, scale: float = 1.0):
        self.x = [float(v) for v in x]
        self.y = [float(v) * scale for v in y]

    def __call__(self, x: float) -> float:
        xs, ys = self.x, self.y
        if len(xs) == 1 or x <= xs[0]:
            return ys[0]
        if x >= xs[-1]:
            return ys[-1]
        j = bisect.bisect_right(xs, x)
        t = (x - xs[j - 1]) / (xs[j] - xs[j - 1])
        return (1.0 - t) * ys[j - 1] + t * ys[j]


def _locate(grid, x):
    n = len(grid)
    if n < 2 or x <= grid[0]:
        return 0, min(1, n - 1), 0.0
    if x >= grid[-1]:
        return n - 2, n - 1, 1.0
    j = bisect.bisect_right(grid, x)
    return j - 1, j, (x - grid[j - 1]) / (grid[j] - grid[j - 1])


class Table2:
    def __init__(self, rows, cols, values, scale: float = 1.0):
        self.rows = [float(v) for v in rows]
        self.cols = [float(v) for v in cols]
        self.v = [[float(a) * scale for a in row] for row in values]

    def __call__(self, r: float, c: float) -> float:
        r0, r1, tr = _locate(self.rows, r)
        c0, c1, tc = _locate(self.cols, c)
        v = self.v
        a = (1.0 - tc) * v[r0][c0] + tc * v[r0][c1]
        b = (1.0 - tc) * v[r1][c0] + tc * v[r1][c1]
        return (1.0 - tr) * a + tr * b


# ----------------------------------------------------------------------------------------
# The scenario, compiled (defaults as in rust/core/src/config/).


class Model:
    def __init__(self, sc: dict):
        if sc.get("model", "9dof") != "9dof":
            raise NotImplementedError("the oracle implements the 9-DOF model only")
        env = sc.get("environment", {})
        if (env.get("atmosphere") or {"kind": "us76"}).get("kind") != "us76":
            raise NotImplementedError("the oracle implements the US76 atmosphere only")
        if env.get("turbulence") is not None:
            raise NotImplementedError("the oracle has no turbulence")
        self.atm = Atmosphere(
            env.get("temperature_offset_k", 0.0), env.get("ground_alt_msl_m", 0.0)
        )
        grav = env.get("gravity", {"kind": "constant"})
        if grav.get("kind", "constant") == "constant":
            g = grav.get("g_mps2", G0)
            self.gravity = lambda alt: g
        else:
            mu = grav.get("mu_m3_s2", 3.986004418e14)
            rad = grav.get("radius_m", 6371007.1809)
            ground = self.atm.ground
            self.gravity = lambda alt: mu / (rad + alt + ground) ** 2
        wind = env.get("wind")
        if wind:
            turn = math.radians(wind.get("direction_offset_deg", 0.0))
            k = wind.get("speed_scale", 1.0)
            s, c = math.sin(turn), math.cos(turn)
            n0, e0 = np.asarray(wind["north_mps"], float), np.asarray(wind["east_mps"], float)
            self.wind_alt = np.asarray(wind["alt_m"], float)
            self.wind_n = k * (c * n0 - s * e0)
            self.wind_e = k * (s * n0 + c * e0)
            self.has_wind = True
        else:
            self.has_wind = False

        f = sc["forebody"]
        a = f["aero"]
        self.structure_mass = f["structure_mass_kg"]
        self.inertia = np.array([f["ixx_kgm2"], f["iyy_kgm2"], f["izz_kgm2"]], float)
        self.s_ref, self.d_ref = f["ref_area_m2"], f["ref_length_m"]
        off = np.array([0.0, -f.get("cg_offset_y_m", 0.0), -f.get("cg_offset_z_m", 0.0)])
        self.base = off + np.array([-f["cm_to_base_m"], 0.0, 0.0])
        self.aero_ref = off
        self.nose = off + np.array([f["length_m"] - f["cm_to_base_m"], 0.0, 0.0])
        al, ma = a["alpha_deg"], a["mach"]
        self.ca = Table2(al, ma, a["ca"], a.get("ca_scale", 1.0))
        self.cn = Table2(al, ma, a["cn"], a.get("cn_scale", 1.0))
        self.cm = Table2(al, ma, a["cm"], a.get("cm_scale", 1.0))
        self.cmq = a.get("cmq_per_rad", 0.0)
        self.clp = a.get("clp_per_rad", 0.0)
        cnr = a.get("cnr_per_rad")
        self.cnr = self.cmq if cnr is None else cnr

        self.stages = [Stage(s) for s in sc.get("stages", [])]
        self.stage_index = {s.name: i for i, s in enumerate(self.stages)}
        rc = sc.get("roll_control", {})
        self.kp = rc.get("kp_nm_per_rad", 2000.0)
        self.kd = rc.get("kd_nms_per_rad", 400.0)
        self.max_moment = rc.get("max_moment_nm", 600.0)
        self.bank_cmd = math.radians(rc.get("bank_cmd_deg", 0.0))
        self.rc_at_release = rc.get("active_at_release", False)
        end = sc.get("end", {})
        self.t_max = end.get("t_max_s", 120.0)
        self.impact_nose = end.get("impact_point", "cm") == "nose"
        self.max_swing_sin2 = math.sin(math.radians(end.get("max_canopy_swing_deg", 85.0))) ** 2
        self.events = sc.get("events", [])
        self.event_index = {e["name"]: i for i, e in enumerate(self.events)}
        for e in self.events:
            if e["trigger"]["kind"] not in ("time", "after_event"):
                raise NotImplementedError("the oracle implements time and after_event triggers")
        self.release = sc["release"]

    def wind_ned(self, alt: float) -> np.ndarray:
        if not self.has_wind:
            return np.zeros(3)
        return np.array(
            [
                np.interp(alt, self.wind_alt, self.wind_n),
                np.interp(alt, self.wind_alt, self.wind_e),
                0.0,
            ]
        )

    def release_mass(self) -> float:
        return self.structure_mass + sum(s.mass for s in self.stages)

    def initial_state(self) -> np.ndarray:
        r = self.release
        alt = r["alt_m"]
        _, sound = self.atm.sample(alt)
        speed = r["mach"] * sound if r.get("mach") is not None else r["speed_mps"]
        rad = math.radians
        q_iw = quat_mul(
            quat_mul(
                quat_axis_angle(2, rad(r.get("heading_deg", 0.0))),
                quat_axis_angle(1, rad(r.get("flight_path_deg", 0.0))),
            ),
            quat_axis_angle(0, rad(r.get("roll_deg", 0.0))),
        )
        al, be = rad(r.get("alpha_deg", 0.0)), rad(r.get("beta_deg", 0.0))
        q_wb = quat_mul(quat_axis_angle(2, -be), quat_axis_angle(1, al))
        q = quat_mul(q_iw, q_wb)
        c_if = dcm_from_quat(q)
        v_air = speed * np.array(
            [math.cos(al) * math.cos(be), math.sin(be), math.sin(al) * math.cos(be)]
        )
        v_body = v_air + c_if.T @ self.wind_ned(alt)
        y = np.zeros(NSTATE)
        y[X] = r.get("downrange_m", 0.0)
        y[Y] = r.get("crossrange_m", 0.0)
        y[Z] = -alt
        y[U : W + 1] = v_body
        y[QW : QZ + 1] = q
        y[P] = rad(r.get("p_dps", 0.0))
        y[Q] = rad(r.get("q_dps", 0.0))
        y[R] = rad(r.get("r_dps", 0.0))
        return y


class Stage:
    def __init__(self, s: dict):
        self.name = s["name"]
        self.diameter = s["diameter_m"]
        self.s0 = s["ref_area_m2"]
        self.mass = s["mass_kg"]
        self.roll_inertia = s["roll_inertia_kgm2"]
        self.l = s["riser_length_m"]
        self.ct = Table1(s["ct_mach"], s["ct"], s.get("ct_scale", 1.0))
        nf = s["normal_force"]
        self.lifting = nf["kind"] == "lifting"
        self.cn_alpha = nf["cn_alpha_per_rad"]
        if self.lifting:
            # Trim: canopy axis trim_alpha_deg BELOW its relative wind -> alpha_z = -trim.
            self.trim = -math.radians(nf["trim_alpha_deg"])
            self.cy_beta = nf["cy_beta_per_rad"]
        self.k_tors = s.get("torsion_stiffness_nm_per_rad", 0.0)
        self.c_tors = s.get("torsion_damping_nms_per_rad", 0.0)
        inf = s["inflation"]
        self.infl_tau = inf["kind"] == "shape"
        if self.infl_tau:
            self.fill_constant = inf["fill_constant"]
            self.shape = Table1(inf["tau"], inf["fraction"])
        else:
            self.shape = Table1(inf["t_s"], inf["fraction"])
        self.reefing = [(r["fraction"], r.get("disreef_after_s")) for r in s.get("reefing", [])]
        self.added_mass_coeff = s.get("added_mass_coeff", 0.0)

    def fill_time(self, speed: float) -> float:
        return self.fill_constant * self.diameter / max(speed, 1.0) if self.infl_tau else 1.0

    def target(self, phase: int) -> float:
        return self.reefing[phase][0] if phase < len(self.reefing) else 1.0


class CanopyMode:
    def __init__(self, stage: int, t_ls: float, phase: int, t_phase: float, f_start, t_fill):
        self.stage, self.t_ls, self.phase = stage, t_ls, phase
        self.t_phase, self.f_start, self.t_fill = t_phase, f_start, t_fill

    def fraction(self, st: Stage, t: float) -> float:
        dt = max(t - self.t_phase, 0.0)
        s = st.shape(dt / self.t_fill) if st.infl_tau else st.shape(dt)
        return self.f_start + (st.target(self.phase) - self.f_start) * s


class Mode:
    def __init__(self, mass: float, roll_control: bool):
        self.mass = mass
        self.canopy: CanopyMode | None = None
        self.roll_control = roll_control


# ----------------------------------------------------------------------------------------
# Loads and the 9-DOF right-hand side.


def forebody_aero(m: Model, rho, sound, v_rel, omega):
    speed = math.sqrt(v_rel @ v_rel)
    force, moment = np.zeros(3), np.zeros(3)
    if speed < MIN_AIRSPEED:
        return force, moment
    lat = math.hypot(v_rel[1], v_rel[2])
    alpha_deg = math.degrees(math.atan2(lat, v_rel[0]))
    mach = speed / sound
    qs = 0.5 * rho * speed * speed * m.s_ref
    qsd = qs * m.d_ref
    force[0] = -m.ca(alpha_deg, mach) * qs
    if lat > 1e-12 * speed:
        ny, nz = v_rel[1] / lat, v_rel[2] / lat
        cn, cm = m.cn(alpha_deg, mach), m.cm(alpha_deg, mach)
        force[1], force[2] = -cn * qs * ny, -cn * qs * nz
        moment[1], moment[2] = cm * qsd * nz, -cm * qsd * ny
    k = qsd * m.d_ref / (2.0 * speed)
    moment += np.array([m.clp, m.cmq, m.cnr]) * omega * k
    moment += cross(m.aero_ref, force)
    return force, moment


def canopy_aero(st: Stage, rho, sound, v_rel_p, fraction):
    """Aerodynamic force in P axes (x_P from the canopy toward the forebody)."""
    speed = math.sqrt(v_rel_p @ v_rel_p)
    if speed < MIN_AIRSPEED:
        return np.zeros(3)
    qsf = 0.5 * rho * speed * speed * st.s0 * fraction
    u, v, w = v_rel_p
    f = np.array([-st.ct(speed / sound) * qsf, 0.0, 0.0])
    if st.lifting:
        f[2] = -st.cn_alpha * (math.atan2(w, u) - st.trim) * qsf
        f[1] = -st.cy_beta * math.atan2(v, u) * qsf
    else:
        lat = math.hypot(v, w)
        if lat > 1e-12 * speed:
            n = -st.cn_alpha * math.atan2(lat, u) * qsf / lat
            f[1], f[2] = n * v, n * w
    return f


def swing_geometry(y):
    """e, e_dot (F axes), sigma, eta, sigma_dot from the canopy block."""
    g2, g3, g2d, g3d = y[G2], y[G3], y[G2D], y[G3D]
    g1 = -math.sqrt(max(1.0 - g2 * g2 - g3 * g3, MIN_G1_SQ))
    g1d = -(g2 * g2d + g3 * g3d) / g1
    eta = math.asin(min(max(-g3, -1.0), 1.0))
    sigma = math.atan2(-g2, -g1)
    sigma_dot = (g1 * g2d - g2 * g1d) / max(g1 * g1 + g2 * g2, MIN_G1_SQ)
    return np.array([g1, g2, g3]), np.array([g1d, g2d, g3d]), sigma, eta, sigma_dot


def rhs(m: Model, mode: Mode, t: float, y: np.ndarray, want_tension: bool = False):
    c_if = dcm_from_quat(y[QW : QZ + 1])
    c_fi = c_if.T
    vel = y[U : W + 1]
    w = y[P : R + 1]
    alt = -y[Z]
    rho, sound = m.atm.sample(alt)
    wind_f = c_fi @ m.wind_ned(alt) if m.has_wind else np.zeros(3)
    force, moment = forebody_aero(m, rho, sound, vel - wind_f, w)
    if mode.roll_control:
        # Bank: the body's y and z axes against the local down vector (heading-independent).
        down = np.array([0.0, 0.0, 1.0])
        bank = math.atan2(c_if[:, 1] @ down, c_if[:, 2] @ down)
        err = wrap_pi(bank - m.bank_cmd)
        moment[0] += min(max(-m.kp * err - m.kd * w[0], -m.max_moment), m.max_moment)
    g_f = c_fi[:, 2] * m.gravity(alt)
    mf = mode.mass
    inertia = m.inertia
    dy = np.zeros(NSTATE)
    tension = 0.0

    cm = mode.canopy
    if cm is not None:
        st = m.stages[cm.stage]
        ell = st.l
        e, e_dot, sigma, eta, sigma_dot = swing_geometry(y)
        rho_vec = m.base + ell * e
        v_p = vel + cross(w, rho_vec) + ell * e_dot
        r_p = y[X : Z + 1] + c_if @ rho_vec
        alt_p = -r_p[2]
        rho_p, sound_p = m.atm.sample(alt_p)
        wind_p = c_fi @ m.wind_ned(alt_p) if m.has_wind else np.zeros(3)
        xi = y[XI]
        c_pf = rot_x(xi) @ rot_y(-eta) @ rot_z(sigma)
        frac = cm.fraction(st, t)
        f_p = c_pf.T @ canopy_aero(st, rho_p, sound_p, c_pf @ (v_p - wind_p), frac)
        m_eff = st.mass
        if st.added_mass_coeff != 0.0:
            dp = 0.7 * st.diameter
            m_eff += st.added_mass_coeff * rho_p * math.pi / 6 * dp**3 * max(frac, 0.0) ** 1.5
        a_p_ext = (f_p + g_f * st.mass) / m_eff
        a_f_ext = (force + g_f * mf) / mf
        # Riser torsion on xi; reaction on the forebody about +e.
        xi_dot = y[SPIN] + w @ e - sigma_dot * math.sin(eta)
        tau = -st.k_tors * xi - st.c_tors * xi_dot
        moment = moment + e * tau
        # Constraint e . e_ddot = -|e_dot|^2 -> riser tension T (closed form).
        wd0 = (moment - cross(w, inertia * w)) / inertia
        c_vec = cross(m.base, e) / inertia
        a0 = (
            a_p_ext
            - a_f_ext
            - cross(wd0, rho_vec)
            - cross(w, cross(w, rho_vec))
            - 2.0 * ell * cross(w, e_dot)
        )
        bvec = e * (1.0 / m_eff + 1.0 / mf) + cross(c_vec, rho_vec)
        tension = (e @ a0 + ell * (e_dot @ e_dot)) / (e @ bvec)
        e_ddot = (a0 - bvec * tension) / ell
        dy[G2], dy[G3] = y[G2D], y[G3D]
        dy[G2D], dy[G3D] = e_ddot[1], e_ddot[2]
        dy[XI] = xi_dot
        dy[SPIN] = tau / st.roll_inertia
        force = force + e * tension
        moment = moment + cross(m.base, e * tension)

    total = force + g_f * mf
    dy[X : Z + 1] = c_if @ vel
    dy[U : W + 1] = total / mf - cross(w, vel)
    dy[P : R + 1] = (moment - cross(w, inertia * w)) / inertia
    q = y[QW : QZ + 1]
    dq = 0.5 * quat_mul(q, np.array([0.0, w[0], w[1], w[2]])) + q * (1.0 - q @ q)
    dy[QW : QZ + 1] = dq
    if want_tension:
        return dy, tension, force[0] / mf
    return dy


# ----------------------------------------------------------------------------------------
# Mission: events, line stretch, release, disreef.


def air_speed_cm(m: Model, y) -> float:
    c_if = dcm_from_quat(y[QW : QZ + 1])
    wind_f = c_if.T @ m.wind_ned(-y[Z]) if m.has_wind else np.zeros(3)
    v = y[U : W + 1] - wind_f
    return math.sqrt(v @ v)


def line_stretch(m: Model, y) -> np.ndarray:
    """The canopy appears trailing along the relative wind at the base, with the base's
    velocity (e fixed in inertial space) and no relative roll rate."""
    c_if = dcm_from_quat(y[QW : QZ + 1])
    w = y[P : R + 1]
    base_pos = y[X : Z + 1] + c_if @ m.base
    wind = c_if.T @ m.wind_ned(-base_pos[2]) if m.has_wind else np.zeros(3)
    v_base = y[U : W + 1] + cross(w, m.base) - wind
    speed = math.sqrt(v_base @ v_base)
    if speed < 1e-3:
        raise RuntimeError("no relative wind at the base at line stretch")
    e = -v_base / speed
    if e[0] >= 0.0 or e[1] ** 2 + e[2] ** 2 >= m.max_swing_sin2:
        raise RuntimeError("relative wind at the base beyond the swing limit at line stretch")
    e_dot = -cross(w, e)
    out = y.copy()
    out[G2], out[G3], out[G2D], out[G3D] = e[1], e[2], e_dot[1], e_dot[2]
    out[XI] = 0.0
    e2, _, _, eta, sigma_dot = swing_geometry(out)
    out[SPIN] = -(w @ e2) + sigma_dot * math.sin(eta)
    return out


def impact_altitude(m: Model, y) -> float:
    if m.impact_nose:
        return -(y[Z] + (dcm_from_quat(y[QW : QZ + 1]) @ m.nose)[2])
    return -y[Z]


def fly(
    scenario: dict, rtol: float = 1e-10, atol: float | np.ndarray = 1e-10, method: str = "DOP853"
) -> dict:
    """Flies one trajectory (``atol`` a number or one value per state component). Returns
    t_s, states (n x 19), impact_time_s (NaN without impact), final_state, status,
    apex_alt_m / apex_time_s, the fired events, n_rhs."""
    m = Model(scenario)
    y = m.initial_state()
    mode = Mode(m.release_mass(), m.rc_at_release)
    nev = len(m.events)
    fired: list[float | None] = [None] * nev
    log: list[tuple[str, float]] = [("release", 0.0)]
    ts, ys = [np.array([0.0])], [y[None, :]]
    deployed: set[int] = set()
    n_rhs = 0
    apex = (-y[Z], 0.0)

    def due(i: int) -> float | None:
        if fired[i] is not None:
            return None
        trig = m.events[i]["trigger"]
        if trig["kind"] == "time":
            return trig["t_s"]
        parent = fired[m.event_index[trig["event"]]]
        return None if parent is None else parent + trig["dt_s"]

    def disreef_due() -> float | None:
        cm = mode.canopy
        if cm is None:
            return None
        reef = m.stages[cm.stage].reefing
        if cm.phase >= len(reef) or reef[cm.phase][1] is None:
            return None
        return cm.t_ls + reef[cm.phase][1]

    def apply(kind: str, stage: int | None, t: float, y: np.ndarray) -> np.ndarray:
        if kind == "line_stretch":
            if mode.canopy is not None or stage in deployed:
                raise RuntimeError(f"stage conflict at line stretch of stage {stage}")
            y_new = line_stretch(m, y)
            speed = air_speed_cm(m, y)
            st = m.stages[stage]
            mode.mass -= st.mass
            mode.canopy = CanopyMode(stage, t, 0, t, 0.0, st.fill_time(speed))
            deployed.add(stage)
            return y_new
        if kind == "release":
            if mode.canopy is None or mode.canopy.stage != stage:
                raise RuntimeError(f"release of stage {stage}, which is not attached")
            mode.canopy = None
            y_new = y.copy()
            y_new[13:] = 0.0
            return y_new
        if kind == "disreef":
            cm = mode.canopy
            if cm is None or cm.stage != stage:
                raise RuntimeError(f"disreef of stage {stage}, which is not attached")
            st = m.stages[stage]
            if cm.phase < len(st.reefing):
                mode.canopy = CanopyMode(
                    stage,
                    cm.t_ls,
                    cm.phase + 1,
                    t,
                    cm.fraction(st, t),
                    st.fill_time(air_speed_cm(m, y)),
                )
            return y
        if kind == "roll_control_on":
            mode.roll_control = True
        elif kind == "roll_control_off":
            mode.roll_control = False
        return y

    def fire_due(t: float, y: np.ndarray) -> np.ndarray:
        while True:
            any_fired = False
            for i in range(nev):
                ti = due(i)
                if ti is not None and ti <= t:
                    fired[i] = t
                    act = m.events[i]["action"]
                    stage = m.stage_index.get(act.get("stage", ""))
                    y = apply(act["kind"], stage, t, y)
                    log.append((m.events[i]["name"], t))
                    any_fired = True
            td = disreef_due()
            if td is not None and td <= t:
                y = apply("disreef", mode.canopy.stage, t, y)
                log.append(("auto_disreef", t))
                any_fired = True
            if not any_fired:
                return y
            ts.append(np.array([t]))
            ys.append(y[None, :])

    t = 0.0
    y = fire_due(0.0, y)
    status, t_impact = "time_limit", math.nan
    while True:
        deadline = m.t_max
        for i in range(nev):
            ti = due(i)
            if ti is not None:
                deadline = min(deadline, ti)
        td = disreef_due()
        if td is not None:
            deadline = min(deadline, td)

        def ev_impact(tt, yy):
            return impact_altitude(m, yy)

        def ev_apex(tt, yy):
            return (dcm_from_quat(yy[QW : QZ + 1]) @ yy[U : W + 1])[2]

        ev_impact.terminal, ev_impact.direction = True, -1
        ev_apex.terminal, ev_apex.direction = False, 1
        events = [ev_impact, ev_apex]
        if mode.canopy is not None:

            def ev_swing(tt, yy):
                return m.max_swing_sin2 - (yy[G2] ** 2 + yy[G3] ** 2)

            ev_swing.terminal, ev_swing.direction = True, -1
            events.append(ev_swing)

        seg_mode = mode

        def fun(tt, yy, seg_mode=seg_mode):
            return rhs(m, seg_mode, tt, yy)

        sol = solve_ivp(fun, (t, deadline), y, method=method, rtol=rtol, atol=atol, events=events)
        n_rhs += sol.nfev
        if sol.status < 0:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        ts.append(sol.t[1:])
        ys.append(sol.y.T[1:])
        for ya, ta in zip(sol.y_events[1], sol.t_events[1]):
            if -ya[Z] > apex[0]:
                apex = (-ya[Z], ta)
        t, y = sol.t[-1], sol.y[:, -1].copy()
        if sol.status == 1:
            if len(sol.t_events[0]):
                status, t_impact = "impact", float(sol.t_events[0][0])
                log.append(("impact", t_impact))
            else:
                status = "canopy_swing_limit"
            break
        if t >= m.t_max:
            break
        y = fire_due(t, y)

    t_s = np.concatenate(ts)
    states = np.vstack(ys)
    k = int(np.argmax(-states[:, Z]))
    if -states[k, Z] > apex[0]:
        apex = (-states[k, Z], t_s[k])
    return {
        "t_s": t_s,
        "states": states,
        "impact_time_s": t_impact,
        "final_state": y,
        "status": status,
        "apex_alt_m": apex[0],
        "apex_time_s": apex[1],
        "events": log,
        "n_rhs": n_rhs,
    }


NOTIONAL = Path(__file__).resolve().parents[2] / "rust/core/tests/data/notional_laydown.json"


def load_notional() -> dict:
    return json.loads(NOTIONAL.read_text())


def _summary(out: dict) -> str:
    y = out["final_state"]
    v_ned = dcm_from_quat(y[QW : QZ + 1]) @ y[U : W + 1]
    return (
        f"status {out['status']}: apex {out['apex_alt_m']:.3f} m at {out['apex_time_s']:.4f} s;"
        f" impact t = {out['impact_time_s']:.6f} s, downrange {y[X]:.4f} m, "
        f"crossrange {y[Y]:.4f} m, speed {np.linalg.norm(v_ned):.5f} m/s, "
        f"path angle {math.degrees(math.atan2(v_ned[2], math.hypot(v_ned[0], v_ned[1]))):.3f}"
        f" deg; {out['n_rhs']} RHS evaluations"
    )


if __name__ == "__main__":
    sc = load_notional()
    for meth, tol in (("RK45", 1e-6), ("DOP853", 1e-6), ("DOP853", 1e-10)):
        t0 = time.perf_counter()
        res = fly(sc, rtol=tol, atol=tol, method=meth)
        dt = time.perf_counter() - t0
        print(f"{meth} rtol=atol={tol:g}: {dt:.3f} s wall")
        print("  " + _summary(res))

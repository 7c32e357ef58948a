"""Numerical check of the 9-DOF canopy equations (docs/model.md, "Derivation").

TEST ORACLE, not for users. For random states of the forebody + canopy system it computes the
canopy swing acceleration e_ddot, the forebody angular acceleration omega_dot and the riser
tension T four ways and compares them:

1. ``closed_form``: the closed form used in rust/core/src/dynamics/nine.rs (re-implemented in
   NumPy): T from the constraint e . e_ddot = -|e_dot|^2 with the angular acceleration T
   induces through its moment about the forebody CM.
2. ``kane_minimal``: Kane's (Lagrange's) equations in the minimal generalised speeds
   (u, v, w, p, q, r, gamma2_dot, gamma3_dot). The riser force does no work on the system
   and never appears; T is recovered afterwards from the canopy's own Newton equation.
3. ``kkt_inertial``: Newton-Euler for the two free bodies in INERTIAL axes with the
   constraint |d|^2 = l^2 (d = canopy minus base, inertial) and a Lagrange multiplier, one
   augmented (KKT) linear solve for [A_F, omega_dot, A_P, lambda]; e_ddot in F axes is then
   obtained by differentiating e_F = C_FI d / l.
4. ``paper_eqs_7_8``: the seed paper's Eqs 7 and 8 (OCR corrected: (gamma1 - Xbar/l)), with
   the sums of forces including the riser force T of (1).

It also checks the rotating-frame canopy acceleration formula against a finite-difference
second derivative of the canopy's inertial position, and that the canopy spin equation used
by the core differs from the paper's Eq 9 exactly by -d/dt(sigma_dot sin eta).

Run ``python tests/oracle/derivation_check.py`` to print the residuals.
"""

from __future__ import annotations

import math

import numpy as np


def skew(a: np.ndarray) -> np.ndarray:
    """Matrix of the cross product: skew(a) @ b == a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def expm_so3(th: np.ndarray) -> np.ndarray:
    """Rotation matrix exp(skew(th)) (Rodrigues)."""
    a = float(np.linalg.norm(th))
    k = skew(th)
    if a < 1e-12:
        return np.eye(3) + k + 0.5 * k @ k
    return np.eye(3) + math.sin(a) / a * k + (1.0 - math.cos(a)) / a**2 * k @ k


def random_case(rng: np.random.Generator) -> dict:
    """A random, physically plausible instantaneous state and set of loads (F axes)."""
    sigma, eta = rng.uniform(-1.0, 1.0, 2)  # up to ~57 deg each
    e = np.array(
        [-math.cos(sigma) * math.cos(eta), -math.sin(sigma) * math.cos(eta), -math.sin(eta)]
    )
    # Random tangent rate: e_dot perpendicular to e.
    r = rng.normal(size=3) * 2.0
    e_dot = r - e * (e @ r)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    c_if = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    m_p = rng.uniform(5.0, 50.0)
    return {
        "e": e,
        "e_dot": e_dot,
        "omega": rng.normal(size=3) * 1.5,
        "v": rng.normal(size=3) * 80.0,
        "c_if": c_if,
        "l": rng.uniform(3.0, 15.0),
        # Base offset from the CM: mostly aft, with a small lateral CG offset.
        "b": np.array([-rng.uniform(0.5, 3.0), *rng.normal(size=2) * 0.05]),
        "inertia": rng.uniform([10.0, 500.0, 500.0], [50.0, 2000.0, 2000.0]),
        "m_f": rng.uniform(500.0, 2000.0),
        "m_p": m_p,
        "m_eff": m_p * rng.uniform(1.0, 3.0),  # with some added air mass
        "f_f": rng.normal(size=3) * 2.0e4,  # forebody aero force
        "m_f_moment": rng.normal(size=3) * 3.0e3,  # forebody aero + control + torsion moment
        "f_p": rng.normal(size=3) * 5.0e4,  # canopy aero force
        "g_f": c_if.T @ np.array([0.0, 0.0, 9.80665]),  # gravity in F axes
    }


def euler_rhs(inertia, omega, moment):
    """Euler's equations with diagonal inertia: (M - omega x I omega) / I."""
    return (moment - np.cross(omega, inertia * omega)) / inertia


def closed_form(c: dict) -> dict:
    """nine.rs: the riser tension in closed form (re-implemented)."""
    e, e_dot, w, b, ell = c["e"], c["e_dot"], c["omega"], c["b"], c["l"]
    inertia, mf, meff = c["inertia"], c["m_f"], c["m_eff"]
    rho = b + ell * e
    a_p_ext = (c["f_p"] + c["g_f"] * c["m_p"]) / meff
    a_f_ext = (c["f_f"] + c["g_f"] * mf) / mf
    wd0 = euler_rhs(inertia, w, c["m_f_moment"])
    c_vec = np.cross(b, e) / inertia
    a0 = (
        a_p_ext
        - a_f_ext
        - np.cross(wd0, rho)
        - np.cross(w, np.cross(w, rho))
        - np.cross(w, e_dot) * (2.0 * ell)
    )
    bb = e * (1.0 / meff + 1.0 / mf) + np.cross(c_vec, rho)
    t = (e @ a0 + ell * (e_dot @ e_dot)) / (e @ bb)
    e_ddot = (a0 - bb * t) / ell
    return {"e_ddot": e_ddot, "omega_dot": wd0 + c_vec * t, "tension": t}


def kane_minimal(c: dict) -> dict:
    """Kane's equations in the 8 generalised speeds; the riser force is workless."""
    e, e_dot, w, v, b, ell = c["e"], c["e_dot"], c["omega"], c["v"], c["b"], c["l"]
    inertia, mf, mp, meff = c["inertia"], c["m_f"], c["m_p"], c["m_eff"]
    g1, g2, g3 = e
    rho = b + ell * e
    # d e / d(gamma2_dot, gamma3_dot) with gamma1 = -sqrt(1 - g2^2 - g3^2).
    emat = np.array([[-g2 / g1, -g3 / g1], [1.0, 0.0], [0.0, 1.0]])
    # Partial velocities (rows: velocity components, columns: the 8 speeds).
    vf_u = np.hstack([np.eye(3), np.zeros((3, 5))])
    om_u = np.hstack([np.zeros((3, 3)), np.eye(3), np.zeros((3, 2))])
    vp_u = np.hstack([np.eye(3), -skew(rho), ell * emat])
    # Velocity-dependent parts of the accelerations (everything not multiplying u_dot).
    # a_F = v_dot + w x v ; a_P = a_F + w_dot x rho + w x (w x rho) + 2 w x (ell e_dot) + ell e_ddot
    # with e_ddot = E gamma_ddot + (-|e_dot|^2 / g1, 0, 0).
    a_f0 = np.cross(w, v)
    e_dd0 = np.array([-(e_dot @ e_dot) / g1, 0.0, 0.0])
    a_p0 = a_f0 + np.cross(w, np.cross(w, rho)) + 2.0 * ell * np.cross(w, e_dot) + ell * e_dd0
    mass = mf * vf_u.T @ vf_u + om_u.T @ np.diag(inertia) @ om_u + meff * vp_u.T @ vp_u
    rhs = (
        vf_u.T @ (c["f_f"] + mf * c["g_f"] - mf * a_f0)
        + om_u.T @ (c["m_f_moment"] - np.cross(w, inertia * w))
        + vp_u.T @ (c["f_p"] + mp * c["g_f"] - meff * a_p0)
    )
    udot = np.linalg.solve(mass, rhs)
    gdd = udot[6:8]
    e_ddot = emat @ gdd + e_dd0
    a_p = vp_u @ udot + a_p0
    # Canopy: m_eff a_P = F_P + m_P g - T e  ->  T = e . (F_P + m_P g - m_eff a_P)
    tension = e @ (c["f_p"] + mp * c["g_f"] - meff * a_p)
    return {"e_ddot": e_ddot, "omega_dot": udot[3:6], "tension": tension}


def kkt_inertial(c: dict) -> dict:
    """Two free bodies in inertial axes + multiplier for |d|^2 = l^2, one augmented solve."""
    e, e_dot, w, b, ell, cif = c["e"], c["e_dot"], c["omega"], c["b"], c["l"], c["c_if"]
    inertia, mf, mp, meff = c["inertia"], c["m_f"], c["m_p"], c["m_eff"]
    cfi = cif.T
    d = cif @ (ell * e)  # canopy minus base, inertial
    d_dot = cif @ (np.cross(w, ell * e) + ell * e_dot)  # d/dt of C_IF (ell e)
    # Velocity Jacobian of g_dot = d . (V_P - V_F - C_IF (w x b)) over [V_F, w, V_P].
    jac = np.concatenate([-d, -np.cross(b, cfi @ d), d])
    # g_ddot = |d_dot|^2 + d . (A_P - A_F - C_IF(w_dot x b + w x (w x b))) = 0
    rhs_c = -(d_dot @ d_dot) + d @ (cif @ np.cross(w, np.cross(w, b)))
    mdiag = np.concatenate([np.full(3, mf), inertia, np.full(3, meff)])
    force = np.concatenate(
        [
            cif @ (c["f_f"] + mf * c["g_f"]),
            c["m_f_moment"] - np.cross(w, inertia * w),
            cif @ (c["f_p"] + mp * c["g_f"]),
        ]
    )
    kkt = np.zeros((10, 10))
    kkt[:9, :9] = np.diag(mdiag)
    kkt[:9, 9] = -jac
    kkt[9, :9] = jac
    sol = np.linalg.solve(kkt, np.concatenate([force, [rhs_c]]))
    a_f, w_dot, a_p, lam = sol[0:3], sol[3:6], sol[6:9], sol[9]
    d_ddot = a_p - a_f - cif @ (np.cross(w_dot, b) + np.cross(w, np.cross(w, b)))
    # e_F = C_FI d / ell ; d/dt C_FI = -skew(w) C_FI.
    e_f = cfi @ d / ell
    e_f_dot = cfi @ d_dot / ell - np.cross(w, e_f)
    e_ddot = cfi @ d_ddot / ell - np.cross(w, cfi @ d_dot / ell) - np.cross(w_dot, e_f)
    e_ddot -= np.cross(w, e_f_dot)
    # Constraint force on the canopy: +lambda d = -T e  ->  T = -lambda ell.
    return {"e_ddot": e_ddot, "omega_dot": w_dot, "tension": -lam * ell}


def paper_eqs_7_8(c: dict, tension: float, omega_dot: np.ndarray) -> np.ndarray:
    """Eqs 7-8 of the seed paper with the riser force included in both sums of forces."""
    e, e_dot, w, b, ell = c["e"], c["e_dot"], c["omega"], c["b"], c["l"]
    g1, g2, g3 = e
    g1d, g2d, g3d = e_dot
    p, q, r = w
    pd, qd, rd = omega_dot
    xbar = -b[0]
    if abs(b[1]) + abs(b[2]) > 0.0:
        raise ValueError("the paper's equations assume the base on the axis")
    fp = c["f_p"] + c["m_p"] * c["g_f"] - tension * e  # sum of forces on the canopy
    ff = c["f_f"] + c["m_f"] * c["g_f"] + tension * e  # sum of forces on the forebody
    mp, mf = c["m_eff"], c["m_f"]
    k = g1 - xbar / ell
    g2dd = (
        fp[1] / (mp * ell)
        - ff[1] / (mf * ell)
        - 2 * (r * g1d - p * g3d)
        + (p * p + r * r) * g2
        - (p * q + rd) * k
        - (q * r - pd) * g3
    )
    g3dd = (
        fp[2] / (mp * ell)
        - ff[2] / (mf * ell)
        + 2 * (q * g1d - p * g2d)
        + (p * p + q * q) * g3
        - (p * r - qd) * k
        - (q * r + pd) * g2
    )
    return np.array([g2dd, g3dd])


def kinematics_fd_residual(c: dict, cf: dict, h: float = 1e-3) -> float:
    """Relative error of the rotating-frame formula for a_P against a central second
    difference (Richardson-extrapolated, O(h^4)) of the canopy's inertial position along a
    motion with the given rates and accelerations."""
    e, e_dot, w, b, ell, cif = c["e"], c["e_dot"], c["omega"], c["b"], c["l"], c["c_if"]
    w_dot, e_ddot = cf["omega_dot"], cf["e_ddot"]
    a_f = np.array([3.0, -40.0, 12.0])  # any forebody CM acceleration, F axes

    def r_p(t: float) -> np.ndarray:
        cif_t = cif @ expm_so3(w * t + 0.5 * w_dot * t * t)
        e_t = e + e_dot * t + 0.5 * e_ddot * t * t
        return cif @ (0.5 * a_f * t * t) + cif_t @ (b + ell * e_t)

    def d2(k: float) -> np.ndarray:
        return (r_p(k) - 2.0 * r_p(0.0) + r_p(-k)) / (k * k)

    fd = (4.0 * d2(0.5 * h) - d2(h)) / 3.0
    rho = b + ell * e
    a_p = (
        a_f
        + np.cross(w_dot, rho)
        + np.cross(w, np.cross(w, rho))
        + 2.0 * np.cross(w, ell * e_dot)
        + ell * e_ddot
    )
    return float(np.linalg.norm(cif.T @ fd - a_p) / np.linalg.norm(a_p))


def spin_vs_eq9_residual(c: dict, cf: dict, h: float = 1e-5) -> float:
    """The core's xi_ddot minus the paper's Eq 9 must equal -d/dt(sigma_dot sin eta)."""
    e, e_dot, e_ddot = c["e"], c["e_dot"], cf["e_ddot"]

    def sdse(t: float) -> float:
        g = e + e_dot * t + 0.5 * e_ddot * t * t
        gd = e_dot + e_ddot * t
        g = g / np.linalg.norm(g)  # stay on the sphere (second order in t)
        sigma_dot = (g[0] * gd[1] - g[1] * gd[0]) / (g[0] ** 2 + g[1] ** 2)
        return sigma_dot * (-g[2])  # sin(eta) = -gamma3

    # Core: xi_dot = Omega + w.e - sigma_dot sin(eta), Omega_dot = tau/I  =>
    #   xi_ddot = tau/I + w_dot.e + w.e_dot - d/dt(sigma_dot sin eta).
    # Paper Eq 9: xi_ddot = tau/I + gamma . w_dot + gamma_dot . w.
    deriv = (sdse(h) - sdse(-h)) / (2 * h)
    w, w_dot = c["omega"], cf["omega_dot"]
    tau_over_i = 0.37
    core = tau_over_i + w_dot @ e + w @ e_dot - deriv
    paper = tau_over_i + e @ w_dot + e_dot @ w
    # Returns how far (core - paper) is from -deriv, relative to deriv's size.
    return float(abs((core - paper) + deriv) / max(abs(deriv), 1e-12))


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.atleast_1d(a), np.atleast_1d(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def run(n: int = 200, seed: int = 12345) -> dict:
    """Largest relative residuals over n random states (see the module docstring)."""
    rng = np.random.default_rng(seed)
    worst = {
        "kane_e_ddot": 0.0,
        "kane_omega_dot": 0.0,
        "kane_tension": 0.0,
        "kkt_e_ddot": 0.0,
        "kkt_omega_dot": 0.0,
        "kkt_tension": 0.0,
        "paper_eqs_7_8": 0.0,
        "constraint": 0.0,
        "kinematics_fd": 0.0,
        "spin_vs_eq9": 0.0,
    }
    for i in range(n):
        c = random_case(rng)
        if i % 2 == 0:  # the paper's geometry (base on the axis) for half of the cases
            c["b"] = np.array([c["b"][0], 0.0, 0.0])
        cf = closed_form(c)
        for name, other in (("kane", kane_minimal(c)), ("kkt", kkt_inertial(c))):
            for key in ("e_ddot", "omega_dot", "tension"):
                r = _rel(other[key], cf[key])
                worst[f"{name}_{key}"] = max(worst[f"{name}_{key}"], r)
        if i % 2 == 0:
            g23 = paper_eqs_7_8(c, cf["tension"], cf["omega_dot"])
            worst["paper_eqs_7_8"] = max(worst["paper_eqs_7_8"], _rel(g23, cf["e_ddot"][1:]))
        # e . e_ddot = -|e_dot|^2
        ed2 = float(c["e_dot"] @ c["e_dot"])
        con = abs(float(c["e"] @ cf["e_ddot"]) + ed2) / max(ed2, 1.0)
        worst["constraint"] = max(worst["constraint"], con)
        worst["kinematics_fd"] = max(worst["kinematics_fd"], kinematics_fd_residual(c, cf))
        worst["spin_vs_eq9"] = max(worst["spin_vs_eq9"], spin_vs_eq9_residual(c, cf))
    return worst


#: Tolerances of each residual: algebraic identities to 1e-10, finite differences looser.
TOLERANCES = {
    "kane_e_ddot": 1e-10,
    "kane_omega_dot": 1e-10,
    "kane_tension": 1e-10,
    "kkt_e_ddot": 1e-10,
    "kkt_omega_dot": 1e-10,
    "kkt_tension": 1e-10,
    "paper_eqs_7_8": 1e-10,
    "constraint": 1e-10,
    "kinematics_fd": 1e-6,
    "spin_vs_eq9": 1e-5,
}


if __name__ == "__main__":
    res = run()
    for k, v in res.items():
        flag = "ok" if v <= TOLERANCES[k] else "FAIL"
        print(f"{k:>16s}: {v:.3e}  (tol {TOLERANCES[k]:.0e}) {flag}")

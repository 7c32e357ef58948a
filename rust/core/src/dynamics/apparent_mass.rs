//! The canopy's apparent-mass tensor (`stages[k].apparent_mass`, 12-DOF only; docs/model.md
//! §12.2, after Lissaman & Brown, AIAA 93-1236): in canopy axes C the air the canopy carries
//! has the momentum P = A w and the angular momentum Pi = A_r omega, with w its velocity
//! relative to the air and
//!
//!   A = rho V diag(k_a, k_n, k_n),   A_r = rho V (D_p/2)^2 f diag(0, k_r, k_r),
//!   V = (pi/6) D_p^3 f^1.5,  D_p = 0.7 D0,
//!
//! growing with the inflated fraction f and the density. Kirchhoff's equations with the
//! growth's momentum term d(A w)/dt give, with F and M the other loads on the canopy (C axes)
//! and a the CM's inertial acceleration in C axes,
//!
//!   (m_P + A) a = F - omega x (A w) + A (omega x w) - A' w,
//!   (I + A_r) omega' = M - omega x ((I + A_r) omega) - w x (A w) - A_r' omega,
//!
//! (w x A w is Munk's moment). With A constant the kinetic energy with the air's,
//! (m_P |v|^2 + w.A w + omega.(I + A_r) omega) / 2, is conserved; a growing A takes
//! (w.A' w + omega.A_r' omega) / 2 out of it (the air is set moving inelastically).
//!
//! On a rotating Earth the air turns with the Earth at Omega (C axes Omega_C) and a parcel
//! of it accelerates at a_air (centripetal and Coriolis, [`AirMotion`]). Kirchhoff's
//! equations hold in the frame turning with the air, on w (relative to the air) and the rates
//! relative to it, omega_r = omega - Omega_C, with the Coriolis force and moment on the air's
//! impulses in their no-work form -(Omega_C x P + A (Omega_C x w)) and
//! -(Omega_C x Pi + A_r (Omega_C x omega_r)) (for an isotropic tensor the -2 Omega x P a
//! mass feels). Written with the inertial a and omega, the frame's terms collapse to
//! (docs/model.md §12.2)
//!
//!   (m_P + A) a = F + A a_air - omega x (A w) + A (omega x w) - A' w,
//!   (I + A_r) omega' = M - omega x (I omega + A_r omega_r) - w x (A w) - A_r' omega_r,
//!
//! and the conserved energy is the rotating frame's (Jacobi) one with the air's
//! (w.A w + omega_r.A_r omega_r) / 2. For an isotropic A and A_r = 0 this is the scalar added
//! mass of `canopy::added_mass` on the rotating Earth, term for term.

use nalgebra::{Matrix3, Vector3};

use crate::dynamics::{AirExchange, CanopyMode};
use crate::model::{ApparentMass, StageModel};
use crate::physics::atmosphere::AtmosphereSample;

/// The tensor's diagonals and their rates at one instant (C axes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ApparentTerms {
    /// diag(A), kg, and diag(A_r), kg m^2.
    pub mass: Vector3<f64>,
    pub inertia: Vector3<f64>,
    /// Their time derivatives.
    pub mass_rate: Vector3<f64>,
    pub inertia_rate: Vector3<f64>,
}

/// Half-width of the central difference of the inflated fraction in time, s.
const FRACTION_DT_S: f64 = 1e-6;
/// Half-width of the central difference of the density in altitude, m.
const DENSITY_DH_M: f64 = 0.5;

/// The fraction's rate at t (central difference; forward at the start of its phase).
pub fn fraction_rate(mode: &CanopyMode, stage: &StageModel, t: f64) -> f64 {
    let lo = (t - FRACTION_DT_S).max(mode.t_phase_s.min(t));
    let hi = t + FRACTION_DT_S;
    (mode.fraction(stage, hi) - mode.fraction(stage, lo)) / (hi - lo)
}

/// The density's rate along the canopy's climb `climb_mps` at altitude `alt_m` (`air_at`
/// gives the air at an altitude), kg/m^3/s.
pub fn density_rate(air_at: impl Fn(f64) -> AtmosphereSample, alt_m: f64, climb_mps: f64) -> f64 {
    if climb_mps == 0.0 {
        return 0.0;
    }
    let up = air_at(alt_m + DENSITY_DH_M).density_kg_m3;
    let down = air_at(alt_m - DENSITY_DH_M).density_kg_m3;
    (up - down) / (2.0 * DENSITY_DH_M) * climb_mps
}

/// The tensor of `stage`'s canopy (coefficients `am`) in air of density `rho` (rate
/// `rho_rate`) at the drag-area fraction `fraction` (rate `fraction_rate`).
pub fn apparent_terms(
    stage: &StageModel,
    am: &ApparentMass,
    rho: f64,
    rho_rate: f64,
    fraction: f64,
    fraction_rate: f64,
) -> ApparentTerms {
    let dp = 0.7 * stage.diameter_m;
    let volume = std::f64::consts::FRAC_PI_6 * dp.powi(3);
    let f = fraction.max(0.0);
    let f_dot = if fraction > 0.0 { fraction_rate } else { 0.0 };
    let sf = f.sqrt();
    // rho V(f) and rho V(f) (D_p/2)^2 f with their rates.
    let m1 = rho * volume * f * sf;
    let m1_dot = volume * (rho_rate * f * sf + 1.5 * rho * sf * f_dot);
    let r2 = 0.25 * dp * dp;
    let i1 = m1 * r2 * f;
    let i1_dot = volume * r2 * (rho_rate * f * f * sf + 2.5 * rho * f * sf * f_dot);
    let diag = Vector3::new(am.axial_coeff, am.normal_coeff, am.normal_coeff);
    let rot = Vector3::new(0.0, am.rotational_coeff, am.rotational_coeff);
    ApparentTerms {
        mass: diag * m1,
        inertia: rot * i1,
        mass_rate: diag * m1_dot,
        inertia_rate: rot * i1_dot,
    }
}

/// The air's own motion at the canopy on a rotating Earth, C axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AirMotion {
    /// The Earth's (and the air's) rotation rate Omega_C, rad/s.
    pub omega: Vector3<f64>,
    /// The inertial acceleration of the air parcel at the canopy, a_air, m/s^2.
    pub acceleration: Vector3<f64>,
}

/// The canopy's inertial acceleration and angular acceleration, both in C axes, under the
/// loads `force` and `moment` (C axes, everything but the air's inertia) with its mass
/// `mass_kg`, inertia `inertia` and the tensor `ap`; `w` is its velocity relative to the air
/// and `omega` its inertial body rates (C axes); `air` the air's motion on a rotating Earth
/// (None: still air on the flat Earth). The module's equations.
#[allow(clippy::too_many_arguments)]
pub fn accelerations(
    ap: &ApparentTerms,
    mass_kg: f64,
    inertia: &Vector3<f64>,
    force: &Vector3<f64>,
    moment: &Vector3<f64>,
    w: &Vector3<f64>,
    omega: &Vector3<f64>,
    air: Option<AirMotion>,
) -> (Vector3<f64>, Vector3<f64>) {
    let p = ap.mass.component_mul(w);
    let mut f = force - omega.cross(&p) + ap.mass.component_mul(&omega.cross(w))
        - ap.mass_rate.component_mul(w);
    let i_total = inertia + ap.inertia;
    let (h, omega_r) = match air {
        None => (i_total.component_mul(omega), *omega),
        Some(air) => {
            f += ap.mass.component_mul(&air.acceleration);
            let omega_r = omega - air.omega;
            let h = inertia.component_mul(omega) + ap.inertia.component_mul(&omega_r);
            (h, omega_r)
        }
    };
    let a = f.component_div(&(ap.mass.add_scalar(mass_kg)));
    let m = moment - omega.cross(&h) - w.cross(&p) - ap.inertia_rate.component_mul(&omega_r);
    (a, m.component_div(&i_total))
}

/// The air's kinetic energy (w.A w + omega.A_r omega) / 2, J (`omega` the rates relative to
/// the air: omega_r on a rotating Earth).
pub fn kinetic_energy(ap: &ApparentTerms, w: &Vector3<f64>, omega: &Vector3<f64>) -> f64 {
    0.5 * (w.component_mul(w).dot(&ap.mass) + omega.component_mul(omega).dot(&ap.inertia))
}

/// The power the tensor's change puts into the motion, W: -(w.A' w + omega.A_r' omega) / 2
/// (negative while it grows).
pub fn growth_power(ap: &ApparentTerms, w: &Vector3<f64>, omega: &Vector3<f64>) -> f64 {
    -0.5 * (w.component_mul(w).dot(&ap.mass_rate)
        + omega.component_mul(omega).dot(&ap.inertia_rate))
}

/// In a wind that differs between the canopy and the audit's reference air (the wind at the
/// forebody) by `dw` (local less reference, C axes), the rate at which the air's kinetic
/// energy counted against the reference air, (w_ref.A w_ref)/2 with w_ref = w + dw, changes
/// with no work done on it, W: (dw.A' dw)/2 - omega.(dw x A dw), the tensor's growth and its
/// turn with the canopy (`omega` its rates relative to the air); docs/model.md §12.2.
pub fn wind_difference_power(ap: &ApparentTerms, dw: &Vector3<f64>, omega: &Vector3<f64>) -> f64 {
    0.5 * dw.component_mul(dw).dot(&ap.mass_rate) - omega.dot(&dw.cross(&ap.mass.component_mul(dw)))
}

/// Adds the air the canopy carries to the audit's [`AirExchange`]: its momentum
/// C_NC A C_CN v (`v` the canopy's velocity relative to the Earth, inertial axes) and its
/// tensor, in the local NED axes at the forebody (`c_ni` the inertial-to-NED turn: the
/// identity on the flat Earth, whose inertial axes they are).
pub fn add_air_exchange(
    air: &mut AirExchange,
    ap: &ApparentTerms,
    c_ni: &Matrix3<f64>,
    c_ic: &Matrix3<f64>,
    v: &Vector3<f64>,
) {
    let c_nc = c_ni * c_ic;
    let a_ned = c_nc * Matrix3::from_diagonal(&ap.mass) * c_nc.transpose();
    air.momentum_ned += a_ned * (c_ni * v);
    air.apparent_ned += a_ned;
}

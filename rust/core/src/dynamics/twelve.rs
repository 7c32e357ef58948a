//! The 12-DOF reference model: the forebody and the canopy each a 6-DOF rigid body, joined by
//! an elastic riser that pulls only in tension. It checks the 9-DOF reduction (the seed paper
//! checked its 9-DOF code against SANAF, two 6-DOF bodies) and gives riser loads directly.
//!
//! # Bodies
//! - Forebody: exactly the 9-DOF's 6-DOF block (`forebody`): own loads (aerodynamics, roll
//!   control), gravity, plus the riser force at the base b (`ForebodyModel::base_m`, F axes)
//!   and the torsion reaction.
//! - Canopy C: mass m_P (translation with the effective mass m_P + m_a, the 9-DOF's added air
//!   mass; gravity acts on m_P only), inertia diag(I_roll, I_t, I_t) about its CM in canopy
//!   axes (added mass does not add rotational inertia). x_C points from the canopy toward the
//!   forebody, as x_P. State: CM position and inertial velocity in inertial axes, q_IC, body
//!   rates in C axes (`state::twelve`).
//!
//! # Confluence point (the choice)
//! The riser attaches to the canopy at the confluence point, l_c = f_c l ahead of the canopy
//! CM along +x_C (`TwelveDof::confluence_fraction` = f_c, default
//! `DEFAULT_CONFLUENCE_FRACTION`). The tension then pulls the canopy's axis into line with the
//! riser (a towed body, stable), as the 9-DOF assumes (its canopy axis *is* the riser). With
//! f_c = 0 the riser acts at the CM and exerts no moment on the canopy but the torsion; the
//! canopy's pitch/yaw attitude is then driven by nothing (canopy aerodynamics are a force at the
//! CM, no moment) and drifts away from the riser, so its angle of attack, and for the lifting
//! canopy its lift, no longer follow the riser: not the 9-DOF's canopy. f_c = 0 is kept
//! available for comparison.
//!
//! # Riser (tension-only spring-damper)
//! l = `riser_length_m` (base to canopy CM, as the 9-DOF). Unstretched base-to-confluence
//! length L0 = l - l_c, so a taut, aligned, unstretched riser holds the canopy CM at l from the
//! base. The elastic element is the riser plus the suspension lines, about l long, so
//! k = EA / l, c = 2 zeta sqrt(k m_red), m_red = m_F m_P / (m_F + m_P) (m_F the forebody's
//! current mass). With r_B = r_F + C_IF b, r_K = r_C + C_IC (l_c, 0, 0) (confluence),
//! d_vec = r_K - r_B, d = |d_vec|, u = d_vec / d (base toward canopy), d_dot = u . (v_K - v_B):
//!
//!   T = max(0, k (d - L0) + c d_dot) if d > L0, else exactly 0 (slack: no compression).
//!
//! Force +T u on the forebody at the base (moment b x T u_F about its CM), -T u on the canopy
//! at the confluence point (moment (l_c, 0, 0) x (-T u_C) about its CM). Strain energy
//! k (d - L0)^2 / 2 while taut.
//!
//! # Torsion
//! Reference frame R: F turned by the yaw sigma and negative pitch -eta of the riser direction
//! e = C_FI u (the 9-DOF's P frame with xi = 0, `frames::dcm_pf`). The relative roll xi is the
//! twist about x of the rotation C_CR = C_CI C_IF C_RF^T (swing-twist decomposition; exactly
//! the 9-DOF's xi when x_C = x_R = -e), xi = atan2(M12 - M21, M11 + M22), wrapped into
//! (-pi, pi] (the 9-DOF integrates xi unwrapped; beyond half a turn of twist the two differ).
//! Its rate, as the 9-DOF's: xi_dot = (omega_C - omega_F) . x_R - sigma_dot sin(eta), inertial
//! angular velocities (exact when the canopy axis is on the riser). Moment
//! tau = -k_t xi - c_t xi_dot about x_C on the canopy, -tau about x_C on the forebody (a pure
//! couple: angular momentum is conserved).
//!
//! # Canopy aerodynamics
//! As the 9-DOF: `canopy::canopy_loads` with the air-relative velocity of the canopy CM in C
//! axes (wind and air at the canopy's altitude), the force applied at the CM; by default no
//! aerodynamic moment and no rate damping of the canopy's own rotation. Optional, per stage:
//! the moment Cm(alpha), Cmq about the CM (`canopy_moment`, added to M_C) and the
//! apparent-mass tensor (`apparent_mass`, whose equations then replace the canopy's two
//! below; docs/model.md §12.1-§12.2). Gravity on each body at its own altitude.
//!
//! # Equations
//!   forebody: as `forebody::write_rigid_body` with F = F_own + m_F g + T u_F,
//!             M = M_own + b x T u_F - tau x_C(F)
//!   canopy:   r_C' = v_C,  (m_P + m_a) v_C' = C_IC F_aero + m_P g - T u,
//!             q_IC' = q_IC (0, omega_C) / 2,
//!             I_C omega_C' = M_C - omega_C x I_C omega_C,
//!             M_C = (l_c, 0, 0) x C_CI(-T u) + tau e_x.
//!
//! With no canopy attached (before the first line stretch, after a release) the canopy block
//! is zero and so is its derivative.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

use crate::dynamics::apparent_mass;
use crate::dynamics::canopy::{added_mass, canopy_loads};
use crate::dynamics::canopy_moment::canopy_moment;
use crate::dynamics::cluster::MAX_CANOPIES;
use crate::dynamics::deployment;
use crate::dynamics::evaluation::{canopy_air, fill_canopy, Pass, RiserAngles};
use crate::dynamics::forebody::{
    add_canopy_energy, air_exchange_with, event_values_with, forebody_energy, forebody_only,
    line_stretch_geometry, CanopyEnergyInput, Kinematics,
};
use crate::dynamics::{
    AirExchange, CanopyMode, Dynamics, EnergyBudget, EnergyTerms, Evaluation, EventValues, Mode,
    Staging,
};
use crate::model::{Model, StageModel};
use crate::physics::frames::{
    canopy_angles, dcm_from_quat, dcm_pf, quat_derivative, zero_fast_atan2,
};
use crate::state::{twelve, State12};

/// Default confluence point: half the base-to-canopy-CM length ahead of the canopy CM (for the
/// notional stages about one nominal diameter, a typical suspension-line length).
pub const DEFAULT_CONFLUENCE_FRACTION: f64 = 0.5;

/// Below this riser length (m) its direction is undefined; the (slack) riser is taken along
/// -x_F.
const MIN_RISER_LENGTH_M: f64 = 1e-9;

/// Guard of the sigma rate at eta = +-90 deg (as the 9-DOF's).
const MIN_G1_SQ: f64 = 1e-12;

pub struct TwelveDof {
    pub model: Model,
    /// Confluence point ahead of the canopy CM as a fraction of `riser_length_m`, in [0, 1).
    pub confluence_fraction: f64,
}

impl TwelveDof {
    pub fn new(model: Model) -> Self {
        TwelveDof {
            model,
            confluence_fraction: DEFAULT_CONFLUENCE_FRACTION,
        }
    }

    /// With the confluence point `fraction * riser_length_m` ahead of the canopy CM (0 puts
    /// the attachment at the CM). Clamped into [0, 0.99].
    pub fn with_confluence_fraction(model: Model, fraction: f64) -> Self {
        let f = if fraction.is_finite() {
            fraction.clamp(0.0, 0.99)
        } else {
            DEFAULT_CONFLUENCE_FRACTION
        };
        TwelveDof {
            model,
            confluence_fraction: f,
        }
    }

    /// The riser constants of `stage` with the forebody at `forebody_mass_kg`.
    pub fn riser(&self, stage: &StageModel, forebody_mass_kg: f64) -> Riser {
        let l = stage.riser_length_m;
        let lc = self.confluence_fraction * l;
        // A modelled deployment's lines replace the riser's constants.
        let (ea, zeta) = stage
            .deployment
            .map_or((stage.riser_ea_n, stage.riser_damping_ratio), |d| {
                (d.lines_ea_n, d.lines_damping_ratio)
            });
        let k = ea / l;
        let mp = stage.mass_kg;
        let m_red = forebody_mass_kg * mp / (forebody_mass_kg + mp);
        Riser {
            length_m: l,
            confluence_m: lc,
            l0_m: l - lc,
            stiffness_n_per_m: k,
            damping_ns_per_m: 2.0 * zeta * (k * m_red).sqrt(),
        }
    }
}

/// The riser's constants for one stage (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Riser {
    /// l: base to canopy CM when taut, aligned and unstretched.
    pub length_m: f64,
    /// l_c: confluence point ahead of the canopy CM along x_C.
    pub confluence_m: f64,
    /// L0 = l - l_c: unstretched base-to-confluence distance.
    pub l0_m: f64,
    /// k = EA / l.
    pub stiffness_n_per_m: f64,
    /// c = 2 zeta sqrt(k m_red).
    pub damping_ns_per_m: f64,
}

impl Riser {
    /// Tension for the base-to-confluence distance `d` and its rate (0 when slack).
    #[inline]
    pub fn tension(&self, d: f64, d_dot: f64) -> f64 {
        if d > self.l0_m {
            (self.stiffness_n_per_m * (d - self.l0_m) + self.damping_ns_per_m * d_dot).max(0.0)
        } else {
            0.0
        }
    }

    /// Strain energy k (d - L0)^2 / 2 when taut, else 0.
    #[inline]
    pub fn strain_energy(&self, d: f64) -> f64 {
        let s = (d - self.l0_m).max(0.0);
        0.5 * self.stiffness_n_per_m * s * s
    }
}

/// The canopy's kinematic state, unpacked once per evaluation.
#[derive(Clone, Copy, Debug)]
pub struct CanopyKinematics {
    /// CM position and inertial velocity, inertial axes.
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    /// Body rates, C axes.
    pub omega: Vector3<f64>,
    /// The stored (possibly slightly unnormalised) q_IC.
    pub quat: Quaternion<f64>,
    /// Canopy to inertial, and back.
    pub c_ic: Matrix3<f64>,
    pub c_ci: Matrix3<f64>,
}

impl CanopyKinematics {
    pub fn from_state(y: &State12) -> CanopyKinematics {
        let c_ic = dcm_from_quat(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ]);
        CanopyKinematics {
            position: Vector3::new(y[twelve::X], y[twelve::Y], y[twelve::Z]),
            velocity: Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]),
            omega: Vector3::new(y[twelve::P], y[twelve::Q], y[twelve::R]),
            quat: Quaternion::new(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ]),
            c_ic,
            c_ci: c_ic.transpose(),
        }
    }
}

/// Riser geometry between the base and the confluence point.
#[derive(Clone, Copy, Debug)]
pub(super) struct RiserGeometry {
    /// Unit vector base -> confluence, inertial axes.
    pub(super) u: Vector3<f64>,
    /// Its rate, inertial axes.
    pub(super) u_dot: Vector3<f64>,
    pub(super) d: f64,
    pub(super) d_dot: f64,
}

pub(super) fn riser_geometry(
    kin: &Kinematics,
    base: &Vector3<f64>,
    can: &CanopyKinematics,
    riser: &Riser,
) -> RiserGeometry {
    let r_b = kin.point_position(base);
    let v_b = kin.c_if * (kin.velocity + kin.omega.cross(base));
    let k_c = Vector3::new(riser.confluence_m, 0.0, 0.0);
    let r_k = can.position + can.c_ic * k_c;
    let v_k = can.velocity + can.c_ic * can.omega.cross(&k_c);
    let d_vec = r_k - r_b;
    let dv = v_k - v_b;
    let d = d_vec.norm();
    if d > MIN_RISER_LENGTH_M {
        let u = d_vec / d;
        let d_dot = u.dot(&dv);
        RiserGeometry {
            u,
            u_dot: (dv - u * d_dot) / d,
            d,
            d_dot,
        }
    } else {
        RiserGeometry {
            u: kin.c_if * -Vector3::x(),
            u_dot: Vector3::zeros(),
            d,
            d_dot: dv.norm(),
        }
    }
}

/// The canopy's trailing distance for its stage's wake: from the forebody base (`base`, F
/// axes) to the canopy CM (`canopy`, inertial); 0, uncomputed, without a wake.
#[inline(always)]
pub(super) fn canopy_trail_m(
    stage: &crate::model::StageModel,
    kin: &Kinematics,
    base: &Vector3<f64>,
    canopy: &Vector3<f64>,
) -> f64 {
    if stage.wake.is_none() {
        return 0.0;
    }
    (canopy - kin.point_position(base)).norm()
}

pub(super) fn riser_angles(kin: &Kinematics, geo: &RiserGeometry) -> RiserAngles {
    let e = kin.c_fi * geo.u;
    // Rate seen in F: d/dt (C_FI u) = C_FI u_dot - omega x e.
    let e_dot = kin.c_fi * geo.u_dot - kin.omega.cross(&e);
    let sigma_dot = (e.x * e_dot.y - e.y * e_dot.x) / (e.x * e.x + e.y * e.y).max(MIN_G1_SQ);
    RiserAngles::of(e, e_dot, sigma_dot)
}

/// Relative roll xi of the canopy about the riser and its rate (module docs).
pub(super) fn relative_roll(
    kin: &Kinematics,
    can: &CanopyKinematics,
    ang: &RiserAngles,
) -> (f64, f64) {
    let c_rf = dcm_pf(ang.sigma, ang.eta, 0.0);
    let m = can.c_ci * kin.c_if * c_rf.transpose();
    let xi = zero_fast_atan2(m[(1, 2)] - m[(2, 1)], m[(1, 1)] + m[(2, 2)]);
    let x_r = kin.c_if * -ang.e;
    let w_rel = can.c_ic * can.omega - kin.c_if * kin.omega;
    let xi_dot = w_rel.dot(&x_r) - ang.sigma_dot * ang.eta.sin();
    (xi, xi_dot)
}

/// Inertia diag(I_roll, I_t, I_t) of a stage's canopy in C axes.
#[inline]
pub fn canopy_inertia(stage: &StageModel) -> Vector3<f64> {
    Vector3::new(
        stage.roll_inertia_kgm2,
        stage.transverse_inertia_kgm2,
        stage.transverse_inertia_kgm2,
    )
}

impl TwelveDof {
    /// Riser direction (base toward confluence) of the attached canopy, F axes.
    fn riser_direction_f(&self, cm: &CanopyMode, y: &State12) -> Vector3<f64> {
        let m = &self.model;
        let stage = &m.stages[cm.stage];
        let kin = Kinematics::from_state(y, &m.env);
        let can = CanopyKinematics::from_state(y);
        // The mass does not enter the geometry.
        let riser = self.riser(stage, 1.0);
        let geo = riser_geometry(&kin, &m.forebody.base_m, &can, &riser);
        kin.c_fi * geo.u
    }
}

/// L0 - d of `riser` (positive while slack), 0 within the rounding of d: the line stretch
/// puts the riser at its length, which d, a difference of positions far from the origin,
/// reproduces only to a few ulps of them.
pub(super) fn riser_slack(
    kin: &Kinematics,
    can: &CanopyKinematics,
    riser: &Riser,
    base: &Vector3<f64>,
) -> f64 {
    let geo = riser_geometry(kin, base, can, riser);
    let slack = riser.l0_m - geo.d;
    let rounding = 16.0 * f64::EPSILON * (kin.position.norm() + can.position.norm() + geo.d);
    if slack.abs() <= rounding {
        0.0
    } else {
        slack
    }
}

impl Dynamics<{ twelve::N }> for TwelveDof {
    const STATE_SCALE: [f64; twelve::N] = twelve::SCALE;
    const TURN_PAIRS: crate::state::TurnPairs = twelve::TURN_PAIRS;

    fn model(&self) -> &Model {
        &self.model
    }

    fn evaluate_in<const WANT_OBS: bool, const ROUND: bool>(
        &self,
        mode: &Mode,
        t: f64,
        y: &State12,
    ) -> Evaluation<{ twelve::N }> {
        let m = &self.model;
        let fbm = &m.forebody;
        let (kin, own, mut pass) = Pass::begin::<WANT_OBS, ROUND>(m, mode, y);
        let mf = pass.mass_kg;

        if let Some(cm) = mode.canopy {
            let stage = &m.stages[cm.stage];
            let riser = self.riser(stage, mf);
            let can = CanopyKinematics::from_state(y);
            let geo = riser_geometry(&kin, &fbm.base_m, &can, &riser);
            let ang = riser_angles(&kin, &geo);

            // Canopy aerodynamics at the canopy CM, C axes.
            let (alt_c, air_c, wind_c) = canopy_air::<ROUND>(&m.env, &can.position, |v| v);
            let v_rel_c = can.c_ci * (can.velocity - wind_c);
            let fraction = cm.fraction(stage, t);
            let trail = canopy_trail_m(stage, &kin, &fbm.base_m, &can.position);
            let q_ratio = stage.wake_q_ratio(trail);
            let loads = canopy_loads(stage, &air_c, &v_rel_c, fraction, q_ratio);
            let m_a = added_mass(stage, air_c.density_kg_m3, fraction);
            let m_eff = stage.mass_kg + m_a;
            pass.canopy_q_pa = loads.q_pa;
            pass.canopy_mach = loads.mach;
            pass.canopy_trail_m = trail;

            // Riser tension: +T u on the forebody, -T u on the canopy.
            let tension = if mode.riser_held_slack(0) {
                0.0
            } else {
                riser.tension(geo.d, geo.d_dot)
            };
            let f_riser_i = geo.u * tension;
            let f_riser_f = kin.c_fi * f_riser_i;

            // Torsion couple about the canopy axis.
            let (xi, xi_dot) = relative_roll(&kin, &can, &ang);
            let tau = -stage.torsion_stiffness * xi - stage.torsion_damping * xi_dot;
            let x_c_f = kin.c_fi * can.c_ic.column(0);

            pass.force += f_riser_f;
            pass.moment += fbm.base_m.cross(&f_riser_f) - x_c_f * tau;
            pass.riser_force_n = tension;

            // Canopy translation (inertial axes) and rotation (C axes).
            let a_c = match m.env.rotating().filter(|_| ROUND) {
                None => {
                    let gravity_c =
                        Vector3::new(0.0, 0.0, m.env.gravity_mps2(alt_c) * stage.mass_kg);
                    (can.c_ic * loads.force + gravity_c - f_riser_i) / m_eff
                }
                Some(e) => {
                    // The added mass reacts to the acceleration relative to the air, which
                    // moves with the rotating Earth.
                    let gravity_c = e.gravitation(&can.position) * stage.mass_kg;
                    let wind = m.env.wind_inertial(&can.position, alt_c);
                    let air_acc = e.air_acceleration(&can.position, &wind) * m_a;
                    (can.c_ic * loads.force + gravity_c + air_acc - f_riser_i) / m_eff
                }
            };
            let k_c = Vector3::new(riser.confluence_m, 0.0, 0.0);
            let mut moment_c = k_c.cross(&(can.c_ci * -f_riser_i)) + Vector3::x() * tau;
            if let Some(c) = &stage.aero_moment {
                let q = loads.q_pa;
                // Cmq damps the rates relative to the air, which turns with a rotating Earth.
                let omega_r = rates_relative_to_air(m, &can);
                moment_c += canopy_moment(stage, c, &v_rel_c, &omega_r, q, fraction).total();
            }
            let inertia_c = canopy_inertia(stage);
            let h_c = inertia_c.component_mul(&can.omega);
            let w_dot_c = (moment_c - can.omega.cross(&h_c)).component_div(&inertia_c);
            // The apparent-mass tensor's equations replace both (`apparent_mass`).
            let (a_c, w_dot_c) = match &stage.apparent_mass {
                None => (a_c, w_dot_c),
                Some(am) => {
                    let (g, air) = tensor_surroundings::<ROUND>(m, stage, &can, alt_c);
                    let force_c = loads.force + can.c_ci * (g - f_riser_i);
                    let ap = apparent_at(m, &cm, am, t, &can);
                    let (mp, w, om) = (stage.mass_kg, &v_rel_c, &can.omega);
                    let (a, wd) = apparent_mass::accelerations(
                        &ap, mp, &inertia_c, &force_c, &moment_c, w, om, air,
                    );
                    (can.c_ic * a, wd)
                }
            };
            write_canopy_derivative(&mut pass.dy, &can, &a_c, &w_dot_c);

            if let Some(obs) = pass.obs.as_mut().filter(|_| WANT_OBS) {
                ang.fill(xi, xi_dot, obs);
                fill_canopy(&m.env, t, &can.position, &loads, fraction, cm.stage, obs);
                obs.riser_strain = (geo.d - riser.l0_m) / riser.length_m;
            }
        } else if let Some(s) = mode.deploying {
            let stage = &m.stages[s];
            if let Some(dep) = &stage.deployment {
                deployment::write_pack_derivative::<ROUND>(m, stage, dep, y, &mut pass.dy);
            }
        }
        pass.finish::<WANT_OBS>(m, mode, t, (&kin, &own), None)
    }

    fn riser_slack_m(&self, mode: &Mode, y: &State12, out: &mut [f64; MAX_CANOPIES]) -> usize {
        let Some(cm) = mode.canopy else {
            return 0;
        };
        let m = &self.model;
        let kin = Kinematics::from_state(y, &m.env);
        let can = CanopyKinematics::from_state(y);
        // The mass does not enter the geometry.
        let riser = self.riser(&m.stages[cm.stage], 1.0);
        out[0] = riser_slack(&kin, &can, &riser, &m.forebody.base_m);
        1
    }

    fn event_values(&self, mode: &Mode, y: &State12) -> EventValues {
        self.watched_values(mode, y, true)
    }

    fn watched_values(&self, mode: &Mode, y: &State12, air_data: bool) -> EventValues {
        let env = &self.model.env;
        let kin = Kinematics::from_state(y, env);
        let mut ev = event_values_with(&self.model, &kin, air_data);
        if let Some(cm) = mode.canopy {
            // sin^2 of the riser direction's angle from -x_F (the 9-DOF's g2^2 + g3^2).
            let e = self.riser_direction_f(&cm, y);
            ev.swing_sin2 = e.y * e.y + e.z * e.z;
            let can = CanopyKinematics::from_state(y);
            let alt_c = env.alt_agl_m(&can.position);
            let v_rel = can.c_ci * (can.velocity - env.air_velocity(&can.position, alt_c));
            let speed = v_rel.norm();
            ev.canopy_cos_alpha = if speed > 0.0 { v_rel.x / speed } else { 1.0 };
        } else if let Some(s) = mode.deploying {
            let l = self.model.stages[s].riser_length_m;
            ev.pack_slack_m = deployment::pack_slack_m(&self.model, &kin, y, l);
        }
        ev
    }
}

impl EnergyBudget<{ twelve::N }> for TwelveDof {
    fn energy(&self, mode: &Mode, t: f64, y: &State12) -> EnergyTerms {
        let m = &self.model;
        let kin = Kinematics::from_state(y, &m.env);
        let fe = forebody_energy(m, mode, &kin);
        let Some(cm) = mode.canopy else {
            return fe.terms;
        };
        let stage = &m.stages[cm.stage];
        let riser = self.riser(stage, mode.forebody_mass_kg);
        let can = CanopyKinematics::from_state(y);
        let geo = riser_geometry(&kin, &m.forebody.base_m, &can, &riser);
        let ang = riser_angles(&kin, &geo);
        let (xi, xi_dot) = relative_roll(&kin, &can, &ang);
        let mut terms = add_canopy_energy(
            m,
            &fe,
            CanopyEnergyInput {
                stage,
                position: can.position,
                velocity: can.velocity,
                fraction: || cm.fraction(stage, t),
                aero_axes: || {
                    let trail = canopy_trail_m(stage, &kin, &m.forebody.base_m, &can.position);
                    (can.c_ci, stage.wake_q_ratio(trail))
                },
                xi,
                tau: -stage.torsion_stiffness * xi - stage.torsion_damping * xi_dot,
                frame_spin_rps: ang.sigma_dot * ang.eta.sin(),
                apparent: stage.apparent_mass.as_ref().map(|am| {
                    let ap = apparent_at(m, &cm, am, t, &can);
                    can.c_ic * Matrix3::from_diagonal(&ap.mass) * can.c_ci
                }),
            },
        );
        let refs = (&fe.wind_ref, &fe.c_ni);
        add_body_aero_energy(m, &cm, t, (&kin, &can), refs, &mut terms);
        let inertia_c = canopy_inertia(stage);
        terms.mechanical_j +=
            0.5 * can.omega.component_mul(&can.omega).dot(&inertia_c) + riser.strain_energy(geo.d);
        if let Some(e) = m.env.rotating() {
            // The rotation's Jacobi form (as the forebody's): less Omega . H_C.
            let h_c = can.omega.component_mul(&inertia_c);
            terms.mechanical_j -= (can.c_ci * e.omega).dot(&h_c);
        }
        terms
    }

    fn air_exchange(&self, mode: &Mode, t: f64, y: &State12) -> AirExchange {
        let m = &self.model;
        let kin = Kinematics::from_state(y, &m.env);
        let mut air = air_exchange_with(m, mode, t, &kin, |_| {
            let can = CanopyKinematics::from_state(y);
            (can.position, can.velocity)
        });
        if let Some(cm) = mode.canopy {
            if let Some(am) = &m.stages[cm.stage].apparent_mass {
                let can = CanopyKinematics::from_state(y);
                let ap = apparent_at(m, &cm, am, t, &can);
                let (c_ni, v) = match kin.local(&m.env) {
                    None => (Matrix3::identity(), can.velocity),
                    Some((e, l)) => (
                        l.c_in.transpose(),
                        can.velocity - e.frame_velocity(&can.position),
                    ),
                };
                apparent_mass::add_air_exchange(&mut air, &ap, &c_ni, &can.c_ic, &v);
            }
        }
        air
    }
}

/// The canopy block of the state derivative: its velocity, inertial acceleration `a_c`
/// (inertial axes), quaternion rate and angular acceleration `w_dot_c` (C axes).
#[inline(always)]
fn write_canopy_derivative(
    dy: &mut State12,
    can: &CanopyKinematics,
    a_c: &Vector3<f64>,
    w_dot_c: &Vector3<f64>,
) {
    let dq = quat_derivative(&can.quat, &can.omega);
    dy[twelve::X] = can.velocity.x;
    dy[twelve::Y] = can.velocity.y;
    dy[twelve::Z] = can.velocity.z;
    dy[twelve::VX] = a_c.x;
    dy[twelve::VY] = a_c.y;
    dy[twelve::VZ] = a_c.z;
    dy[twelve::QW] = dq.w;
    dy[twelve::QX] = dq.i;
    dy[twelve::QY] = dq.j;
    dy[twelve::QZ] = dq.k;
    dy[twelve::P] = w_dot_c.x;
    dy[twelve::Q] = w_dot_c.y;
    dy[twelve::R] = w_dot_c.z;
}

/// The tensor of the attached canopy `cm` (coefficients `am`) at t, with its rates.
fn apparent_at(
    m: &Model,
    cm: &CanopyMode,
    am: &crate::model::ApparentMass,
    t: f64,
    can: &CanopyKinematics,
) -> apparent_mass::ApparentTerms {
    let stage = &m.stages[cm.stage];
    let alt = m.env.alt_agl_m(&can.position);
    let rho = m.env.air(alt).density_kg_m3;
    let climb = match m.env.rotating() {
        None => -can.velocity.z,
        Some(e) => {
            let down = e.local(&can.position).c_in.column(2).into_owned();
            -down.dot(&(can.velocity - e.frame_velocity(&can.position)))
        }
    };
    let rho_rate = apparent_mass::density_rate(|h| m.env.air(h), alt, climb);
    let f = cm.fraction(stage, t);
    let f_rate = apparent_mass::fraction_rate(cm, stage, t);
    apparent_mass::apparent_terms(stage, am, rho, rho_rate, f, f_rate)
}

/// The canopy's weight (inertial axes) and, on a rotating Earth, the air's motion at it for
/// the apparent-mass tensor (`apparent_mass::AirMotion`, C axes).
#[inline(always)]
fn tensor_surroundings<const ROUND: bool>(
    m: &Model,
    stage: &StageModel,
    can: &CanopyKinematics,
    alt_m: f64,
) -> (Vector3<f64>, Option<apparent_mass::AirMotion>) {
    match m.env.rotating().filter(|_| ROUND) {
        None => (
            Vector3::new(0.0, 0.0, m.env.gravity_mps2(alt_m) * stage.mass_kg),
            None,
        ),
        Some(e) => {
            let wind = m.env.wind_inertial(&can.position, alt_m);
            let air = apparent_mass::AirMotion {
                omega: can.c_ci * e.omega,
                acceleration: can.c_ci * e.air_acceleration(&can.position, &wind),
            };
            (e.gravitation(&can.position) * stage.mass_kg, Some(air))
        }
    }
}

/// The canopy's body rates relative to the air (C axes): less the Earth's rotation on a
/// rotating Earth.
fn rates_relative_to_air(m: &Model, can: &CanopyKinematics) -> Vector3<f64> {
    match m.env.rotating() {
        None => can.omega,
        Some(e) => can.omega - can.c_ci * e.omega,
    }
}

/// The energy audit's terms of the canopy's aerodynamic moment and apparent-mass tensor: the
/// static moment's positive power (a quasi-steady stiffness whose potential is not tracked,
/// as the forebody's), the air's kinetic energy relative to the reference air `wind_ref`
/// (inertial axes), the power a shrinking tensor puts in, and the air's momentum for the
/// audit's air work. Nothing when the stage has neither.
fn add_body_aero_energy(
    m: &Model,
    cm: &CanopyMode,
    t: f64,
    (kin, can): (&Kinematics, &CanopyKinematics),
    (wind_ref, c_ni): (&Vector3<f64>, &Matrix3<f64>),
    terms: &mut EnergyTerms,
) {
    let stage = &m.stages[cm.stage];
    if stage.aero_moment.is_none() && stage.apparent_mass.is_none() {
        return;
    }
    let env = &m.env;
    let alt = env.alt_agl_m(&can.position);
    let (velocity, wind) = match env.rotating() {
        None => (can.velocity, env.wind_ned(alt)),
        Some(e) => (
            can.velocity - e.frame_velocity(&can.position),
            env.wind_inertial(&can.position, alt),
        ),
    };
    let w = can.c_ci * (velocity - wind);
    let fraction = cm.fraction(stage, t);
    if let Some(cmo) = &stage.aero_moment {
        let trail = canopy_trail_m(stage, kin, &m.forebody.base_m, &can.position);
        let q = 0.5 * env.air(alt).density_kg_m3 * w.norm_squared() * stage.wake_q_ratio(trail);
        let omega_r = rates_relative_to_air(m, can);
        let loads = canopy_moment(stage, cmo, &w, &omega_r, q, fraction);
        terms.source_w += loads.static_nm.dot(&omega_r).max(0.0);
    }
    if let Some(am) = &stage.apparent_mass {
        let ap = apparent_at(m, cm, am, t, can);
        let w_ref = can.c_ci * (velocity - wind_ref);
        let omega_r = rates_relative_to_air(m, can);
        terms.mechanical_j += apparent_mass::kinetic_energy(&ap, &w_ref, &omega_r);
        terms.source_w += apparent_mass::growth_power(&ap, &w, &omega_r).max(0.0);
        let dw = can.c_ci * (wind - wind_ref);
        terms.source_w += apparent_mass::wind_difference_power(&ap, &dw, &omega_r).max(0.0);
        if env.wind.is_some() {
            apparent_mass::add_air_exchange(&mut terms.air, &ap, c_ni, &can.c_ic, &velocity);
        }
    }
}

impl Staging<{ twelve::N }> for TwelveDof {
    /// The canopy appears with its CM at l behind the base along the local relative wind, its
    /// confluence point at L0 (riser just straight, T = 0), moving with the base's inertial
    /// velocity, x_C = -e and the roll that makes xi = 0. The riser direction is then fixed in
    /// inertial space (canopy and base move together), so, as the 9-DOF's canopy, the canopy
    /// has no pitch/yaw rate and the spin rate that makes xi_dot = 0.
    ///
    /// After a `deploy` the canopy takes the pack's place instead (`deployment::pack_at_stretch`):
    /// on the line from the base to the pack, with the pack's velocity.
    fn line_stretch(&self, mode: &Mode, y: &State12, stage: usize) -> Result<State12, String> {
        let m = &self.model;
        let kin = Kinematics::from_state(y, &m.env);
        let l = m.stages[stage].riser_length_m;
        let (e, r_c, v_c) = if mode.deploying == Some(stage) {
            deployment::pack_at_stretch(m, &kin, y, l)?
        } else {
            let ls = line_stretch_geometry(m, &kin)?;
            let e = ls.e;
            (
                e,
                ls.base_position + kin.c_if * e * l,
                kin.c_if * ls.base_velocity,
            )
        };
        let (sigma, eta) = canopy_angles(e.x, e.y, e.z);
        let c_ic = kin.c_if * dcm_pf(sigma, eta, 0.0).transpose();
        let q_ic = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(c_ic));
        // e fixed in inertial space: e_dot = -omega x e in F.
        let e_dot = -kin.omega.cross(&e);
        let sigma_dot = (e.x * e_dot.y - e.y * e_dot.x) / (e.x * e.x + e.y * e.y).max(MIN_G1_SQ);
        let spin = -kin.omega.dot(&e) + sigma_dot * eta.sin();

        let mut out = *y;
        out[twelve::X] = r_c.x;
        out[twelve::Y] = r_c.y;
        out[twelve::Z] = r_c.z;
        out[twelve::VX] = v_c.x;
        out[twelve::VY] = v_c.y;
        out[twelve::VZ] = v_c.z;
        let q = q_ic.quaternion();
        out[twelve::QW] = q.w;
        out[twelve::QX] = q.i;
        out[twelve::QY] = q.j;
        out[twelve::QZ] = q.k;
        out[twelve::P] = spin;
        out[twelve::Q] = 0.0;
        out[twelve::R] = 0.0;
        Ok(out)
    }

    fn deploy(&self, _mode: &Mode, y: &State12, _stage: usize) -> Option<State12> {
        let kin = Kinematics::from_state(y, &self.model.env);
        Some(deployment::deploy_state(&self.model, &kin, y))
    }

    fn release(&self, y: &State12) -> State12 {
        forebody_only(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioConfig;
    use crate::dynamics::nine::NineDof;
    use crate::model::CanopyNormalForce;
    use crate::physics::atmosphere::Gravity;
    use crate::state::{forebody, nine, State9};

    const NOTIONAL: &str = include_str!("../../tests/data/notional_laydown.json");

    fn notional() -> Model {
        Model::compile(&ScenarioConfig::from_json(NOTIONAL).unwrap()).unwrap()
    }

    /// Every external load off (aerodynamics, gravity); internal ones (riser damping,
    /// torsion) kept.
    fn free(mut model: Model) -> Model {
        let f = &mut model.forebody;
        f.aero = f.aero.scaled(0.0);
        f.cmq_per_rad = 0.0;
        f.clp_per_rad = 0.0;
        f.cnr_per_rad = 0.0;
        for s in &mut model.stages {
            s.ct = s.ct.scaled(0.0);
            s.normal_force = CanopyNormalForce::Axisymmetric {
                cn_alpha_per_rad: 0.0,
            };
            s.torsion_stiffness = 900.0;
            s.torsion_damping = 40.0;
        }
        model.env.gravity = Gravity::Constant { g_mps2: 0.0 };
        model
    }

    fn attached(model: &Model, stage: usize) -> Mode {
        let mut mode = Mode::at_release(model);
        mode.forebody_mass_kg -= model.stages[stage].mass_kg;
        mode.canopy = Some(CanopyMode {
            stage,
            t_line_stretch_s: 0.0,
            phase: 0,
            t_phase_s: 0.0,
            f_start: 0.5,
            t_fill_s: 1.0,
            canopies: Default::default(),
        });
        mode
    }

    /// A forebody state with rates and a sideslip, for line stretch.
    fn forebody_state(dy: &TwelveDof) -> State12 {
        let mut y = dy.initial_state();
        y[forebody::V] = 12.0;
        y[forebody::W] = -20.0;
        y[forebody::P] = 0.4;
        y[forebody::Q] = -0.3;
        y[forebody::R] = 0.2;
        y
    }

    fn set_vec(y: &mut State12, i: usize, v: &Vector3<f64>) {
        y[i] = v.x;
        y[i + 1] = v.y;
        y[i + 2] = v.z;
    }

    #[test]
    fn line_stretch_matches_nine_dof_geometry() {
        let dy = TwelveDof::new(notional());
        let y = forebody_state(&dy);
        let mode0 = Mode::at_release(&dy.model);
        let y12 = dy.line_stretch(&mode0, &y, 0).unwrap();
        let nine_dof = NineDof::new(notional());
        let mut y9 = State9::zeros();
        y9.as_mut_slice()[..forebody::LEN].copy_from_slice(&y.as_slice()[..forebody::LEN]);
        let y9 = nine_dof.line_stretch(&mode0, &y9, 0).unwrap();
        let mode = attached(&dy.model, 0);
        let o12 = dy.observe(&mode, 0.0, &y12);
        let o9 = nine_dof.observe(&mode, 0.0, &y9);
        assert!((o12.sigma_rad - o9.sigma_rad).abs() < 1e-12);
        assert!((o12.eta_rad - o9.eta_rad).abs() < 1e-12);
        assert!((o12.sigma_dot_rps - o9.sigma_dot_rps).abs() < 1e-9);
        assert!((o12.eta_dot_rps - o9.eta_dot_rps).abs() < 1e-9);
        assert!(o12.xi_rad.abs() < 1e-12 && o12.xi_dot_rps.abs() < 1e-12);
        assert!((o9.xi_dot_rps).abs() < 1e-12);
        for k in 0..3 {
            assert!((o12.canopy_position_m[k] - o9.canopy_position_m[k]).abs() < 1e-9);
        }
        assert!((o12.canopy_q_pa - o9.canopy_q_pa).abs() < 1e-6 * o9.canopy_q_pa);
        assert!((o12.canopy_alpha_rad - o9.canopy_alpha_rad).abs() < 1e-9);
        assert_eq!(o12.riser_force_n, 0.0);
        assert!(o12.riser_strain.abs() < 1e-12);
        let ev12 = dy.event_values(&mode, &y12);
        let ev9 = nine_dof.event_values(&mode, &y9);
        assert!((ev12.swing_sin2 - ev9.swing_sin2).abs() < 1e-12);
        assert!(
            ev12.swing_sin2 > 1e-3,
            "the sideslip and alpha swing the canopy"
        );
        // Unit quaternion, x_C = -e.
        let q = Quaternion::new(
            y12[twelve::QW],
            y12[twelve::QX],
            y12[twelve::QY],
            y12[twelve::QZ],
        );
        assert!((q.norm() - 1.0).abs() < 1e-12);
        assert!(y9[nine::G2].abs() > 0.0);
    }

    #[test]
    fn internal_forces_conserve_momentum() {
        let dy = TwelveDof::new(free(notional()));
        let mode = attached(&dy.model, 1);
        let mut y = dy
            .line_stretch(&Mode::at_release(&dy.model), &forebody_state(&dy), 1)
            .unwrap();
        // Stretch and swing the canopy, turn it off the riser, give it rates.
        let r_c = Vector3::new(y[twelve::X], y[twelve::Y], y[twelve::Z]);
        set_vec(&mut y, twelve::X, &(r_c + Vector3::new(-0.05, 0.3, -0.2)));
        let v_c = Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]);
        set_vec(&mut y, twelve::VX, &(v_c + Vector3::new(-1.5, 2.0, 0.7)));
        let q = crate::physics::frames::quat_from_slice(
            y[twelve::QW],
            y[twelve::QX],
            y[twelve::QY],
            y[twelve::QZ],
        ) * UnitQuaternion::from_euler_angles(0.4, 0.05, -0.08);
        y[twelve::QW] = q.w;
        y[twelve::QX] = q.i;
        y[twelve::QY] = q.j;
        y[twelve::QZ] = q.k;
        set_vec(&mut y, twelve::P, &Vector3::new(1.0, -0.5, 0.3));
        let o = dy.observe(&mode, 0.0, &y);
        assert!(o.riser_force_n > 1e3 && o.xi_rad.abs() > 0.1, "{o:?}");

        let d = dy.derivative(&mode, 0.0, &y);
        let m = &dy.model;
        let st = &m.stages[1];
        let (mf, mp) = (mode.forebody_mass_kg, st.mass_kg);
        let kin = Kinematics::from_state(&y, &dy.model.env);
        let can = CanopyKinematics::from_state(&y);
        let v_dot = Vector3::new(d[forebody::U], d[forebody::V], d[forebody::W]);
        let w_dot = Vector3::new(d[forebody::P], d[forebody::Q], d[forebody::R]);
        let a_f = kin.c_if * (v_dot + kin.omega.cross(&kin.velocity));
        let a_c = Vector3::new(d[twelve::VX], d[twelve::VY], d[twelve::VZ]);
        let wc_dot = Vector3::new(d[twelve::P], d[twelve::Q], d[twelve::R]);
        let p_dot = a_f * mf + a_c * mp;
        let (i_f, i_c) = (m.forebody.inertia_kgm2, canopy_inertia(st));
        let h_dot = kin.position.cross(&(a_f * mf))
            + kin.c_if
                * (kin.omega.cross(&i_f.component_mul(&kin.omega)) + i_f.component_mul(&w_dot))
            + can.position.cross(&(a_c * mp))
            + can.c_ic
                * (can.omega.cross(&i_c.component_mul(&can.omega)) + i_c.component_mul(&wc_dot));
        let scale = o.riser_force_n;
        assert!(p_dot.norm() < 1e-10 * scale, "dp/dt = {p_dot}");
        assert!(
            h_dot.norm() < 1e-10 * scale * kin.position.norm(),
            "dH/dt = {h_dot}"
        );
    }

    #[test]
    fn tension_is_a_spring_damper_and_slack_is_free() {
        let dy = TwelveDof::new(notional());
        let mode = attached(&dy.model, 0);
        let y_ls = dy
            .line_stretch(&Mode::at_release(&dy.model), &forebody_state(&dy), 0)
            .unwrap();
        let st = &dy.model.stages[0];
        let riser = dy.riser(st, mode.forebody_mass_kg);
        let geo0 = {
            let kin = Kinematics::from_state(&y_ls, &dy.model.env);
            let can = CanopyKinematics::from_state(&y_ls);
            riser_geometry(&kin, &dy.model.forebody.base_m, &can, &riser)
        };
        assert!((geo0.d - riser.l0_m).abs() < 1e-12 && geo0.d_dot.abs() < 1e-9);
        // Move the canopy along the riser by s with axial velocity s_dot.
        let shifted = |s: f64, s_dot: f64| {
            let mut y = y_ls;
            let r = Vector3::new(y[twelve::X], y[twelve::Y], y[twelve::Z]) + geo0.u * s;
            let v = Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]) + geo0.u * s_dot;
            set_vec(&mut y, twelve::X, &r);
            set_vec(&mut y, twelve::VX, &v);
            y
        };
        let (s, s_dot) = (0.004, -0.3);
        let o = dy.observe(&mode, 0.0, &shifted(s, s_dot));
        let want = riser.stiffness_n_per_m * s + riser.damping_ns_per_m * s_dot;
        assert!(
            (o.riser_force_n - want).abs() < 1e-6 * want,
            "{} vs {want}",
            o.riser_force_n
        );
        assert!((o.riser_strain - s / riser.length_m).abs() < 1e-12);
        // Taut but pulling apart slower than the damper: clamped at zero.
        let o = dy.observe(&mode, 0.0, &shifted(1e-4, -5.0));
        assert_eq!(o.riser_force_n, 0.0);
        // Slack and closing: exactly no force; the forebody flies as if alone.
        let y = shifted(-0.2, -3.0);
        let o = dy.observe(&mode, 0.0, &y);
        assert_eq!(o.riser_force_n, 0.0);
        assert!(o.riser_strain < 0.0);
        let d = dy.derivative(&mode, 0.0, &y);
        let mut alone_mode = mode;
        alone_mode.canopy = None;
        let y_alone = forebody_only(&y);
        let d_alone = dy.derivative(&alone_mode, 0.0, &y_alone);
        // (The torsion couple still acts on a slack riser; here xi = 0 and xi_dot is zero to
        // rounding.)
        for i in 0..forebody::LEN {
            let tol = 1e-12 * d_alone[i].abs().max(1.0);
            assert!((d[i] - d_alone[i]).abs() <= tol, "forebody component {i}");
        }
        // The slack the crossing watches: 0 at line stretch, -s stretched, 0.2 m here.
        let slack = |y: &State12| {
            let mut out = [f64::NAN; MAX_CANOPIES];
            assert_eq!(dy.riser_slack_m(&mode, y, &mut out), 1);
            out[0]
        };
        assert_eq!(slack(&y_ls), 0.0);
        assert!((slack(&shifted(s, s_dot)) + s).abs() < 1e-9);
        assert!((slack(&y) - 0.2).abs() < 1e-9);
        // Held slack through a step, a stretched riser pulls nothing.
        let held = Mode {
            slack_risers: 1,
            ..mode
        };
        assert_eq!(
            dy.observe(&held, 0.0, &shifted(s, s_dot)).riser_force_n,
            0.0
        );
    }

    #[test]
    fn relative_roll_follows_the_canopy_spin() {
        let dy = TwelveDof::new(notional());
        let mode = attached(&dy.model, 0);
        let mut y = dy
            .line_stretch(&Mode::at_release(&dy.model), &forebody_state(&dy), 0)
            .unwrap();
        let q = crate::physics::frames::quat_from_slice(
            y[twelve::QW],
            y[twelve::QX],
            y[twelve::QY],
            y[twelve::QZ],
        ) * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
        y[twelve::QW] = q.w;
        y[twelve::QX] = q.i;
        y[twelve::QY] = q.j;
        y[twelve::QZ] = q.k;
        y[twelve::P] += 0.5;
        let o = dy.observe(&mode, 0.0, &y);
        assert!((o.xi_rad - 0.3).abs() < 1e-12, "xi = {}", o.xi_rad);
        assert!(
            (o.xi_dot_rps - 0.5).abs() < 1e-9,
            "xi_dot = {}",
            o.xi_dot_rps
        );
        // The torsion spring turns the canopy back.
        let d = dy.derivative(&mode, 0.0, &y);
        assert!(d[twelve::P] < 0.0);
    }

    #[test]
    fn release_freezes_the_canopy_block() {
        let dy = TwelveDof::new(notional());
        let y = dy
            .line_stretch(&Mode::at_release(&dy.model), &forebody_state(&dy), 0)
            .unwrap();
        let y = dy.release(&y);
        assert!(y.as_slice()[forebody::LEN..].iter().all(|&v| v == 0.0));
        let mut mode = Mode::at_release(&dy.model);
        mode.forebody_mass_kg -= dy.model.stages[0].mass_kg;
        let d = dy.derivative(&mode, 1.0, &y);
        assert!(d.as_slice()[forebody::LEN..].iter().all(|&v| v == 0.0));
        let o = dy.observe(&mode, 1.0, &y);
        assert_eq!(o.stage, -1.0);
        assert_eq!(dy.event_values(&mode, &y).swing_sin2, 0.0);
    }
}

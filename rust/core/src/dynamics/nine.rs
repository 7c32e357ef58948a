//! The seed paper's 9-DOF model: forebody 6-DOF plus the canopy's swing (gamma2, gamma3) and
//! relative roll xi about the forebody base. Derivation: docs/model.md.
//!
//! The canopy is a point mass m_P at distance l from the base along e = (g1, g2, g3) (pitch and
//! yaw), with a roll inertia about its axis. The riser is a rigid, pin-jointed link: its
//! tension T is the constraint force that keeps |e| = 1, solved in closed form each evaluation
//! together with the forebody's angular acceleration it induces (T's moment about the CM).
//!
//! A rigid riser cannot fly a deploying pack: after a `deploy` the line stretch is scheduled
//! from the closed-form pack deceleration and the snatch force reported is the spring-mass
//! estimate dV sqrt(k m_red), `snatch_is_estimate` = 1 (`dynamics::deployment`).

use nalgebra::{Matrix3, SVector, Vector3};
use num_traits::{One, Zero};

use crate::blend_fields;
use crate::compile::environment::{air_lanes, wind_ned_lanes};
use crate::compile::forebody::AeroTables;
use crate::dynamics::canopy::CanopyLoads;
use crate::dynamics::canopy::{added_mass, canopy_loads, canopy_loads_in};
use crate::dynamics::cluster::{fill_canopies, MAX_CANOPIES};
use crate::dynamics::evaluation::{canopy_air, fill_canopy, Pass, RiserAngles};
use crate::dynamics::forebody::{
    add_canopy_energy, air_exchange_with, angular_acceleration, event_values_with, forebody_energy,
    forebody_only, line_stretch_geometry, own_loads_flat, write_rigid_body, CanopyEnergyInput,
    Kinematics,
};
use crate::dynamics::forebody::{ForebodyOutputs, OwnLoads};
use crate::dynamics::{
    AirExchange, Dynamics, EnergyBudget, EnergyTerms, Evaluation, EventValues, Loads, Mode,
    Observation, Staging,
};
use crate::model::{Environment, Model};
use crate::physics::atmosphere::AtmosphereSample;
use crate::physics::frames::dcm_pf_from_gamma;
use crate::physics::lanes::{branch, gather4, norm_squared, scatter4, vec_of, Models, Real, F4};
use crate::state::{nine, State9};

/// Smallest gamma1^2 used inside the RHS: keeps trial states beyond 90 deg swing finite (the
/// run is ended by the swing-limit event long before).
const MIN_G1_SQ: f64 = 1e-12;

pub struct NineDof {
    pub model: Model,
}

impl NineDof {
    pub fn new(model: Model) -> Self {
        NineDof { model }
    }

    /// The observation of the flat-Earth evaluation `flat` at (t, y) in `mode`.
    fn flat_observation(
        &self,
        mode: &Mode,
        t: f64,
        y: &State9,
        flat: &FlatEvaluation<f64>,
    ) -> Observation {
        let m = &self.model;
        let part = &flat.part;
        let mut obs = Observation::default();
        if let Some(cm) = mode.canopy {
            RiserAngles::of(part.e, part.e_dot, part.sigma_dot).fill(
                y[nine::XI],
                part.xi_dot,
                &mut obs,
            );
            fill_canopy(
                &m.env,
                t,
                &part.r_p,
                &part.loads,
                part.fraction,
                cm.stage,
                &mut obs,
            );
        }
        let out = ForebodyOutputs {
            kin: &flat.kin,
            own: &flat.own,
            force: part.force,
            mass_kg: flat.mass_kg,
            riser_force_n: part.riser_force_n,
            canopy_q_pa: part.loads.q_pa,
        };
        out.fill(&m.env, mode, t, &mut obs);
        fill_canopies(m, mode, t, &mut obs);
        obs
    }
}

/// One flight's evaluation in a group of lanes ([`derivatives_lanes`]).
#[derive(Clone, Copy)]
pub struct LaneCall<'a> {
    pub dynamics: &'a NineDof,
    pub mode: &'a Mode,
    pub t: f64,
    pub y: &'a State9,
}

/// The evaluations of flights flown together (`mc::lanes`): `put(i, dy, loads)` receives,
/// bit for bit, `calls[i].dynamics.derivative_with_loads(calls[i].mode, calls[i].t,
/// calls[i].y)`, once for each call.
/// Calls sharing a [`LaneShape`] go through [`flat_rhs`] four at a time (a group of two or
/// three filled up with copies of its first, whose results are dropped); the rest one by
/// one.
pub fn derivatives_lanes(calls: &[LaneCall<'_>], mut put: impl FnMut(usize, State9, Loads)) {
    // At most 64 calls a group (a bit each); the lane driver sends at most four.
    let mut done = 0u64;
    for first in 0..calls.len() {
        if done >> first & 1 != 0 {
            continue;
        }
        let shape = lane_shape(calls[first].dynamics);
        let mut group = [first; 4];
        let mut len = 1;
        if let Some(shape) = shape {
            for (j, c) in calls.iter().enumerate().skip(first + 1) {
                if len < 4 && done >> j & 1 == 0 && lane_shape(c.dynamics) == Some(shape) {
                    group[len] = j;
                    len += 1;
                }
            }
        }
        for &j in &group[..len] {
            done |= 1 << j;
        }
        if len == 1 {
            let c = &calls[first];
            let (dy, loads) = c.dynamics.derivative_with_loads(c.mode, c.t, c.y);
            put(first, dy, loads);
            continue;
        }
        // A group of two or three is filled up with copies of its last call.
        for k in len..4 {
            group[k] = group[len - 1];
        }
        let pick = |k: usize| &calls[group[k]];
        let dynamics = [
            pick(0).dynamics,
            pick(1).dynamics,
            pick(2).dynamics,
            pick(3).dynamics,
        ];
        let modes = [pick(0).mode, pick(1).mode, pick(2).mode, pick(3).mode];
        let t = F4::new([pick(0).t, pick(1).t, pick(2).t, pick(3).t]);
        let y = gather4([pick(0).y, pick(1).y, pick(2).y, pick(3).y]);
        let FlatEvaluation { dy, loads, .. } = flat_rhs(dynamics, modes, t, &y);
        let dy = scatter4(&dy);
        for (k, &j) in group[..len].iter().enumerate() {
            put(j, dy[k], loads_lane(&loads, k));
        }
    }
}

/// Canopy geometry and motion relative to the forebody, in F axes.
#[derive(Clone, Copy, Debug)]
struct Swing<T: Real = f64> {
    e: Vector3<T>,
    e_dot: Vector3<T>,
    sigma_dot: T,
}

impl<T: Real> Swing<T> {
    /// sin(eta), with eta = asin(-g3).
    fn sin_eta(&self) -> T {
        -self.e.z
    }
}

#[inline(always)]
fn swing<T: Real>(y: &SVector<T, { nine::N }>) -> Swing<T> {
    let (g2, g3) = (y[nine::G2], y[nine::G3]);
    let (g2d, g3d) = (y[nine::G2_DOT], y[nine::G3_DOT]);
    let min_sq = T::splat(MIN_G1_SQ);
    let g1 = -(T::one() - g2 * g2 - g3 * g3).max(min_sq).sqrt();
    let g1d = -(g2 * g2d + g3 * g3d) / g1;
    let sigma_dot = (g1 * g2d - g2 * g1d) / (g1 * g1 + g2 * g2).max(min_sq);
    Swing {
        e: Vector3::new(g1, g2, g3),
        e_dot: Vector3::new(g1d, g2d, g3d),
        sigma_dot,
    }
}

/// What every lane of a group shares for [`flat_rhs`] to evaluate them together: the flat
/// Earth and what the right-hand side branches on that is not a lane's own (the lanes of a
/// Monte Carlo batch share them: they come from one base scenario). None: an evaluation only
/// the scalar path takes (a rotating Earth).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct LaneShape {
    wind: bool,
    body_axis_tables: bool,
}

fn lane_shape(d: &NineDof) -> Option<LaneShape> {
    let m = &d.model;
    if m.env.rotating().is_some() {
        return None;
    }
    Some(LaneShape {
        wind: m.env.wind.is_some(),
        body_axis_tables: matches!(m.forebody.aero, AeroTables::BodyAxis(_)),
    })
}

/// The air at the canopy's inertial position `r` over the flat Earth: its sample and the
/// wind turned into F axes by `c_fi` (zero, and no turn, in still air).
#[inline(always)]
fn flat_canopy_air<'a, P: Models<'a, Environment>>(
    env: P,
    r: &Vector3<P::T>,
    c_fi: &Matrix3<P::T>,
) -> (AtmosphereSample<P::T>, Vector3<P::T>) {
    let alt = -r.z;
    let air = air_lanes(env, alt);
    let wind = if env.lead().wind.is_some() {
        c_fi * wind_ned_lanes(env, alt)
    } else {
        Vector3::zeros()
    };
    (air, wind)
}

/// What the attached canopy adds to an evaluation (nothing, with none attached): its rates,
/// the riser's force and the forebody's angular acceleration with it, and what the
/// observation reports of it (the riser's direction and rates, the canopy's position, loads
/// and inflation).
#[derive(Clone, Copy, Debug)]
struct CanopyPart<T: Real> {
    /// dy at G2, G3, G2_DOT, G3_DOT, XI, SPIN.
    rates: [T; 6],
    w_dot: Vector3<T>,
    force: Vector3<T>,
    riser_force_n: T,
    canopy_trail_m: T,
    e: Vector3<T>,
    e_dot: Vector3<T>,
    sigma_dot: T,
    xi_dot: T,
    /// The canopy CM's inertial position.
    r_p: Vector3<T>,
    loads: CanopyLoads<T>,
    fraction: T,
}
blend_fields!(CanopyPart {
    rates,
    w_dot,
    force,
    riser_force_n,
    canopy_trail_m,
    e,
    e_dot,
    sigma_dot,
    xi_dot,
    r_p,
    loads,
    fraction
});

/// One evaluation over the flat Earth: the derivative and the tracked loads, and what the
/// observation is filled from (`NineDof::evaluate_in`; the lanes keep only the first two).
struct FlatEvaluation<T: Real> {
    dy: SVector<T, { nine::N }>,
    loads: Loads<T>,
    kin: Kinematics<T>,
    own: OwnLoads<T>,
    mass_kg: T,
    part: CanopyPart<T>,
}

/// The 9-DOF's right-hand side over the flat Earth with its tracked loads, of one sample
/// (`&NineDof`, `f64`: the scalar path) or of lanes of samples sharing a [`LaneShape`]
/// (`[&NineDof; 4]`, `F4`): one source for both, so each lane is its sample's scalar
/// evaluation bit for bit (`physics::lanes`). Each lane has its own mode: attached stage (or
/// none), inflation and roll control. [`NineDof::evaluate_in`] is the same equations with the
/// observation and the rotating Earth.
#[inline(always)]
fn flat_rhs<'a, P, Md>(
    dynamics: P,
    modes: Md,
    t: P::T,
    y: &SVector<P::T, { nine::N }>,
) -> FlatEvaluation<P::T>
where
    P: Models<'a, NineDof>,
    Md: Models<'a, Mode, T = P::T>,
{
    let m = dynamics.part(|d| &d.model);
    let fbm = m.part(|mm| &mm.forebody);
    let kin = Kinematics::flat(y);
    let own = own_loads_flat(m, modes, &kin);
    let mf = modes.each(|md| md.forebody_mass_kg);
    let zero = P::T::zero();
    let inertia = vec_of(fbm, |f| f.inertia_kgm2);
    let inv_inertia = vec_of(fbm, |f| f.inv_inertia_kgm2);
    let attached = P::T::mask_from(|i| modes.lane_model(i).canopy.is_some());
    let part = branch(
        attached,
        #[inline(always)]
        || canopy_part(m, modes, t, y, (&kin, &own), mf),
        #[inline(always)]
        || CanopyPart {
            rates: [zero; 6],
            w_dot: angular_acceleration(&inertia, &inv_inertia, &kin.omega, &own.moment),
            force: own.force,
            riser_force_n: zero,
            canopy_trail_m: zero,
            e: Vector3::zeros(),
            e_dot: Vector3::zeros(),
            sigma_dot: zero,
            xi_dot: zero,
            r_p: Vector3::zeros(),
            loads: CanopyLoads::none(),
            fraction: zero,
        },
    );
    let mut dy = SVector::zeros();
    for (k, rate) in [
        nine::G2,
        nine::G3,
        nine::G2_DOT,
        nine::G3_DOT,
        nine::XI,
        nine::SPIN,
    ]
    .into_iter()
    .zip(part.rates)
    {
        dy[k] = rate;
    }
    let total_force = part.force + own.gravity_f * mf;
    write_rigid_body(&mut dy, &kin, mf, &total_force, &part.w_dot);
    let loads = Loads {
        alt_m: kin.alt_m,
        q_pa: own.aero.q_pa,
        // Specific force: everything but gravity, over the forebody's mass.
        axial_accel_mps2: part.force.x / mf,
        riser_force_n: part.riser_force_n,
        canopy_q_pa: part.loads.q_pa,
        alpha_total_rad: own.aero.angles.alpha_total,
        incidence_deg: own.aero.angles.incidence_deg,
        mach: own.aero.mach,
        canopy_mach: part.loads.mach,
        canopy_trail_m: part.canopy_trail_m,
        canopy_riser_force_n: [zero; MAX_CANOPIES],
    };
    FlatEvaluation {
        dy,
        loads,
        kin,
        own,
        mass_kg: mf,
        part,
    }
}

/// [`flat_rhs`]'s attached canopy: its swing, air, loads and added mass, the riser's tension
/// from the constraint and the torsion on the relative roll. A lane with no canopy attached
/// (whose result [`flat_rhs`] drops) flies its model's first stage, at no inflation.
#[inline(always)]
fn canopy_part<'a, P, Md>(
    m: P,
    modes: Md,
    t: P::T,
    y: &SVector<P::T, { nine::N }>,
    (kin, own): (&Kinematics<P::T>, &OwnLoads<P::T>),
    mf: P::T,
) -> CanopyPart<P::T>
where
    P: Models<'a, Model>,
    Md: Models<'a, Mode, T = P::T>,
{
    let one = P::T::one();
    let fbm = m.part(|mm| &mm.forebody);
    let stage = m.part_by(|mm, i| &mm.stages[modes.lane_model(i).canopy.map_or(0, |c| c.stage)]);
    let inertia = vec_of(fbm, |f| f.inertia_kgm2);
    let inv_inertia = vec_of(fbm, |f| f.inv_inertia_kgm2);
    let l = stage.each(|s| s.riser_length_m);
    let sw = swing(y);
    let (e, e_dot) = (sw.e, sw.e_dot);
    let base = vec_of(fbm, |f| f.base_m);
    let rho_vec = base + e * l;
    let w = kin.omega;
    // Canopy velocity: forebody translation + transport by rotation + relative swing.
    let v_p = kin.velocity + w.cross(&rho_vec) + e_dot * l;
    let r_p = kin.point_position(&rho_vec);
    let (air_p, wind_p) = flat_canopy_air(m.part(|mm| &mm.env), &r_p, &kin.c_fi);
    let xi = y[nine::XI];
    let c_pf = dcm_pf_from_gamma(&e, xi);
    let v_rel_p = c_pf * (v_p - wind_p);
    let [fraction] = stage.per_lane(
        #[inline(always)]
        |s, i| {
            [modes
                .lane_model(i)
                .canopy
                .map_or(0.0, |cm| cm.fraction(s, t.lane(i)))]
        },
    );
    // The rigid riser trails the canopy CM at l behind the base.
    let [q_ratio] = stage.per_lane(
        #[inline(always)]
        |s, i| [s.wake.as_ref().map_or(1.0, |wake| wake.q_ratio(l.lane(i)))],
    );
    let air = (air_p.density_kg_m3, air_p.speed_of_sound_mps);
    let loads = canopy_loads_in(stage, air, &v_rel_p, fraction, q_ratio);
    let f_p = c_pf.transpose() * loads.force;
    let m_a = added_mass(stage, air_p.density_kg_m3, fraction);
    let stage_mass = stage.each(|s| s.mass_kg);
    let m_eff = stage_mass + m_a;
    // Specific external forces (gravity acts on the canopy's own mass only).
    let (inv_m_eff, inv_mf) = (one / m_eff, one / mf);
    let a_p_ext = (f_p + own.gravity_f * stage_mass) * inv_m_eff;
    let a_f_ext = (own.force + own.gravity_f * mf) * inv_mf;

    // Riser torsion on the relative roll. Spin about x_P = -e is
    // Omega = omega.x_P + xi_dot + sigma_dot sin(eta) (yaw-pitch-roll rates).
    let xi_dot = y[nine::SPIN] + w.dot(&e) - sw.sigma_dot * sw.sin_eta();
    let tau =
        -stage.each(|s| s.torsion_stiffness) * xi - stage.each(|s| s.torsion_damping) * xi_dot;
    let moment = own.moment + e * tau; // reaction on the forebody: -tau about x_P

    // Riser tension T from the constraint e . e_ddot = -|e_dot|^2, with the angular
    // acceleration T itself induces through its moment about the CM.
    let wd0 = angular_acceleration(&inertia, &inv_inertia, &w, &moment);
    let c_vec = base.cross(&e).component_mul(&inv_inertia);
    let a0 = a_p_ext
        - a_f_ext
        - wd0.cross(&rho_vec)
        - w.cross(&w.cross(&rho_vec))
        - w.cross(&e_dot) * (P::T::splat(2.0) * l);
    let b = e * (inv_m_eff + inv_mf) + c_vec.cross(&rho_vec);
    // The reciprocal first: e.b is ready long before a0 (which waits on the canopy's
    // air data and loads), so the division leaves the critical path.
    let inv_eb = one / e.dot(&b);
    let tension = (e.dot(&a0) + l * norm_squared(&e_dot)) * inv_eb;
    let e_ddot = (a0 - b * tension) * (one / l);
    CanopyPart {
        rates: [
            y[nine::G2_DOT],
            y[nine::G3_DOT],
            e_ddot.y,
            e_ddot.z,
            xi_dot,
            tau / stage.each(|s| s.roll_inertia_kgm2),
        ],
        // The Euler equations are linear in the moment: T's share is c_vec T.
        w_dot: wd0 + c_vec * tension,
        force: own.force + e * tension,
        riser_force_n: tension,
        canopy_trail_m: l,
        e,
        e_dot,
        sigma_dot: sw.sigma_dot,
        xi_dot,
        r_p,
        loads,
        fraction,
    }
}

/// Lane `i` of lanes of loads.
fn loads_lane(l: &Loads<F4>, i: usize) -> Loads {
    Loads {
        alt_m: l.alt_m.lane(i),
        q_pa: l.q_pa.lane(i),
        axial_accel_mps2: l.axial_accel_mps2.lane(i),
        riser_force_n: l.riser_force_n.lane(i),
        canopy_q_pa: l.canopy_q_pa.lane(i),
        alpha_total_rad: l.alpha_total_rad.lane(i),
        incidence_deg: l.incidence_deg.map(|v| v.lane(i)),
        mach: l.mach.lane(i),
        canopy_mach: l.canopy_mach.lane(i),
        canopy_trail_m: l.canopy_trail_m.lane(i),
        canopy_riser_force_n: l.canopy_riser_force_n.map(|v| v.lane(i)),
    }
}

/// The attached canopy's position and motion, for the event values and the energy audit
/// (the RHS computes the same inline).
struct CanopyPoint {
    sw: Swing,
    /// Inertial position and velocity, inertial axes.
    position: Vector3<f64>,
    velocity: Vector3<f64>,
}

fn canopy_point(m: &Model, kin: &Kinematics, y: &State9, l: f64) -> CanopyPoint {
    let sw = swing(y);
    let rho_vec = m.forebody.base_m + sw.e * l;
    let v_p = kin.velocity + kin.omega.cross(&rho_vec) + sw.e_dot * l;
    CanopyPoint {
        sw,
        position: kin.point_position(&rho_vec),
        velocity: kin.c_if * v_p,
    }
}

impl Dynamics<{ nine::N }> for NineDof {
    const STATE_SCALE: [f64; nine::N] = nine::SCALE;
    const TURN_PAIRS: crate::state::TurnPairs = nine::TURN_PAIRS;

    fn model(&self) -> &Model {
        &self.model
    }

    fn evaluate_in<const WANT_OBS: bool, const ROUND: bool>(
        &self,
        mode: &Mode,
        t: f64,
        y: &State9,
    ) -> Evaluation<{ nine::N }> {
        if !ROUND {
            let flat = flat_rhs(self, mode, t, y);
            let obs = WANT_OBS.then(|| self.flat_observation(mode, t, y, &flat));
            return Evaluation {
                dy: flat.dy,
                obs,
                loads: flat.loads,
            };
        }
        let m = &self.model;
        let fbm = &m.forebody;
        let (kin, own, mut pass) = Pass::begin::<WANT_OBS, ROUND>(m, mode, y);
        let mf = pass.mass_kg;
        let mut w_dot = None;

        if let Some(cm) = mode.canopy {
            let stage = &m.stages[cm.stage];
            let l = stage.riser_length_m;
            let sw = swing(y);
            let (e, e_dot) = (sw.e, sw.e_dot);
            let rho_vec = fbm.base_m + e * l;
            let w = kin.omega;
            // Canopy velocity: forebody translation + transport by rotation + relative swing.
            let v_p = kin.velocity + w.cross(&rho_vec) + e_dot * l;
            let r_p = kin.point_position(&rho_vec);
            let (alt_p, air_p, wind_p) = canopy_air::<ROUND>(&m.env, &r_p, |v| kin.c_fi * v);
            let xi = y[nine::XI];
            let c_pf = dcm_pf_from_gamma(&e, xi);
            let v_rel_p = c_pf * (v_p - wind_p);
            let fraction = cm.fraction(stage, t);
            // The rigid riser trails the canopy CM at l behind the base.
            // `StageModel::wake_q_ratio` spelled out: in the free stream (no wake) no call.
            let q_ratio = match &stage.wake {
                None => 1.0,
                Some(wake) => wake.q_ratio(l),
            };
            let loads = canopy_loads(stage, &air_p, &v_rel_p, fraction, q_ratio);
            let f_p = c_pf.transpose() * loads.force;
            pass.canopy_q_pa = loads.q_pa;
            pass.canopy_mach = loads.mach;
            pass.canopy_trail_m = l;
            let m_a = added_mass(stage, air_p.density_kg_m3, fraction);
            let m_eff = stage.mass_kg + m_a;
            // Specific external forces (gravity acts on the canopy's own mass only).
            let (inv_m_eff, inv_mf) = (1.0 / m_eff, 1.0 / mf);
            let mut a_p_ext = (f_p + own.gravity_f * stage.mass_kg) * inv_m_eff;
            if let Some(e) = m.env.rotating().filter(|_| ROUND) {
                // The added mass reacts to the acceleration relative to the air, which moves
                // with the rotating Earth.
                let wind = m.env.wind_inertial(&r_p, alt_p);
                a_p_ext += kin.c_fi * e.air_acceleration(&r_p, &wind) * (m_a * inv_m_eff);
            }
            let a_f_ext = (pass.force + own.gravity_f * mf) * inv_mf;

            // Riser torsion on the relative roll. Spin about x_P = -e is
            // Omega = omega.x_P + xi_dot + sigma_dot sin(eta) (yaw-pitch-roll rates).
            let xi_dot = y[nine::SPIN] + w.dot(&e) - sw.sigma_dot * sw.sin_eta();
            let tau = -stage.torsion_stiffness * xi - stage.torsion_damping * xi_dot;
            pass.moment += e * tau; // reaction on the forebody: -tau about x_P

            // Riser tension T from the constraint e . e_ddot = -|e_dot|^2, with the angular
            // acceleration T itself induces through its moment about the CM.
            let wd0 =
                angular_acceleration(&fbm.inertia_kgm2, &fbm.inv_inertia_kgm2, &w, &pass.moment);
            let c_vec = fbm.base_m.cross(&e).component_mul(&fbm.inv_inertia_kgm2);
            let a0 = a_p_ext
                - a_f_ext
                - wd0.cross(&rho_vec)
                - w.cross(&w.cross(&rho_vec))
                - w.cross(&e_dot) * (2.0 * l);
            let b = e * (inv_m_eff + inv_mf) + c_vec.cross(&rho_vec);
            // The reciprocal first: e.b is ready long before a0 (which waits on the canopy's
            // air data and loads), so the division leaves the critical path.
            let inv_eb = 1.0 / e.dot(&b);
            let tension = (e.dot(&a0) + l * e_dot.norm_squared()) * inv_eb;
            let e_ddot = (a0 - b * tension) * (1.0 / l);

            pass.dy[nine::G2] = y[nine::G2_DOT];
            pass.dy[nine::G3] = y[nine::G3_DOT];
            pass.dy[nine::G2_DOT] = e_ddot.y;
            pass.dy[nine::G3_DOT] = e_ddot.z;
            pass.dy[nine::XI] = xi_dot;
            pass.dy[nine::SPIN] = tau / stage.roll_inertia_kgm2;

            pass.force += e * tension;
            pass.moment += fbm.base_m.cross(&(e * tension));
            // The Euler equations are linear in the moment: T's share is c_vec T.
            w_dot = Some(wd0 + c_vec * tension);
            pass.riser_force_n = tension;

            if let Some(obs) = pass.obs.as_mut().filter(|_| WANT_OBS) {
                RiserAngles::of(e, e_dot, sw.sigma_dot).fill(xi, xi_dot, obs);
                fill_canopy(&m.env, t, &r_p, &loads, fraction, cm.stage, obs);
            }
        }
        pass.finish::<WANT_OBS>(m, mode, t, (&kin, &own), w_dot)
    }

    fn event_values(&self, mode: &Mode, y: &State9) -> EventValues {
        self.watched_values(mode, y, true)
    }

    fn watched_values(&self, mode: &Mode, y: &State9, air_data: bool) -> EventValues {
        let kin = Kinematics::from_state(y, &self.model.env);
        let mut ev = event_values_with(&self.model, &kin, air_data);
        if let Some(cm) = mode.canopy {
            let m = &self.model;
            ev.swing_sin2 = y[nine::G2] * y[nine::G2] + y[nine::G3] * y[nine::G3];
            let l = m.stages[cm.stage].riser_length_m;
            let p = canopy_point(m, &kin, y, l);
            let alt_p = m.env.alt_agl_m(&p.position);
            let v_rel = p.velocity - m.env.air_velocity(&p.position, alt_p);
            // x_P = -e: the canopy's axis, toward the forebody.
            let u = -(kin.c_if * p.sw.e).dot(&v_rel);
            let speed = v_rel.norm();
            ev.canopy_cos_alpha = if speed > 0.0 { u / speed } else { 1.0 };
        }
        ev
    }
}

impl EnergyBudget<{ nine::N }> for NineDof {
    fn energy(&self, mode: &Mode, t: f64, y: &State9) -> EnergyTerms {
        let m = &self.model;
        let kin = Kinematics::from_state(y, &m.env);
        let fe = forebody_energy(m, mode, &kin);
        let Some(cm) = mode.canopy else {
            return fe.terms;
        };
        let stage = &m.stages[cm.stage];
        let p = canopy_point(m, &kin, y, stage.riser_length_m);
        let (xi, spin) = (y[nine::XI], y[nine::SPIN]);
        let frame_spin_rps = p.sw.sigma_dot * p.sw.sin_eta();
        let xi_dot = spin + kin.omega.dot(&p.sw.e) - frame_spin_rps;
        let tau = -stage.torsion_stiffness * xi - stage.torsion_damping * xi_dot;
        let mut terms = add_canopy_energy(
            m,
            &fe,
            CanopyEnergyInput {
                stage,
                position: p.position,
                velocity: p.velocity,
                fraction: || cm.fraction(stage, t),
                aero_axes: || {
                    (
                        dcm_pf_from_gamma(&p.sw.e, xi) * kin.c_fi,
                        stage.wake_q_ratio(stage.riser_length_m),
                    )
                },
                xi,
                tau,
                frame_spin_rps,
                apparent: None,
            },
        );
        terms.mechanical_j += 0.5 * stage.roll_inertia_kgm2 * spin * spin;
        if let Some(e) = m.env.rotating() {
            // The canopy's spin energy is the inertial one; the torsion's reaction on the
            // forebody works on its rates relative to the Earth: the couple's power on the
            // Earth's rate about the canopy axis x_P = -e is the difference.
            let x_p = -(kin.c_if * p.sw.e);
            terms.source_w += (tau * x_p.dot(&e.omega)).max(0.0);
        }
        terms
    }

    fn air_exchange(&self, mode: &Mode, t: f64, y: &State9) -> AirExchange {
        let m = &self.model;
        let kin = Kinematics::from_state(y, &m.env);
        air_exchange_with(m, mode, t, &kin, |stage| {
            let p = canopy_point(m, &kin, y, stage.riser_length_m);
            (p.position, p.velocity)
        })
    }
}

impl Staging<{ nine::N }> for NineDof {
    fn line_stretch(&self, _mode: &Mode, y: &State9, _stage: usize) -> Result<State9, String> {
        let kin = Kinematics::from_state(y, &self.model.env);
        let e = line_stretch_geometry(&self.model, &kin)?.e;
        // The canopy leaves with the base's velocity: e fixed in inertial space.
        let e_dot = -kin.omega.cross(&e);
        let mut out = *y;
        out[nine::G2] = e.y;
        out[nine::G3] = e.z;
        out[nine::G2_DOT] = e_dot.y;
        out[nine::G3_DOT] = e_dot.z;
        out[nine::XI] = 0.0;
        // Start with no relative roll rate.
        let sw = swing(&out);
        out[nine::SPIN] = -kin.omega.dot(&sw.e) + sw.sigma_dot * sw.sin_eta();
        Ok(out)
    }

    fn release(&self, y: &State9) -> State9 {
        forebody_only(y)
    }
}

#[cfg(test)]
#[path = "nine_lanes_tests.rs"]
mod lanes_tests;

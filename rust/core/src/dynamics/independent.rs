//! The 12-DOF's independent cluster (`cluster_model = "independent"`; docs/systems.md,
//! "Clusters"): each canopy of a cluster its own rigid body on its own elastic riser, CPAS's
//! "independent parachute simulation". The canopies' crowding is left to the cluster
//! efficiency eta.
//!
//! # State
//! `state::independent`: the forebody, then one 13-component block per canopy (`twelve`'s
//! canopy block, repeated), N = 13 + 13 n for the largest independent cluster of the flight
//! (`IndependentDof<N>`, chosen by `mission::run`). Before the first line stretch, after a
//! release and while a stage flies as a single canopy or a composite, the model *is* the
//! 12-DOF (`TwelveDof`, on the state's first 26 components) and the further blocks are exactly
//! zero with a zero derivative; a stage of n canopies uses blocks 0..n and leaves the rest so.
//! The integrator's RMS error norm is divided by the live length (`Dynamics::live_len`:
//! 13 + 13 n, or 26) rather than N, so dormant blocks (which add exactly 0 to its sum) change
//! neither the norm nor the step sequence: the flight up to an independent stage's line
//! stretch is the 12-DOF's bit for bit.
//!
//! # Each canopy k (of the stage's `Cluster::canopies`)
//! - Drag: `canopy_loads` of canopy k (its CT, normal force, reference area S0_k) at its own
//!   inflation fraction f_k(t) (its delay, reefing, failures: `CanopyPhase`), with the
//!   efficiency applied to its drag: the flown canopy's reference area is eta S0_k
//!   (`IndependentDof::flown`), so its drag area is eta CT S0_k f_k(t) and the cluster's the
//!   composite's eta sum CT S0_k f_k(t). Its air, wind and wake (trailing distance) at its own
//!   CM.
//! - Mass m_k, added air mass k_a rho (pi/6) (0.7 D0_k)^3 f_k^1.5 (on f_k, not eta f_k, as the
//!   composite's), inertia diag(I_roll, I_t,k, I_t,k) (`canopy_inertia` of canopy k: the
//!   stage's `roll_inertia_kgm2`, and `transverse_inertia_kgm2` or m_k (0.35 D0_k)^2).
//! - Riser: its own tension-only spring-damper (`twelve::Riser`) from the common confluence
//!   point, which is the forebody's riser attachment (the base b, `ForebodyModel::base_m`),
//!   to canopy k's own confluence point l_c,k = f_c l_k ahead of its CM: l_k its
//!   `riser_length_m` (the canopy's override, else the stage's), k_k = EA_k / l_k (its
//!   `riser_ea_n`, else the stage's `riser.ea_n`), c_k = 2 zeta_k sqrt(k_k m_red,k) with
//!   m_red,k = m_F m_k / (m_F + sum_j m_j): canopy k's share of the reduced mass of the mode
//!   in which the cluster moves as one against the forebody (for n identical canopies n c_k
//!   is the composite's damping of n k_k on the cluster's mass). Torsion about its own riser
//!   with the stage's torsion constants, as the 12-DOF's.
//! - Equations: exactly the 12-DOF's canopy equations (`twelve`) for each body; the forebody
//!   takes the sum of the risers' forces +T_k u_k at the base, their moments b x T_k u_k and
//!   torsion couples.
//!
//! Limits: no common riser leg (each riser runs to the forebody's attachment point; a leg's
//! own stretch and mass are not modelled), no contact between canopies (they may pass through
//! each other: their crowding is only eta), and no aerodynamic moment, apparent-mass tensor or
//! flown deployment on a cluster (all refused at compile time).
//!
//! # Line stretch
//! Every canopy of the stage appears as the 12-DOF's canopy does, coincident in direction: its
//! CM at l_k behind the base along the local relative wind, its riser just straight, moving
//! with the base. Identical canopies so started stay together; they separate only through their
//! differences (delays, reefing, failures, risers, sizes).
//!
//! # Outputs
//! `riser_force_n` is the magnitude of the risers' summed force on the forebody, |sum T_k u_k|
//! (the load at the attachment point); `canopy<k>_riser_force_n` each riser's tension T_k and
//! `canopy<k>_drag_area_m2` each canopy's drag area. The stage's other canopy channels: the
//! cluster's CM (mass-weighted) for the canopy position, the largest canopy dynamic pressure
//! and Mach number, the summed drag area and the composite's inflation fraction, canopy 0's
//! riser angles, relative roll, angle of attack and riser strain.

use nalgebra::{Quaternion, Rotation3, SVector, UnitQuaternion, Vector3};

use crate::dynamics::canopy::{added_mass, canopy_loads, CanopyLoads};
use crate::dynamics::cluster::MAX_CANOPIES;
use crate::dynamics::evaluation::{canopy_air, fill_canopy, Pass, RiserAngles};
use crate::dynamics::forebody::{
    add_canopy_air_exchange, add_canopy_energy, event_values, forebody_air_exchange,
    forebody_energy, forebody_only, line_stretch_geometry, CanopyEnergyInput, ForebodyEnergy,
    Kinematics,
};
use crate::dynamics::twelve::{
    canopy_inertia, canopy_trail_m, relative_roll, riser_angles, riser_geometry, riser_slack,
    CanopyKinematics, Riser, TwelveDof,
};
use crate::dynamics::{
    AirExchange, CanopyMode, Dynamics, EnergyBudget, EnergyTerms, Evaluation, EventValues, Mode,
    Staging,
};
use crate::model::{Model, StageModel};
use crate::physics::frames::{canopy_angles, dcm_from_quat, dcm_pf, quat_derivative};
use crate::state::{independent as layout, twelve, State12, TurnPairs};

/// Guard of the sigma rate at eta = +-90 deg (as the 12-DOF's).
const MIN_G1_SQ: f64 = 1e-12;

/// The 12-DOF with independent canopy bodies for its `independent` clusters, on an N =
/// 13 + 13 n state (module docs).
pub struct IndependentDof<const N: usize> {
    /// The 12-DOF it is outside an independent stage (and whose model and confluence
    /// fraction it uses).
    pub twelve: TwelveDof,
    /// Per stage, the canopies as flown by this model: each `Cluster::canopies[k]` with its
    /// reference area times the efficiency (empty for a stage that is not independent).
    flown: Vec<Vec<StageModel>>,
}

impl<const N: usize> IndependentDof<N> {
    /// The model on an N-component state (N = 13 + 13 n, n the largest independent cluster).
    pub fn new(model: Model) -> Self {
        Self::from_twelve(TwelveDof::new(model))
    }

    /// With the 12-DOF `twelve`'s model and confluence fraction.
    pub fn from_twelve(twelve: TwelveDof) -> Self {
        let flown = twelve
            .model
            .stages
            .iter()
            .map(|s| match &s.cluster {
                Some(c) if c.independent => c
                    .canopies
                    .iter()
                    .map(|k| {
                        let mut k = k.clone();
                        k.ref_area_m2 *= c.efficiency;
                        k
                    })
                    .collect(),
                _ => Vec::new(),
            })
            .collect();
        IndependentDof { twelve, flown }
    }

    /// The canopy bodies of `stage` as flown (empty: not an independent stage).
    pub fn canopies(&self, stage: usize) -> &[StageModel] {
        &self.flown[stage]
    }

    /// The attached stage's mode if it flies independent canopies.
    fn independent_mode(&self, mode: &Mode) -> Option<CanopyMode> {
        mode.canopy.filter(|cm| !self.flown[cm.stage].is_empty())
    }

    /// Canopy `canopy`'s riser constants in `stage` with the forebody at `forebody_mass_kg`
    /// (module docs).
    pub fn riser(&self, stage: &StageModel, canopy: &StageModel, forebody_mass_kg: f64) -> Riser {
        let l = canopy.riser_length_m;
        let lc = self.twelve.confluence_fraction * l;
        let k = canopy.riser_ea_n / l;
        let mf = forebody_mass_kg;
        let m_red = mf * canopy.mass_kg / (mf + stage.mass_kg);
        Riser {
            length_m: l,
            confluence_m: lc,
            l0_m: l - lc,
            stiffness_n_per_m: k,
            damping_ns_per_m: 2.0 * canopy.riser_damping_ratio * (k * m_red).sqrt(),
        }
    }
}

/// The state's first 26 components: the 12-DOF's state.
fn head<const N: usize>(y: &SVector<f64, N>) -> State12 {
    State12::from_fn(|i, _| y[i])
}

/// A 12-DOF state widened to N with the further blocks zero.
fn widen<const N: usize>(y: &State12) -> SVector<f64, N> {
    SVector::from_fn(|i, _| if i < twelve::N { y[i] } else { 0.0 })
}

/// Canopy k's kinematics from its block.
pub fn block_kinematics<const N: usize>(y: &SVector<f64, N>, k: usize) -> CanopyKinematics {
    let o = layout::offset(k);
    let c_ic = dcm_from_quat(y[o + 6], y[o + 7], y[o + 8], y[o + 9]);
    CanopyKinematics {
        position: Vector3::new(y[o], y[o + 1], y[o + 2]),
        velocity: Vector3::new(y[o + 3], y[o + 4], y[o + 5]),
        omega: Vector3::new(y[o + 10], y[o + 11], y[o + 12]),
        quat: Quaternion::new(y[o + 6], y[o + 7], y[o + 8], y[o + 9]),
        c_ic,
        c_ci: c_ic.transpose(),
    }
}

/// Canopy k's block of the derivative.
fn write_block<const N: usize>(
    dy: &mut SVector<f64, N>,
    k: usize,
    can: &CanopyKinematics,
    a_c: &Vector3<f64>,
    w_dot_c: &Vector3<f64>,
) {
    let o = layout::offset(k);
    let dq = quat_derivative(&can.quat, &can.omega);
    let vals = [
        can.velocity.x,
        can.velocity.y,
        can.velocity.z,
        a_c.x,
        a_c.y,
        a_c.z,
        dq.w,
        dq.i,
        dq.j,
        dq.k,
        w_dot_c.x,
        w_dot_c.y,
        w_dot_c.z,
    ];
    for (i, v) in vals.into_iter().enumerate() {
        dy[o + i] = v;
    }
}

/// One canopy body's part of an evaluation.
#[derive(Clone, Copy, Debug, Default)]
struct Body {
    /// The riser's force on the forebody, inertial and F axes, and its moment (with the
    /// torsion couple) about the forebody CM, F axes.
    force_i: Vector3<f64>,
    force_f: Vector3<f64>,
    moment_f: Vector3<f64>,
    tension_n: f64,
    loads: CanopyLoads,
    trail_m: f64,
    strain: f64,
    xi: (f64, f64),
    angles: Option<RiserAngles>,
}

impl<const N: usize> IndependentDof<N> {
    /// Canopy k's equations (the 12-DOF's canopy's, module docs): writes its block of `dy`
    /// and returns its riser's pull on the forebody and its outputs.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn body<const ROUND: bool>(
        &self,
        kin: &Kinematics,
        cm: &CanopyMode,
        k: usize,
        held_slack: bool,
        mf: f64,
        t: f64,
        y: &SVector<f64, N>,
        dy: &mut SVector<f64, N>,
    ) -> Body {
        let m = &self.twelve.model;
        let base = &m.forebody.base_m;
        let stage = &m.stages[cm.stage];
        let canopy = &self.flown[cm.stage][k];
        let riser = self.riser(stage, canopy, mf);
        let can = block_kinematics(y, k);
        let geo = riser_geometry(kin, base, &can, &riser);
        let ang = riser_angles(kin, &geo);

        let (alt_c, air_c, wind_c) = canopy_air::<ROUND>(&m.env, &can.position, |v| v);
        let v_rel_c = can.c_ci * (can.velocity - wind_c);
        let f_k = cm.canopies[k].fraction(canopy, t);
        let trail = canopy_trail_m(canopy, kin, base, &can.position);
        let loads = canopy_loads(canopy, &air_c, &v_rel_c, f_k, canopy.wake_q_ratio(trail));
        let m_a = added_mass(canopy, air_c.density_kg_m3, f_k);
        let m_eff = canopy.mass_kg + m_a;

        let tension = if held_slack {
            0.0
        } else {
            riser.tension(geo.d, geo.d_dot)
        };
        let force_i = geo.u * tension;
        let force_f = kin.c_fi * force_i;
        let (xi, xi_dot) = relative_roll(kin, &can, &ang);
        let tau = -canopy.torsion_stiffness * xi - canopy.torsion_damping * xi_dot;
        let x_c_f = kin.c_fi * can.c_ic.column(0);

        let f_aero = can.c_ic * loads.force;
        let a_c = match m.env.rotating().filter(|_| ROUND) {
            None => {
                let gravity = Vector3::new(0.0, 0.0, m.env.gravity_mps2(alt_c) * canopy.mass_kg);
                (f_aero + gravity - force_i) / m_eff
            }
            Some(e) => {
                let gravity = e.gravitation(&can.position) * canopy.mass_kg;
                let wind = m.env.wind_inertial(&can.position, alt_c);
                let air_acc = e.air_acceleration(&can.position, &wind) * m_a;
                (f_aero + gravity + air_acc - force_i) / m_eff
            }
        };
        let k_c = Vector3::new(riser.confluence_m, 0.0, 0.0);
        let moment_c = k_c.cross(&(can.c_ci * -force_i)) + Vector3::x() * tau;
        let inertia = canopy_inertia(canopy);
        let h_c = inertia.component_mul(&can.omega);
        let w_dot_c = (moment_c - can.omega.cross(&h_c)).component_div(&inertia);
        write_block(dy, k, &can, &a_c, &w_dot_c);
        Body {
            force_i,
            force_f,
            moment_f: base.cross(&force_f) - x_c_f * tau,
            tension_n: tension,
            loads,
            trail_m: trail,
            strain: (geo.d - riser.l0_m) / riser.length_m,
            xi: (xi, xi_dot),
            angles: Some(ang),
        }
    }

    /// One evaluation with the independent stage `cm` attached.
    #[inline(always)]
    fn evaluate_bodies<const WANT_OBS: bool, const ROUND: bool>(
        &self,
        mode: &Mode,
        cm: &CanopyMode,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Evaluation<N> {
        let m = &self.twelve.model;
        let (kin, own, mut pass) = Pass::<N>::begin::<WANT_OBS, ROUND>(m, mode, y);
        let mf = pass.mass_kg;
        let n = self.flown[cm.stage].len();
        let mut bodies = [Body::default(); MAX_CANOPIES];
        let mut total = Vector3::zeros();
        for (k, b) in bodies.iter_mut().enumerate().take(n) {
            let slack = mode.riser_held_slack(k);
            *b = self.body::<ROUND>(&kin, cm, k, slack, mf, t, y, &mut pass.dy);
            pass.force += b.force_f;
            pass.moment += b.moment_f;
            total += b.force_i;
            pass.canopy_q_pa = pass.canopy_q_pa.max(b.loads.q_pa);
            pass.canopy_mach = pass.canopy_mach.max(b.loads.mach);
            pass.canopy_trail_m = pass.canopy_trail_m.max(b.trail_m);
        }
        pass.riser_force_n = total.norm();
        if let Some(obs) = pass.obs.as_mut().filter(|_| WANT_OBS) {
            self.fill_cluster(cm, t, y, &bodies[..n], obs);
        }
        let mut ev = pass.finish::<WANT_OBS>(m, mode, t, (&kin, &own), None);
        for (k, b) in bodies.iter().enumerate().take(n) {
            ev.loads.canopy_riser_force_n[k] = b.tension_n;
        }
        if let Some(obs) = ev.obs.as_mut().filter(|_| WANT_OBS) {
            for (k, b) in bodies.iter().enumerate() {
                obs.canopy_drag_area_m2[k] = b.loads.drag_area_m2;
                obs.canopy_riser_force_n[k] = b.tension_n;
            }
        }
        ev
    }

    /// The stage's canopy outputs of an independent cluster (module docs, "Outputs").
    fn fill_cluster(
        &self,
        cm: &CanopyMode,
        t: f64,
        y: &SVector<f64, N>,
        bodies: &[Body],
        obs: &mut crate::dynamics::Observation,
    ) {
        let m = &self.twelve.model;
        let stage = &m.stages[cm.stage];
        let mut r_cm = Vector3::zeros();
        let mut loads = bodies[0].loads;
        loads.drag_area_m2 = 0.0;
        for (k, (b, canopy)) in bodies.iter().zip(&self.flown[cm.stage]).enumerate() {
            r_cm += block_kinematics(y, k).position * canopy.mass_kg;
            loads.drag_area_m2 += b.loads.drag_area_m2;
            loads.q_pa = loads.q_pa.max(b.loads.q_pa);
            loads.mach = loads.mach.max(b.loads.mach);
        }
        r_cm /= stage.mass_kg;
        if let Some(ang) = &bodies[0].angles {
            ang.fill(bodies[0].xi.0, bodies[0].xi.1, obs);
        }
        let fraction = cm.fraction(stage, t);
        fill_canopy(&m.env, t, &r_cm, &loads, fraction, cm.stage, obs);
        obs.riser_strain = bodies[0].strain;
    }
}

impl<const N: usize> Dynamics<N> for IndependentDof<N> {
    const STATE_SCALE: [f64; N] = layout::scale::<N>();
    const TURN_PAIRS: TurnPairs = layout::turn_pairs(N);

    fn model(&self) -> &Model {
        &self.twelve.model
    }

    fn evaluate_in<const WANT_OBS: bool, const ROUND: bool>(
        &self,
        mode: &Mode,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Evaluation<N> {
        match self.independent_mode(mode) {
            Some(cm) => self.evaluate_bodies::<WANT_OBS, ROUND>(mode, &cm, t, y),
            None => {
                let ev = self
                    .twelve
                    .evaluate_in::<WANT_OBS, ROUND>(mode, t, &head(y));
                Evaluation {
                    dy: widen(&ev.dy),
                    obs: ev.obs,
                    loads: ev.loads,
                }
            }
        }
    }

    fn event_values(&self, mode: &Mode, y: &SVector<f64, N>) -> EventValues {
        let Some(cm) = self.independent_mode(mode) else {
            return self.twelve.event_values(mode, &head(y));
        };
        let m = &self.twelve.model;
        let env = &m.env;
        let kin = Kinematics::from_state(y, env);
        let mut ev = event_values(m, &kin);
        let stage = &m.stages[cm.stage];
        // The most swung riser and the canopy with the largest angle of attack.
        for (k, canopy) in self.flown[cm.stage].iter().enumerate() {
            let can = block_kinematics(y, k);
            let riser = self.riser(stage, canopy, 1.0);
            let e = kin.c_fi * riser_geometry(&kin, &m.forebody.base_m, &can, &riser).u;
            ev.swing_sin2 = ev.swing_sin2.max(e.y * e.y + e.z * e.z);
            let alt_c = env.alt_agl_m(&can.position);
            let v_rel = can.c_ci * (can.velocity - env.air_velocity(&can.position, alt_c));
            let speed = v_rel.norm();
            let cos_alpha = if speed > 0.0 { v_rel.x / speed } else { 1.0 };
            ev.canopy_cos_alpha = ev.canopy_cos_alpha.min(cos_alpha);
        }
        ev
    }

    fn riser_slack_m(
        &self,
        mode: &Mode,
        y: &SVector<f64, N>,
        out: &mut [f64; MAX_CANOPIES],
    ) -> usize {
        let Some(cm) = self.independent_mode(mode) else {
            return self.twelve.riser_slack_m(mode, &head(y), out);
        };
        let m = &self.twelve.model;
        let kin = Kinematics::from_state(y, &m.env);
        let stage = &m.stages[cm.stage];
        let flown = &self.flown[cm.stage];
        for (k, canopy) in flown.iter().enumerate() {
            let riser = self.riser(stage, canopy, 1.0);
            out[k] = riser_slack(&kin, &block_kinematics(y, k), &riser, &m.forebody.base_m);
        }
        flown.len()
    }

    fn live_len(&self, mode: &Mode) -> usize {
        match self.independent_mode(mode) {
            Some(cm) => layout::n(self.flown[cm.stage].len()),
            None => twelve::N,
        }
    }
}

impl<const N: usize> EnergyBudget<N> for IndependentDof<N> {
    /// The forebody's terms and each canopy body's as the 12-DOF's canopy's (its translation
    /// with its added mass, rotation, weight, torsion, riser strain); the audit's added-mass
    /// growth term with the bodies' summed added mass at their mass-weighted mean squared
    /// speed.
    fn energy(&self, mode: &Mode, t: f64, y: &SVector<f64, N>) -> EnergyTerms {
        let Some(cm) = self.independent_mode(mode) else {
            return self.twelve.energy(mode, t, &head(y));
        };
        let m = &self.twelve.model;
        let base = &m.forebody.base_m;
        let kin = Kinematics::from_state(y, &m.env);
        let fe = forebody_energy(m, mode, &kin);
        let stage = &m.stages[cm.stage];
        let mut terms = fe.terms;
        let (mut m_a, mut m_a_v2) = (0.0, 0.0);
        for (k, canopy) in self.flown[cm.stage].iter().enumerate() {
            let riser = self.riser(stage, canopy, mode.forebody_mass_kg);
            let can = block_kinematics(y, k);
            let geo = riser_geometry(&kin, base, &can, &riser);
            let ang = riser_angles(&kin, &geo);
            let (xi, xi_dot) = relative_roll(&kin, &can, &ang);
            let acc = ForebodyEnergy { terms, ..fe };
            terms = add_canopy_energy(
                m,
                &acc,
                CanopyEnergyInput {
                    stage: canopy,
                    position: can.position,
                    velocity: can.velocity,
                    fraction: || cm.canopies[k].fraction(canopy, t),
                    aero_axes: || {
                        let trail = canopy_trail_m(canopy, &kin, base, &can.position);
                        (can.c_ci, canopy.wake_q_ratio(trail))
                    },
                    xi,
                    tau: -canopy.torsion_stiffness * xi - canopy.torsion_damping * xi_dot,
                    frame_spin_rps: ang.sigma_dot * ang.eta.sin(),
                    // A cluster's canopy has no apparent-mass tensor (refused at compile).
                    apparent: None,
                },
            );
            m_a += terms.added_mass_kg;
            m_a_v2 += terms.added_mass_kg * terms.canopy_speed2;
            let inertia = canopy_inertia(canopy);
            terms.mechanical_j += 0.5 * can.omega.component_mul(&can.omega).dot(&inertia)
                + riser.strain_energy(geo.d);
            if let Some(e) = m.env.rotating() {
                let h_c = can.omega.component_mul(&inertia);
                terms.mechanical_j -= (can.c_ci * e.omega).dot(&h_c);
            }
        }
        terms.added_mass_kg = m_a;
        terms.canopy_speed2 = if m_a > 0.0 { m_a_v2 / m_a } else { 0.0 };
        terms
    }

    fn air_exchange(&self, mode: &Mode, t: f64, y: &SVector<f64, N>) -> AirExchange {
        let Some(cm) = self.independent_mode(mode) else {
            return self.twelve.air_exchange(mode, t, &head(y));
        };
        let m = &self.twelve.model;
        let kin = Kinematics::from_state(y, &m.env);
        let (mut air, c_ni) = forebody_air_exchange(m, mode, &kin);
        for (k, canopy) in self.flown[cm.stage].iter().enumerate() {
            let can = block_kinematics(y, k);
            let f_k = cm.canopies[k].fraction(canopy, t);
            add_canopy_air_exchange(
                m,
                &mut air,
                &c_ni,
                canopy,
                &can.position,
                &can.velocity,
                f_k,
            );
        }
        air
    }
}

impl<const N: usize> Staging<N> for IndependentDof<N> {
    /// An independent stage's canopies appear as the 12-DOF's canopy does (`TwelveDof`'s
    /// `line_stretch`), each at its own riser length: CM at l_k behind the base along the
    /// local relative wind, riser just straight, moving with the base, x_C = -e, xi = 0.
    fn line_stretch(
        &self,
        mode: &Mode,
        y: &SVector<f64, N>,
        stage: usize,
    ) -> Result<SVector<f64, N>, String> {
        if self.flown[stage].is_empty() {
            return Ok(widen(&self.twelve.line_stretch(mode, &head(y), stage)?));
        }
        let m = &self.twelve.model;
        let kin = Kinematics::from_state(y, &m.env);
        let ls = line_stretch_geometry(m, &kin)?;
        let e = ls.e;
        let (sigma, eta) = canopy_angles(e.x, e.y, e.z);
        let c_ic = kin.c_if * dcm_pf(sigma, eta, 0.0).transpose();
        let q_ic = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(c_ic));
        let q = q_ic.quaternion();
        let e_dot = -kin.omega.cross(&e);
        let sigma_dot = (e.x * e_dot.y - e.y * e_dot.x) / (e.x * e.x + e.y * e.y).max(MIN_G1_SQ);
        let spin = -kin.omega.dot(&e) + sigma_dot * eta.sin();
        let v_c = kin.c_if * ls.base_velocity;
        let mut out = forebody_only(y);
        for (k, canopy) in self.flown[stage].iter().enumerate() {
            let r_c = ls.base_position + kin.c_if * e * canopy.riser_length_m;
            let o = layout::offset(k);
            let vals = [
                r_c.x, r_c.y, r_c.z, v_c.x, v_c.y, v_c.z, q.w, q.i, q.j, q.k, spin, 0.0, 0.0,
            ];
            for (i, v) in vals.into_iter().enumerate() {
                out[o + i] = v;
            }
        }
        Ok(out)
    }

    fn deploy(&self, mode: &Mode, y: &SVector<f64, N>, stage: usize) -> Option<SVector<f64, N>> {
        // Only a composite stage flies a deployment (`compile::cluster`).
        self.twelve.deploy(mode, &head(y), stage).map(|s| widen(&s))
    }

    fn release(&self, y: &SVector<f64, N>) -> SVector<f64, N> {
        forebody_only(y)
    }
}

//! What one evaluation of either model's right-hand side shares: the forebody's part before
//! the canopy (kinematics, own loads, the running force and moment), the rigid body's rates
//! and the loads and observation after it, the air at the canopy and the canopy's outputs.
//! The right-hand side's pieces are `#[inline(always)]`: they are the per-step path, and the
//! const parameters (`WANT_OBS`, `ROUND`) must reach the model's code unchanged.

use nalgebra::{SVector, Vector3};

use crate::dynamics::canopy::CanopyLoads;
use crate::dynamics::forebody::{
    angular_acceleration, own_loads_in, write_rigid_body, ForebodyOutputs, Kinematics, OwnLoads,
};
use crate::dynamics::{Evaluation, Mode, Observation};
use crate::model::{Environment, Model};
use crate::physics::atmosphere::AtmosphereSample;
use crate::physics::frames::canopy_angles;

/// One evaluation under way: what the forebody's part has accumulated, to which the model
/// adds its canopy. (The kinematics and own loads stay the caller's locals: a reference into
/// this struct passed to a function kept out of line would keep all of it in memory.)
pub(super) struct Pass<const N: usize> {
    /// The forebody's mass in this mode.
    pub(super) mass_kg: f64,
    /// Forces and moments on the forebody but gravity, F axes: its own loads, the model
    /// adds the riser's.
    pub(super) force: Vector3<f64>,
    pub(super) moment: Vector3<f64>,
    pub(super) dy: SVector<f64, N>,
    /// Only when asked for (`WANT_OBS`).
    pub(super) obs: Option<Observation>,
    pub(super) riser_force_n: f64,
    pub(super) canopy_q_pa: f64,
    pub(super) canopy_mach: f64,
    /// The canopy's trailing distance behind the base, m (for the wake table's clamp record).
    pub(super) canopy_trail_m: f64,
}

impl<const N: usize> Pass<N> {
    /// The forebody's kinematics and own loads at `y` on a round, rotating Earth (`ROUND`)
    /// or the flat one, and the evaluation with nothing attached yet.
    #[inline(always)]
    pub(super) fn begin<const WANT_OBS: bool, const ROUND: bool>(
        m: &Model,
        mode: &Mode,
        y: &SVector<f64, N>,
    ) -> (Kinematics, OwnLoads, Pass<N>) {
        let kin = if ROUND {
            Kinematics::from_state(y, &m.env)
        } else {
            Kinematics::flat(y)
        };
        let own = own_loads_in::<ROUND>(m, mode, &kin);
        let pass = Pass {
            mass_kg: mode.forebody_mass_kg,
            force: own.force,
            moment: own.moment,
            dy: SVector::zeros(),
            obs: if WANT_OBS {
                Some(Observation::default())
            } else {
                None
            },
            riser_force_n: 0.0,
            canopy_q_pa: 0.0,
            canopy_mach: 0.0,
            canopy_trail_m: 0.0,
        };
        (kin, own, pass)
    }

    /// Writes the forebody's rates (`kin` and `own` from [`Pass::begin`]; its angular
    /// acceleration `w_dot` where the model has solved it with the riser's constraint, else
    /// from the Euler equations), then the loads and, with `WANT_OBS`, the forebody's outputs.
    #[inline(always)]
    pub(super) fn finish<const WANT_OBS: bool>(
        mut self,
        m: &Model,
        mode: &Mode,
        t: f64,
        (kin, own): (&Kinematics, &OwnLoads),
        w_dot: Option<Vector3<f64>>,
    ) -> Evaluation<N> {
        let fbm = &m.forebody;
        let mf = self.mass_kg;
        let dw = match w_dot {
            Some(dw) => dw,
            None => angular_acceleration(
                &fbm.inertia_kgm2,
                &fbm.inv_inertia_kgm2,
                &kin.omega,
                &self.moment,
            ),
        };
        let total_force = self.force + own.gravity_f * mf;
        write_rigid_body(&mut self.dy, kin, mf, &total_force, &dw);
        let out = ForebodyOutputs {
            kin,
            own,
            force: self.force,
            mass_kg: mf,
            riser_force_n: self.riser_force_n,
            canopy_q_pa: self.canopy_q_pa,
        };
        if let Some(obs) = self.obs.as_mut().filter(|_| WANT_OBS) {
            out.fill(&m.env, mode, t, obs);
            super::cluster::fill_canopies(m, mode, t, obs);
        }
        let mut loads = out.loads();
        loads.canopy_mach = self.canopy_mach;
        loads.canopy_trail_m = self.canopy_trail_m;
        Evaluation {
            dy: self.dy,
            obs: self.obs,
            loads,
        }
    }
}

/// The air at the canopy (inertial position `r`): its altitude above ground, the air data
/// there and the air's velocity turned by `axes` into the model's axes (zero, and no turn,
/// for still air over the flat Earth).
#[inline(always)]
pub(super) fn canopy_air<const ROUND: bool>(
    env: &Environment,
    r: &Vector3<f64>,
    axes: impl Fn(Vector3<f64>) -> Vector3<f64>,
) -> (f64, AtmosphereSample, Vector3<f64>) {
    let alt = if ROUND { env.alt_agl_m(r) } else { -r.z };
    let air = env.air(alt);
    let wind = if ROUND {
        axes(env.air_velocity(r, alt))
    } else if env.wind.is_some() {
        axes(env.wind_ned(alt))
    } else {
        Vector3::zeros()
    };
    (alt, air, wind)
}

/// The riser direction relative to the forebody: the 9-DOF angles and rates.
#[derive(Clone, Copy, Debug)]
pub(super) struct RiserAngles {
    /// e, base toward canopy in F (the 9-DOF's (gamma1, gamma2, gamma3)).
    pub(super) e: Vector3<f64>,
    pub(super) e_dot: Vector3<f64>,
    pub(super) sigma: f64,
    pub(super) eta: f64,
    pub(super) sigma_dot: f64,
}

impl RiserAngles {
    /// The angles of the riser direction `e` (and its rate `e_dot`, the yaw rate `sigma_dot`).
    pub(super) fn of(e: Vector3<f64>, e_dot: Vector3<f64>, sigma_dot: f64) -> RiserAngles {
        let (sigma, eta) = canopy_angles(e.x, e.y, e.z);
        RiserAngles {
            e,
            e_dot,
            sigma,
            eta,
            sigma_dot,
        }
    }

    /// The swing outputs, with the canopy's relative roll `xi` and its rate.
    pub(super) fn fill(&self, xi: f64, xi_dot: f64, obs: &mut Observation) {
        obs.sigma_rad = self.sigma;
        obs.eta_rad = self.eta;
        obs.xi_rad = xi;
        obs.sigma_dot_rps = self.sigma_dot;
        // eta = asin(-e_z)
        obs.eta_dot_rps = -self.e_dot.z / self.eta.cos().max(1e-12);
        obs.xi_dot_rps = xi_dot;
        obs.swing_rad = (-self.e.x).clamp(-1.0, 1.0).acos();
    }
}

/// The attached canopy's outputs: position (tangent-plane coordinates and altitude) at
/// inertial position `r`, time `t`, its aerodynamic `loads` at inflation `fraction`, and the
/// `stage`.
pub(super) fn fill_canopy(
    env: &Environment,
    t: f64,
    r: &Vector3<f64>,
    loads: &CanopyLoads,
    fraction: f64,
    stage: usize,
    obs: &mut Observation,
) {
    obs.canopy_position_m = match env.rotating() {
        None => [r.x, r.y, r.z],
        Some(e) => {
            let p = e.plane(r, t);
            [p.x, p.y, p.z]
        }
    };
    obs.canopy_alt_m = env.alt_agl_m(r);
    obs.canopy_mach = loads.mach;
    obs.canopy_q_pa = loads.q_pa;
    obs.canopy_alpha_rad = loads.alpha;
    obs.drag_area_m2 = loads.drag_area_m2;
    obs.inflation_fraction = fraction;
    obs.stage = stage as f64;
}

//! The 3-DOF point mass (`model = "3dof"`), the quick sizing mode: the store and its attached
//! canopy are one point mass under drag alone. The store flies along its relative wind (its
//! forebody drag is the tabulated CA at alpha = 0), the canopy trails it perfectly (its
//! tangential coefficient CT at alpha = 0, with the stage's inflation and reefing), so both
//! forces act against the system's air-relative velocity. Derivation and limits:
//! docs/model.md §13.
//!
//! Masses mirror the 9-DOF: every canopy rides packed in the store until its line stretch,
//! and then flies as the canopy's own mass, here at the same point, so the system's mass does
//! not change at a line stretch; it loses the canopy's mass when the canopy is cut away. The
//! canopy's added air mass (`added_mass_coeff`) joins the inertia as in the 9-DOF's canopy
//! equation: (m + m_a) a = F_aero + m g (+ m_a times the moving air's acceleration on a
//! rotating Earth).
//!
//! Outputs: the attitude is the velocity-aligned one (body x along the air-relative velocity,
//! zero bank; alpha = beta = 0), its rates the rates of that frame; the canopy sits at the
//! system's point with zero swing, and the riser force is the tension that pulls the canopy
//! along with the store.

use nalgebra::{Matrix3, Rotation3, SVector, UnitQuaternion, Vector3};

use crate::dynamics::canopy::{added_mass, canopy_loads, CanopyLoads};
use crate::dynamics::evaluation::fill_canopy;
use crate::dynamics::forebody::{
    add_canopy_energy, air_exchange_with, event_values_with, forebody_energy, CanopyEnergyInput,
    ForebodyOutputs, Kinematics, OwnLoads,
};
use crate::dynamics::{
    AirExchange, Dynamics, EnergyBudget, EnergyTerms, Evaluation, EventValues, Loads, Mode,
    Observation, Staging,
};
use crate::model::{Environment, Model};
use crate::physics::aero::{ForebodyLoads, MIN_AIRSPEED_MPS};
use crate::physics::atmosphere::AtmosphereSample;
use crate::physics::frames::dcm_from_quat;
use crate::state::{three, State3};

/// Half the state step (s of flight along the state's derivative) over which the observation
/// differentiates the velocity-aligned frame for its rates (central difference: the error is
/// of order 1e-7 of the rates, the rounding 1e-13 rad/s).
const RATE_STEP_S: f64 = 1e-3;

pub struct ThreeDof {
    pub model: Model,
}

impl ThreeDof {
    pub fn new(model: Model) -> Self {
        ThreeDof { model }
    }
}

/// The point and the air it flies through, inertial axes.
#[derive(Clone, Copy, Debug)]
struct Point {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    alt_m: f64,
    air: AtmosphereSample,
    /// The air's velocity (the wind; on a rotating Earth with the Earth's motion).
    air_velocity: Vector3<f64>,
    /// Air-relative velocity, its length and direction (zero below `MIN_AIRSPEED_MPS`).
    v_rel: Vector3<f64>,
    speed: f64,
    dir: Vector3<f64>,
}

#[inline(always)]
fn point<const ROUND: bool>(env: &Environment, y: &State3) -> Point {
    let position = Vector3::new(y[three::X], y[three::Y], y[three::Z]);
    let velocity = Vector3::new(y[three::VX], y[three::VY], y[three::VZ]);
    let alt_m = if ROUND {
        env.alt_agl_m(&position)
    } else {
        -position.z
    };
    let air_velocity = if ROUND {
        env.air_velocity(&position, alt_m)
    } else if env.wind.is_some() {
        env.wind_ned(alt_m)
    } else {
        Vector3::zeros()
    };
    let v_rel = velocity - air_velocity;
    let speed = v_rel.norm();
    let dir = if speed < MIN_AIRSPEED_MPS {
        Vector3::zeros()
    } else {
        v_rel * (1.0 / speed)
    };
    Point {
        position,
        velocity,
        alt_m,
        air: env.air(alt_m),
        air_velocity,
        v_rel,
        speed,
        dir,
    }
}

/// [`point`] on the variant of `env`'s Earth.
fn point_of(env: &Environment, y: &State3) -> Point {
    if env.rotating().is_some() {
        point::<true>(env, y)
    } else {
        point::<false>(env, y)
    }
}

/// The forces on the point in a mode and what the outputs read of them (inertial axes).
#[derive(Clone, Copy, Debug)]
struct Forces {
    accel: Vector3<f64>,
    /// Gravity per kg.
    gravity: Vector3<f64>,
    /// The store's drag, CA(0, Mach) q S, N, with its Mach number and q.
    store: ForebodyLoads,
    /// The attached canopy: its loads (P axes, x_P along the relative wind), inflation
    /// fraction and stage; its mass and added mass (0 with none attached).
    canopy: Option<(CanopyLoads, f64, usize)>,
    canopy_mass_kg: f64,
    added_mass_kg: f64,
    /// The acceleration the added mass feels from the moving air (a rotating Earth's).
    air_accel: Vector3<f64>,
}

#[inline(always)]
fn forces<const ROUND: bool>(m: &Model, mode: &Mode, t: f64, p: &Point) -> Forces {
    let (rho, sound) = (p.air.density_kg_m3, p.air.speed_of_sound_mps);
    let mut store = ForebodyLoads::default();
    if p.speed >= MIN_AIRSPEED_MPS {
        let fb = &m.forebody;
        let mach = p.speed / sound;
        let q = 0.5 * rho * p.speed * p.speed;
        let ca = fb.aero.axial_at_zero_incidence(mach);
        store.force.x = -ca * q * fb.ref_area_m2;
        store.mach = mach;
        store.q_pa = q;
    }
    let rotating = m.env.rotating().filter(|_| ROUND);
    let gravity = match rotating {
        Some(e) => e.gravitation(&p.position),
        None => Vector3::new(0.0, 0.0, m.env.gravity_mps2(p.alt_m)),
    };
    let mut drag_x = store.force.x;
    let (mut canopy, mut canopy_mass_kg, mut added_mass_kg) = (None, 0.0, 0.0);
    let mut air_accel = Vector3::zeros();
    if let Some(cm) = mode.canopy {
        let stage = &m.stages[cm.stage];
        let fraction = cm.fraction(stage, t);
        // The wake at the riser's length behind the store, as the 9-DOF's rigid riser has it.
        let q_ratio = stage.wake_q_ratio(stage.riser_length_m);
        let v_rel = Vector3::new(p.speed, 0.0, 0.0);
        let loads = canopy_loads(stage, &p.air, &v_rel, fraction, q_ratio);
        drag_x += loads.force.x;
        canopy = Some((loads, fraction, cm.stage));
        canopy_mass_kg = stage.mass_kg;
        added_mass_kg = added_mass(stage, rho, fraction);
        if let Some(e) = rotating {
            let wind = m.env.wind_inertial(&p.position, p.alt_m);
            air_accel = e.air_acceleration(&p.position, &wind);
        }
    }
    let mass = mode.forebody_mass_kg + canopy_mass_kg;
    let force = p.dir * drag_x + gravity * mass + air_accel * added_mass_kg;
    Forces {
        accel: force * (1.0 / (mass + added_mass_kg)),
        gravity,
        store,
        canopy,
        canopy_mass_kg,
        added_mass_kg,
        air_accel,
    }
}

impl Forces {
    /// What an accelerometer on the store reads along its axis (the relative wind), m/s^2.
    fn axial_accel_mps2(&self, p: &Point) -> f64 {
        (self.accel - self.gravity).dot(&p.dir)
    }

    /// The riser's tension: the force along the relative wind that makes the canopy (its own
    /// and added mass) keep the store's acceleration, N.
    fn riser_force_n(&self, p: &Point) -> f64 {
        let Some((loads, _, _)) = self.canopy else {
            return 0.0;
        };
        let on_canopy = self.accel * (self.canopy_mass_kg + self.added_mass_kg)
            - p.dir * loads.force.x
            - self.gravity * self.canopy_mass_kg
            - self.air_accel * self.added_mass_kg;
        on_canopy.dot(&p.dir)
    }
}

/// C_NF of the velocity-aligned frame for an air-relative velocity in local NED axes: x_F
/// along it (straight down below `MIN_AIRSPEED_MPS`), y_F horizontal (zero bank; north
/// heading for a vertical velocity).
fn aligned_c_nf(v_ned: &Vector3<f64>) -> Matrix3<f64> {
    let speed = v_ned.norm();
    let x = if speed < MIN_AIRSPEED_MPS {
        Vector3::z()
    } else {
        v_ned / speed
    };
    let h = x.x.hypot(x.y);
    let y = if h > 1e-12 {
        Vector3::new(-x.y / h, x.x / h, 0.0)
    } else {
        Vector3::y()
    };
    Matrix3::from_columns(&[x, y, x.cross(&y)])
}

/// C_IF of the velocity-aligned frame at the point.
fn aligned_c_if(env: &Environment, p: &Point) -> Matrix3<f64> {
    match env.rotating() {
        None => aligned_c_nf(&p.v_rel),
        Some(e) => {
            let c_in = e.local(&p.position).c_in;
            c_in * aligned_c_nf(&(c_in.transpose() * p.v_rel))
        }
    }
}

/// The forebody's kinematics of the point, velocity-aligned and not rotating (the forebody
/// functions of the observation, the events and the energy audit read these).
fn kinematics(env: &Environment, p: &Point) -> Kinematics {
    let c_if = aligned_c_if(env, p);
    let c_fi = c_if.transpose();
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(c_if));
    Kinematics {
        position: p.position,
        velocity: c_fi * p.velocity,
        omega: Vector3::zeros(),
        quat: *q.quaternion(),
        c_if,
        c_fi,
        alt_m: p.alt_m,
    }
}

impl ThreeDof {
    /// The rates of the velocity-aligned frame relative to inertial space at `y` (F axes),
    /// from its turn along the state's derivative `dy`: [omega x] = C_FI dC_IF/dt.
    fn aligned_rates(&self, y: &State3, dy: &State3, c_fi: &Matrix3<f64>) -> Vector3<f64> {
        let env = &self.model.env;
        let c_at = |s: f64| aligned_c_if(env, &point_of(env, &(y + dy * s)));
        let w = c_fi * (c_at(RATE_STEP_S) - c_at(-RATE_STEP_S)) * (0.5 / RATE_STEP_S);
        Vector3::new(w.m32 - w.m23, w.m13 - w.m31, w.m21 - w.m12) * 0.5
    }

    /// The observation at (t, y) with its derivative `dy`, point `p` and forces `f`.
    fn observation(
        &self,
        mode: &Mode,
        (t, y, dy): (f64, &State3, &State3),
        p: &Point,
        f: &Forces,
    ) -> Observation {
        let m = &self.model;
        let kin = kinematics(&m.env, p);
        let own = OwnLoads {
            aero: f.store,
            force: f.store.force,
            moment: Vector3::zeros(),
            gravity_f: kin.c_fi * f.gravity,
            air: p.air,
            wind_f: kin.c_fi * p.air_velocity,
        };
        let mass_kg = mode.forebody_mass_kg;
        let riser_force_n = f.riser_force_n(p);
        let out = ForebodyOutputs {
            kin: &kin,
            own: &own,
            force: Vector3::new(f.axial_accel_mps2(p) * mass_kg, 0.0, 0.0),
            mass_kg,
            riser_force_n,
            canopy_q_pa: f.canopy.map_or(0.0, |c| c.0.q_pa),
        };
        let mut obs = Observation::default();
        out.fill(&m.env, mode, t, &mut obs);
        let w = self.aligned_rates(y, dy, &kin.c_fi);
        obs.rates_rps = [w.x, w.y, w.z];
        (obs.alpha_rad, obs.beta_rad, obs.alpha_total_rad) = (0.0, 0.0, 0.0);
        if let Some((loads, fraction, stage)) = f.canopy {
            fill_canopy(&m.env, t, &p.position, &loads, fraction, stage, &mut obs);
            super::cluster::fill_canopies(m, mode, t, &mut obs);
        }
        obs
    }
}

impl Dynamics<{ three::N }> for ThreeDof {
    const STATE_SCALE: [f64; three::N] = three::SCALE;
    const TURN_PAIRS: crate::state::TurnPairs = three::TURN_PAIRS;

    fn model(&self) -> &Model {
        &self.model
    }

    /// The release position and inertial velocity (the release attitude only turns the
    /// body-axis velocity).
    fn initial_state(&self) -> State3 {
        let r = &self.model.release;
        let q = r.attitude.quaternion();
        let v = dcm_from_quat(q.w, q.i, q.j, q.k) * r.velocity_body_mps;
        let x = r.position_m;
        SVector::from([x.x, x.y, x.z, v.x, v.y, v.z])
    }

    fn evaluate_in<const WANT_OBS: bool, const ROUND: bool>(
        &self,
        mode: &Mode,
        t: f64,
        y: &State3,
    ) -> Evaluation<{ three::N }> {
        let m = &self.model;
        let p = point::<ROUND>(&m.env, y);
        let f = forces::<ROUND>(m, mode, t, &p);
        let dy = SVector::from([
            p.velocity.x,
            p.velocity.y,
            p.velocity.z,
            f.accel.x,
            f.accel.y,
            f.accel.z,
        ]);
        let canopy_q_pa = f.canopy.map_or(0.0, |c| c.0.q_pa);
        let canopy_trail_m = f.canopy.map_or(0.0, |c| m.stages[c.2].riser_length_m);
        let loads = Loads {
            alt_m: p.alt_m,
            q_pa: f.store.q_pa,
            axial_accel_mps2: f.axial_accel_mps2(&p),
            riser_force_n: f.riser_force_n(&p),
            canopy_q_pa,
            alpha_total_rad: 0.0,
            // The store flies on its axis: zero incidence for any table kind.
            incidence_deg: [0.0; 2],
            mach: f.store.mach,
            canopy_mach: f.canopy.map_or(0.0, |c| c.0.mach),
            canopy_trail_m,
            canopy_riser_force_n: Default::default(),
        };
        let obs = if WANT_OBS {
            Some(self.observation(mode, (t, y, &dy), &p, &f))
        } else {
            None
        };
        Evaluation { dy, obs, loads }
    }

    fn event_values(&self, mode: &Mode, y: &State3) -> EventValues {
        self.watched_values(mode, y, true)
    }

    fn watched_values(&self, _mode: &Mode, y: &State3, air_data: bool) -> EventValues {
        let env = &self.model.env;
        event_values_with(&self.model, &kinematics(env, &point_of(env, y)), air_data)
    }

    /// No attitude state: roll control has nothing to act on.
    fn body_pitch_rad(&self, _y: &State3) -> Option<f64> {
        None
    }
}

impl EnergyBudget<{ three::N }> for ThreeDof {
    /// The 9-DOF's terms of a store and a canopy at one point, moving together: the store
    /// not rotating, and so with no roll control or static moment to supply power.
    fn energy(&self, mode: &Mode, t: f64, y: &State3) -> EnergyTerms {
        let m = &self.model;
        let p = point_of(&m.env, y);
        let kin = kinematics(&m.env, &p);
        let still = Mode {
            roll_control: false,
            ..*mode
        };
        let fe = forebody_energy(m, &still, &kin);
        let Some(cm) = mode.canopy else {
            return fe.terms;
        };
        let stage = &m.stages[cm.stage];
        add_canopy_energy(
            m,
            &fe,
            CanopyEnergyInput {
                stage,
                position: p.position,
                velocity: p.velocity,
                fraction: || cm.fraction(stage, t),
                aero_axes: || (kin.c_fi, stage.wake_q_ratio(stage.riser_length_m)),
                xi: 0.0,
                tau: 0.0,
                frame_spin_rps: 0.0,
                apparent: None,
            },
        )
    }

    fn air_exchange(&self, mode: &Mode, t: f64, y: &State3) -> AirExchange {
        let m = &self.model;
        let p = point_of(&m.env, y);
        let kin = kinematics(&m.env, &p);
        air_exchange_with(m, mode, t, &kin, |_| (p.position, p.velocity))
    }
}

impl Staging<{ three::N }> for ThreeDof {
    /// The canopy joins the point: the state does not change (the store's mass already
    /// carried the packed canopy's).
    fn line_stretch(&self, _mode: &Mode, y: &State3, _stage: usize) -> Result<State3, String> {
        if point_of(&self.model.env, y).speed < 1e-3 {
            return Err("no relative wind at the store to stretch the lines along".into());
        }
        Ok(*y)
    }

    fn release(&self, y: &State3) -> State3 {
        *y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::frames::heading_pitch_bank_from_dcm_nf;

    #[test]
    fn aligned_frame_is_the_velocitys_with_zero_bank() {
        for v in [
            Vector3::new(120.0, -40.0, 30.0),
            Vector3::new(-3.0, 2.0, -50.0),
            Vector3::new(0.0, 0.0, 8.0),
            Vector3::new(1e-9, 0.0, 0.0),
        ] {
            let c = aligned_c_nf(&v);
            assert!((c.transpose() * c - Matrix3::identity()).norm() < 1e-14);
            assert!((c.determinant() - 1.0).abs() < 1e-14);
            let (heading, pitch, bank) = heading_pitch_bank_from_dcm_nf(&c);
            assert!(bank.abs() < 1e-12, "{v}: bank {bank}");
            if v.norm() >= MIN_AIRSPEED_MPS {
                assert!((c.column(0) - v.normalize()).norm() < 1e-14, "{v}");
                let h = v.x.hypot(v.y);
                assert!((pitch - (-v.z).atan2(h)).abs() < 1e-12, "{v}");
                if h > 0.0 {
                    let turn = (heading - v.y.atan2(v.x)).rem_euclid(std::f64::consts::TAU);
                    assert!(turn.min(std::f64::consts::TAU - turn) < 1e-12, "{v}");
                }
            } else {
                // No air speed: nose down.
                assert_eq!(c.column(0).into_owned(), Vector3::z());
            }
        }
    }
}

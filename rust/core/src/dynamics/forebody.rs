//! The forebody as a 6-DOF rigid body: kinematics from the state, its own external loads
//! (aerodynamics, gravity, roll control) and the rigid-body equations (translation in F with
//! the transport term, general Euler equations with diagonal inertia). Shared by both models.

use nalgebra::{Matrix3, Quaternion, SVector, Vector3};

use crate::compile::environment::{air_lanes, wind_ned_lanes};
use crate::config::ImpactPoint;
use crate::dynamics::canopy::{added_mass, canopy_loads};
use crate::dynamics::{AirExchange, EnergyTerms, EventValues, Loads, Mode, Observation};
use crate::model::{Environment, Model, ReleaseState};
use crate::physics::aero::{forebody_loads, ForebodyLoads};
use crate::physics::atmosphere::AtmosphereSample;
use crate::physics::earth::{Local, RotatingEarth};
use crate::physics::fastmath::atan2;
use crate::physics::frames::{
    bank_from_dcm_nf, dcm_from_quat, euler_from_dcm_if, heading_pitch_bank_from_dcm_nf,
    quat_derivative_coords,
};
use crate::physics::lanes::{Models, Real};
use crate::state::forebody;

/// The forebody's kinematic state, unpacked once per evaluation (over lanes of samples: `T`,
/// `physics::lanes`).
#[derive(Clone, Copy, Debug)]
pub struct Kinematics<T: Real = f64> {
    pub position: Vector3<T>,
    /// Inertial velocity of the CM in F axes.
    pub velocity: Vector3<T>,
    pub omega: Vector3<T>,
    pub quat: Quaternion<T>,
    /// Body to inertial.
    pub c_if: Matrix3<T>,
    pub c_fi: Matrix3<T>,
    /// Altitude of the CM above ground.
    pub alt_m: T,
}

impl<T: Real> Kinematics<T> {
    /// The flat Earth's kinematics: altitude above ground -z.
    #[inline(always)]
    pub fn flat<const N: usize>(y: &SVector<T, N>) -> Kinematics<T> {
        let c_if = dcm_from_quat(
            y[forebody::QW],
            y[forebody::QX],
            y[forebody::QY],
            y[forebody::QZ],
        );
        Kinematics {
            position: Vector3::new(y[forebody::X], y[forebody::Y], y[forebody::Z]),
            velocity: Vector3::new(y[forebody::U], y[forebody::V], y[forebody::W]),
            omega: Vector3::new(y[forebody::P], y[forebody::Q], y[forebody::R]),
            quat: Quaternion::new(
                y[forebody::QW],
                y[forebody::QX],
                y[forebody::QY],
                y[forebody::QZ],
            ),
            c_if,
            c_fi: c_if.transpose(),
            alt_m: -y[forebody::Z],
        }
    }

    /// Inertial position of a point fixed in F at `r_body` (relative to the CM).
    #[inline]
    pub fn point_position(&self, r_body: &Vector3<T>) -> Vector3<T> {
        self.position + self.c_if * r_body
    }
}

impl Kinematics {
    /// The kinematics with the altitude of `env`'s Earth. The right-hand sides call
    /// [`Kinematics::flat`] directly when the Earth is flat (their `ROUND = false` path).
    #[inline(always)]
    pub fn from_state<const N: usize>(y: &SVector<f64, N>, env: &Environment) -> Kinematics {
        let mut kin = Kinematics::flat(y);
        if let Some(e) = env.rotating() {
            kin.alt_m = rotating_alt(e, env.ground_msl_m, &kin.position);
        }
        kin
    }

    /// On a rotating Earth, the local NED axes (and height) at the CM; None with the flat
    /// Earth, whose local axes are the inertial ones.
    #[inline]
    pub fn local<'e>(&self, env: &'e Environment) -> Option<(&'e RotatingEarth, Local)> {
        env.rotating().map(|e| (e, e.local(&self.position)))
    }

    /// C_NF: body to the local NED axes `local` (the inertial axes with the flat Earth).
    #[inline]
    pub fn c_nf(&self, local: Option<&Local>) -> Matrix3<f64> {
        match local {
            None => self.c_if,
            Some(l) => l.c_in.transpose() * self.c_if,
        }
    }
}

/// The altitude at `position` on a rotating Earth (kept out of line: the flat Earth's hot path
/// inlines `Kinematics::from_state` without it).
#[inline(never)]
fn rotating_alt(e: &RotatingEarth, ground_msl_m: f64, position: &Vector3<f64>) -> f64 {
    e.height_m(position) - ground_msl_m
}

/// The body rates relative to the Earth (and so to still air), F axes: the inertial ones less
/// the Earth's rate on a rotating Earth.
#[inline]
pub fn earth_relative_rates(env: &Environment, kin: &Kinematics) -> Vector3<f64> {
    match env.rotating() {
        None => kin.omega,
        Some(e) => kin.omega - kin.c_fi * e.omega,
    }
}

/// The forebody's own loads: aerodynamics and roll control (no gravity, no riser).
#[derive(Clone, Copy, Debug)]
pub struct OwnLoads<T: Real = f64> {
    pub aero: ForebodyLoads<T>,
    pub force: Vector3<T>,
    pub moment: Vector3<T>,
    /// Gravity acceleration in F axes.
    pub gravity_f: Vector3<T>,
    pub air: AtmosphereSample<T>,
    pub wind_f: Vector3<T>,
}

/// [`own_loads_in`] for `env`'s Earth.
#[inline]
pub fn own_loads(model: &Model, mode: &Mode, kin: &Kinematics) -> OwnLoads {
    if model.env.rotating().is_some() {
        own_loads_in::<true>(model, mode, kin)
    } else {
        own_loads_in::<false>(model, mode, kin)
    }
}

/// The forebody's own loads with a round, rotating Earth (`ROUND`) or the flat one: the
/// right-hand sides pick the variant once per evaluation, so the flat Earth's path holds
/// no Earth test at all.
#[inline(always)]
pub fn own_loads_in<const ROUND: bool>(model: &Model, mode: &Mode, kin: &Kinematics) -> OwnLoads {
    let env = &model.env;
    let air = env.air(kin.alt_m);
    match kin.local(env).filter(|_| ROUND) {
        Some((e, local)) => {
            // Round, rotating Earth: the air moves with the Earth (and the wind, turned from
            // the local NED axes), gravity is the field's at the CM, and the aerodynamic
            // damping acts on the rates relative to the air.
            let mut air_i = e.frame_velocity(&kin.position);
            if env.wind.is_some() {
                air_i += local.c_in * env.wind_ned(kin.alt_m);
            }
            let wind_f = kin.c_fi * air_i;
            let omega_air = kin.omega - kin.c_fi * e.omega;
            let aero = forebody_loads(
                &model.forebody,
                air.density_kg_m3,
                air.speed_of_sound_mps,
                &(kin.velocity - wind_f),
                &omega_air,
            );
            let mut moment = aero.moment;
            if mode.roll_control {
                moment.x += model
                    .roll_control
                    .moment(bank_from_dcm_nf(&kin.c_nf(Some(&local))), omega_air.x);
            }
            OwnLoads {
                aero,
                force: aero.force,
                moment,
                gravity_f: kin.c_fi * e.gravitation(&kin.position),
                air,
                wind_f,
            }
        }
        None => own_loads_flat(model, mode, kin),
    }
}

/// The forebody's own loads over the flat Earth, of one sample or of lanes of them
/// (`physics::lanes`; the lanes share whether there is a wind).
#[inline(always)]
pub fn own_loads_flat<'a, P, Md>(model: P, mode: Md, kin: &Kinematics<P::T>) -> OwnLoads<P::T>
where
    P: Models<'a, Model>,
    Md: Models<'a, Mode, T = P::T>,
{
    let env = model.part(|m| &m.env);
    let air = air_lanes(env, kin.alt_m);
    let wind_f = if env.lead().wind.is_some() {
        kin.c_fi * wind_ned_lanes(env, kin.alt_m)
    } else {
        Vector3::zeros()
    };
    let v_rel = kin.velocity - wind_f;
    let aero = forebody_loads(
        model.part(|m| &m.forebody),
        air.density_kg_m3,
        air.speed_of_sound_mps,
        &v_rel,
        &kin.omega,
    );
    let mut moment = aero.moment;
    // Roll control is each lane's own: a lane without it keeps its moment's bits.
    let roll = P::T::mask_from(|i| mode.lane_model(i).roll_control);
    if P::T::any(roll) {
        let [control] = model.per_lane(
            #[inline(always)]
            |m, i| {
                if !mode.lane_model(i).roll_control {
                    return [0.0];
                }
                let bank = atan2(kin.c_if[(2, 1)].lane(i), kin.c_if[(2, 2)].lane(i));
                [m.roll_control.moment(bank, kin.omega.x.lane(i))]
            },
        );
        moment.x = P::T::select(roll, moment.x + control, moment.x);
    }
    let [g] = env.per_lane(
        #[inline(always)]
        |e, i| [e.gravity_mps2(kin.alt_m.lane(i))],
    );
    let gravity_f = kin.c_fi.column(2) * g;
    OwnLoads {
        aero,
        force: aero.force,
        moment,
        gravity_f,
        air,
        wind_f,
    }
}

/// Angular acceleration from the general Euler equations with diagonal inertia (`inv_inertia`
/// holds the reciprocals: multiplying is far cheaper than dividing on the hot path).
#[inline]
pub fn angular_acceleration<T: Real>(
    inertia: &Vector3<T>,
    inv_inertia: &Vector3<T>,
    omega: &Vector3<T>,
    moment: &Vector3<T>,
) -> Vector3<T> {
    let h = inertia.component_mul(omega);
    (moment - omega.cross(&h)).component_mul(inv_inertia)
}

/// Writes the forebody block of dy: total force (including gravity) and the angular
/// acceleration `dw` (from [`angular_acceleration`], or the model's own solution).
#[inline]
pub fn write_rigid_body<T: Real, const N: usize>(
    dy: &mut SVector<T, N>,
    kin: &Kinematics<T>,
    mass_kg: T,
    force: &Vector3<T>,
    dw: &Vector3<T>,
) {
    let dr = kin.c_if * kin.velocity;
    let dv = force * (T::one() / mass_kg) - kin.omega.cross(&kin.velocity);
    let dq = quat_derivative_coords(&kin.quat.coords, &kin.omega);
    dy[forebody::X] = dr.x;
    dy[forebody::Y] = dr.y;
    dy[forebody::Z] = dr.z;
    dy[forebody::U] = dv.x;
    dy[forebody::V] = dv.y;
    dy[forebody::W] = dv.z;
    dy[forebody::QW] = dq[3];
    dy[forebody::QX] = dq[0];
    dy[forebody::QY] = dq[1];
    dy[forebody::QZ] = dq[2];
    dy[forebody::P] = dw.x;
    dy[forebody::Q] = dw.y;
    dy[forebody::R] = dw.z;
}

/// Event values of the forebody alone (swing left at 0 for the caller to fill).
#[inline]
pub fn event_values(model: &Model, kin: &Kinematics) -> EventValues {
    event_values_with(model, kin, true)
}

/// [`event_values`], with the forebody's air data (`speed_mps`, `q_pa`: an atmosphere sample
/// and the wind) only if `air_data`, NaN otherwise (see `Dynamics::watched_values`).
#[inline]
pub fn event_values_with(model: &Model, kin: &Kinematics, air_data: bool) -> EventValues {
    let env = &model.env;
    let (speed, q_pa) = if air_data {
        let air = env.air(kin.alt_m);
        let wind_f = if env.moving_air() {
            kin.c_fi * env.air_velocity(&kin.position, kin.alt_m)
        } else {
            Vector3::zeros()
        };
        let speed = (kin.velocity - wind_f).norm();
        (speed, 0.5 * air.density_kg_m3 * speed * speed)
    } else {
        (f64::NAN, f64::NAN)
    };
    let impact_alt_m = match model.impact_point {
        ImpactPoint::Cm => kin.alt_m,
        ImpactPoint::Nose => env.alt_agl_m(&kin.point_position(&model.forebody.nose_m)),
    };
    let vd_mps = match kin.local(env) {
        Some((e, l)) => {
            let v_rel = kin.c_if * kin.velocity - e.frame_velocity(&kin.position);
            l.c_in.column(2).dot(&v_rel)
        }
        None => (kin.c_if * kin.velocity).z,
    };
    EventValues {
        alt_m: kin.alt_m,
        impact_alt_m,
        speed_mps: speed,
        q_pa,
        vd_mps,
        swing_sin2: 0.0,
        canopy_cos_alpha: 1.0,
        pack_slack_m: 0.0,
    }
}

/// The forebody's part of the energy audit, and what the canopy's part needs.
pub struct ForebodyEnergy {
    pub terms: EnergyTerms,
    /// The reference air's velocity relative to the ground (wind at the forebody), inertial
    /// axes.
    pub wind_ref: Vector3<f64>,
    /// On a rotating Earth, its rate from the local axes' turn as they move over the Earth
    /// (its change with the altitude is the audit's, from `EnergyTerms::air`), inertial
    /// axes; zero on the flat Earth.
    pub wind_turn_rate: Vector3<f64>,
    /// Inertial to the local NED axes at the forebody (the identity on the flat Earth, and
    /// without a wind, where `terms.air` is not filled).
    pub c_ni: Matrix3<f64>,
}

/// The forebody's part of [`AirExchange`], and the inertial-to-NED turn at the forebody.
pub fn forebody_air_exchange(
    model: &Model,
    mode: &Mode,
    kin: &Kinematics,
) -> (AirExchange, Matrix3<f64>) {
    let mf = mode.forebody_mass_kg;
    let (v_ned, c_ni) = match kin.local(&model.env) {
        None => (kin.c_if * kin.velocity, Matrix3::identity()),
        Some((e, local)) => {
            let c_ni = local.c_in.transpose();
            let v_r = kin.c_if * kin.velocity - e.frame_velocity(&kin.position);
            (c_ni * v_r, c_ni)
        }
    };
    (
        AirExchange {
            alt_m: kin.alt_m,
            climb_mps: -v_ned.z,
            momentum_ned: v_ned * mf,
            mass_kg: mf,
            apparent_ned: Matrix3::zeros(),
        },
        c_ni,
    )
}

/// Adds an attached canopy (CM `position`, inertial `velocity`, inflation `fraction`) to
/// the forebody's [`AirExchange`] (`c_ni` its inertial-to-NED turn).
pub fn add_canopy_air_exchange(
    model: &Model,
    air: &mut AirExchange,
    c_ni: &Matrix3<f64>,
    stage: &crate::model::StageModel,
    position: &Vector3<f64>,
    velocity: &Vector3<f64>,
    fraction: f64,
) {
    let env = &model.env;
    let alt = env.alt_agl_m(position);
    let m_eff = stage.mass_kg + added_mass(stage, env.air(alt).density_kg_m3, fraction);
    let v = match env.rotating() {
        None => *velocity,
        Some(e) => velocity - e.frame_velocity(position),
    };
    add_canopy_momentum(air, c_ni, &v, m_eff);
}

/// Adds a canopy of effective mass `m_eff` (with its added air mass) moving at `v` relative
/// to the Earth (inertial axes) to an [`AirExchange`] (`c_ni` its inertial-to-NED turn).
#[inline]
fn add_canopy_momentum(air: &mut AirExchange, c_ni: &Matrix3<f64>, v: &Vector3<f64>, m_eff: f64) {
    air.momentum_ned += c_ni * v * m_eff;
    air.mass_kg += m_eff;
}

/// Energy-audit terms of the forebody alone (`EnergyTerms`): its kinetic and potential
/// energy relative to the reference air, the positive power of roll control and of its
/// static aerodynamic moment, and gravity's on the reference air's vertical motion.
pub fn forebody_energy(model: &Model, mode: &Mode, kin: &Kinematics) -> ForebodyEnergy {
    let (mechanical_j, source_w, wind_ref, wind_turn_rate) = match kin.local(&model.env) {
        Some((e, local)) => rotating_forebody_energy(model, mode, kin, e, &local),
        None => flat_forebody_energy(model, mode, kin),
    };
    // The air exchange feeds the audit's air work only, which a wind profile has.
    let (air, c_ni) = if model.env.wind.is_some() {
        forebody_air_exchange(model, mode, kin)
    } else {
        (AirExchange::default(), Matrix3::identity())
    };
    ForebodyEnergy {
        terms: EnergyTerms {
            mechanical_j,
            source_w,
            added_mass_kg: 0.0,
            canopy_speed2: 0.0,
            air,
        },
        wind_ref,
        wind_turn_rate,
        c_ni,
    }
}

/// What [`forebody_energy`] computes on either Earth: the mechanical energy (J), the source
/// power (W), the reference wind and its turn rate (inertial axes).
type OwnEnergy = (f64, f64, Vector3<f64>, Vector3<f64>);

/// [`forebody_energy`] on the flat Earth.
fn flat_forebody_energy(model: &Model, mode: &Mode, kin: &Kinematics) -> OwnEnergy {
    let env = &model.env;
    let fbm = &model.forebody;
    let mf = mode.forebody_mass_kg;
    let wind_ref = env.wind_ned(kin.alt_m);
    let v_ned = kin.c_if * kin.velocity;
    let v_rel = v_ned - wind_ref;
    let w = kin.omega;
    let rot = 0.5 * w.component_mul(&w).dot(&fbm.inertia_kgm2);
    let mechanical_j =
        0.5 * mf * v_rel.norm_squared() + rot + mf * env.potential_j_per_kg(kin.alt_m);
    let mut source_w = static_moment(model, kin, &v_rel).dot(&w).max(0.0);
    if mode.roll_control {
        let m_rc = model
            .roll_control
            .moment(bank_from_dcm_nf(&kin.c_if), kin.omega.x);
        source_w += (m_rc * w.x).max(0.0);
    }
    // Gravity on the reference air's vertical motion (turbulence's vertical gust).
    source_w += -mf * env.gravity_mps2(kin.alt_m) * wind_ref.z;
    (mechanical_j, source_w, wind_ref, Vector3::zeros())
}

/// [`forebody_energy`] on a rotating Earth, in the Earth-fixed frame (docs/environment.md):
/// velocities relative to the Earth (less the reference wind), the effective potential of
/// gravity and the centrifugal force, and the rotation's Jacobi form
/// omega.I.omega/2 - Omega.I.omega (Omega the Earth's rate), whose rate is the moment's power
/// on the rates relative to the Earth. Besides the flat Earth's sources, the Coriolis force
/// works on the wind frame (2 m W.(Omega x v_r)), gravity on the wind (-m g_eff.W with its
/// sign, the effective gravity not quite normal to the ellipsoid) and the reference wind
/// turns with the local axes as they move over the Earth (the transport rate).
fn rotating_forebody_energy(
    model: &Model,
    mode: &Mode,
    kin: &Kinematics,
    e: &RotatingEarth,
    local: &Local,
) -> OwnEnergy {
    let env = &model.env;
    let fbm = &model.forebody;
    let mf = mode.forebody_mass_kg;
    let r = kin.position;
    let w_ned = env.wind_ned(kin.alt_m);
    let wind_ref = local.c_in * w_ned;
    let v_r = kin.c_if * kin.velocity - e.frame_velocity(&r);
    let v_rel = v_r - wind_ref;
    let w = kin.omega;
    let h = w.component_mul(&fbm.inertia_kgm2);
    let omega_e_f = kin.c_fi * e.omega;
    let rot = 0.5 * w.dot(&h) - omega_e_f.dot(&h);
    let mechanical_j =
        0.5 * mf * v_rel.norm_squared() + rot + mf * e.effective_potential_j_per_kg(&r);
    let w_rel = w - omega_e_f;
    let mut source_w = static_moment(model, kin, &v_rel).dot(&w_rel).max(0.0);
    if mode.roll_control {
        let m_rc = model
            .roll_control
            .moment(bank_from_dcm_nf(&kin.c_nf(Some(local))), w_rel.x);
        source_w += (m_rc * w_rel.x).max(0.0);
    }
    let wind_turn_rate = if env.wind.is_some() {
        let v_ned = local.c_in.transpose() * v_r;
        local.c_in * e.transport_rate_ned(local, &v_ned).cross(&w_ned)
    } else {
        Vector3::zeros()
    };
    source_w += (-mf * v_rel.dot(&wind_turn_rate)).max(0.0);
    if env.wind.is_some() {
        let coriolis = -2.0 * mf * v_rel.dot(&e.omega.cross(&v_r));
        let g_eff = e.gravitation(&r) - e.omega.cross(&e.omega.cross(&e.centred(&r)));
        source_w += coriolis.max(0.0) - mf * g_eff.dot(&wind_ref);
    }
    (mechanical_j, source_w, wind_ref, wind_turn_rate)
}

/// The static aerodynamic moment at the air-relative velocity `v_rel` (inertial axes): the
/// forebody's loads with the rates (hence the damping) left out.
fn static_moment(model: &Model, kin: &Kinematics, v_rel: &Vector3<f64>) -> Vector3<f64> {
    let air = model.env.air(kin.alt_m);
    forebody_loads(
        &model.forebody,
        air.density_kg_m3,
        air.speed_of_sound_mps,
        &(kin.c_fi * v_rel),
        &Vector3::zeros(),
    )
    .moment
}

/// Writes the forebody block of a state at release (both models start from it).
pub fn write_release_state<const N: usize>(y: &mut SVector<f64, N>, r: &ReleaseState) {
    y[forebody::X] = r.position_m.x;
    y[forebody::Y] = r.position_m.y;
    y[forebody::Z] = r.position_m.z;
    y[forebody::U] = r.velocity_body_mps.x;
    y[forebody::V] = r.velocity_body_mps.y;
    y[forebody::W] = r.velocity_body_mps.z;
    let q = r.attitude.quaternion();
    y[forebody::QW] = q.w;
    y[forebody::QX] = q.i;
    y[forebody::QY] = q.j;
    y[forebody::QZ] = q.k;
    y[forebody::P] = r.rates_rps.x;
    y[forebody::Q] = r.rates_rps.y;
    y[forebody::R] = r.rates_rps.z;
}

/// What the forebody contributes to one evaluation's outputs: its non-gravitational force
/// (aero + riser) `force`, mass, the riser tension and the attached canopy's q.
pub struct ForebodyOutputs<'a> {
    pub kin: &'a Kinematics,
    pub own: &'a OwnLoads,
    pub force: Vector3<f64>,
    pub mass_kg: f64,
    pub riser_force_n: f64,
    pub canopy_q_pa: f64,
}

impl ForebodyOutputs<'_> {
    /// The loads the summary tracks at every step.
    #[inline]
    pub fn loads(&self) -> Loads {
        Loads {
            alt_m: self.kin.alt_m,
            q_pa: self.own.aero.q_pa,
            // Specific force: everything but gravity, over the forebody's mass.
            axial_accel_mps2: self.force.x / self.mass_kg,
            riser_force_n: self.riser_force_n,
            canopy_q_pa: self.canopy_q_pa,
            alpha_total_rad: self.own.aero.angles.alpha_total,
            incidence_deg: self.own.aero.angles.incidence_deg,
            mach: self.own.aero.mach,
            canopy_mach: 0.0,
            canopy_trail_m: 0.0,
            canopy_riser_force_n: [0.0; crate::dynamics::cluster::MAX_CANOPIES],
        }
    }

    /// Fills the forebody fields of an observation at time `t` (the canopy fields are the
    /// model's). On a rotating Earth the velocities and attitude are relative to the Earth
    /// and the local NED axes at the CM; the rates stay inertial.
    pub fn fill(&self, env: &Environment, mode: &Mode, t: f64, obs: &mut Observation) {
        let (kin, own) = (self.kin, self.own);
        let v_rel = kin.velocity - own.wind_f;
        let (alpha, beta) = crate::physics::aero::alpha_beta(&v_rel);
        let local = kin.local(env);
        let (heading, pitch, bank) =
            heading_pitch_bank_from_dcm_nf(&kin.c_nf(local.as_ref().map(|l| &l.1)));
        obs.heading_pitch_bank_rad = [heading, pitch, bank];
        let wind = env.wind_ned(kin.alt_m);
        obs.wind_ned_mps = [wind.x, wind.y, wind.z];
        match local {
            Some((e, l)) => {
                let (theta, psi, phi) = euler_from_dcm_if(&kin.c_nf(Some(&l)));
                let v_earth = kin.c_if * kin.velocity - e.frame_velocity(&kin.position);
                let v_ned = l.c_in.transpose() * v_earth;
                let v_body = kin.c_fi * v_earth;
                let plane = e.plane(&kin.position, t);
                let (lat, lon, _) = e.geodetic(&kin.position, t);
                obs.position_m = [plane.x, plane.y, plane.z];
                obs.lat_rad = lat;
                obs.lon_rad = lon;
                obs.velocity_ned_mps = [v_ned.x, v_ned.y, v_ned.z];
                obs.velocity_body_mps = [v_body.x, v_body.y, v_body.z];
                obs.euler_rad = [theta, psi, phi];
            }
            None => {
                let (theta, psi, phi) = euler_from_dcm_if(&kin.c_if);
                let v_ned = kin.c_if * kin.velocity;
                let (lat, lon) = env.site.flat_lat_lon(kin.position.x, kin.position.y);
                obs.position_m = [kin.position.x, kin.position.y, kin.position.z];
                obs.lat_rad = lat;
                obs.lon_rad = lon;
                obs.velocity_ned_mps = [v_ned.x, v_ned.y, v_ned.z];
                obs.velocity_body_mps = [kin.velocity.x, kin.velocity.y, kin.velocity.z];
                obs.euler_rad = [theta, psi, phi];
            }
        }
        obs.alt_m = kin.alt_m;
        obs.rates_rps = [kin.omega.x, kin.omega.y, kin.omega.z];
        obs.airspeed_mps = v_rel.norm();
        obs.mach = own.aero.mach;
        obs.q_pa = own.aero.q_pa;
        obs.alpha_rad = alpha;
        obs.beta_rad = beta;
        obs.alpha_total_rad = own.aero.angles.alpha_total;
        obs.axial_accel_mps2 = self.force.x / self.mass_kg;
        obs.riser_force_n = self.riser_force_n;
        obs.forebody_mass_kg = self.mass_kg;
        if mode.canopy.is_none() {
            obs.stage = -1.0;
        }
    }
}

/// The attached canopy's motion and loads that the energy audit needs (both models).
///
/// The inflation fraction (`fraction`) and the canopy axes with the wake's q ratio
/// (`aero_axes`) are asked for only when a term needs them (`add_canopy_energy`): in air
/// that moves with the reference air (calm, a uniform wind) the canopy force does no work
/// on the wind difference, and without added mass nothing else needs the fraction.
pub struct CanopyEnergyInput<'a, F, A> {
    pub stage: &'a crate::model::StageModel,
    /// CM position and inertial velocity, inertial axes.
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    /// The drag-area fraction at the instant.
    pub fraction: F,
    /// Inertial to canopy (P or C) axes, and the forebody wake's dynamic-pressure ratio at
    /// the canopy (1: free stream).
    pub aero_axes: A,
    /// Relative roll and the torsion couple about the canopy axis.
    pub xi: f64,
    pub tau: f64,
    /// sigma_dot sin(eta): the swinging riser frame's rate about the canopy axis.
    pub frame_spin_rps: f64,
    /// The 12-DOF canopy's apparent-mass tensor C_IC A C_CI, inertial axes
    /// (`stages[k].apparent_mass`; None without): on a rotating Earth the air it carries
    /// feels the Coriolis force and the reference wind's turn as the added mass does.
    pub apparent: Option<Matrix3<f64>>,
}

/// Adds the canopy's common energy terms to the forebody's: its translation relative to the
/// reference air with the added air mass, its weight, the torsion spring; as sources the
/// canopy force's work on the wind difference, gravity's on the reference air's vertical
/// motion and the torsion couple's on the riser frame; its added mass and speed, and its
/// momentum (`EnergyTerms`). The model adds its own (the spin, or the 12-DOF's rotation and
/// riser strain).
///
/// The canopy's air data, force and added mass are computed only where a term needs them:
/// with the wind difference exactly zero the force's work is 0 whatever the force (`max(0)`
/// of 0, or of NaN), and with no added-mass coefficient the added mass is 0 whatever the
/// density, so the results are those of the full computation bit for bit.
pub fn add_canopy_energy<F, A>(
    model: &Model,
    fe: &ForebodyEnergy,
    c: CanopyEnergyInput<'_, F, A>,
) -> EnergyTerms
where
    F: FnOnce() -> f64,
    A: FnOnce() -> (Matrix3<f64>, f64),
{
    let mut terms = fe.terms;
    let stage = c.stage;
    let env = &model.env;
    let alt = env.alt_agl_m(&c.position);
    let (velocity, wind) = match env.rotating() {
        None => (c.velocity, env.wind_ned(alt)),
        Some(e) => (
            c.velocity - e.frame_velocity(&c.position),
            env.wind_inertial(&c.position, alt),
        ),
    };
    let wind_difference = wind - fe.wind_ref;
    let aero_works = wind_difference != Vector3::zeros();
    let (mut m_a, mut aero_power) = (0.0, 0.0);
    if aero_works || stage.added_mass_coeff != 0.0 {
        let air = env.air(alt);
        let fraction = (c.fraction)();
        m_a = added_mass(stage, air.density_kg_m3, fraction);
        if aero_works {
            let (c_ci, q_ratio) = (c.aero_axes)();
            let loads = canopy_loads(stage, &air, &(c_ci * (velocity - wind)), fraction, q_ratio);
            let f_aero = c_ci.transpose() * loads.force;
            aero_power = f_aero.dot(&wind_difference).max(0.0);
        }
    }
    let m_eff = stage.mass_kg + m_a;
    let v_rel = velocity - fe.wind_ref;
    terms.mechanical_j += 0.5 * m_eff * v_rel.norm_squared()
        + 0.5 * stage.torsion_stiffness * c.xi * c.xi
        + stage.mass_kg * env.potential_at(&c.position, alt);
    let turn = -m_eff * v_rel.dot(&fe.wind_turn_rate)
        - c.apparent
            .map_or(0.0, |a| (a * v_rel).dot(&fe.wind_turn_rate));
    terms.source_w += aero_power + turn.max(0.0) + (c.tau * c.frame_spin_rps).max(0.0);
    if env.rotating().is_none() {
        terms.source_w += -stage.mass_kg * env.gravity_mps2(alt) * fe.wind_ref.z;
    }
    if let Some(e) = env.rotating() {
        // In the Earth-fixed frame the canopy feels the Coriolis force on its own and added
        // mass (the added mass reacts to its acceleration relative to the moving air, see
        // `RotatingEarth::air_acceleration`); against the reference wind it can work.
        let mut coriolis = -2.0 * v_rel.dot(&e.omega.cross(&(velocity * m_eff - wind * m_a)));
        if let Some(a) = c.apparent {
            // The tensor's air: -(Omega x A u + A (Omega x u)), u relative to the local air
            // (docs/model.md §12.2; -2 m_a Omega x u for an isotropic tensor).
            let u = velocity - wind;
            coriolis -= v_rel.dot(&(e.omega.cross(&(a * u)) + a * e.omega.cross(&u)));
        }
        let g_eff =
            e.gravitation(&c.position) - e.omega.cross(&e.omega.cross(&e.centred(&c.position)));
        terms.source_w += coriolis.max(0.0) - stage.mass_kg * g_eff.dot(&fe.wind_ref);
    }
    terms.added_mass_kg = m_a;
    terms.canopy_speed2 = v_rel.norm_squared();
    // What `add_canopy_air_exchange` would compute again from the position and fraction
    // (the same air sample, added mass and Earth-relative velocity): reused.
    if env.wind.is_some() {
        add_canopy_momentum(&mut terms.air, &fe.c_ni, &velocity, m_eff);
    }
    terms
}

/// The state with the canopy block frozen at zero (before line stretch, after a release).
pub fn forebody_only<const N: usize>(y: &SVector<f64, N>) -> SVector<f64, N> {
    let mut out = *y;
    for i in forebody::LEN..N {
        out[i] = 0.0;
    }
    out
}

/// Where a canopy appears at line stretch (both models): behind the base along the local
/// relative wind.
pub struct LineStretch {
    /// The base's inertial position, inertial axes.
    pub base_position: Vector3<f64>,
    /// The base's inertial velocity, F axes.
    pub base_velocity: Vector3<f64>,
    /// The direction base -> canopy, F axes (against the relative wind).
    pub e: Vector3<f64>,
}

/// The line-stretch geometry at the forebody's `kin`, or why the lines cannot stretch there
/// (no relative wind at the base, or a wind beyond the canopy swing limit).
pub fn line_stretch_geometry(model: &Model, kin: &Kinematics) -> Result<LineStretch, String> {
    let env = &model.env;
    let base = model.forebody.base_m;
    let base_position = kin.point_position(&base);
    let wind = if env.moving_air() {
        kin.c_fi * env.air_velocity(&base_position, env.alt_agl_m(&base_position))
    } else {
        Vector3::zeros()
    };
    let base_velocity = kin.velocity + kin.omega.cross(&base);
    let relative_velocity = base_velocity - wind;
    let speed = relative_velocity.norm();
    if speed < 1e-3 {
        return Err("no relative wind at the base to stretch the lines along".into());
    }
    let e = -relative_velocity / speed;
    let swing_sin2 = e.y * e.y + e.z * e.z;
    if e.x >= 0.0 || swing_sin2 >= model.max_swing_sin2 {
        return Err(format!(
            "the relative wind at the base is {:.1} deg off the forebody axis, beyond the \
             canopy swing limit",
            (-e.x).clamp(-1.0, 1.0).acos().to_degrees()
        ));
    }
    Ok(LineStretch {
        base_position,
        base_velocity,
        e,
    })
}

/// [`AirExchange`] of the forebody and the attached canopy, whose CM position and inertial
/// velocity (inertial axes) `canopy` gives for its stage.
pub fn air_exchange_with(
    model: &Model,
    mode: &Mode,
    t: f64,
    kin: &Kinematics,
    canopy: impl FnOnce(&crate::model::StageModel) -> (Vector3<f64>, Vector3<f64>),
) -> AirExchange {
    let (mut air, c_ni) = forebody_air_exchange(model, mode, kin);
    if let Some(cm) = mode.canopy {
        let stage = &model.stages[cm.stage];
        let (position, velocity) = canopy(stage);
        let fraction = cm.fraction(stage, t);
        add_canopy_air_exchange(
            model, &mut air, &c_ni, stage, &position, &velocity, fraction,
        );
    }
    air
}

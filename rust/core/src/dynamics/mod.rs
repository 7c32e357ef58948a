//! Equations of motion. `nine` is the seed paper's 9-DOF model (forebody 6-DOF + canopy swing
//! and relative roll); `twelve` joins two 6-DOF rigid bodies by an elastic riser; `three` is
//! the quick sizing mode, a point mass under drag with a trailing canopy. All share
//! the flight `Mode` (what is attached, inflation phase, masses) and the `Observation` of
//! derived outputs, so the mission loop drives either one. The `Dynamics` trait holds the
//! equations of motion; what the mission needs besides is in `Staging` (the state changes at
//! a line stretch and a release) and `EnergyBudget` (the energy audit's terms).

pub mod apparent_mass;
pub mod canopy;
pub mod canopy_moment;
pub mod cluster;
pub mod deployment;
mod energy;
mod evaluation;
pub mod forebody;
pub mod independent;
pub mod nine;
mod staging;
pub mod three;
pub mod twelve;

pub use canopy::CanopyMode;
pub use energy::{AirExchange, EnergyBudget, EnergyTerms};
pub use staging::Staging;

use nalgebra::SVector;

use crate::model::Model;
use crate::physics::lanes::Real;

/// Everything about the flight that changes only at events.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    pub forebody_mass_kg: f64,
    pub canopy: Option<CanopyMode>,
    pub roll_control: bool,
    /// The stage whose pack is in flight after its `deploy` (12-DOF; `dynamics::deployment`).
    pub deploying: Option<usize>,
    /// The elastic risers held slack through the step being taken (bit i: riser i of
    /// [`Dynamics::riser_slack_m`]): the mission sets it at each step's start to those slack
    /// there. A held riser pulls nothing even where it is stretched, so that its going taut
    /// (a jump of its tension) is located between steps, never stepped across.
    pub slack_risers: u8,
}

impl Mode {
    pub fn at_release(model: &Model) -> Mode {
        Mode {
            forebody_mass_kg: model.release_mass_kg(),
            canopy: None,
            roll_control: model.roll_control.active_at_release,
            deploying: None,
            slack_risers: 0,
        }
    }

    /// Whether riser `i` is held slack through this step ([`Mode::slack_risers`]).
    #[inline]
    pub fn riser_held_slack(&self, i: usize) -> bool {
        self.slack_risers >> i & 1 != 0
    }
}

/// The cheap quantities events and end conditions watch.
#[derive(Clone, Copy, Debug, Default)]
pub struct EventValues {
    /// Altitude above ground of the forebody CM and of the impact point (CM or nose), m.
    pub alt_m: f64,
    pub impact_alt_m: f64,
    /// Forebody air-relative speed and dynamic pressure.
    pub speed_mps: f64,
    pub q_pa: f64,
    /// Vertical (down) inertial velocity of the forebody CM.
    pub vd_mps: f64,
    /// Canopy swing from trailing, as sin^2 (0 with no canopy attached).
    pub swing_sin2: f64,
    /// cos of the attached canopy's total angle of attack (1 with none attached).
    pub canopy_cos_alpha: f64,
    /// With a pack in flight (`Mode::deploying`), the lines' length less the pack's distance
    /// from the base (line stretch where it reaches 0), m; else 0.
    pub pack_slack_m: f64,
}

/// Derived outputs at one instant (SI; angles in radians here, degrees in the output table).
#[derive(Clone, Copy, Debug, Default)]
pub struct Observation {
    /// Forebody CM in the release point's tangent plane (north, east, down), m: with the
    /// flat Earth the inertial position; on a rotating Earth the Earth-fixed plane's.
    pub position_m: [f64; 3],
    /// Altitude of the forebody CM above ground (on a round Earth: its height above the
    /// ellipsoid less the terrain's), m.
    pub alt_m: f64,
    /// Geodetic latitude and longitude of the forebody CM, rad.
    pub lat_rad: f64,
    pub lon_rad: f64,
    /// Velocity relative to the ground in local NED axes, and in body axes.
    pub velocity_ned_mps: [f64; 3],
    pub velocity_body_mps: [f64; 3],
    /// Attitude relative to the local NED axes (the paper's pitch, yaw, roll).
    pub euler_rad: [f64; 3],
    /// The same attitude as heading, pitch and bank (the aerospace 3-2-1 sequence: heading-
    /// independent pitch and bank; `frames::heading_pitch_bank_from_dcm_nf`).
    pub heading_pitch_bank_rad: [f64; 3],
    /// The air's velocity relative to the ground at the forebody CM, local NED axes: the
    /// scenario's wind, the sounding's and the turbulence's gusts together.
    pub wind_ned_mps: [f64; 3],
    /// Body rates relative to inertial space.
    pub rates_rps: [f64; 3],
    pub airspeed_mps: f64,
    pub mach: f64,
    pub q_pa: f64,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub alpha_total_rad: f64,
    /// Specific force along x_F (what an axial accelerometer reads), m/s^2.
    pub axial_accel_mps2: f64,
    pub riser_force_n: f64,
    pub forebody_mass_kg: f64,
    /// Attached stage index or -1.
    pub stage: f64,
    /// Canopy angles relative to the forebody and their rates (9-DOF definitions; the 12-DOF
    /// reports the same angles of its riser direction and relative roll).
    pub sigma_rad: f64,
    pub eta_rad: f64,
    pub xi_rad: f64,
    pub sigma_dot_rps: f64,
    pub eta_dot_rps: f64,
    pub xi_dot_rps: f64,
    pub swing_rad: f64,
    /// The canopy CM in the tangent plane (as `position_m`) and its altitude above ground.
    pub canopy_position_m: [f64; 3],
    pub canopy_alt_m: f64,
    pub canopy_mach: f64,
    pub canopy_q_pa: f64,
    pub canopy_alpha_rad: f64,
    pub drag_area_m2: f64,
    pub inflation_fraction: f64,
    /// Riser stretch relative to its unstretched length (12-DOF; 0 for the rigid 9-DOF riser).
    pub riser_strain: f64,
    /// Each canopy's drag area and riser force: a cluster's canopies' shares of the composite's
    /// (`cluster::drag_shares`), a single canopy's the stage's (canopy 0); an independent
    /// cluster's each body's own (`independent`); 0 past the count.
    pub canopy_drag_area_m2: [f64; cluster::MAX_CANOPIES],
    pub canopy_riser_force_n: [f64; cluster::MAX_CANOPIES],
}

/// The few load quantities the summary tracks at every step (peaks, apex), available from
/// any RHS evaluation at no extra cost.
#[derive(Clone, Copy, Debug, Default)]
pub struct Loads<T: Real = f64> {
    pub alt_m: T,
    pub q_pa: T,
    pub axial_accel_mps2: T,
    pub riser_force_n: T,
    pub canopy_q_pa: T,
    /// The table coordinates, for the record of lookups outside a table (`mission`):
    /// forebody total angle of attack and Mach, canopy Mach (0 with none attached).
    pub alpha_total_rad: T,
    /// The body-axis tables' incidence angles, deg ((alpha, beta) or (alpha_t, phi_a); zero
    /// with the `total_alpha` tables).
    pub incidence_deg: [T; 2],
    pub mach: T,
    pub canopy_mach: T,
    /// The attached canopy's trailing distance behind the base (0 with none attached, or
    /// without a wake), m.
    pub canopy_trail_m: T,
    /// Each canopy's own riser force, N: an independent cluster's (`independent`); zero for
    /// the others, whose canopies' peaks split the stage's force (`cluster::drag_shares`).
    pub canopy_riser_force_n: [T; cluster::MAX_CANOPIES],
}

impl Loads {
    pub fn from_observation(o: &Observation) -> Loads {
        Loads {
            alt_m: o.alt_m,
            q_pa: o.q_pa,
            axial_accel_mps2: o.axial_accel_mps2,
            riser_force_n: o.riser_force_n,
            canopy_q_pa: o.canopy_q_pa,
            alpha_total_rad: o.alpha_total_rad,
            // The peaks that read these loads do not track the incidence angles.
            incidence_deg: [0.0; 2],
            mach: o.mach,
            canopy_mach: o.canopy_mach,
            canopy_trail_m: 0.0,
            canopy_riser_force_n: o.canopy_riser_force_n,
        }
    }
}

/// Everything one evaluation of a model's right-hand side computes; the RHS keeps `dy`,
/// outputs read the rest.
pub struct Evaluation<const N: usize> {
    pub dy: SVector<f64, N>,
    /// Only when asked for (`WANT_OBS`).
    pub obs: Option<Observation>,
    pub loads: Loads,
}

/// A model of the forebody-canopy system with an N-component state.
pub trait Dynamics<const N: usize>: Sync {
    /// Characteristic size of each state component (`state::nine::SCALE` or
    /// `state::twelve::SCALE`), for the integrator's scaled absolute tolerance.
    const STATE_SCALE: [f64; N];
    /// The state's turn pairs (`state::nine::TURN_PAIRS` or `state::twelve::TURN_PAIRS`).
    const TURN_PAIRS: crate::state::TurnPairs;
    fn model(&self) -> &Model;
    /// The state at release: the forebody block from the model's release state, the rest zero
    /// (the canopy is packed).
    fn initial_state(&self) -> SVector<f64, N> {
        let mut y = SVector::zeros();
        forebody::write_release_state(&mut y, &self.model().release);
        y
    }
    /// [`Dynamics::STATE_SCALE`] as a state vector.
    fn state_scale(&self) -> SVector<f64, N> {
        SVector::from_row_slice(&Self::STATE_SCALE)
    }
    /// One evaluation of the right-hand side on a round, rotating Earth (`ROUND`,
    /// `Environment::rotating`) or the flat one (compiled without any Earth test), with the
    /// observation only when `WANT_OBS`: it is a const parameter so that the RHS path is
    /// compiled without any of the observation code (and without building the Observation
    /// at all). The models' blocks test `filter(|_| WANT_OBS)`, not only the Option: with
    /// the Option alone LLVM kept them.
    fn evaluate_in<const WANT_OBS: bool, const ROUND: bool>(
        &self,
        mode: &Mode,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Evaluation<N>;
    /// One evaluation, on the variant of the scenario's Earth.
    #[inline(always)]
    fn evaluate<const WANT_OBS: bool>(
        &self,
        mode: &Mode,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Evaluation<N> {
        if self.model().env.rotating().is_some() {
            self.evaluate_in::<WANT_OBS, true>(mode, t, y)
        } else {
            self.evaluate_in::<WANT_OBS, false>(mode, t, y)
        }
    }
    /// The state derivative, with the tracked loads of the same evaluation.
    fn derivative_with_loads(
        &self,
        mode: &Mode,
        t: f64,
        y: &SVector<f64, N>,
    ) -> (SVector<f64, N>, Loads) {
        let ev = self.evaluate::<false>(mode, t, y);
        (ev.dy, ev.loads)
    }
    fn derivative(&self, mode: &Mode, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self.derivative_with_loads(mode, t, y).0
    }
    fn observe(&self, mode: &Mode, t: f64, y: &SVector<f64, N>) -> Observation {
        self.evaluate::<true>(mode, t, y).obs.unwrap_or_default()
    }
    fn event_values(&self, mode: &Mode, y: &SVector<f64, N>) -> EventValues;
    /// Each elastic riser's unstretched length less its length at `y` (positive while it is
    /// slack), written into `out`; returns how many risers (0 for a rigid riser: the 9-DOF,
    /// the 3-DOF, or with no canopy attached). A slack riser going taut is a crossing
    /// (`Crossing::RiserTaut`): its tension jumps there to c d_dot, which the integrator must
    /// meet at a step's start, not step across (at tight tolerances it could not).
    fn riser_slack_m(
        &self,
        _mode: &Mode,
        _y: &SVector<f64, N>,
        _out: &mut [f64; cluster::MAX_CANOPIES],
    ) -> usize {
        0
    }
    /// The event values the runner watches at every step: [`Dynamics::event_values`], but
    /// without the forebody's air data (`speed_mps` and `q_pa` NaN, sparing an atmosphere
    /// sample) unless `air_data`: only crossing triggers on the speed or the dynamic
    /// pressure read them. Every other value is the same, bit for bit. By default all of
    /// them.
    fn watched_values(&self, mode: &Mode, y: &SVector<f64, N>, air_data: bool) -> EventValues {
        let _ = air_data;
        self.event_values(mode, y)
    }
    /// How many leading components of the state are live in `mode` (the rest exactly zero
    /// with a zero derivative), for the integrator's error norm (`Stepper::set_norm_len`);
    /// N but for `independent`'s dormant canopy blocks.
    fn live_len(&self, _mode: &Mode) -> usize {
        N
    }
    /// The 3-2-1 pitch of the forebody axis above the inertial horizontal at `y`, for the
    /// roll-control record (`mission::audit::RollControlRecord`); None for a model with no
    /// attitude state (the 3-DOF), where roll control has nothing to act on.
    fn body_pitch_rad(&self, y: &SVector<f64, N>) -> Option<f64> {
        use crate::state::forebody::{QW, QX, QY, QZ};
        Some(crate::physics::frames::pitch_from_quat(
            y[QW], y[QX], y[QY], y[QZ],
        ))
    }
}

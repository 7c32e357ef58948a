//! What a trajectory returns: its summary (impact, apex, peaks, per-stage conditions, cost
//! counters, warnings), the events that fired, and the result that holds them.

use crate::dynamics::cluster::MAX_CANOPIES;
use crate::dynamics::Observation;
use crate::mission::audit::{warning_flags, Warning, WarningCode};
use crate::mission::{Recording, Status};
use crate::model::Model;

/// g0 for reporting accelerations in g (the one declaration: `constants::G0_MPS2`).
pub use crate::constants::G0_MPS2 as G0;

#[derive(Clone, Debug)]
pub struct FiredEvent {
    pub name: String,
    /// What happened: the action (`line_stretch:descent`), or `release_point`, `impact`, ...
    pub kind: String,
    pub t_s: f64,
    /// State right after the event's action.
    pub state: Vec<f64>,
    pub obs: Observation,
}

/// One canopy's peak riser force in its stage's flight (`cluster::raise_canopy_peaks`).
#[derive(Clone, Copy, Debug)]
pub struct CanopySummary {
    pub peak_riser_force_n: f64,
    pub peak_riser_force_time_s: f64,
}

impl Default for CanopySummary {
    fn default() -> Self {
        CanopySummary {
            peak_riser_force_n: f64::NAN,
            peak_riser_force_time_s: f64::NAN,
        }
    }
}

/// Peak loads and line-stretch conditions of one stage (NaN if the stage never flew).
#[derive(Clone, Copy, Debug)]
pub struct StageSummary {
    pub line_stretch_time_s: f64,
    pub line_stretch_speed_mps: f64,
    pub peak_riser_force_n: f64,
    pub peak_riser_force_time_s: f64,
    pub peak_canopy_q_pa: f64,
    pub peak_axial_g: f64,
    /// rated_strength_n / (design_factor * peak_riser_force_n) - 1 (NaN without a rated
    /// strength or if the stage never flew).
    pub margin_of_safety: f64,
    /// With a `deployment`: when the pack left (`deploy`), the snatch force at line stretch
    /// and whether it is the spring-mass estimate (1, models with a rigid riser) or flown
    /// (0, the 12-DOF); the same margin on the snatch force. NaN otherwise.
    pub deploy_time_s: f64,
    pub peak_snatch_force_n: f64,
    pub snatch_is_estimate: f64,
    pub snatch_margin_of_safety: f64,
    /// The stage's canopies (1 for a single canopy) and each one's peaks (the first
    /// `n_canopies` entries).
    pub n_canopies: usize,
    pub canopies: [CanopySummary; MAX_CANOPIES],
    /// The largest compression (N, positive: minus the riser force) at an accepted step's end
    /// after line stretch, and when the riser first pushed (NaN: never; a rigid riser only,
    /// see `close_riser_compression`).
    pub peak_push_n: f64,
    pub first_push_time_s: f64,
}

impl Default for StageSummary {
    fn default() -> Self {
        StageSummary {
            line_stretch_time_s: f64::NAN,
            line_stretch_speed_mps: f64::NAN,
            peak_riser_force_n: f64::NAN,
            peak_riser_force_time_s: f64::NAN,
            peak_canopy_q_pa: f64::NAN,
            peak_axial_g: f64::NAN,
            margin_of_safety: f64::NAN,
            deploy_time_s: f64::NAN,
            peak_snatch_force_n: f64::NAN,
            snatch_is_estimate: f64::NAN,
            snatch_margin_of_safety: f64::NAN,
            n_canopies: 1,
            canopies: [CanopySummary::default(); MAX_CANOPIES],
            peak_push_n: f64::NAN,
            first_push_time_s: f64::NAN,
        }
    }
}

impl StageSummary {
    /// The summary of `stage` before it flies.
    fn of(stage: &crate::model::StageModel) -> Self {
        StageSummary {
            n_canopies: stage.cluster.as_ref().map_or(1, |c| c.canopies.len()),
            ..StageSummary::default()
        }
    }
}

#[derive(Clone, Debug)]
pub struct Summary {
    pub apex_alt_m: f64,
    pub apex_time_s: f64,
    pub end_time_s: f64,
    pub impact_time_s: f64,
    pub impact_downrange_m: f64,
    pub impact_crossrange_m: f64,
    /// Geodetic latitude and longitude of the impact point, deg.
    pub impact_lat_deg: f64,
    pub impact_lon_deg: f64,
    pub impact_speed_mps: f64,
    /// Angle of the velocity below the horizontal (90 = vertical).
    pub impact_path_angle_deg: f64,
    pub impact_theta_deg: f64,
    pub impact_psi_deg: f64,
    pub impact_phi_deg: f64,
    /// The impact attitude as heading, pitch and bank (3-2-1, heading-independent pitch and
    /// bank), deg.
    pub impact_heading_deg: f64,
    pub impact_pitch_deg: f64,
    pub impact_bank_deg: f64,
    pub impact_alpha_total_deg: f64,
    pub peak_axial_g: f64,
    pub peak_q_pa: f64,
    pub stages: Vec<StageSummary>,
    pub n_steps: u64,
    /// RHS evaluations: the integrator's plus `n_rhs_peaks`.
    pub n_rhs: u64,
    /// RHS evaluations beyond the integrator's: the loads just before each state-triggered
    /// event (impact included; they also feed the table record and the energy audit), and the
    /// searches locating peaks on the continuous solution
    /// ([`SimOptions::refine_peaks`](super::SimOptions::refine_peaks)).
    pub n_rhs_peaks: u64,
    /// Warnings (each starts with its code, `audit::WarningCode`): the scenario's own, and
    /// every table lookup outside its grid.
    pub warnings: Vec<Warning>,
    /// The energy audit's largest rise, over its stretch's energy (0 if it never rose).
    pub energy_rise: f64,
}

impl Summary {
    /// The summary before release: nothing seen yet (NaN), the scenario's own warnings.
    pub(super) fn at_release(model: &Model) -> Summary {
        Summary {
            apex_alt_m: f64::NAN,
            apex_time_s: f64::NAN,
            end_time_s: 0.0,
            impact_time_s: f64::NAN,
            impact_downrange_m: f64::NAN,
            impact_crossrange_m: f64::NAN,
            impact_lat_deg: f64::NAN,
            impact_lon_deg: f64::NAN,
            impact_speed_mps: f64::NAN,
            impact_path_angle_deg: f64::NAN,
            impact_theta_deg: f64::NAN,
            impact_psi_deg: f64::NAN,
            impact_phi_deg: f64::NAN,
            impact_heading_deg: f64::NAN,
            impact_pitch_deg: f64::NAN,
            impact_bank_deg: f64::NAN,
            impact_alpha_total_deg: f64::NAN,
            peak_axial_g: f64::NAN,
            peak_q_pa: f64::NAN,
            stages: model.stages.iter().map(StageSummary::of).collect(),
            n_steps: 0,
            n_rhs: 0,
            n_rhs_peaks: 0,
            warnings: model.warnings.clone(),
            energy_rise: 0.0,
        }
    }

    /// Fills the impact fields from the observation at the impact time t.
    pub(super) fn record_impact(&mut self, t: f64, obs: &Observation) {
        let v = obs.velocity_ned_mps;
        let vh = v[0].hypot(v[1]);
        self.impact_time_s = t;
        self.impact_downrange_m = obs.position_m[0];
        self.impact_crossrange_m = obs.position_m[1];
        self.impact_lat_deg = obs.lat_rad.to_degrees();
        self.impact_lon_deg = obs.lon_rad.to_degrees();
        self.impact_speed_mps = (vh * vh + v[2] * v[2]).sqrt();
        self.impact_path_angle_deg = v[2].atan2(vh).to_degrees();
        self.impact_theta_deg = obs.euler_rad[0].to_degrees();
        self.impact_psi_deg = obs.euler_rad[1].to_degrees();
        self.impact_phi_deg = obs.euler_rad[2].to_degrees();
        let [heading, pitch, bank] = obs.heading_pitch_bank_rad;
        self.impact_heading_deg = heading.to_degrees();
        self.impact_pitch_deg = pitch.to_degrees();
        self.impact_bank_deg = bank.to_degrees();
        self.impact_alpha_total_deg = obs.alpha_total_rad.to_degrees();
    }

    /// Each stage's margin of safety from its peak riser force, with a `negative_margin`
    /// warning for a negative one (at the end of the flight).
    pub(super) fn close_margins(&mut self, model: &Model) {
        for (ss, st) in self.stages.iter_mut().zip(&model.stages) {
            let Some(rated) = st.rated_strength_n else {
                continue;
            };
            let peak = ss.peak_riser_force_n;
            ss.margin_of_safety = rated / (st.design_factor * peak) - 1.0;
            ss.snatch_margin_of_safety = rated / (st.design_factor * ss.peak_snatch_force_n) - 1.0;
            let snatch = ss.peak_snatch_force_n;
            for (what, load, margin, force) in [
                (
                    "margin of safety",
                    "peak riser force",
                    ss.margin_of_safety,
                    peak,
                ),
                (
                    "snatch margin of safety",
                    "snatch force",
                    ss.snatch_margin_of_safety,
                    snatch,
                ),
            ] {
                if margin < 0.0 {
                    self.warnings.push(Warning::new(
                        WarningCode::NegativeMargin,
                        format!(
                            "stage `{}`: {what} {margin:.3} < 0 (rated_strength_n = {rated} N, \
                             design_factor = {} x {load} {force:.1} N)",
                            st.name, st.design_factor
                        ),
                    ));
                }
            }
        }
    }

    /// A `riser_compression` warning for each stage whose rigid riser pushed after its line
    /// stretch (the line-stretch instant itself, where the canopy has no drag yet, is not an
    /// accepted step's end and does not count: docs/model.md §4.7).
    pub(super) fn close_riser_compression(&mut self, model: &Model) {
        for (ss, st) in self.stages.iter().zip(&model.stages) {
            if ss.first_push_time_s.is_nan() {
                continue;
            }
            self.warnings.push(Warning::new(
                WarningCode::RiserCompression,
                format!(
                    "stage `{}`: the rigid riser pushed on the forebody from t = {:.3} s \
                     (down to {:.1} N): this model has no slack riser, so the flight from \
                     there is not the physical one (the 12-DOF's riser goes slack)",
                    st.name, ss.first_push_time_s, -ss.peak_push_n
                ),
            ));
        }
    }

    /// The flag bits of the warnings (`audit::WarningCode::bit`).
    pub fn warning_flags(&self) -> u32 {
        warning_flags(&self.warnings)
    }
}

#[derive(Clone, Debug)]
pub struct SimResult {
    pub status: Status,
    pub message: String,
    pub summary: Summary,
    pub events: Vec<FiredEvent>,
    pub recording: Option<Recording>,
}

//! The mission executor: integrates one trajectory from release to its end, firing the
//! declared events (time triggers hit exactly by clipping the step; state crossings
//! root-found on the dense output) and restarting the integrator after each discontinuity.
//! A whole trajectory runs here without returning to Python.

/// Declares an enum of stable codes (stored in result files): each variant with its numeric
/// code and its stable name, listed once; generates `ALL` (every variant, in declaration
/// order) and `name()`.
macro_rules! stable_codes {
    (
        $(#[$attr:meta])*
        pub enum $enum:ident {
            $($(#[$vattr:meta])* $variant:ident = $code:literal => $name:literal,)*
        }
    ) => {
        $(#[$attr])*
        pub enum $enum {
            $($(#[$vattr])* $variant = $code,)*
        }

        impl $enum {
            pub const ALL: [$enum; [$($code),*].len()] = [$($enum::$variant),*];
            pub fn name(self) -> &'static str {
                match self {
                    $($enum::$variant => $name,)*
                }
            }
        }
    };
}

pub mod audit;
pub mod output;
pub mod run;

use nalgebra::SVector;

use crate::config::ModelKind;
use crate::dynamics::{CanopyMode, Dynamics, EventValues, Loads, Mode, Observation};
use crate::error::{CoreError, CoreResult};
use crate::integrator::{find_max, find_root, Method, Stepper};
use crate::mission::audit::{warning_flags, ClampRecord, EnergyAudit, RollControlRecord, Warning};
use crate::model::{Action, InflationShape, Model, Quantity, Trigger};
use crate::physics::frames::pitch_from_quat;
use crate::state::forebody::{QW, QX, QY, QZ};

/// g0 for reporting accelerations in g.
pub const G0: f64 = 9.80665;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OutputMode {
    /// Summary only (Monte Carlo).
    None,
    /// Every accepted integrator step, plus events.
    Steps,
    /// A uniform grid of this spacing (s), plus events and the end point.
    Interval(f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    pub method: Method,
    pub output: OutputMode,
    /// Upper bound on accepted steps, a guard against a stalled integration.
    pub max_steps: u64,
    /// Locate the summary's peak loads (axial g, q; per stage riser force and its time,
    /// canopy q, axial g) on the continuous solution (the default), so that they do not
    /// depend on where the steps fall; false keeps the maxima over the accepted step ends and
    /// the events (for comparison).
    ///
    /// When a step end raised a peak (at t0) and the next step end (t1) is lower, the maximum
    /// lies in (t0 - h_prev, t1); it is located there by Brent's method ([`find_max`]) on the
    /// loads of `derivative_with_loads` at the dense-output state (the previous step's, from
    /// a copy of the stepper taken only when a step end raises a peak, for t < t0). At an
    /// inflation breakpoint t0 (a corner in time) each side is searched on its own, only if
    /// it rises from t0. The refined value is never below the sampled one, and the
    /// trajectory is unchanged. Nothing is searched across an event: a peak set by an
    /// event's sample, or by the last sample before an event, keeps its sampled value (a
    /// hump inside the first or last step of a stretch, above both its ends, is not
    /// searched). Cost: the RHS evaluations in [`Summary::n_rhs_peaks`].
    pub refine_peaks: bool,
    /// Stop with `CoreError::Cancelled` at the next step once `mc::batch::request_cancel` is
    /// called (batches set it; single flights do not watch).
    pub watch_cancel: bool,
}

impl SimOptions {
    pub fn new(method: Method, output: OutputMode) -> Self {
        SimOptions {
            method,
            output,
            max_steps: 2_000_000,
            refine_peaks: true,
            watch_cancel: false,
        }
    }
}

stable_codes! {
    /// How a trajectory ended. The numeric codes are stable (they are stored in result files).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    #[repr(u8)]
    pub enum Status {
        Impact = 0 => "impact",
        TimeLimit = 1 => "time_limit",
        CanopySwingLimit = 2 => "canopy_swing_limit",
        NonFinite = 3 => "non_finite",
        IntegratorFailure = 4 => "integrator_failure",
        StageConflict = 5 => "stage_conflict",
        InvalidInput = 6 => "invalid_input",
        /// The canopy's total angle of attack passed `end.max_canopy_alpha_deg`.
        CanopyReversed = 7 => "canopy_reversed",
        /// The ground was reached before a declared line stretch fired.
        EarlyImpact = 8 => "early_impact",
        /// The energy audit found energy that no modelled source supplies.
        EnergyGain = 9 => "energy_gain",
        /// More than `end.max_steps` integrator steps.
        StepLimit = 10 => "step_limit",
    }
}

impl Status {
    pub fn is_ok(self) -> bool {
        self == Status::Impact
    }
}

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

/// Peak loads and line-stretch conditions of one stage (NaN if the stage never flew).
#[derive(Clone, Copy, Debug)]
pub struct StageSummary {
    pub line_stretch_time_s: f64,
    pub line_stretch_speed_mps: f64,
    pub peak_riser_force_n: f64,
    pub peak_riser_force_time_s: f64,
    pub peak_canopy_q_pa: f64,
    pub peak_axial_g: f64,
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
    /// searches locating peaks on the continuous solution ([`SimOptions::refine_peaks`]).
    pub n_rhs_peaks: u64,
    /// Warnings (each starts with its code, `audit::WarningCode`): the scenario's own, and
    /// every table lookup outside its grid.
    pub warnings: Vec<Warning>,
    /// The energy audit's largest rise, over its stretch's energy (0 if it never rose).
    pub energy_rise: f64,
}

impl Summary {
    /// The flag bits of the warnings (`audit::WarningCode::bit`).
    pub fn warning_flags(&self) -> u32 {
        warning_flags(&self.warnings)
    }
}

/// Output samples: time, observation and the raw state at each.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    pub t_s: Vec<f64>,
    pub obs: Vec<Observation>,
    pub states: Vec<f64>,
    pub n_state: usize,
}

#[derive(Clone, Debug)]
pub struct SimResult {
    pub status: Status,
    pub message: String,
    pub summary: Summary,
    pub events: Vec<FiredEvent>,
    pub recording: Option<Recording>,
}

/// Raises a running maximum (NaN = nothing seen yet); true if `v` is the new peak.
fn raise_peak(peak: &mut f64, v: f64) -> bool {
    if peak.is_nan() || v > *peak {
        *peak = v;
        true
    } else {
        false
    }
}

/// Bits of a running-peak set (which summary peaks a sample raised).
const PK_AXIAL_G: u8 = 1;
const PK_Q: u8 = 2;
const PK_STAGE_RISER: u8 = 4;
const PK_STAGE_CANOPY_Q: u8 = 8;
const PK_STAGE_AXIAL_G: u8 = 16;
const PK_ALL: u8 = PK_AXIAL_G | PK_Q | PK_STAGE_RISER | PK_STAGE_CANOPY_Q | PK_STAGE_AXIAL_G;

/// A load quantity whose running peak(s) the summary tracks and refines (see
/// [`SimOptions::refine_peaks`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum PeakLoad {
    AxialG,
    Q,
    RiserForce,
    CanopyQ,
}

impl PeakLoad {
    const ALL: [PeakLoad; 4] = [
        PeakLoad::AxialG,
        PeakLoad::Q,
        PeakLoad::RiserForce,
        PeakLoad::CanopyQ,
    ];

    fn of(self, l: &Loads) -> f64 {
        match self {
            PeakLoad::AxialG => l.axial_accel_mps2.abs() / G0,
            PeakLoad::Q => l.q_pa,
            PeakLoad::RiserForce => l.riser_force_n,
            PeakLoad::CanopyQ => l.canopy_q_pa,
        }
    }

    /// The summary peaks (`PK_*`) of this quantity.
    fn peaks(self) -> u8 {
        match self {
            PeakLoad::AxialG => PK_AXIAL_G | PK_STAGE_AXIAL_G,
            PeakLoad::Q => PK_Q,
            PeakLoad::RiserForce => PK_STAGE_RISER,
            PeakLoad::CanopyQ => PK_STAGE_CANOPY_Q,
        }
    }
}

/// Time tolerance of the peak search near time t: 1e-8 relative, about where a smooth
/// maximum's value stops changing in double precision (a time error dt costs
/// |v''| dt^2 / 2 of the value).
fn peak_tol_s(t: f64) -> f64 {
    1e-8 * t.abs().max(1.0)
}

/// Something found inside a step that interrupts it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Crossing {
    Impact,
    SwingLimit,
    CanopyReversed,
    User(usize),
}

fn action_kind(model: &Model, a: Action) -> String {
    let s = |i: usize| model.stages[i].name.as_str();
    match a {
        Action::LineStretch(i) => format!("line_stretch:{}", s(i)),
        Action::Release(i) => format!("release:{}", s(i)),
        Action::Disreef(i) => format!("disreef:{}", s(i)),
        Action::RollControlOn => "roll_control_on".into(),
        Action::RollControlOff => "roll_control_off".into(),
    }
}

/// Value whose sign change marks a user crossing trigger (positive before it fires).
fn crossing_value(ev: &EventValues, quantity: Quantity, threshold: f64, below: bool) -> f64 {
    let v = match quantity {
        Quantity::Altitude => ev.alt_m,
        Quantity::DynamicPressure => ev.q_pa,
        Quantity::Speed => ev.speed_mps,
    };
    if below {
        v - threshold
    } else {
        threshold - v
    }
}

struct Runner<'a, const N: usize, D: Dynamics<N>> {
    dynamics: &'a D,
    model: &'a Model,
    opts: SimOptions,
    mode: Mode,
    fired_at: Vec<Option<f64>>,
    events: Vec<FiredEvent>,
    summary: Summary,
    recording: Option<Recording>,
    next_out_index: u64,
    /// Peaks (`PK_*`) raised by the last step-end sample, at `raised_t` with `raised_loads`,
    /// with no event since (0 otherwise).
    raised: u8,
    raised_t: f64,
    raised_loads: Loads,
    /// Whether `raised_t` is an inflation breakpoint (the step was landed on it).
    raised_on_kink: bool,
    /// The stepper right after the step that ended at `raised_t` (its dense output), when
    /// `raised != 0`.
    raised_stepper: Option<Stepper<N>>,
    audit: EnergyAudit,
    clamps: ClampRecord,
    roll_control: RollControlRecord,
}

impl<'a, const N: usize, D: Dynamics<N>> Runner<'a, N, D> {
    /// Tracks an event's (or the end's) sample; it starts or ends a stretch, so nothing is
    /// refined across it.
    fn observe_and_track(&mut self, t: f64, y: &SVector<f64, N>) -> Observation {
        let obs = self.dynamics.observe(&self.mode, t, y);
        self.track(t, &Loads::from_observation(&obs));
        self.raised = 0;
        obs
    }

    /// Updates the running peaks and apex with the loads at time t; returns the peaks
    /// (`PK_*`) raised.
    fn track(&mut self, t: f64, loads: &Loads) -> u8 {
        if raise_peak(&mut self.summary.apex_alt_m, loads.alt_m) {
            self.summary.apex_time_s = t;
        }
        self.raise_peaks(PK_ALL, t, |q| q.of(loads))
    }

    /// Raises the summary peaks in `which` (`PK_*`; the per-stage ones only while a canopy
    /// is attached) to `value` of their quantity found at time t; returns those raised.
    fn raise_peaks(&mut self, which: u8, t: f64, value: impl Fn(PeakLoad) -> f64) -> u8 {
        let s = &mut self.summary;
        let mut raised = 0;
        let mut raise = |bit: u8, peak: &mut f64, q: PeakLoad| {
            if which & bit != 0 && raise_peak(peak, value(q)) {
                raised |= bit;
            }
        };
        raise(PK_AXIAL_G, &mut s.peak_axial_g, PeakLoad::AxialG);
        raise(PK_Q, &mut s.peak_q_pa, PeakLoad::Q);
        if let Some(cm) = self.mode.canopy {
            let st = &mut s.stages[cm.stage];
            raise(
                PK_STAGE_RISER,
                &mut st.peak_riser_force_n,
                PeakLoad::RiserForce,
            );
            raise(
                PK_STAGE_CANOPY_Q,
                &mut st.peak_canopy_q_pa,
                PeakLoad::CanopyQ,
            );
            raise(PK_STAGE_AXIAL_G, &mut st.peak_axial_g, PeakLoad::AxialG);
            if raised & PK_STAGE_RISER != 0 {
                st.peak_riser_force_time_s = t;
            }
        }
        raised
    }

    /// Ends a stretch `[t0, t]` of the flight at the state `y` with its `loads`: records the
    /// table lookups outside their grids and runs the energy audit through t (Err: the
    /// energy rose, the message).
    fn close_stretch(
        &mut self,
        stepper: &Stepper<N>,
        t0: f64,
        t: f64,
        y: &SVector<f64, N>,
        loads: &Loads,
    ) -> Result<(), String> {
        let (dynamics, model) = (self.dynamics, self.model);
        let stage = self.mode.canopy.map(|cm| cm.stage);
        self.clamps.observe(model, stage, t - t0, loads);
        if self.mode.roll_control {
            // Against the inertial vertical: on a rotating Earth the local one is within a
            // fraction of a degree of it over a flight's minutes and kilometres.
            let pitch = pitch_from_quat(y[QW], y[QX], y[QY], y[QZ]);
            self.roll_control.observe(t - t0, pitch.to_degrees());
        }
        if self.audit.is_on() {
            let terms = dynamics.energy(&self.mode, t, y);
            let mode = self.mode;
            let interior = |tt: f64| dynamics.air_exchange(&mode, tt, &stepper.dense(tt));
            let wind = model.env.wind.as_ref();
            self.audit.advance_through(t, terms, wind, interior)?;
        }
        Ok(())
    }

    /// A sample at time t1 inside the stepper's last accepted step `[t0, t1']` (t1 <= t1',
    /// the mode unchanged since t0): refines the peaks raised at t0 that this sample no
    /// longer raises (see [`SimOptions::refine_peaks`]), then tracks it. Returns the RHS evaluations spent.
    fn track_step_end(&mut self, stepper: &Stepper<N>, t1: f64, loads: &Loads) -> u64 {
        let t0 = stepper.t_prev();
        let mut n_rhs = 0;
        if !self.opts.refine_peaks {
            self.track(t1, loads);
            return 0;
        }
        if self.raised != 0 && self.raised_t == t0 && stepper.has_dense() {
            if let Some(raised_stepper) = self.raised_stepper.as_ref() {
                let (dynamics, mode) = (self.dynamics, self.mode);
                let mut found = [(0u8, 0.0, 0.0); PeakLoad::ALL.len()];
                for (k, q) in PeakLoad::ALL.into_iter().enumerate() {
                    let which = self.raised & q.peaks();
                    let v0 = q.of(&self.raised_loads);
                    // Only a peak that this sample no longer raises (NaN: nothing to do).
                    let falling = q.of(loads) < v0;
                    if which == 0 || !falling {
                        continue;
                    }
                    let mut f = |t: f64| {
                        let y = if t < t0 {
                            raised_stepper.dense(t)
                        } else {
                            stepper.dense(t)
                        };
                        n_rhs += 1;
                        q.of(&dynamics.derivative_with_loads(&mode, t, &y).1)
                    };
                    let (ta, tol) = (raised_stepper.t_prev(), peak_tol_s(t0));
                    let (tm, vm) = if self.raised_on_kink {
                        // t0 is an inflation breakpoint, a corner of the loads in time (often
                        // the peak itself, where a search across it would crawl to t0 by
                        // golden sections): probe just beside t0 and search only a side
                        // that rises from it.
                        let d = 1e-6 * (t0 - ta).min(t1 - t0);
                        let mut best = (t0, v0);
                        for (lo, hi, tp) in [(ta, t0, t0 - d), (t0, t1, t0 + d)] {
                            let vp = f(tp);
                            if vp > v0 {
                                let r = find_max(&mut f, lo, hi, tp, vp, tol);
                                if r.1 > best.1 {
                                    best = r;
                                }
                            }
                        }
                        best
                    } else {
                        find_max(f, ta, t1, t0, v0, tol)
                    };
                    found[k] = (which, tm, vm);
                }
                for (which, tm, vm) in found {
                    if which != 0 {
                        self.raise_peaks(which, tm, |_| vm);
                    }
                }
            }
        }
        self.raised = self.track(t1, loads);
        if self.raised != 0 {
            self.raised_t = t1;
            self.raised_loads = *loads;
            self.raised_on_kink = self.next_inflation_kink(t0) == Some(t1);
            self.raised_stepper = Some(stepper.clone());
        }
        n_rhs
    }

    fn record(&mut self, t: f64, y: &SVector<f64, N>, obs: Observation) {
        if let Some(rec) = self.recording.as_mut() {
            rec.t_s.push(t);
            rec.obs.push(obs);
            rec.states.extend(y.iter());
        }
    }

    /// Records the uniform output grid inside (t0, t1] from the stepper's dense output.
    fn record_grid(&mut self, stepper: &Stepper<N>, t1: f64) {
        let OutputMode::Interval(dt) = self.opts.output else {
            return;
        };
        loop {
            let tk = self.next_out_index as f64 * dt;
            if tk > t1 {
                break;
            }
            let yk = stepper.dense(tk);
            let obs = self.dynamics.observe(&self.mode, tk, &yk);
            self.record(tk, &yk, obs);
            self.next_out_index += 1;
        }
    }

    fn due_time(&self, i: usize) -> Option<f64> {
        if self.fired_at[i].is_some() {
            return None;
        }
        match self.model.events[i].trigger {
            Trigger::Time { t_s } => Some(t_s),
            Trigger::AfterEvent { event, dt_s } => self.fired_at[event].map(|t| t + dt_s),
            Trigger::Crossing { .. } => None,
        }
    }

    /// Automatic disreef of the attached canopy, if its phase has a timer.
    fn disreef_due(&self) -> Option<f64> {
        let cm = self.mode.canopy?;
        let st = &self.model.stages[cm.stage];
        st.reefing
            .get(cm.phase)?
            .disreef_after_s
            .map(|d| cm.t_line_stretch_s + d)
    }

    /// The next breakpoint of the attached canopy's inflation history after `t`: the drag
    /// area is piecewise linear in time there, a kink in the RHS that a step straddling it
    /// would resolve only by rejections. Landing a step on it costs nothing (the state and
    /// the derivative are continuous, so no restart).
    fn next_inflation_kink(&self, t: f64) -> Option<f64> {
        let cm = self.mode.canopy?;
        let (grid, t_unit) = match &self.model.stages[cm.stage].inflation {
            InflationShape::Tau { shape, .. } => (shape.x(), cm.t_fill_s),
            InflationShape::Time { shape } => (shape.x(), 1.0),
        };
        // The breakpoint times increase with the grid (t_unit > 0): bisect for the first one
        // ahead of t (by a margin, so that a step never has to be of zero length).
        let at = |x: f64| cm.t_phase_s + x * t_unit;
        let after = t * (1.0 + 1e-12) + 1e-12;
        let i = grid.partition_point(|&x| at(x) <= after);
        grid.get(i).map(|&x| at(x))
    }

    fn next_deadline(&self, t_now: f64) -> f64 {
        let mut t = self.model.t_max_s;
        if let Some(tk) = self.next_inflation_kink(t_now) {
            t = t.min(tk);
        }
        for i in 0..self.model.events.len() {
            if let Some(ti) = self.due_time(i) {
                t = t.min(ti);
            }
        }
        if let Some(td) = self.disreef_due() {
            t = t.min(td);
        }
        t
    }

    /// Applies an action; returns the new state or a failure message.
    fn apply(
        &mut self,
        action: Action,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, (Status, String)> {
        let model = self.model;
        match action {
            Action::LineStretch(s) => {
                if let Some(cm) = self.mode.canopy {
                    return Err((
                        Status::StageConflict,
                        format!(
                            "line stretch of `{}` at t = {t:.4} s while `{}` is still attached",
                            model.stages[s].name, model.stages[cm.stage].name
                        ),
                    ));
                }
                if !self.summary.stages[s].line_stretch_time_s.is_nan() {
                    return Err((
                        Status::StageConflict,
                        format!("stage `{}` was already deployed", model.stages[s].name),
                    ));
                }
                let y_new = self
                    .dynamics
                    .line_stretch(&self.mode, y, s)
                    .map_err(|m| (Status::CanopySwingLimit, m))?;
                let speed = self.dynamics.event_values(&self.mode, y).speed_mps;
                let stage = &model.stages[s];
                self.mode.forebody_mass_kg -= stage.mass_kg;
                self.mode.canopy = Some(CanopyMode {
                    stage: s,
                    t_line_stretch_s: t,
                    phase: 0,
                    t_phase_s: t,
                    f_start: 0.0,
                    t_fill_s: stage.fill_time_s(speed),
                });
                let ss = &mut self.summary.stages[s];
                ss.line_stretch_time_s = t;
                ss.line_stretch_speed_mps = speed;
                Ok(y_new)
            }
            Action::Release(s) => match self.mode.canopy {
                Some(cm) if cm.stage == s => {
                    self.mode.canopy = None;
                    Ok(self.dynamics.release(y))
                }
                _ => Err((
                    Status::StageConflict,
                    format!(
                        "release of `{}` at t = {t:.4} s, which is not attached",
                        model.stages[s].name
                    ),
                )),
            },
            Action::Disreef(s) => match self.mode.canopy {
                Some(cm) if cm.stage == s => {
                    let stage = &model.stages[s];
                    if cm.phase >= stage.reefing.len() {
                        return Ok(*y); // already fully open: nothing to disreef
                    }
                    let speed = self.dynamics.event_values(&self.mode, y).speed_mps;
                    self.mode.canopy = Some(CanopyMode {
                        phase: cm.phase + 1,
                        t_phase_s: t,
                        f_start: cm.fraction(stage, t),
                        t_fill_s: stage.fill_time_s(speed),
                        ..cm
                    });
                    Ok(*y)
                }
                _ => Err((
                    Status::StageConflict,
                    format!(
                        "disreef of `{}` at t = {t:.4} s, which is not attached",
                        model.stages[s].name
                    ),
                )),
            },
            Action::RollControlOn => {
                self.mode.roll_control = true;
                Ok(*y)
            }
            Action::RollControlOff => {
                self.mode.roll_control = false;
                Ok(*y)
            }
        }
    }

    fn push_event(
        &mut self,
        name: String,
        kind: String,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Observation {
        let obs = self.observe_and_track(t, y);
        self.events.push(FiredEvent {
            name,
            kind,
            t_s: t,
            state: y.iter().copied().collect(),
            obs,
        });
        obs
    }

    /// Logs an event named by its `kind` (the release, the impact, a limit) at t and records
    /// its sample.
    fn push_recorded_event(&mut self, kind: &str, t: f64, y: &SVector<f64, N>) -> Observation {
        let obs = self.push_event(kind.into(), kind.into(), t, y);
        self.record(t, y, obs);
        obs
    }

    /// Fires user event `i` (or the automatic disreef when `i` is None) at t.
    fn fire(
        &mut self,
        i: Option<usize>,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, (Status, String)> {
        let (name, action) = match i {
            Some(i) => {
                self.fired_at[i] = Some(t);
                let e = &self.model.events[i];
                (e.name.clone(), e.action)
            }
            None => {
                let s = self.mode.canopy.map(|c| c.stage).unwrap_or(0);
                (
                    format!("auto_disreef_{}", self.model.stages[s].name),
                    Action::Disreef(s),
                )
            }
        };
        let y_new = self.apply(action, t, y)?;
        if self.audit.is_on() {
            let terms = self.dynamics.energy(&self.mode, t, &y_new);
            self.audit.restart(t, terms);
        }
        let kind = action_kind(self.model, action);
        let obs = self.push_event(name, kind, t, &y_new);
        self.record(t, &y_new, obs);
        Ok(y_new)
    }

    /// Fires every time-triggered event due at exactly t (declaration order, repeating for
    /// zero-delay chains). Returns whether anything fired.
    fn fire_due(&mut self, t: f64, y: &mut SVector<f64, N>) -> Result<bool, (Status, String)> {
        let mut any = false;
        loop {
            let mut fired_now = false;
            for i in 0..self.model.events.len() {
                if self.due_time(i).is_some_and(|ti| ti <= t) {
                    *y = self.fire(Some(i), t, y)?;
                    fired_now = true;
                }
            }
            if self.disreef_due().is_some_and(|td| td <= t) {
                *y = self.fire(None, t, y)?;
                fired_now = true;
            }
            if !fired_now {
                return Ok(any);
            }
            any = true;
        }
    }

    /// The crossings watched now (impact always; the swing limit with a canopy attached;
    /// unfired user crossing triggers) with their values, via `value_of`.
    fn crossing_values(&self, ev: &EventValues, out: &mut Vec<(Crossing, f64)>) {
        out.clear();
        out.push((Crossing::Impact, self.value_of(Crossing::Impact, ev)));
        if self.mode.canopy.is_some() {
            for c in [Crossing::SwingLimit, Crossing::CanopyReversed] {
                out.push((c, self.value_of(c, ev)));
            }
        }
        for (i, e) in self.model.events.iter().enumerate() {
            if self.fired_at[i].is_none() && matches!(e.trigger, Trigger::Crossing { .. }) {
                out.push((Crossing::User(i), self.value_of(Crossing::User(i), ev)));
            }
        }
    }

    fn value_of(&self, c: Crossing, ev: &EventValues) -> f64 {
        match c {
            Crossing::Impact => ev.impact_alt_m,
            Crossing::SwingLimit => self.model.max_swing_sin2 - ev.swing_sin2,
            Crossing::CanopyReversed => ev.canopy_cos_alpha - self.model.max_canopy_alpha_cos,
            Crossing::User(i) => match self.model.events[i].trigger {
                Trigger::Crossing {
                    quantity,
                    threshold,
                    below,
                } => crossing_value(ev, quantity, threshold, below),
                _ => f64::NAN,
            },
        }
    }
}

/// Flies one trajectory. Configuration errors (bad integrator settings) are `Err`; every way a
/// flight can end, including failures, is a `Status` in the result.
pub fn simulate<const N: usize, D: Dynamics<N>>(
    dynamics: &D,
    opts: &SimOptions,
) -> CoreResult<SimResult> {
    let model = dynamics.model();
    if let OutputMode::Interval(dt) = opts.output {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::value("dt_out", dt, "must be finite and > 0"));
        }
    }
    let y0 = dynamics.initial_state();
    let mut stepper = Stepper::new(opts.method, 0.0, y0)?
        .with_atol_scale(&dynamics.state_scale())?
        .with_turn_pairs(D::TURN_PAIRS)?;
    // Room for the rows up front (bounded: a long t_max_s may end much earlier), so that the
    // recording does not copy itself as it grows.
    let rows = match opts.output {
        OutputMode::Interval(dt) => ((model.t_max_s / dt) as usize).saturating_add(64),
        _ => 1024,
    }
    .min(1 << 14);
    let recording = match opts.output {
        OutputMode::None => None,
        _ => Some(Recording {
            t_s: Vec::with_capacity(rows),
            obs: Vec::with_capacity(rows),
            states: Vec::with_capacity(rows * N),
            n_state: N,
        }),
    };
    let mut run = Runner {
        dynamics,
        model,
        opts: *opts,
        mode: Mode::at_release(model),
        fired_at: vec![None; model.events.len()],
        events: Vec::new(),
        summary: Summary {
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
            stages: vec![StageSummary::default(); model.stages.len()],
            n_steps: 0,
            n_rhs: 0,
            n_rhs_peaks: 0,
            warnings: model.warnings.clone(),
            energy_rise: 0.0,
        },
        recording,
        next_out_index: 0,
        raised: 0,
        raised_t: f64::NAN,
        raised_loads: Loads::default(),
        raised_on_kink: false,
        raised_stepper: None,
        audit: EnergyAudit::new(model.energy_tolerance, 0.0, || {
            dynamics.energy(&Mode::at_release(model), 0.0, &y0)
        }),
        clamps: ClampRecord::new(model),
        roll_control: RollControlRecord::default(),
    };

    let mut y = y0;
    let mut t = 0.0;
    run.push_recorded_event("release", 0.0, &y0);
    run.next_out_index = 1;
    let (status, message) = 'flight: {
        match run.fire_due(0.0, &mut y) {
            Ok(true) => stepper.reset(0.0, y),
            Ok(false) => {}
            Err((s, m)) => break 'flight (s, m),
        }
        let mut crossings: Vec<(Crossing, f64)> = Vec::with_capacity(8);
        let mut crossings_new: Vec<(Crossing, f64)> = Vec::with_capacity(8);
        let mut ev = dynamics.event_values(&run.mode, &y);
        run.crossing_values(&ev, &mut crossings);
        loop {
            if opts.watch_cancel && crate::mc::batch::cancel_requested() {
                return Err(CoreError::Cancelled);
            }
            let max_steps = model.max_steps.min(opts.max_steps);
            if run.summary.n_steps >= max_steps {
                break 'flight (
                    Status::StepLimit,
                    format!("more than {max_steps} integrator steps (end.max_steps)"),
                );
            }
            let deadline = run.next_deadline(t);
            // The RHS remembers its last evaluation: DOPRI5's FSAL stage (and RK4's Hermite
            // end derivative) is evaluated at the accepted point, so the step-end loads come
            // free instead of from another evaluation.
            // (`Stepper::step` guarantees its last evaluation of a successful step is at the
            // accepted point, so the time is enough to recognise it.)
            let mut last: Option<(f64, Loads)> = None;
            {
                let mode = run.mode;
                let mut rhs = |tt: f64, yy: &SVector<f64, N>| {
                    let (dy, loads) = dynamics.derivative_with_loads(&mode, tt, yy);
                    last = Some((tt, loads));
                    dy
                };
                if let Err(e) = stepper.step(&mut rhs, deadline) {
                    let status = match e {
                        CoreError::Integration {
                            non_finite: true, ..
                        } => Status::NonFinite,
                        _ => Status::IntegratorFailure,
                    };
                    break 'flight (status, e.to_string());
                }
            }
            run.summary.n_steps += 1;
            let n_events_before = run.events.len();
            let (t0, t1) = (stepper.t_prev(), stepper.t());
            let y1 = *stepper.y();
            if y1.iter().any(|v| !v.is_finite()) {
                break 'flight (Status::NonFinite, format!("non-finite state at t = {t1} s"));
            }
            let ev1 = dynamics.event_values(&run.mode, &y1);
            // Apex: the vertical velocity turns from up to down inside the step.
            if ev.vd_mps < 0.0 && ev1.vd_mps >= 0.0 {
                let mode = run.mode;
                let f = |tt: f64| dynamics.event_values(&mode, &stepper.dense(tt)).vd_mps;
                if let Some(ta) = find_root(f, t0, ev.vd_mps, t1, ev1.vd_mps, 1e-12) {
                    let alt = dynamics.event_values(&mode, &stepper.dense(ta)).alt_m;
                    if raise_peak(&mut run.summary.apex_alt_m, alt) {
                        run.summary.apex_time_s = ta;
                    }
                }
            }
            // Earliest state crossing inside (t0, t1].
            run.crossing_values(&ev1, &mut crossings_new);
            let mut first: Option<(Crossing, f64)> = None;
            for &(c, g1) in &crossings_new {
                let Some(&(_, g0)) = crossings.iter().find(|(c0, _)| *c0 == c) else {
                    continue;
                };
                if g0 > 0.0 && g1 <= 0.0 {
                    let mode = run.mode;
                    let f = |tt: f64| {
                        let e = dynamics.event_values(&mode, &stepper.dense(tt));
                        run.value_of(c, &e)
                    };
                    let tol = 1e-12 * t1.abs().max(1.0);
                    let tc = find_root(f, t0, g0, t1, g1, tol).unwrap_or(t1);
                    if first.is_none_or(|(_, tf)| tc < tf) {
                        first = Some((c, tc));
                    }
                }
            }
            match first {
                Some((c, tc)) => {
                    run.record_grid(&stepper, tc);
                    let yc = stepper.dense(tc);
                    t = tc;
                    // The loads just before the event end this stretch's samples (and may
                    // close a peak bracket opened at t0).
                    let loads = dynamics.derivative_with_loads(&run.mode, tc, &yc).1;
                    run.summary.n_rhs_peaks += 1;
                    if opts.refine_peaks {
                        run.summary.n_rhs_peaks += run.track_step_end(&stepper, tc, &loads);
                    }
                    if let Err(m) = run.close_stretch(&stepper, t0, tc, &yc, &loads) {
                        y = yc;
                        break 'flight (Status::EnergyGain, m);
                    }
                    match c {
                        Crossing::Impact => {
                            let obs = run.push_recorded_event("impact", tc, &yc);
                            let s = &mut run.summary;
                            let v = obs.velocity_ned_mps;
                            let vh = v[0].hypot(v[1]);
                            s.impact_time_s = tc;
                            s.impact_downrange_m = obs.position_m[0];
                            s.impact_crossrange_m = obs.position_m[1];
                            s.impact_lat_deg = obs.lat_rad.to_degrees();
                            s.impact_lon_deg = obs.lon_rad.to_degrees();
                            s.impact_speed_mps = (vh * vh + v[2] * v[2]).sqrt();
                            s.impact_path_angle_deg = v[2].atan2(vh).to_degrees();
                            s.impact_theta_deg = obs.euler_rad[0].to_degrees();
                            s.impact_psi_deg = obs.euler_rad[1].to_degrees();
                            s.impact_phi_deg = obs.euler_rad[2].to_degrees();
                            let [heading, pitch, bank] = obs.heading_pitch_bank_rad;
                            s.impact_heading_deg = heading.to_degrees();
                            s.impact_pitch_deg = pitch.to_degrees();
                            s.impact_bank_deg = bank.to_degrees();
                            s.impact_alpha_total_deg = obs.alpha_total_rad.to_degrees();
                            let unfired = |stretch_only: bool| -> Vec<&str> {
                                model
                                    .events
                                    .iter()
                                    .zip(&run.fired_at)
                                    .filter(|(e, fired)| {
                                        fired.is_none()
                                            && (!stretch_only
                                                || matches!(e.action, Action::LineStretch(_)))
                                    })
                                    .map(|(e, _)| e.name.as_str())
                                    .collect()
                            };
                            if !unfired(true).is_empty() {
                                break 'flight (
                                    Status::EarlyImpact,
                                    format!(
                                        "impact at t = {tc:.4} s before a declared line stretch \
                                         fired; events that did not fire: {}",
                                        unfired(false).join(", ")
                                    ),
                                );
                            }
                            break 'flight (Status::Impact, String::new());
                        }
                        Crossing::CanopyReversed => {
                            y = yc;
                            run.push_recorded_event("canopy_reversed", tc, &yc);
                            let cos_alpha = dynamics.event_values(&run.mode, &yc).canopy_cos_alpha;
                            let stage = run
                                .mode
                                .canopy
                                .map_or("", |cm| model.stages[cm.stage].name.as_str());
                            break 'flight (
                                Status::CanopyReversed,
                                format!(
                                    "canopy `{stage}` reached a total angle of attack of {:.1} \
                                     deg at t = {tc:.4} s, past end.max_canopy_alpha_deg (the \
                                     air meets the canopy from behind)",
                                    cos_alpha.clamp(-1.0, 1.0).acos().to_degrees()
                                ),
                            );
                        }
                        Crossing::SwingLimit => {
                            y = yc; // the end sample below is at (tc, yc)
                            let obs = run.push_recorded_event("canopy_swing_limit", tc, &yc);
                            break 'flight (
                                Status::CanopySwingLimit,
                                format!(
                                    "canopy swung {:.1} deg from trailing at t = {tc:.4} s, \
                                     past end.max_canopy_swing_deg{}",
                                    obs.swing_rad.to_degrees(),
                                    match model.kind {
                                        ModelKind::NineDof => {
                                            " (the 9-DOF gamma2/gamma3 form is singular at 90 deg)"
                                        }
                                        ModelKind::TwelveDof => "",
                                    }
                                ),
                            );
                        }
                        Crossing::User(i) => match run.fire(Some(i), tc, &yc) {
                            Ok(yn) => {
                                y = yn;
                                // Events due at the same instant (zero-delay chains).
                                if let Err((s, m)) = run.fire_due(tc, &mut y) {
                                    break 'flight (s, m);
                                }
                                stepper.reset(tc, y);
                            }
                            Err((s, m)) => break 'flight (s, m),
                        },
                    }
                }
                None => {
                    run.record_grid(&stepper, t1);
                    t = t1;
                    y = y1;
                    let loads = match last {
                        Some((tl, l)) if tl == t1 => l,
                        _ => dynamics.derivative_with_loads(&run.mode, t1, &y1).1,
                    };
                    run.summary.n_rhs_peaks += run.track_step_end(&stepper, t1, &loads);
                    if let Err(m) = run.close_stretch(&stepper, t0, t1, &y1, &loads) {
                        break 'flight (Status::EnergyGain, m);
                    }
                    if run.opts.output == OutputMode::Steps {
                        let obs = dynamics.observe(&run.mode, t1, &y1);
                        run.record(t1, &y1, obs);
                    }
                    if t1 >= deadline {
                        match run.fire_due(t1, &mut y) {
                            Ok(true) => stepper.reset(t1, y),
                            Ok(false) => {}
                            Err((s, m)) => break 'flight (s, m),
                        }
                    }
                    if t1 >= model.t_max_s {
                        break 'flight (
                            Status::TimeLimit,
                            format!("no impact before end.t_max_s = {} s", model.t_max_s),
                        );
                    }
                }
            }
            if run.events.len() == n_events_before && y == y1 {
                // Nothing fired: the step end's values are the next step's start values.
                ev = ev1;
                std::mem::swap(&mut crossings, &mut crossings_new);
            } else {
                ev = dynamics.event_values(&run.mode, &y);
                run.crossing_values(&ev, &mut crossings);
            }
        }
    };
    if !matches!(status, Status::Impact | Status::EarlyImpact) {
        let obs = run.observe_and_track(t, &y);
        if !matches!(status, Status::CanopySwingLimit | Status::CanopyReversed) {
            run.push_event(status.name().into(), status.name().into(), t, &y);
            run.record(t, &y, obs);
        }
    }
    let c = stepper.counters();
    run.summary.n_rhs = c.n_rhs + run.summary.n_rhs_peaks;
    run.summary.end_time_s = t;
    run.summary.warnings.extend(run.clamps.warnings());
    run.summary.warnings.extend(run.roll_control.warning());
    run.summary.energy_rise = if run.audit.is_on() {
        run.audit.worst_rise
    } else {
        f64::NAN
    };
    Ok(SimResult {
        status,
        message,
        summary: run.summary,
        events: run.events,
        recording: run.recording,
    })
}

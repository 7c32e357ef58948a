//! The runner: one trajectory from release to its end. It steps the integrator up to the
//! next deadline, looks for the earliest state crossing inside each step, ends each stretch
//! between events (table record, energy audit), fires the events and restarts the integrator
//! after each discontinuity. A whole trajectory runs here without returning to Python.

use std::cell::Cell;
use std::ops::ControlFlow;

use nalgebra::SVector;

use crate::dynamics::{Dynamics, EnergyBudget, EventValues, Loads, Mode, Staging};
use crate::error::{CoreError, CoreResult};
use crate::integrator::{all_finite, Stepper};
use crate::mission::audit::{ClampRecord, EnergyAudit, RollControlRecord};
use crate::mission::events::crossing::{Crossing, CrossingValues};
use crate::mission::events::deploy::PackDue;
use crate::mission::events::kinks::KinkMemory;
use crate::mission::peaks::RaisedPeaks;
use crate::mission::{
    End, FiredEvent, OutputMode, Recording, SimOptions, SimResult, Status, Summary,
};
use crate::model::{Action, Model, Quantity, Trigger};

/// What the runner needs of a model: its equations of motion, its staging and its energy
/// budget (for the audit).
pub trait FlightModel<const N: usize>: Dynamics<N> + Staging<N> + EnergyBudget<N> {}

impl<const N: usize, D: Dynamics<N> + Staging<N> + EnergyBudget<N>> FlightModel<N> for D {}

/// One trajectory in flight: the model, the mode, the event schedule's state and everything
/// the result collects.
pub(super) struct Runner<'a, const N: usize, D: FlightModel<N>> {
    pub(super) dynamics: &'a D,
    pub(super) model: &'a Model,
    pub(super) opts: SimOptions,
    pub(super) mode: Mode,
    /// When each user event fired (None: not yet).
    pub(super) fired_at: Vec<Option<f64>>,
    pub(super) events: Vec<FiredEvent>,
    pub(super) summary: Summary,
    pub(super) recording: Option<Recording>,
    /// Index of the next sample of the uniform output grid.
    pub(super) next_out_index: u64,
    pub(super) raised: RaisedPeaks<N>,
    pub(super) audit: EnergyAudit,
    clamps: ClampRecord,
    roll_control: RollControlRecord,
    /// Stages whose riser broke (failure `riser_break`), and whether roll control failed.
    pub(super) broken: Vec<bool>,
    pub(super) roll_control_failed: bool,
    /// RHS evaluations spent on riser forces for `riser_break` (counted in `n_rhs_peaks`).
    pub(super) failure_rhs: Cell<u64>,
    /// A deployment's line stretch scheduled from the closed form (`events::deploy`).
    pub(super) pack_due: Option<PackDue>,
    /// The end of the flown snatch's window (NaN: none open).
    pub(super) snatch_end_s: f64,
    /// The last inflation breakpoint found (`next_inflation_kink`).
    pub(super) kinks: KinkMemory,
    /// The user events with a crossing trigger (`crossing_values`).
    pub(super) crossing_events: Vec<usize>,
    /// Whether a crossing trigger watches the forebody's speed or dynamic pressure (else
    /// the watched values leave them out: `Dynamics::watched_values`).
    pub(super) watch_air_data: bool,
}

/// The RHS of a step: the model's derivative, keeping the time and loads of its last
/// evaluation at a trial's end point (`Rhs::eval_end`; NaN: none yet). Only those are kept:
/// the other stages' loads are not copied out.
struct StepRhs<'a, const N: usize, D: FlightModel<N>> {
    dynamics: &'a D,
    mode: &'a Mode,
    last_t: f64,
    last_loads: Loads,
}

impl<const N: usize, D: FlightModel<N>> crate::integrator::Rhs<N> for StepRhs<'_, N, D> {
    #[inline]
    fn eval(&mut self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self.dynamics.derivative_with_loads(self.mode, t, y).0
    }

    #[inline]
    fn eval_end(&mut self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        // The time stored before the call and the loads taken from its result as it stands:
        // one copy of the loads (a destructured pair, set after the call, copied twice).
        self.last_t = t;
        let out = self.dynamics.derivative_with_loads(self.mode, t, y);
        self.last_loads = out.1;
        out.0
    }
}

/// Whether `a == b` component by component (as nalgebra's `==`), without an early exit and
/// over the slices, so that the compares vectorise (nalgebra's `==` walks its strided
/// iterator: ~500 instructions a step for 19 components).
#[inline]
fn same_state<const N: usize>(a: &SVector<f64, N>, b: &SVector<f64, N>) -> bool {
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .fold(true, |same, (x, y)| same & (x == y))
}

/// Flies one trajectory. Configuration errors (bad integrator settings) are `Err`; every way a
/// flight can end, including failures, is a `Status` in the result.
pub fn simulate<const N: usize, D: FlightModel<N>>(
    dynamics: &D,
    opts: &SimOptions,
) -> CoreResult<SimResult> {
    if let OutputMode::Interval(dt) = opts.output {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CoreError::value("dt_out", dt, "must be finite and > 0"));
        }
    }
    let y0 = dynamics.initial_state();
    let mut stepper = Stepper::new(opts.method, 0.0, y0)?
        .with_atol_scale(&dynamics.state_scale())?
        .with_turn_pairs(D::TURN_PAIRS)?;
    stepper.set_norm_len(dynamics.live_len(&Mode::at_release(dynamics.model())));
    let mut run = Runner::new(dynamics, opts, &y0);
    let (mut t, mut y) = (0.0, y0);
    run.push_recorded_event("release", 0.0, &y0);
    run.next_out_index = 1;
    let (status, message) = run.fly(&mut stepper, &mut t, &mut y)?;
    Ok(run.finish(&stepper, status, message, t, &y))
}

impl<'a, const N: usize, D: FlightModel<N>> Runner<'a, N, D> {
    fn new(dynamics: &'a D, opts: &SimOptions, y0: &SVector<f64, N>) -> Self {
        let model = dynamics.model();
        Runner {
            dynamics,
            model,
            opts: *opts,
            mode: Mode::at_release(model),
            fired_at: vec![None; model.events.len()],
            events: Vec::new(),
            summary: Summary::at_release(model),
            recording: Recording::for_output(opts.output, model.t_max_s, N),
            next_out_index: 0,
            raised: RaisedPeaks::none(),
            audit: EnergyAudit::new(model.energy_tolerance, 0.0, || {
                dynamics.energy(&Mode::at_release(model), 0.0, y0)
            }),
            clamps: ClampRecord::new(model),
            roll_control: RollControlRecord::default(),
            broken: vec![false; model.stages.len()],
            roll_control_failed: false,
            failure_rhs: Cell::new(0),
            pack_due: None,
            snatch_end_s: f64::NAN,
            kinks: KinkMemory::default(),
            crossing_events: model
                .events
                .iter()
                .enumerate()
                .filter(|(_, e)| matches!(e.trigger, Trigger::Crossing { .. }))
                .map(|(i, _)| i)
                .collect(),
            watch_air_data: model.events.iter().any(|e| {
                matches!(
                    e.trigger,
                    Trigger::Crossing {
                        quantity: Quantity::Speed | Quantity::DynamicPressure,
                        ..
                    }
                )
            }),
        }
    }

    /// Flies from (t, y) to the end, keeping (t, y) at the last state reached (the end
    /// sample's); returns how the flight ended, or `Err(Cancelled)`.
    fn fly(
        &mut self,
        stepper: &mut Stepper<N>,
        t: &mut f64,
        y: &mut SVector<f64, N>,
    ) -> CoreResult<End> {
        if let Err(end) = self.fire_due_and_restart(stepper, *t, y) {
            return Ok(end);
        }
        let mut crossings: CrossingValues = Vec::with_capacity(8);
        let mut crossings_new: CrossingValues = Vec::with_capacity(8);
        let mut ev = self.watched_values(y);
        let riser = self.riser_break_value(&self.mode, *t, y, None);
        // The risers slack at the step's start (`crossing_values`).
        let mut slack = self.crossing_values(&ev, riser, y, &mut crossings);
        loop {
            if let Some(end) = self.out_of_budget()? {
                return Ok(end);
            }
            self.mode.slack_risers = slack;
            let deadline = self.next_deadline(*t);
            let last = match self.take_step(stepper, deadline) {
                Ok(last) => last,
                Err(end) => return Ok(end),
            };
            self.summary.n_steps += 1;
            let n_events_before = self.events.len();
            let y1 = *stepper.y();
            if !all_finite(&y1) {
                let t1 = stepper.t();
                return Ok((Status::NonFinite, format!("non-finite state at t = {t1} s")));
            }
            let ev1 = self.watched_values(&y1);
            self.locate_apex(stepper, &ev, &ev1);
            let riser = self.riser_break_value(&self.mode, stepper.t(), &y1, last.as_ref());
            let slack_new = self.crossing_values(&ev1, riser, &y1, &mut crossings_new);
            let flow = match self.first_crossing(stepper, &crossings, &crossings_new) {
                Some((c, tc)) => {
                    *t = tc;
                    self.at_crossing(stepper, c, tc, y)
                }
                None => self.at_step_end(stepper, deadline, last, &y1, t, y),
            };
            if let ControlFlow::Break(end) = flow {
                return Ok(end);
            }
            if self.events.len() == n_events_before && same_state(y, &y1) {
                // Nothing fired: the step end's values are the next step's start values.
                ev = ev1;
                std::mem::swap(&mut crossings, &mut crossings_new);
                slack = slack_new;
            } else {
                ev = self.watched_values(y);
                let riser = self.riser_break_value(&self.mode, *t, y, None);
                slack = self.crossing_values(&ev, riser, y, &mut crossings);
            }
        }
    }

    /// The values the crossings watch at y in the current mode (the forebody's air data
    /// only if a trigger reads it).
    pub(super) fn watched_values(&self, y: &SVector<f64, N>) -> EventValues {
        self.dynamics
            .watched_values(&self.mode, y, self.watch_air_data)
    }

    /// `Err(Cancelled)` once a cancel is requested (if watched); the step-limit end once the
    /// steps are used up.
    fn out_of_budget(&self) -> CoreResult<Option<End>> {
        if self.opts.watch_cancel && crate::mc::batch::cancel_requested() {
            return Err(CoreError::Cancelled);
        }
        let max_steps = self.model.max_steps.min(self.opts.max_steps);
        if self.summary.n_steps >= max_steps {
            return Ok(Some((
                Status::StepLimit,
                format!("more than {max_steps} integrator steps (end.max_steps)"),
            )));
        }
        Ok(None)
    }

    /// One accepted step towards `deadline`; returns the loads of the RHS's last evaluation
    /// with its time, or how the flight ends if the integrator fails.
    fn take_step(
        &self,
        stepper: &mut Stepper<N>,
        deadline: f64,
    ) -> Result<Option<(f64, Loads)>, End> {
        // The RHS remembers its last evaluation at a trial's end point: DOPRI5's FSAL stage
        // (and RK4's Hermite end derivative) is evaluated at the accepted point, so the
        // step-end loads come free instead of from another evaluation. (`Stepper::step`
        // guarantees its last evaluation of a successful step is an `eval_end` at the
        // accepted point, so the time is enough to recognise it.)
        let mut rhs = StepRhs {
            dynamics: self.dynamics,
            mode: &self.mode,
            last_t: f64::NAN,
            last_loads: Loads::default(),
        };
        let result = stepper.step(&mut rhs, deadline);
        let last = (!rhs.last_t.is_nan()).then_some((rhs.last_t, rhs.last_loads));
        match result {
            Ok(()) => Ok(last),
            Err(e) => {
                let status = match e {
                    CoreError::Integration {
                        non_finite: true, ..
                    } => Status::NonFinite,
                    _ => Status::IntegratorFailure,
                };
                Err((status, e.to_string()))
            }
        }
    }

    /// The crossing `c` at tc inside the last step: the stretch ends just before it, then the
    /// flight ends there (a limit, the impact) or the user event fires, with any events due
    /// at the same instant, and the integrator restarts. `y` becomes the state after it.
    fn at_crossing(
        &mut self,
        stepper: &mut Stepper<N>,
        c: Crossing,
        tc: f64,
        y: &mut SVector<f64, N>,
    ) -> ControlFlow<End> {
        self.record_grid(stepper, tc);
        let yc = stepper.dense(tc);
        // The loads just before the event end this stretch's samples (and may close a peak
        // bracket opened at t0).
        let loads = self.dynamics.derivative_with_loads(&self.mode, tc, &yc).1;
        self.summary.n_rhs_peaks += 1;
        if self.opts.refine_peaks {
            self.summary.n_rhs_peaks += self.track_step_end(stepper, tc, &loads);
        }
        if let Err(m) = self.close_stretch(stepper, tc, &yc, &loads) {
            *y = yc;
            return ControlFlow::Break((Status::EnergyGain, m));
        }
        match c {
            Crossing::Impact => ControlFlow::Break(self.impact(tc, &yc)),
            Crossing::CanopyReversed => {
                *y = yc;
                ControlFlow::Break(self.canopy_reversed(tc, &yc))
            }
            Crossing::SwingLimit => {
                *y = yc; // the end sample is at (tc, yc)
                ControlFlow::Break(self.swing_limit(tc, &yc))
            }
            Crossing::RiserBreak => {
                let Some(s) = self.mode.canopy.map(|cm| cm.stage) else {
                    return ControlFlow::Continue(());
                };
                self.continue_after(stepper, tc, y, |run| {
                    let name = format!("riser_break_{}", run.model.stages[s].name);
                    run.fire_action(name, Action::RiserBreak(s), tc, &yc)
                })
            }
            Crossing::User(i) => {
                self.continue_after(stepper, tc, y, |run| run.fire(Some(i), tc, &yc))
            }
            Crossing::PackStretch => {
                let Some(s) = self.mode.deploying else {
                    return ControlFlow::Continue(());
                };
                self.continue_after(stepper, tc, y, |run| run.fire_pack_stretch(s, tc, &yc))
            }
            // Nothing fires; the integrator restarts where the tension jumps.
            Crossing::RiserTaut(_) => self.continue_after(stepper, tc, y, |_| Ok(yc)),
        }
    }

    /// Fires `fire` at tc (an event at a crossing), then the events due at the same instant
    /// (zero-delay chains), and restarts the integrator there; `y` becomes the state after.
    fn continue_after(
        &mut self,
        stepper: &mut Stepper<N>,
        tc: f64,
        y: &mut SVector<f64, N>,
        fire: impl FnOnce(&mut Self) -> Result<SVector<f64, N>, End>,
    ) -> ControlFlow<End> {
        match fire(self) {
            Ok(yn) => {
                *y = yn;
                // Events due at the same instant (zero-delay chains).
                if let Err(end) = self.fire_due(tc, y) {
                    return ControlFlow::Break(end);
                }
                stepper.reset(tc, *y);
                stepper.set_norm_len(self.dynamics.live_len(&self.mode));
                ControlFlow::Continue(())
            }
            Err(end) => ControlFlow::Break(end),
        }
    }

    /// The last step ends at `y1` with no crossing inside: its sample (the loads of the RHS's
    /// `last` evaluation if it was at the step end), the events due at the `deadline`, the
    /// time limit. (t, y) become the step end's (or the state after the events).
    fn at_step_end(
        &mut self,
        stepper: &mut Stepper<N>,
        deadline: f64,
        last: Option<(f64, Loads)>,
        y1: &SVector<f64, N>,
        t: &mut f64,
        y: &mut SVector<f64, N>,
    ) -> ControlFlow<End> {
        let t1 = stepper.t();
        self.record_grid(stepper, t1);
        *t = t1;
        *y = *y1;
        let loads = match last {
            Some((tl, l)) if tl == t1 => l,
            _ => self.dynamics.derivative_with_loads(&self.mode, t1, y1).1,
        };
        self.summary.n_rhs_peaks += self.track_step_end(stepper, t1, &loads);
        if let Err(m) = self.close_stretch(stepper, t1, y1, &loads) {
            return ControlFlow::Break((Status::EnergyGain, m));
        }
        if self.opts.output == OutputMode::Steps {
            let obs = self.dynamics.observe(&self.mode, t1, y1);
            self.record(t1, y1, obs);
        }
        if t1 >= deadline {
            if let Err(end) = self.fire_due_and_restart(stepper, t1, y) {
                return ControlFlow::Break(end);
            }
        }
        if t1 >= self.model.t_max_s {
            return ControlFlow::Break((
                Status::TimeLimit,
                format!("no impact before end.t_max_s = {} s", self.model.t_max_s),
            ));
        }
        ControlFlow::Continue(())
    }

    /// Fires the events due at t, restarting the integrator there if any fired.
    fn fire_due_and_restart(
        &mut self,
        stepper: &mut Stepper<N>,
        t: f64,
        y: &mut SVector<f64, N>,
    ) -> Result<(), End> {
        if self.fire_due(t, y)? {
            stepper.reset(t, *y);
            stepper.set_norm_len(self.dynamics.live_len(&self.mode));
        }
        Ok(())
    }

    /// Ends the stretch `[t0, t]` of the flight (t0: the stepper's last step's start) at the
    /// state `y` with its `loads`: records the table lookups outside their grids and runs the
    /// energy audit through t (Err: the energy rose, the message).
    fn close_stretch(
        &mut self,
        stepper: &Stepper<N>,
        t: f64,
        y: &SVector<f64, N>,
        loads: &Loads,
    ) -> Result<(), String> {
        let (dynamics, model) = (self.dynamics, self.model);
        let t0 = stepper.t_prev();
        let stage = self.mode.canopy.map(|cm| cm.stage);
        self.clamps.observe(model, stage, t - t0, loads);
        if self.mode.roll_control {
            // Against the inertial vertical: on a rotating Earth the local one is within a
            // fraction of a degree of it over a flight's minutes and kilometres.
            if let Some(pitch) = dynamics.body_pitch_rad(y) {
                self.roll_control.observe(t - t0, pitch.to_degrees());
            }
        }
        if self.audit.is_on() {
            let terms = dynamics.energy(&self.mode, t, y);
            let mode = &self.mode;
            let interior = |tt: f64| dynamics.air_exchange(mode, tt, &stepper.dense(tt));
            let wind = model.env.wind.as_ref();
            self.audit.advance_through(t, terms, wind, interior)?;
        }
        Ok(())
    }

    /// The result of the flight that ended at (t, y) with `status`: the end sample (unless
    /// the ending logged its own), the cost counters, the records' warnings.
    fn finish(
        mut self,
        stepper: &Stepper<N>,
        status: Status,
        message: String,
        t: f64,
        y: &SVector<f64, N>,
    ) -> SimResult {
        if !matches!(status, Status::Impact | Status::EarlyImpact) {
            let obs = self.observe_and_track(t, y);
            if !matches!(status, Status::CanopySwingLimit | Status::CanopyReversed) {
                self.push_event(status.name().into(), status.name().into(), t, y);
                self.record(t, y, obs);
            }
        }
        let c = stepper.counters();
        self.summary.n_rhs_peaks += self.failure_rhs.get();
        self.summary.n_rhs = c.n_rhs + self.summary.n_rhs_peaks;
        self.summary.close_margins(self.model);
        self.summary.close_riser_compression(self.model);
        self.summary.end_time_s = t;
        self.summary.warnings.extend(self.clamps.warnings());
        self.summary.warnings.extend(self.roll_control.warning());
        self.summary.energy_rise = if self.audit.is_on() {
            self.audit.worst_rise
        } else {
            f64::NAN
        };
        SimResult {
            status,
            message,
            summary: self.summary,
            events: self.events,
            recording: self.recording,
        }
    }
}

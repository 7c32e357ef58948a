//! What a trajectory records on the way: the time-history samples (every step, or a uniform
//! grid from the dense output) and the log of the events that fired.

use nalgebra::SVector;

use crate::dynamics::Observation;
use crate::integrator::Stepper;
use crate::mission::runner::{FlightModel, Runner};
use crate::mission::{FiredEvent, OutputMode};

/// Output samples: time, observation and the raw state at each.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    pub t_s: Vec<f64>,
    pub obs: Vec<Observation>,
    pub states: Vec<f64>,
    pub n_state: usize,
}

impl Recording {
    /// An empty recording for `output` (None: summary only), with room for the rows up front
    /// (bounded: a long t_max_s may end much earlier), so that it does not copy itself as it
    /// grows.
    pub(super) fn for_output(output: OutputMode, t_max_s: f64, n_state: usize) -> Option<Self> {
        let rows = match output {
            OutputMode::Interval(dt) => ((t_max_s / dt) as usize).saturating_add(64),
            _ => 1024,
        }
        .min(1 << 14);
        match output {
            OutputMode::None => None,
            _ => Some(Recording {
                t_s: Vec::with_capacity(rows),
                obs: Vec::with_capacity(rows),
                states: Vec::with_capacity(rows * n_state),
                n_state,
            }),
        }
    }
}

impl<const N: usize, D: FlightModel<N>> Runner<'_, N, D> {
    pub(super) fn record(&mut self, t: f64, y: &SVector<f64, N>, obs: Observation) {
        if let Some(rec) = self.recording.as_mut() {
            rec.t_s.push(t);
            rec.obs.push(obs);
            rec.states.extend(y.iter());
        }
    }

    /// Records the uniform output grid inside (t0, t1] from the stepper's dense output.
    pub(super) fn record_grid(&mut self, stepper: &Stepper<N>, t1: f64) {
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

    /// Logs an event at t with the state after it (its sample tracked for the peaks).
    pub(super) fn push_event(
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
    pub(super) fn push_recorded_event(
        &mut self,
        kind: &str,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Observation {
        let obs = self.push_event(kind.into(), kind.into(), t, y);
        self.record(t, y, obs);
        obs
    }
}

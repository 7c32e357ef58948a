//! State crossings: what is watched (the impact, the canopy limits, the unfired user crossing
//! triggers, a riser's rated strength under failure mode `riser_break`, a slack elastic riser
//! going taut), the value whose sign change marks each, and the search for the earliest one
//! inside a step, root-found on the dense output.

use nalgebra::SVector;

use crate::dynamics::cluster::MAX_CANOPIES;
use crate::dynamics::{EventValues, Loads, Mode};
use crate::integrator::{find_root, Stepper};
use crate::mission::runner::{FlightModel, Runner};
use crate::model::{Quantity, Trigger};

/// Something found inside a step that interrupts it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::mission) enum Crossing {
    Impact,
    SwingLimit,
    CanopyReversed,
    User(usize),
    /// The attached stage's riser force reaches its rated strength (`riser_break`).
    RiserBreak,
    /// The lines of a deploying pack reach their length (`events::deploy`).
    PackStretch,
    /// Elastic riser i (`Dynamics::riser_slack_m`) goes from slack to taut: nothing fires,
    /// but the integrator restarts there, where its tension jumps.
    RiserTaut(usize),
}

/// The watched crossings with their values (positive before each fires).
pub(in crate::mission) type CrossingValues = Vec<(Crossing, f64)>;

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

impl<const N: usize, D: FlightModel<N>> Runner<'_, N, D> {
    /// The rated strength less the riser force of the attached stage at (t, y) in `mode`
    /// when its riser can break (`riser_break`; None otherwise): from `loads` if given (the
    /// RHS's own at t), else from one more RHS evaluation.
    pub(in crate::mission) fn riser_break_value(
        &self,
        mode: &Mode,
        t: f64,
        y: &SVector<f64, N>,
        loads: Option<&(f64, Loads)>,
    ) -> Option<f64> {
        let cm = mode.canopy?;
        let rated = self.model.failures.stages[cm.stage].riser_break_n?;
        let force = match loads {
            Some((tl, l)) if *tl == t => l.riser_force_n,
            _ => {
                self.failure_rhs.set(self.failure_rhs.get() + 1);
                self.dynamics
                    .derivative_with_loads(mode, t, y)
                    .1
                    .riser_force_n
            }
        };
        Some(rated - force)
    }

    /// Each elastic riser's slack at (mode, y) (`Dynamics::riser_slack_m`).
    fn riser_slack(&self, mode: &Mode, y: &SVector<f64, N>) -> ([f64; MAX_CANOPIES], usize) {
        let mut slack = [0.0; MAX_CANOPIES];
        let n = self.dynamics.riser_slack_m(mode, y, &mut slack);
        (slack, n)
    }

    /// The crossings watched now (impact always; the swing limit with a canopy attached;
    /// unfired user crossing triggers; a riser that can break, `riser`: its
    /// [`Runner::riser_break_value`]; each elastic riser's slack at `y`) with their values,
    /// via `value_of`. Returns the risers slack at `y` (bit i: riser i), what
    /// [`slack_risers`] reads from the list, found here on the way.
    pub(in crate::mission) fn crossing_values(
        &self,
        ev: &EventValues,
        riser: Option<f64>,
        y: &SVector<f64, N>,
        out: &mut CrossingValues,
    ) -> u8 {
        out.clear();
        if let Some(v) = riser {
            out.push((Crossing::RiserBreak, v));
        }
        out.push((Crossing::Impact, self.value_of(Crossing::Impact, ev)));
        if self.mode.canopy.is_some() {
            for c in [Crossing::SwingLimit, Crossing::CanopyReversed] {
                out.push((c, self.value_of(c, ev)));
            }
        }
        if self.mode.deploying.is_some() {
            out.push((Crossing::PackStretch, ev.pack_slack_m));
        }
        let (slack, n) = self.riser_slack(&self.mode, y);
        let mut slack_bits = 0;
        for (i, &s) in slack.iter().enumerate().take(n) {
            out.push((Crossing::RiserTaut(i), s));
            if s > 0.0 {
                slack_bits |= 1 << i;
            }
        }
        for &i in &self.crossing_events {
            if self.fired_at[i].is_none() {
                out.push((Crossing::User(i), self.value_of(Crossing::User(i), ev)));
            }
        }
        debug_assert_eq!(slack_bits, slack_risers(out));
        slack_bits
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
            Crossing::RiserBreak => f64::NAN, // from the loads: `riser_break_value`
            Crossing::RiserTaut(_) => f64::NAN, // from the state: `riser_slack`
            Crossing::PackStretch => ev.pack_slack_m,
        }
    }

    /// The earliest crossing inside the stepper's last step (t0, t1], from the watched values
    /// at its start (`before`) and its end (`after`), and its time.
    pub(in crate::mission) fn first_crossing(
        &self,
        stepper: &Stepper<N>,
        before: &CrossingValues,
        after: &CrossingValues,
    ) -> Option<(Crossing, f64)> {
        let (t0, t1) = (stepper.t_prev(), stepper.t());
        let mut first: Option<(Crossing, f64)> = None;
        for (k, &(c, g1)) in after.iter().enumerate() {
            // Both lists are usually built in one mode, in the same order: look at the same
            // place first.
            let g0 = match before.get(k) {
                Some(&(c0, g0)) if c0 == c => g0,
                _ => match before.iter().find(|(c0, _)| *c0 == c) {
                    Some(&(_, g0)) => g0,
                    None => continue,
                },
            };
            if g0 > 0.0 && g1 <= 0.0 {
                let mode = self.mode;
                let f = |tt: f64| {
                    let y = stepper.dense(tt);
                    match c {
                        Crossing::RiserBreak => self
                            .riser_break_value(&mode, tt, &y, None)
                            .unwrap_or(f64::NAN),
                        Crossing::RiserTaut(i) => self.riser_slack(&mode, &y).0[i],
                        _ => {
                            let e = self.dynamics.watched_values(&mode, &y, self.watch_air_data);
                            self.value_of(c, &e)
                        }
                    }
                };
                let tol = 1e-12 * t1.abs().max(1.0);
                let mut tc = find_root(&f, t0, g0, t1, g1, tol).unwrap_or(t1);
                if matches!(c, Crossing::RiserTaut(_)) {
                    // Restart where the riser is taut, or the next step would start slack
                    // and find the same crossing again at its start.
                    tc = taut_side(f, tc, t1, tol);
                }
                if first.is_none_or(|(_, tf)| tc < tf) {
                    first = Some((c, tc));
                }
            }
        }
        first
    }
}

/// The risers slack at a step's start, from its watched values (`Mode::slack_risers`): a
/// riser exactly at its length counts as taut. (`crossing_values` returns them as it builds
/// the list; this reads them back from it, its check.)
pub(in crate::mission) fn slack_risers(start: &CrossingValues) -> u8 {
    start.iter().fold(0, |bits, &(c, v)| match c {
        Crossing::RiserTaut(i) if v > 0.0 => bits | 1 << i,
        _ => bits,
    })
}

/// The first of tc, tc + tol, tc + 2 tol, tc + 4 tol, ... (at most t1) where `slack` is not
/// positive: Brent's estimate of a root may lie on either side of the sign change.
fn taut_side(slack: impl Fn(f64) -> f64, tc: f64, t1: f64, tol: f64) -> f64 {
    let mut dt = tol;
    let mut t = tc;
    while t < t1 && slack(t) > 0.0 {
        t = (tc + dt).min(t1);
        dt *= 2.0;
    }
    t
}

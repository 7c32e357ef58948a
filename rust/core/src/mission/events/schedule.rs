//! When events fire: the due times of the time-triggered events (and the automatic disreef),
//! the deadlines a step must land on, and firing what is due.

use nalgebra::SVector;

use super::kinks::{kink_margin, PhaseKey};
use crate::dynamics::CanopyMode;
use crate::mission::runner::{FlightModel, Runner};
use crate::mission::End;
use crate::model::{Action, InflationShape, Trigger};

impl<const N: usize, D: FlightModel<N>> Runner<'_, N, D> {
    /// The fire time of user event `i` if it is time-triggered and has not fired (for an
    /// `after_event` trigger: once the event it waits for has fired).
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
        if let Some(c) = &st.cluster {
            return crate::dynamics::cluster::disreef_due(c, &cm);
        }
        st.reefing
            .get(cm.phase)?
            .disreef_after_s
            .map(|d| cm.t_line_stretch_s + d)
    }

    /// The next breakpoint of the attached canopy's inflation history after `t`: the drag
    /// area is piecewise linear in time there, a kink in the RHS that a step straddling it
    /// would resolve only by rejections. Landing a step on it costs nothing (the state and
    /// the derivative are continuous, so no restart).
    /// (Asked at every step with t rising: the answer found for the phase is remembered,
    /// `kinks::KinkMemory`, while it still holds.)
    pub(in crate::mission) fn next_inflation_kink(&self, t: f64) -> Option<f64> {
        // By reference: a copy of the canopy mode (its cluster phases included) cost more
        // than the remembered answer.
        let cm = self.mode.canopy.as_ref()?;
        let stage = &self.model.stages[cm.stage];
        if let Some(c) = &stage.cluster {
            return crate::dynamics::cluster::next_kink(c, cm, t);
        }
        self.kinks
            .get(PhaseKey::of(cm), t, || self.inflation_kink_after(cm, t))
    }

    /// The search of [`Runner::next_inflation_kink`] for a single canopy's phase `cm`: it
    /// reads only what [`PhaseKey`] holds of the mode.
    fn inflation_kink_after(&self, cm: &CanopyMode, t: f64) -> Option<f64> {
        let stage = &self.model.stages[cm.stage];
        let cpas;
        let (grid, t_unit) = match &stage.inflation {
            InflationShape::Tau { shape, .. } => (shape.x(), cm.t_fill_s),
            InflationShape::Time { shape } => (shape.x(), 1.0),
            InflationShape::Cpas(_) => {
                // The phase's law changes at its peak and at the end of its ramp down.
                let law = stage.cpas_law(cm.phase)?;
                let b = law.breaks(cm.f_start, stage.phase_target(cm.phase), cm.t_fill_s);
                cpas = [b.peak_s, b.end_s];
                (&cpas[..], 1.0)
            }
        };
        // The breakpoint times increase with the grid (t_unit > 0): bisect for the first one
        // ahead of t (by a margin, so that a step never has to be of zero length).
        let at = |x: f64| cm.t_phase_s + x * t_unit;
        let after = kink_margin(t);
        let i = grid.partition_point(|&x| at(x) <= after);
        grid.get(i).map(|&x| at(x))
    }

    /// When roll control fails (failure `roll_control_fails`), if it has not yet.
    fn roll_control_fail_due(&self) -> Option<f64> {
        let t = self.model.failures.roll_control_fails_at_s?;
        (!self.roll_control_failed).then_some(t)
    }

    /// Where the next step must end: the earliest of the time limit, the next inflation
    /// breakpoint, the due user events, the automatic disreef and a roll-control failure.
    pub(in crate::mission) fn next_deadline(&self, t_now: f64) -> f64 {
        let mut t = self.model.t_max_s;
        if let Some(tf) = self.roll_control_fail_due() {
            t = t.min(tf);
        }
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
        if let Some(tp) = self.pack_stretch_due() {
            t = t.min(tp);
        }
        t
    }

    /// Fires user event `i` (or the automatic disreef when `i` is None) at t: applies its
    /// action, restarts the energy audit, logs and records it.
    pub(in crate::mission) fn fire(
        &mut self,
        i: Option<usize>,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, End> {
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
        self.fire_action(name, action, t, y)
    }

    /// Applies `action` at t as the event `name`: restarts the energy audit, logs and records
    /// it (a release that a failure stops is logged as `no_cut_away:<stage>`).
    pub(in crate::mission) fn fire_action(
        &mut self,
        name: String,
        action: Action,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, End> {
        let y_new = self.apply(action, t, y)?;
        if self.audit.is_on() {
            let terms = self.dynamics.energy(&self.mode, t, &y_new);
            self.audit.restart(t, terms);
        }
        let kind = match (action, self.mode.canopy) {
            (Action::Release(s), Some(cm)) if cm.stage == s => {
                format!("no_cut_away:{}", self.model.stages[s].name)
            }
            _ => super::actions::action_kind(self.model, action),
        };
        let obs = self.push_event(name, kind, t, &y_new);
        self.record(t, &y_new, obs);
        Ok(y_new)
    }

    /// Fires every time-triggered event due at exactly t (declaration order, repeating for
    /// zero-delay chains). Returns whether anything fired.
    pub(in crate::mission) fn fire_due(
        &mut self,
        t: f64,
        y: &mut SVector<f64, N>,
    ) -> Result<bool, End> {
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
            if let Some(p) = self.pack_due.filter(|p| p.t_s <= t) {
                *y = self.fire_pack_stretch(p.stage, t, y)?;
                fired_now = true;
            }
            if self.roll_control_fail_due().is_some_and(|tf| tf <= t) {
                let name = "roll_control_fails".to_string();
                *y = self.fire_action(name, Action::RollControlFails, t, y)?;
                fired_now = true;
            }
            if !fired_now {
                return Ok(any);
            }
            any = true;
        }
    }

    /// The names of the user events that have not fired (only the line stretches if
    /// `stretch_only`).
    pub(in crate::mission) fn unfired(&self, stretch_only: bool) -> Vec<&str> {
        self.model
            .events
            .iter()
            .zip(&self.fired_at)
            .filter(|(e, fired)| {
                fired.is_none()
                    && (!stretch_only
                        || matches!(e.action, Action::LineStretch(_) | Action::Deploy(_)))
            })
            .map(|(e, _)| e.name.as_str())
            .collect()
    }
}

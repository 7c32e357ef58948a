//! What events do: the actions that change the flight's mode (and, at a line stretch or a
//! release, its state), refused with a stage-conflict status when they cannot apply; and what
//! the scenario's failures (`[[failures]]`, `compile::failure`) change in them.

use nalgebra::SVector;

use crate::dynamics::{cluster, CanopyMode};
use crate::mission::audit::{Warning, WarningCode};
use crate::mission::runner::{FlightModel, Runner};
use crate::mission::{End, Status};
use crate::model::{Action, Model};

/// The logged kind of an action (`line_stretch:descent`, `roll_control_on`, ...).
pub(super) fn action_kind(model: &Model, a: Action) -> String {
    let s = |i: usize| model.stages[i].name.as_str();
    match a {
        Action::LineStretch(i) => format!("line_stretch:{}", s(i)),
        Action::Deploy(i) => format!("deploy:{}", s(i)),
        Action::Release(i) => format!("release:{}", s(i)),
        Action::Disreef(i) => format!("disreef:{}", s(i)),
        Action::RollControlOn => "roll_control_on".into(),
        Action::RollControlOff => "roll_control_off".into(),
        Action::RiserBreak(i) => format!("riser_break:{}", s(i)),
        Action::RollControlFails => "roll_control_fails".into(),
    }
}

/// A stage-conflict end.
fn conflict(message: String) -> End {
    (Status::StageConflict, message)
}

impl<const N: usize, D: FlightModel<N>> Runner<'_, N, D> {
    /// Applies an action at t; returns the new state or how the flight ends.
    pub(super) fn apply(
        &mut self,
        action: Action,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, End> {
        let model = self.model;
        let name = |s: usize| model.stages[s].name.as_str();
        match action {
            Action::LineStretch(s) => self.line_stretch(s, t, y),
            Action::Deploy(s) => self.deploy(s, t, y),
            // A stage whose riser broke is gone: its release and disreef find nothing to do.
            Action::Release(s) | Action::Disreef(s) if self.broken[s] => Ok(*y),
            Action::Release(s) => match self.mode.canopy {
                Some(cm) if cm.stage == s && model.failures.stages[s].no_cut_away => Ok(*y),
                Some(cm) if cm.stage == s => {
                    self.mode.canopy = None;
                    Ok(self.dynamics.release(y))
                }
                _ => Err(conflict(format!(
                    "release of `{}` at t = {t:.4} s, which is not attached",
                    name(s)
                ))),
            },
            Action::Disreef(s) => match self.mode.canopy {
                Some(cm) if cm.stage == s => {
                    self.disreef(cm, t, y);
                    Ok(*y)
                }
                _ => Err(conflict(format!(
                    "disreef of `{}` at t = {t:.4} s, which is not attached",
                    name(s)
                ))),
            },
            Action::RollControlOn => {
                self.mode.roll_control = !self.roll_control_failed;
                Ok(*y)
            }
            Action::RollControlFails => {
                self.roll_control_failed = true;
                self.mode.roll_control = false;
                Ok(*y)
            }
            Action::RiserBreak(s) => {
                let rated = model.failures.stages[s].riser_break_n.unwrap_or(f64::NAN);
                self.summary.warnings.push(Warning::new(
                    WarningCode::RiserBreak,
                    format!(
                        "the riser of `{}` broke at t = {t:.4} s, its force reaching \
                         rated_strength_n = {rated} N: the stage detached",
                        name(s)
                    ),
                ));
                self.mode.canopy = None;
                self.broken[s] = true;
                Ok(self.dynamics.release(y))
            }
            Action::RollControlOff => {
                self.mode.roll_control = false;
                Ok(*y)
            }
        }
    }

    /// Stage `s`'s canopy appears at t: the forebody sheds its mass, the canopy starts
    /// filling (its fill time from the speed at stretch), the stage's summary notes when.
    fn line_stretch(
        &mut self,
        s: usize,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, End> {
        let model = self.model;
        if let Some(cm) = self.mode.canopy {
            if model.failures.stages[cm.stage].no_cut_away {
                return Err((
                    Status::CutAwayFailed,
                    format!(
                        "line stretch of `{}` at t = {t:.4} s refused: the cut-away of `{}` \
                         failed (failure mode no_cut_away), it is still attached",
                        model.stages[s].name, model.stages[cm.stage].name
                    ),
                ));
            }
            return Err(conflict(format!(
                "line stretch of `{}` at t = {t:.4} s while `{}` is still attached",
                model.stages[s].name, model.stages[cm.stage].name
            )));
        }
        if let Some(end) = self.deploying_conflict(s, t) {
            return Err(end);
        }
        if !self.summary.stages[s].line_stretch_time_s.is_nan() {
            return Err(conflict(format!(
                "stage `{}` was already deployed",
                model.stages[s].name
            )));
        }
        let y_new = self
            .dynamics
            .line_stretch(&self.mode, y, s)
            .map_err(|m| (Status::CanopySwingLimit, m))?;
        let speed = self.dynamics.event_values(&self.mode, y).speed_mps;
        let stage = &model.stages[s];
        if self.mode.deploying == Some(s) {
            // The forebody shed the pack at its `deploy`.
            self.mode.deploying = None;
            self.open_snatch_window(s, t);
        } else {
            self.mode.forebody_mass_kg -= stage.mass_kg;
        }
        // A reefing that fails (`skip_reef`) starts the canopy in its full phase.
        let phase = if model.failures.stages[s].skip_reef {
            stage.reefing.len()
        } else {
            0
        };
        self.mode.canopy = Some(CanopyMode {
            stage: s,
            t_line_stretch_s: t,
            phase,
            t_phase_s: t,
            f_start: 0.0,
            t_fill_s: stage.fill_time_s(0, speed),
            canopies: match &stage.cluster {
                Some(c) => cluster::start(c, &model.failures.stages[s], t, speed),
                None => Default::default(),
            },
        });
        let ss = &mut self.summary.stages[s];
        ss.line_stretch_time_s = t;
        ss.line_stretch_speed_mps = speed;
        Ok(y_new)
    }

    /// The attached canopy `cm` enters its next reefing phase at t (nothing if it is fully
    /// open already; a cluster's canopies as `cluster::disreef` says).
    fn disreef(&mut self, cm: CanopyMode, t: f64, y: &SVector<f64, N>) {
        let stage = &self.model.stages[cm.stage];
        if let Some(c) = &stage.cluster {
            let speed = self.dynamics.event_values(&self.mode, y).speed_mps;
            let canopies = cluster::disreef(c, &cm, t, speed);
            self.mode.canopy = Some(CanopyMode { canopies, ..cm });
            return;
        }
        if cm.phase >= stage.reefing.len() {
            return;
        }
        let speed = self.dynamics.event_values(&self.mode, y).speed_mps;
        self.mode.canopy = Some(CanopyMode {
            phase: cm.phase + 1,
            t_phase_s: t,
            f_start: cm.fraction(stage, t),
            t_fill_s: stage.fill_time_s(cm.phase + 1, speed),
            ..cm
        });
    }
}

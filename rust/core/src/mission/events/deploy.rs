//! The `deploy` action and the line stretch it leads to (`dynamics::deployment`): a model
//! that flies the pack (the 12-DOF) takes it over at `deploy` and its line stretch is a
//! located crossing (`Crossing::PackStretch`); for the others the line stretch is scheduled
//! from the closed-form pack deceleration and its snatch force is the spring-mass estimate.
//! Either way the stage's summary gets `deploy_time_s`, `peak_snatch_force_n` and
//! `snatch_is_estimate`.

use nalgebra::SVector;

use crate::dynamics::deployment::{
    ballistic_length_m, closed_form_stretch, reduced_mass_kg, snatch_estimate_n, snatch_window_s,
    Deployment,
};
use crate::mission::runner::{FlightModel, Runner};
use crate::mission::{End, Status};
use crate::model::Action;

/// A line stretch scheduled from the closed form (models that cannot fly the pack).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::mission) struct PackDue {
    pub stage: usize,
    /// When the lines reach their length.
    pub t_s: f64,
    /// Their closing speed then.
    pub delta_v_mps: f64,
}

/// The line spring's stiffness k = EA_lines / l and the two-body reduced mass of `stage` with
/// a forebody of `forebody_kg` (after it shed the pack).
fn line_spring(dep: &Deployment, length_m: f64, forebody_kg: f64, pack_kg: f64) -> (f64, f64) {
    (
        dep.lines_ea_n / length_m,
        reduced_mass_kg(forebody_kg, pack_kg),
    )
}

impl<const N: usize, D: FlightModel<N>> Runner<'_, N, D> {
    /// The stage whose pack is deploying (flown, or its line stretch scheduled), if any.
    pub(in crate::mission) fn deploying_stage(&self) -> Option<usize> {
        self.mode.deploying.or(self.pack_due.map(|p| p.stage))
    }

    /// Why stage `s` cannot start a deployment or line-stretch at t while another stage's
    /// pack is in flight (None: nothing deploying, or `s` itself).
    pub(in crate::mission) fn deploying_conflict(&self, s: usize, t: f64) -> Option<End> {
        let other = self.deploying_stage().filter(|&d| d != s)?;
        let name = |i: usize| self.model.stages[i].name.as_str();
        Some((
            Status::StageConflict,
            format!(
                "`{}` at t = {t:.4} s while the pack of `{}` is deploying",
                name(s),
                name(other)
            ),
        ))
    }

    /// Stage `s`'s pack leaves the forebody at t (`deploy`).
    pub(in crate::mission) fn deploy(
        &mut self,
        s: usize,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, End> {
        let model = self.model;
        let stage = &model.stages[s];
        let conflict = |what: String| (Status::StageConflict, what);
        if let Some(cm) = self.mode.canopy {
            return Err(conflict(format!(
                "deploy of `{}` at t = {t:.4} s while `{}` is still attached",
                stage.name, model.stages[cm.stage].name
            )));
        }
        if let Some(end) = self.deploying_conflict(s, t) {
            return Err(end);
        }
        let ss = &self.summary.stages[s];
        if !(ss.deploy_time_s.is_nan() && ss.line_stretch_time_s.is_nan()) {
            return Err(conflict(format!(
                "stage `{}` was already deployed",
                stage.name
            )));
        }
        let Some(dep) = stage.deployment else {
            return Err(conflict(format!(
                "stage `{}` has no deployment",
                stage.name
            )));
        };
        self.summary.stages[s].deploy_time_s = t;
        if let Some(y_new) = self.dynamics.deploy(&self.mode, y, s) {
            self.mode.forebody_mass_kg -= stage.mass_kg;
            self.mode.deploying = Some(s);
            return Ok(y_new);
        }
        let ev = self.dynamics.event_values(&self.mode, y);
        let rho = model.env.air(ev.alt_m).density_kg_m3;
        let lb = ballistic_length_m(stage.mass_kg, rho, dep.pack_cds_m2);
        let ps = closed_form_stretch(ev.speed_mps, lb, stage.riser_length_m).ok_or_else(|| {
            conflict(format!(
                "deploy of `{}` at t = {t:.4} s: no airspeed for the pack to fall behind",
                stage.name
            ))
        })?;
        self.pack_due = Some(PackDue {
            stage: s,
            t_s: t + ps.t_s,
            delta_v_mps: ps.delta_v_mps,
        });
        Ok(*y)
    }

    /// When the scheduled (closed-form) line stretch is due.
    pub(in crate::mission) fn pack_stretch_due(&self) -> Option<f64> {
        self.pack_due.map(|p| p.t_s)
    }

    /// The line stretch of the deployed pack of stage `s` at t, as the event
    /// `line_stretch_<stage>` (the crossing's, or the closed form's when due).
    pub(in crate::mission) fn fire_pack_stretch(
        &mut self,
        s: usize,
        t: f64,
        y: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>, End> {
        let due = self.pack_due.take();
        let name = format!("line_stretch_{}", self.model.stages[s].name);
        let y_new = self.fire_action(name, Action::LineStretch(s), t, y)?;
        if let Some(p) = due {
            let st = &self.model.stages[s];
            if let Some(dep) = st.deployment {
                let (k, m_red) = line_spring(
                    &dep,
                    st.riser_length_m,
                    self.mode.forebody_mass_kg,
                    st.mass_kg,
                );
                let ss = &mut self.summary.stages[s];
                ss.peak_snatch_force_n = snatch_estimate_n(p.delta_v_mps, k, m_red);
                ss.snatch_is_estimate = 1.0;
            }
        }
        Ok(y_new)
    }

    /// At the line stretch of the flown pack of stage `s` at t (the forebody already shed
    /// it): the window of its snatch peak opens.
    pub(in crate::mission) fn open_snatch_window(&mut self, s: usize, t: f64) {
        let st = &self.model.stages[s];
        let Some(dep) = st.deployment else {
            return;
        };
        let (k, m_red) = line_spring(
            &dep,
            st.riser_length_m,
            self.mode.forebody_mass_kg,
            st.mass_kg,
        );
        self.snatch_end_s = t + snatch_window_s(k, m_red);
        self.summary.stages[s].snatch_is_estimate = 0.0;
    }
}

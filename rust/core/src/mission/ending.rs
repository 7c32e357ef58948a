//! How a flight ends at a limit crossing: the impact (filling the summary's impact fields;
//! early if a declared line stretch never fired), the canopy swing limit and the canopy's
//! reversal, each with its status and message.

use nalgebra::SVector;

use crate::config::ModelKind;
use crate::mission::runner::{FlightModel, Runner};
use crate::mission::{End, Status};

impl<const N: usize, D: FlightModel<N>> Runner<'_, N, D> {
    /// The ground reached at t in the state y.
    pub(super) fn impact(&mut self, t: f64, y: &SVector<f64, N>) -> End {
        let obs = self.push_recorded_event("impact", t, y);
        self.summary.record_impact(t, &obs);
        if let Some(s) = self.deploying_stage() {
            return (
                Status::EarlyImpact,
                format!(
                    "impact at t = {t:.4} s before the line stretch of `{}`, whose pack was \
                     deploying",
                    self.model.stages[s].name
                ),
            );
        }
        if !self.unfired(true).is_empty() {
            return (
                Status::EarlyImpact,
                format!(
                    "impact at t = {t:.4} s before a declared line stretch fired; events that \
                     did not fire: {}",
                    self.unfired(false).join(", ")
                ),
            );
        }
        (Status::Impact, String::new())
    }

    /// The attached canopy's total angle of attack passed its limit at t.
    pub(super) fn canopy_reversed(&mut self, t: f64, y: &SVector<f64, N>) -> End {
        self.push_recorded_event("canopy_reversed", t, y);
        let cos_alpha = self.dynamics.event_values(&self.mode, y).canopy_cos_alpha;
        let stage = self
            .mode
            .canopy
            .map_or("", |cm| self.model.stages[cm.stage].name.as_str());
        (
            Status::CanopyReversed,
            format!(
                "canopy `{stage}` reached a total angle of attack of {:.1} deg at t = {t:.4} s, \
                 past end.max_canopy_alpha_deg (the air meets the canopy from behind)",
                cos_alpha.clamp(-1.0, 1.0).acos().to_degrees()
            ),
        )
    }

    /// The canopy swung past its limit at t.
    pub(super) fn swing_limit(&mut self, t: f64, y: &SVector<f64, N>) -> End {
        let obs = self.push_recorded_event("canopy_swing_limit", t, y);
        (
            Status::CanopySwingLimit,
            format!(
                "canopy swung {:.1} deg from trailing at t = {t:.4} s, past \
                 end.max_canopy_swing_deg{}",
                obs.swing_rad.to_degrees(),
                match self.model.kind {
                    ModelKind::NineDof => " (the 9-DOF gamma2/gamma3 form is singular at 90 deg)",
                    ModelKind::TwelveDof | ModelKind::ThreeDof => "",
                }
            ),
        )
    }
}

//! The record of roll control acting near the vertical (`roll_control_vertical` warnings).

use super::{Warning, WarningCode};

/// How close to vertical (deg) the body axis may come while roll control acts before the
/// flight warns `roll_control_vertical`: the bank about the body axis from the vertical plane
/// is undefined with the axis vertical, and at 10 deg from it an attitude error turns into a
/// bank error 1/cos(80 deg) = 5.8 times as large.
pub const ROLL_CONTROL_VERTICAL_DEG: f64 = 10.0;

/// The time roll control spent acting with the body axis within
/// [`ROLL_CONTROL_VERTICAL_DEG`] of vertical, and the steepest pitch it saw there.
#[derive(Clone, Debug, Default)]
pub struct RollControlRecord {
    time_s: f64,
    steepest_pitch_deg: f64,
}

impl RollControlRecord {
    /// Notes a step of `dt_s` ending at `pitch_deg` (3-2-1 pitch) with roll control acting.
    pub fn observe(&mut self, dt_s: f64, pitch_deg: f64) {
        if pitch_deg.abs() > 90.0 - ROLL_CONTROL_VERTICAL_DEG {
            self.time_s += dt_s;
            if pitch_deg.abs() > self.steepest_pitch_deg.abs() {
                self.steepest_pitch_deg = pitch_deg;
            }
        }
    }

    /// The `roll_control_vertical` warning, if roll control acted near vertical.
    pub fn warning(&self) -> Option<Warning> {
        (self.time_s > 0.0).then(|| {
            Warning::new(
                WarningCode::RollControlVertical,
                format!(
                    "roll control acted for {:.3} s with the body axis within {} deg of \
                     vertical (pitch {:.1} deg), where the bank it holds is undefined; turn \
                     it off before (a roll_control_off event)",
                    self.time_s, ROLL_CONTROL_VERTICAL_DEG, self.steepest_pitch_deg
                ),
            )
        })
    }
}

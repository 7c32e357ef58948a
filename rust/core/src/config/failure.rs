//! Off-nominal cases in the scenario document: `[[failures]]`, each a `mode` with the stage
//! it strikes and its parameters (docs/scenario-format.md, "Failure modes"). None by default.

use chutesim_derive::Patch;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// What goes wrong.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Eq, Patch)]
#[serde(rename_all = "snake_case")]
pub enum FailureMode {
    /// The canopy of `stage` never opens past `fraction` of its full drag area (a streamer).
    FailToInflate,
    /// The reefing of `stage` fails at line stretch: the canopy inflates straight to full.
    SkipReef,
    /// The release (cut-away) of `stage` does not happen: it stays attached, and a later
    /// line stretch is refused with status `cut_away_failed`.
    NoCutAway,
    /// The riser of `stage` breaks when its force passes the stage's `rated_strength_n`: the
    /// stage detaches as at a cut-away and the flight goes on (warning `riser_break`).
    RiserBreak,
    /// Roll control is off from `t_s` on, whatever the events say.
    RollControlFails,
}

impl FailureMode {
    pub const ALL: [FailureMode; 5] = [
        FailureMode::FailToInflate,
        FailureMode::SkipReef,
        FailureMode::NoCutAway,
        FailureMode::RiserBreak,
        FailureMode::RollControlFails,
    ];

    /// The mode's name in the document (`fail_to_inflate`, ...).
    pub fn name(self) -> &'static str {
        match self {
            FailureMode::FailToInflate => "fail_to_inflate",
            FailureMode::SkipReef => "skip_reef",
            FailureMode::NoCutAway => "no_cut_away",
            FailureMode::RiserBreak => "riser_break",
            FailureMode::RollControlFails => "roll_control_fails",
        }
    }

    /// Whether the mode strikes one stage (`stage` required) or the vehicle (`t_s`).
    pub fn takes_stage(self) -> bool {
        self != FailureMode::RollControlFails
    }
}

/// One failure: its `mode`, the `stage` it strikes (every mode but `roll_control_fails`), for
/// a cluster's `fail_to_inflate` and `skip_reef` optionally the `canopy`, and the mode's
/// parameter (`fraction` for `fail_to_inflate`, `t_s` for `roll_control_fails`).
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct FailureConfig {
    pub mode: FailureMode,
    #[serde(default)]
    pub stage: Option<String>,
    /// `fail_to_inflate` and `skip_reef` of a cluster: the one canopy it strikes (0-based
    /// index into the stage's canopies); none: every canopy of the stage.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub canopy: Option<usize>,
    /// `fail_to_inflate`: the drag-area fraction of the full canopy it stays at, in [0, 1].
    #[serde(default)]
    pub fraction: Option<f64>,
    /// `roll_control_fails`: the time after release from which roll control is off, s.
    #[serde(default)]
    pub t_s: Option<f64>,
}

//! What keeps a result right or loud besides the statuses: the energy audit, the record of
//! table lookups outside their grids, and the warnings both (and the scenario itself) give.
//!
//! Warnings are strings that start with a stable code (`table_clamped: ...`); each code has
//! a bit in a sample's `warning_flags`, so a Monte Carlo study can count them.
//!
//! One file a record: `energy` (the energy audit), `clamps` (table lookups outside their
//! grids), `roll_control` (roll control near the vertical); the warnings are here.

mod clamps;
mod energy;
mod roll_control;

pub use clamps::ClampRecord;
pub use energy::EnergyAudit;
pub use roll_control::{RollControlRecord, ROLL_CONTROL_VERTICAL_DEG};

use crate::model::Model;

stable_codes! {
    /// The kinds of warning, with stable names and flag bits (stored in result files).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum WarningCode {
        /// A table was looked up outside its grid and its edge value used.
        TableClamped = 0 => "table_clamped",
        /// A stage's `ref_area_m2` is far from pi D0^2 / 4: the drag uses the one, the fill
        /// time the other.
        RefAreaMismatch = 1 => "ref_area_mismatch",
        /// The wind table ends below the release altitude: its top value is held above.
        WindTableShort = 2 => "wind_table_short",
        /// An explicit `environment.wind` table overrides the sounding's own wind.
        WindOverridden = 3 => "wind_overridden",
        /// The flight leaves the sounding's levels: above its top the air blends into US76,
        /// below its lowest level it is extrapolated (isothermal, hydrostatic).
        SoundingShort = 4 => "sounding_short",
        /// Roll control acted with the body axis near vertical, where the bank it holds is
        /// undefined (`ROLL_CONTROL_VERTICAL_DEG`).
        RollControlVertical = 5 => "roll_control_vertical",
        /// The 3-DOF flies a lifting stage's drag only, not its lift.
        ThreeDofNoLift = 6 => "three_dof_no_lift",
        /// A stage's margin of safety on its riser's rated strength is negative.
        NegativeMargin = 7 => "negative_margin",
        /// A stage's riser broke (failure mode `riser_break`): the stage detached.
        RiserBreak = 8 => "riser_break",
        /// A rigid riser (9-DOF, 3-DOF) pushed on the forebody after its line stretch: the
        /// canopy pulled less than its own inertia and weight ask (a streamer, a canopy that
        /// failed to inflate), where a real riser goes slack. The flight after is not the
        /// physical one; the 12-DOF's elastic riser goes slack.
        RiserCompression = 11 => "riser_compression",
    }
}

impl WarningCode {
    pub fn bit(self) -> u32 {
        1 << (self as u32)
    }

    /// Whether a Monte Carlo sample with this warning is kept out of the study's statistics
    /// (and counted by code): the warning puts the result itself in doubt — a table or a
    /// sounding used beyond its data, a scenario whose fields contradict each other, a
    /// controller acting where its angle is undefined, a model that leaves out what the
    /// scenario asks of it. A warning that is a finding about the system (a negative margin,
    /// a broken riser) or names a choice the user made (a wind table over a sounding's wind)
    /// leaves the sample in. Every code must be classed here (the match has no default arm).
    pub fn keeps_out_of_statistics(self) -> bool {
        use WarningCode::*;
        match self {
            TableClamped | RefAreaMismatch | WindTableShort | SoundingShort
            | RollControlVertical | ThreeDofNoLift | RiserCompression => true,
            WindOverridden | NegativeMargin | RiserBreak => false,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Warning {
    pub code: WarningCode,
    /// The whole message, starting with `<code>: `.
    pub text: String,
}

impl Warning {
    pub fn new(code: WarningCode, detail: impl AsRef<str>) -> Self {
        Warning {
            code,
            text: format!("{}: {}", code.name(), detail.as_ref()),
        }
    }
}

/// The flag bits of a list of warnings.
pub fn warning_flags(warnings: &[Warning]) -> u32 {
    warnings.iter().fold(0, |f, w| f | w.code.bit())
}

/// Relative difference between `ref_area_m2` and pi D0^2 / 4 beyond which a stage warns.
pub const REF_AREA_TOLERANCE: f64 = 0.25;

/// How far the ground may lie below a sounding's lowest level without a `sounding_short`
/// warning, m (a station's geopotential height converted to geometric altitude is a few mm
/// above the same number as a ground height).
pub const SOUNDING_GROUND_TOLERANCE_M: f64 = 1.0;

/// Warnings about fields that silently override what a user would expect.
pub fn scenario_warnings(model: &Model) -> Vec<Warning> {
    let mut out = three_dof_warnings(model);
    for (i, st) in model.stages.iter().enumerate() {
        let s0 = std::f64::consts::FRAC_PI_4 * st.diameter_m * st.diameter_m;
        let rel = st.ref_area_m2 / s0 - 1.0;
        if rel.abs() > REF_AREA_TOLERANCE {
            out.push(Warning::new(
                WarningCode::RefAreaMismatch,
                format!(
                    "stages[{i}] `{}` ref_area_m2 = {:.4} m^2 is {:+.0}% from pi*diameter_m^2/4 \
                     = {s0:.4} m^2: the drag uses ref_area_m2, the fill time diameter_m",
                    st.name,
                    st.ref_area_m2,
                    100.0 * rel
                ),
            ));
        }
    }
    let env = &model.env;
    let release_alt = -model.release.position_m.z;
    if let Some(top) = env.wind_table_top_m {
        if top < release_alt {
            let what = if env.wind_source == "environment.wind" {
                "environment.wind"
            } else {
                "the sounding's wind (environment.atmosphere)"
            };
            out.push(Warning::new(
                WarningCode::WindTableShort,
                format!(
                    "{what} ends at {top:.1} m above ground, below the release altitude \
                     {release_alt:.1} m: its top value is held above"
                ),
            ));
        }
    }
    if env.sounding_wind_ignored {
        out.push(Warning::new(
            WarningCode::WindOverridden,
            "environment.wind overrides the sounding's wind (environment.atmosphere): the \
             sounding gives the temperature and pressure only",
        ));
    }
    if let Some(s) = &env.sounding {
        let (bottom, top) = s.range_m();
        let release_msl = release_alt + env.ground_msl_m;
        if release_msl > top {
            out.push(Warning::new(
                WarningCode::SoundingShort,
                format!(
                    "the release at {release_msl:.1} m MSL is above the sounding's top \
                     {top:.1} m: the air there blends into US76 (over {:.0} m)",
                    s.blend_depth_m()
                ),
            ));
        }
        if env.ground_msl_m < bottom - SOUNDING_GROUND_TOLERANCE_M {
            out.push(Warning::new(
                WarningCode::SoundingShort,
                format!(
                    "the ground at {:.1} m MSL is below the sounding's lowest level \
                     {bottom:.1} m: the air there is extrapolated (isothermal, hydrostatic)",
                    env.ground_msl_m
                ),
            ));
        }
    }
    out
}

/// The 3-DOF's `three_dof_no_lift`: a lifting stage flies as drag alone.
fn three_dof_warnings(model: &Model) -> Vec<Warning> {
    if model.kind != crate::config::ModelKind::ThreeDof {
        return Vec::new();
    }
    let lifting = |s: &&crate::model::StageModel| {
        matches!(
            s.normal_force,
            crate::model::CanopyNormalForce::Lifting { .. }
        )
    };
    model
        .stages
        .iter()
        .filter(lifting)
        .map(|s| {
            Warning::new(
                WarningCode::ThreeDofNoLift,
                format!(
                    "stage `{}` is a lifting canopy: the 3-DOF flies its drag only, not its \
                     lift (use the 9-DOF for a climb on it)",
                    s.name
                ),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warning_texts_start_with_their_code_and_set_their_bit() {
        let w = Warning::new(WarningCode::TableClamped, "x");
        assert_eq!(w.text, "table_clamped: x");
        let ws = [w, Warning::new(WarningCode::WindTableShort, "y")];
        assert_eq!(warning_flags(&ws), 0b101);
    }
}

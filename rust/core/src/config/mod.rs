//! The scenario document: what Python sends to the core (as JSON), parsed with serde.
//!
//! This is the single schema of a scenario. Unknown fields are rejected (`deny_unknown_fields`)
//! so a typo is an error, not a silently ignored value. All units SI; angles in degrees only
//! where the name ends in `_deg` (`_dps` = degrees per second). Validation with field names
//! happens when the scenario is compiled into a model (`crate::compile`), before integration.
//!
//! One file a part: `environment`, `vehicle` (forebody, stages, roll control), `flight`
//! (release, events, end conditions), `failure` (off-nominal cases); `parse` reads JSON text with errors that name the path.
//! Every type is re-exported here (`config::ScenarioConfig`, `config::StageConfig`, ...).

/// Declares the functions `#[serde(default = "...")]` names, one line each:
/// `name: Type = value;` becomes `fn name() -> Type { value }` (attributes and a visibility
/// may precede the name).
macro_rules! serde_defaults {
    ($($(#[$attr:meta])* $vis:vis $name:ident: $ty:ty = $value:expr;)*) => {
        $($(#[$attr])* $vis fn $name() -> $ty { $value })*
    };
}

mod environment;
mod failure;
mod flight;
mod forebody_aero;
mod parse;
mod vehicle;

#[cfg(test)]
mod tests;

pub use environment::{
    AtmosphereConfig, EarthConfig, EnvironmentConfig, GravityConfig, TurbulenceConfig,
    TurbulenceKind, TurbulenceSeverity, WindConfig, WindPerturbationConfig,
};
pub use failure::{FailureConfig, FailureMode};
pub use flight::{ActionConfig, EndConfig, EventConfig, ImpactPoint, ReleaseConfig, TriggerConfig};
pub use parse::{json_path, located, parse_json, plain_reason};
pub use vehicle::{
    ApparentMassConfig, CanopyMomentConfig, CanopyNormalForceConfig, ClusterCanopyConfig,
    ClusterModel, CpasPhaseConfig, DeploymentConfig, ForebodyAeroConfig, ForebodyConfig,
    InflationConfig, ReefStageConfig, RiserConfig, RollControlConfig, StageConfig, WakeConfig,
};

use chutesim_derive::Patch;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::error::{CoreError, CoreResult};

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct ScenarioConfig {
    #[serde(default = "default_name")]
    pub name: String,
    /// "9dof" (forebody 6-DOF + canopy swing and roll), "12dof" (two rigid bodies + elastic
    /// riser) or "3dof" (a point mass under drag with trailing canopies: quick sizing).
    #[serde(default)]
    pub model: ModelKind,
    #[serde(default)]
    pub environment: EnvironmentConfig,
    pub forebody: ForebodyConfig,
    #[serde(default)]
    pub stages: Vec<StageConfig>,
    #[serde(default)]
    pub roll_control: RollControlConfig,
    pub release: ReleaseConfig,
    #[serde(default)]
    pub events: Vec<EventConfig>,
    #[serde(default)]
    pub end: EndConfig,
    /// Off-nominal cases flown deliberately (`config::failure`); none by default.
    #[serde(default)]
    pub failures: Vec<FailureConfig>,
}

serde_defaults! {
    /// The default of a factor (a scale of 1).
    one: f64 = 1.0;
    default_name: String = "scenario".to_string();
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Eq, Default, Patch)]
pub enum ModelKind {
    #[default]
    #[serde(rename = "9dof")]
    NineDof,
    #[serde(rename = "12dof")]
    TwelveDof,
    #[serde(rename = "3dof")]
    ThreeDof,
}

impl ScenarioConfig {
    /// Parses a scenario from its JSON text; unknown fields and wrong types are errors, which
    /// name the JSON path of the offending element (`stages[1].normal_force.kind`).
    pub fn from_json(text: &str) -> CoreResult<Self> {
        parse_json(text).map_err(|(field, reason)| CoreError::parse(field, reason))
    }

    /// Deserialises a canonical document: one made by serialising a `ScenarioConfig` (and
    /// then edited in place, as a Monte Carlo sample's is), in which every tag is written.
    /// The same result as `ScenarioConfig::deserialize(doc)`, without the copy that reading
    /// an older document's untagged `[forebody.aero]` needs.
    pub fn from_canonical(doc: &serde_json::Value) -> Result<Self, serde_json::Error> {
        forebody_aero::parsing_canonical(|| Self::deserialize(doc))
    }

    pub fn to_json(&self) -> String {
        // Serialising plain data with finite or NaN floats cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    pub fn stage_index(&self, name: &str) -> Option<usize> {
        self.stages.iter().position(|s| s.name == name)
    }
}

/// The JSON Schema of the scenario document (generated from these types, so it cannot drift):
/// what `chutesim schema` prints. Numbers are plain JSON numbers; the value rules (ranges,
/// event order) are the core's checks at compile, reported with the field's path.
pub fn scenario_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(ScenarioConfig)).unwrap_or_default()
}

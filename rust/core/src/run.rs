//! One entry point that compiles a scenario and flies it with the model it asks for.

use crate::config::{ModelKind, ScenarioConfig};
use crate::dynamics::nine::NineDof;
use crate::dynamics::twelve::TwelveDof;
use crate::error::CoreResult;
use crate::mission::{simulate, SimOptions, SimResult};
use crate::model::Model;

/// Compiles (validating every input) and flies a scenario.
pub fn fly(cfg: &ScenarioConfig, opts: &SimOptions) -> CoreResult<SimResult> {
    let model = Model::compile(cfg)?;
    fly_model(model, opts)
}

/// Flies an already compiled model.
pub fn fly_model(model: Model, opts: &SimOptions) -> CoreResult<SimResult> {
    match model.kind {
        ModelKind::NineDof => simulate(&NineDof::new(model), opts),
        ModelKind::TwelveDof => simulate(&TwelveDof::new(model), opts),
    }
}

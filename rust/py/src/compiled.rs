//! `CompiledModel`: a scenario parsed, validated and compiled once, flown many times (what
//! `chutesim.compile` wraps). Each flight starts from a copy of the compiled model, so flights
//! are independent and equal to `simulate` of the same JSON, bit for bit.

use chutesim_core::mission::run::fly_model;
use chutesim_core::mission::SimOptions;
use chutesim_core::model::Model;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{compile, convert, errors, output_mode, solver_from};

/// A compiled scenario (`CompiledModel(scenario_json)`: parses and validates the JSON of the
/// core schema, raising the field's ScenarioError as `validate_scenario` does).
#[pyclass(module = "chutesim._core", frozen)]
pub struct CompiledModel {
    model: Model,
    stage_names: Vec<String>,
}

#[pymethods]
impl CompiledModel {
    #[new]
    fn new(py: Python<'_>, scenario_json: &str) -> PyResult<Self> {
        let model = errors::run_detached(py, || compile(scenario_json))?;
        let stage_names = model.stages.iter().map(|s| s.name.clone()).collect();
        Ok(CompiledModel { model, stage_names })
    }

    /// Stage names, in order.
    #[getter]
    fn stage_names(&self) -> Vec<String> {
        self.stage_names.clone()
    }

    /// `end.t_max_s` of the scenario, s.
    #[getter]
    fn t_max_s(&self) -> f64 {
        self.model.t_max_s
    }

    /// Flies the compiled scenario; arguments and result dict as `simulate`.
    #[pyo3(signature = (*, solver=None, dt_out=None, record=true, channels=None))]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        solver: Option<&Bound<'py, PyDict>>,
        dt_out: Option<f64>,
        record: bool,
        channels: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let solver = solver_from(solver)?;
        let (result, selection) = errors::run_detached(py, || {
            let selection = convert::channel_selection(channels.as_deref())?;
            let opts = SimOptions::new(solver.method(), output_mode(record, dt_out)?);
            Ok((fly_model(self.model.clone(), &opts)?, selection))
        })?;
        convert::sim_result(py, &result, &self.stage_names, selection.as_deref())
    }
}

//! `chutesim._core`: thin pyo3 bindings of chutesim-core. Scenarios arrive as JSON text of the
//! core's schema (built by the Python layer); results leave as dicts of numpy arrays. Every
//! long call releases the GIL and maps errors through `errors::run_detached`.

mod batch;
mod compiled;
mod convert;
mod errors;

use chutesim_core::config::ScenarioConfig;
use chutesim_core::integrator::Method;
use chutesim_core::mission::audit::WarningCode;
use chutesim_core::mission::output::{state_names, STAGE_FIELDS, SUMMARY_FIELDS};
use chutesim_core::mission::run::{fly_model, MAX_OUTPUT_SAMPLES};
use chutesim_core::mission::{OutputMode, SimOptions, Status};
use chutesim_core::model::Model;
use chutesim_core::physics::atmosphere::Atmosphere;
use chutesim_core::state::{nine, twelve};
use chutesim_core::CoreError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Integrator settings from Python keywords (validated by the stepper itself).
pub fn method_from(
    method: &str,
    rtol: f64,
    atol: Option<f64>,
    h_max: f64,
    h: f64,
) -> Result<Method, CoreError> {
    match method {
        // Without an explicit atol, each component's absolute tolerance is rtol times its
        // characteristic size (state::*::SCALE): 1 mm of 1 km, 0.1 mm/s of 100 m/s, ...
        "dopri5" => Ok(Method::Dopri5 {
            rtol,
            atol: atol.unwrap_or(rtol),
            h_max,
            h_init: 0.0,
            scale_atol: atol.is_none(),
        }),
        "rk4" => Ok(Method::Rk4 { h }),
        other => Err(CoreError::value(
            "method",
            other,
            "must be \"dopri5\" or \"rk4\"",
        )),
    }
}

fn compile(json: &str) -> Result<Model, CoreError> {
    Model::compile(&ScenarioConfig::from_json(json)?)
}

/// Validates a scenario (JSON of the core schema) without flying it.
#[pyfunction]
fn validate_scenario(py: Python<'_>, scenario_json: &str) -> PyResult<()> {
    errors::run_detached(py, || compile(scenario_json).map(|_| ()))
}

/// The output mode of `record` / `dt_out` (a bad `dt_out` is an error naming it).
pub fn output_mode(record: bool, dt_out: Option<f64>) -> Result<OutputMode, CoreError> {
    match (record, dt_out) {
        (false, _) => Ok(OutputMode::None),
        (true, None) => Ok(OutputMode::Steps),
        (true, Some(dt)) => {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(CoreError::value("dt_out", dt, "must be finite and > 0"));
            }
            Ok(OutputMode::Interval(dt))
        }
    }
}

/// Flies one trajectory and returns a dict: status, message, summary, events, and (unless
/// `record=False`) t_s, channels (dict of arrays: every channel, or those named in
/// `channels`), states (n x N) and state_names.
/// `dt_out=None` records every integrator step; a number records that uniform grid, of at
/// most `MAX_OUTPUT_SAMPLES` samples over `end.t_max_s` (a larger one is a ScenarioError
/// naming `dt_out`, raised before anything is flown).
#[pyfunction]
#[pyo3(signature = (scenario_json, *, method="dopri5", rtol=1e-6, atol=None, h_max=1.0, h=1e-3, dt_out=None, record=true, channels=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    scenario_json: &str,
    method: &str,
    rtol: f64,
    atol: Option<f64>,
    h_max: f64,
    h: f64,
    dt_out: Option<f64>,
    record: bool,
    channels: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (result, names, selection) = errors::run_detached(py, || {
        let selection = convert::channel_selection(channels.as_deref())?;
        let model = compile(scenario_json)?;
        let opts = SimOptions::new(
            method_from(method, rtol, atol, h_max, h)?,
            output_mode(record, dt_out)?,
        );
        let names: Vec<String> = model.stages.iter().map(|s| s.name.clone()).collect();
        Ok((fly_model(model, &opts)?, names, selection))
    })?;
    convert::sim_result(py, &result, &names, selection.as_deref())
}

/// (name, unit) of every output channel, in order.
#[pyfunction]
fn channels() -> Vec<(&'static str, &'static str)> {
    convert::channel_units()
}

/// (name, unit) of the summary's scalar fields (the Monte Carlo output columns), in order.
#[pyfunction]
fn summary_fields() -> Vec<(&'static str, &'static str)> {
    SUMMARY_FIELDS.iter().map(|f| (f.name, f.unit)).collect()
}

/// (name, unit) of the summary's per-stage fields, in order.
#[pyfunction]
fn stage_fields() -> Vec<(&'static str, &'static str)> {
    STAGE_FIELDS.iter().map(|f| (f.name, f.unit)).collect()
}

/// The atmosphere the simulation uses (US76 with a temperature offset) at geometric altitudes
/// `alt_m` above mean sea level: (temperature K, pressure Pa, density kg/m^3, speed of sound
/// m/s) per altitude. Altitudes outside [-5 km, 86 km] are clamped, as in flight.
#[pyfunction]
#[pyo3(signature = (alt_m, temperature_offset_k=0.0))]
fn atmosphere(alt_m: Vec<f64>, temperature_offset_k: f64) -> PyResult<Vec<(f64, f64, f64, f64)>> {
    let atm = Atmosphere::new(temperature_offset_k).map_err(errors::to_py_err)?;
    Ok(alt_m
        .iter()
        .map(|&z| {
            let a = atm.sample(z);
            (
                a.temperature_k,
                a.pressure_pa,
                a.density_kg_m3,
                a.speed_of_sound_mps,
            )
        })
        .collect())
}

/// The compiled environment of a scenario (JSON of the core schema) at altitudes above
/// ground: a dict of lists `temperature_k`, `pressure_pa`, `density_kg_m3`,
/// `speed_of_sound_mps`, `wind_north_mps`, `wind_east_mps`, `wind_down_mps` (the wind toward
/// which the air moves, gusts included: down is turbulence's vertical gust), one value per
/// altitude; and `warnings`, the scenario's warnings.
#[pyfunction]
fn environment_profile<'py>(
    py: Python<'py>,
    scenario_json: &str,
    alt_agl_m: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let (cols, warnings) = errors::run_detached(py, || {
        let model = compile(scenario_json)?;
        let mut cols: [Vec<f64>; 7] = Default::default();
        for &h in &alt_agl_m {
            let a = model.env.air(h);
            let w = model.env.wind_ned(h);
            for (c, v) in cols.iter_mut().zip([
                a.temperature_k,
                a.pressure_pa,
                a.density_kg_m3,
                a.speed_of_sound_mps,
                w.x,
                w.y,
                w.z,
            ]) {
                c.push(v);
            }
        }
        let warnings: Vec<String> = model.warnings.iter().map(|w| w.text.clone()).collect();
        Ok((cols, warnings))
    })?;
    let out = PyDict::new(py);
    let names = [
        "temperature_k",
        "pressure_pa",
        "density_kg_m3",
        "speed_of_sound_mps",
        "wind_north_mps",
        "wind_east_mps",
        "wind_down_mps",
    ];
    for (name, col) in names.iter().zip(cols) {
        out.set_item(name, col)?;
    }
    out.set_item("warnings", warnings)?;
    Ok(out)
}

/// Names of the state components for "9dof" or "12dof".
#[pyfunction]
fn state_layout(model: &str) -> PyResult<Vec<&'static str>> {
    match model {
        "9dof" => Ok(state_names(nine::N)),
        "12dof" => Ok(state_names(twelve::N)),
        other => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "model must be \"9dof\" or \"12dof\", got {other:?}"
        ))),
    }
}

/// Characteristic size of each state component, in the order of `state_layout` (the
/// integrator's absolute tolerance per component is rtol times this when atol is not given).
#[pyfunction]
fn state_scale(model: &str) -> PyResult<Vec<f64>> {
    match model {
        "9dof" => Ok(nine::SCALE.to_vec()),
        "12dof" => Ok(twelve::SCALE.to_vec()),
        other => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "model must be \"9dof\" or \"12dof\", got {other:?}"
        ))),
    }
}

/// Trajectory status names by their numeric code.
#[pyfunction]
fn status_names() -> Vec<&'static str> {
    Status::ALL.iter().map(|s| s.name()).collect()
}

/// The JSON Schema of the scenario document (`"scenario"`) or of the dispersion-set document
/// (`"dispersions"`), generated from the core's types, as JSON text.
#[pyfunction]
fn json_schema(document: &str) -> PyResult<String> {
    let schema = match document {
        "scenario" => chutesim_core::config::scenario_schema(),
        "dispersions" => chutesim_core::mc::study::dispersion_schema(),
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "no schema for {other:?}; documents are 'scenario' and 'dispersions'"
            )))
        }
    };
    Ok(serde_json::to_string_pretty(&schema).unwrap_or_default())
}

/// Warning codes by their flag bit (bit k of `warning_flags` is name k).
#[pyfunction]
fn warning_names() -> Vec<&'static str> {
    WarningCode::ALL.iter().map(|w| w.name()).collect()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MAX_OUTPUT_SAMPLES", MAX_OUTPUT_SAMPLES)?;
    m.add_function(wrap_pyfunction!(validate_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(channels, m)?)?;
    m.add_function(wrap_pyfunction!(state_layout, m)?)?;
    m.add_function(wrap_pyfunction!(state_scale, m)?)?;
    m.add_function(wrap_pyfunction!(status_names, m)?)?;
    m.add_function(wrap_pyfunction!(warning_names, m)?)?;
    m.add_function(wrap_pyfunction!(json_schema, m)?)?;
    m.add_function(wrap_pyfunction!(summary_fields, m)?)?;
    m.add_function(wrap_pyfunction!(stage_fields, m)?)?;
    m.add_function(wrap_pyfunction!(atmosphere, m)?)?;
    m.add_function(wrap_pyfunction!(environment_profile, m)?)?;
    batch::register(m)?;
    m.add_class::<compiled::CompiledModel>()?;
    Ok(())
}

//! `chutesim._core`: thin pyo3 bindings of chutesim-core. Scenarios arrive as JSON text of the
//! core's schema (built by the Python layer); results leave as dicts of numpy arrays. Every
//! long call releases the GIL and maps errors through `errors::run_detached`.

mod batch;
mod compiled;
mod convert;
mod cpu;
mod errors;
mod probability;

use chutesim_core::config::ScenarioConfig;
use chutesim_core::constants;
use chutesim_core::integrator::{SolverMethod, SolverOptions};
use chutesim_core::mc::columns::OutputLayout;
use chutesim_core::mission::audit::WarningCode;
use chutesim_core::mission::output::{state_names, CANOPY_FIELDS, STAGE_FIELDS, SUMMARY_FIELDS};
use chutesim_core::mission::run::{fly_model, MAX_OUTPUT_SAMPLES};
use chutesim_core::mission::{OutputMode, SimOptions, Status};
use chutesim_core::model::Model;
use chutesim_core::physics::atmosphere::Atmosphere;
use chutesim_core::state::{nine, three, twelve};
use chutesim_core::CoreError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The integrator settings from Python: `None` (the defaults) or a dict of some of `method`,
/// `rtol`, `atol`, `h_max`, `h` (`chutesim.SolverOptions.as_dict()`), checked by the core's
/// rules; a bad or unknown one is an error naming it.
pub fn solver_from(solver: Option<&Bound<'_, PyDict>>) -> PyResult<SolverOptions> {
    let read = || -> Result<SolverOptions, CoreError> {
        let mut o = SolverOptions::default();
        for (key, value) in solver.into_iter().flat_map(|d| d.iter()) {
            let key: String = key
                .extract()
                .map_err(|_| CoreError::value("solver", key.to_string(), "keys are names"))?;
            let number = |v: &Bound<'_, PyAny>| -> Result<f64, CoreError> {
                v.extract::<f64>()
                    .map_err(|_| CoreError::value(key.as_str(), v.to_string(), "must be a number"))
            };
            match key.as_str() {
                "method" => {
                    let name: String = value.extract().map_err(|_| {
                        CoreError::value("method", value.to_string(), "must be a string")
                    })?;
                    o.method = SolverMethod::from_name(&name)?;
                }
                "rtol" => o.rtol = number(&value)?,
                "atol" if value.is_none() => o.atol = None,
                "atol" => o.atol = Some(number(&value)?),
                "h_max" => o.h_max = number(&value)?,
                "h" => o.h = number(&value)?,
                other => {
                    return Err(CoreError::value(
                        "solver",
                        other,
                        "unknown setting; the settings are method, rtol, atol, h_max, h",
                    ))
                }
            }
        }
        o.check()?;
        Ok(o)
    };
    read().map_err(errors::to_py_err)
}

/// The integrator settings' defaults (`chutesim.SolverOptions` reads them).
#[pyfunction]
fn solver_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = SolverOptions::default();
    let out = PyDict::new(py);
    out.set_item("method", d.method.name())?;
    out.set_item("rtol", d.rtol)?;
    out.set_item("atol", d.atol)?;
    out.set_item("h_max", d.h_max)?;
    out.set_item("h", d.h)?;
    Ok(out)
}

/// The integrator methods' names.
#[pyfunction]
fn solver_method_names() -> Vec<&'static str> {
    SolverMethod::NAMES.to_vec()
}

/// Checks integrator settings (a dict as `solver=` takes) without flying.
#[pyfunction]
fn check_solver(solver: &Bound<'_, PyDict>) -> PyResult<()> {
    solver_from(Some(solver)).map(|_| ())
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
#[pyo3(signature = (scenario_json, *, solver=None, dt_out=None, record=true, channels=None))]
fn simulate<'py>(
    py: Python<'py>,
    scenario_json: &str,
    solver: Option<&Bound<'py, PyDict>>,
    dt_out: Option<f64>,
    record: bool,
    channels: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    let solver = solver_from(solver)?;
    let (result, names, selection) = errors::run_detached(py, || {
        let selection = convert::channel_selection(channels.as_deref())?;
        let model = compile(scenario_json)?;
        let opts = SimOptions::new(solver.method(), output_mode(record, dt_out)?);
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

/// (name, unit) of each canopy's fields in a cluster stage's summary (its `canopies` entries,
/// and the Monte Carlo columns `<stage>.canopy<i>.<name>`), in order.
#[pyfunction]
fn canopy_fields() -> Vec<(&'static str, &'static str)> {
    CANOPY_FIELDS.iter().map(|f| (f.name, f.unit)).collect()
}

/// The summary outputs of a scenario's flights, as a batch's output columns: the scalar
/// fields, then per stage `<stage>.<field>` and, for a cluster, `<stage>.canopy<i>.<field>`.
#[pyfunction]
fn output_names(py: Python<'_>, scenario_json: &str) -> PyResult<Vec<String>> {
    errors::run_detached(py, || {
        ScenarioConfig::from_json(scenario_json).map(|cfg| OutputLayout::of(&cfg).names())
    })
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

/// Names of the state components for "9dof", "12dof" or "3dof".
#[pyfunction]
fn state_layout(model: &str) -> PyResult<Vec<&'static str>> {
    match model {
        "9dof" => Ok(state_names(nine::N)),
        "12dof" => Ok(state_names(twelve::N)),
        "3dof" => Ok(state_names(three::N)),
        other => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "model must be \"9dof\", \"12dof\" or \"3dof\", got {other:?}"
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
        "3dof" => Ok(three::SCALE.to_vec()),
        other => Err(pyo3::exceptions::PyValueError::new_err(format!(
            "model must be \"9dof\", \"12dof\" or \"3dof\", got {other:?}"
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

/// The warning codes that keep a Monte Carlo sample out of the study's statistics
/// (`WarningCode::keeps_out_of_statistics`), in bit order.
#[pyfunction]
fn warnings_kept_out() -> Vec<&'static str> {
    WarningCode::ALL
        .iter()
        .filter(|w| w.keeps_out_of_statistics())
        .map(|w| w.name())
        .collect()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CPU_FEATURES", cpu::features())?;
    m.add("MAX_OUTPUT_SAMPLES", MAX_OUTPUT_SAMPLES)?;
    // The physical constants by name (g0, the US76 atmosphere's), for the Python layer.
    let consts = PyDict::new(m.py());
    for (name, value) in constants::ALL {
        consts.set_item(name, value)?;
    }
    m.add("CONSTANTS", consts)?;
    m.add_function(wrap_pyfunction!(validate_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(solver_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(check_solver, m)?)?;
    m.add_function(wrap_pyfunction!(solver_method_names, m)?)?;
    m.add_function(wrap_pyfunction!(channels, m)?)?;
    m.add_function(wrap_pyfunction!(state_layout, m)?)?;
    m.add_function(wrap_pyfunction!(state_scale, m)?)?;
    m.add_function(wrap_pyfunction!(status_names, m)?)?;
    m.add_function(wrap_pyfunction!(warning_names, m)?)?;
    m.add_function(wrap_pyfunction!(warnings_kept_out, m)?)?;
    m.add_function(wrap_pyfunction!(json_schema, m)?)?;
    m.add_function(wrap_pyfunction!(summary_fields, m)?)?;
    m.add_function(wrap_pyfunction!(stage_fields, m)?)?;
    m.add_function(wrap_pyfunction!(canopy_fields, m)?)?;
    m.add_function(wrap_pyfunction!(output_names, m)?)?;
    m.add_function(wrap_pyfunction!(atmosphere, m)?)?;
    m.add_function(wrap_pyfunction!(environment_profile, m)?)?;
    batch::register(m)?;
    probability::register(m)?;
    m.add_class::<compiled::CompiledModel>()?;
    Ok(())
}

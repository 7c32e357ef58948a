//! Batch bindings (registered by `register`): Monte Carlo samples and explicit design points,
//! built and flown inside Rust on rayon threads with the GIL released; results as numpy columns.

use chutesim_core::mc::batch::{
    clear_cancel, request_cancel, run_batch as core_run_batch, BatchOptions, BatchResult, Source,
};
use chutesim_core::mc::points::Points;
use chutesim_core::mc::study::{self, check_dispersion_entry, Study};
use numpy::{PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors;
use crate::solver_from;

/// Flies samples `[start, start + count)` of the study (base scenario JSON of the core schema,
/// dispersion set JSON) with `seed` on `threads` rayon threads (None: one per core), and
/// returns a dict: `index` (int64), `status` (uint8 codes, see `status_names()`), `n_steps`
/// (uint64), `warning_flags` (uint32 bits, see `warning_names()`), `message` (list of str, empty when the sample reached the ground),
/// `input_names`, `output_names` (lists of str), `inputs` and `outputs` (dicts name -> float64
/// array). Identical for any `threads` and any split of the index range. `lanes` (1..=4, 1 by
/// default): 9-DOF samples each thread flies at once (`mc::lanes`), with identical results.
#[pyfunction]
#[pyo3(signature = (scenario_json, dispersions_json, seed, start, count, *, threads=None, lanes=1, solver=None))]
#[allow(clippy::too_many_arguments)]
fn run_batch<'py>(
    py: Python<'py>,
    scenario_json: &str,
    dispersions_json: &str,
    seed: u64,
    start: u64,
    count: u64,
    threads: Option<usize>,
    lanes: usize,
    solver: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let solver = solver_from(solver)?;
    let work = || {
        let study = Study::new(scenario_json, dispersions_json)?;
        let opts = BatchOptions {
            method: solver.method(),
            threads,
            lanes,
        };
        core_run_batch(&study, seed, start, count, &opts)
    };
    let result = run_interruptible(py, work)?;
    batch_dict(py, result)
}

/// A batch's rows as the dict `run_batch` and `run_points` return.
pub(crate) fn batch_dict(py: Python<'_>, result: BatchResult) -> PyResult<Bound<'_, PyDict>> {
    let start = result.start;
    let d = PyDict::new(py);
    let index: Vec<i64> = (0..result.len() as u64)
        .map(|i| (start + i) as i64)
        .collect();
    d.set_item("index", PyArray1::from_vec(py, index))?;
    d.set_item("status", PyArray1::from_vec(py, result.status))?;
    d.set_item("n_steps", PyArray1::from_vec(py, result.n_steps))?;
    d.set_item(
        "warning_flags",
        PyArray1::from_vec(py, result.warning_flags),
    )?;
    d.set_item("message", PyList::new(py, &result.message)?)?;
    d.set_item("input_names", PyList::new(py, &result.input_names)?)?;
    d.set_item("output_names", PyList::new(py, &result.output_names)?)?;
    let inputs = PyDict::new(py);
    for (name, col) in result.input_names.iter().zip(result.inputs) {
        inputs.set_item(name, PyArray1::from_vec(py, col))?;
    }
    d.set_item("inputs", inputs)?;
    let outputs = PyDict::new(py);
    for (name, col) in result.output_names.iter().zip(result.outputs) {
        outputs.set_item(name, PyArray1::from_vec(py, col))?;
    }
    d.set_item("outputs", outputs)?;
    Ok(d)
}

/// The rows of a (count x len(paths)) values matrix, row after row.
fn matrix(values: &PyReadonlyArray2<'_, f64>, k: usize) -> PyResult<Vec<f64>> {
    let a = values.as_array();
    if a.ncols() != k {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "values must have one column per path ({k}), got {}",
            a.ncols()
        )));
    }
    Ok(a.iter().copied().collect())
}

/// Flies explicit design points `start .. start + len(values)` (a sweep's rows): row i of
/// `values` (a 2-D float64 array, one column per path) replaces the base scenario's values at
/// `paths` for point `start + i`. Same engine, threads, cancel and dict as `run_batch` (the
/// inputs are the paths, holding the values flown, at their JSON fixed points).
/// Identical for any `threads` and any split of the rows.
#[pyfunction]
#[pyo3(signature = (scenario_json, paths, values, start, *, threads=None, lanes=1, solver=None))]
#[allow(clippy::too_many_arguments)]
fn run_points<'py>(
    py: Python<'py>,
    scenario_json: &str,
    paths: Vec<String>,
    values: PyReadonlyArray2<'py, f64>,
    start: u64,
    threads: Option<usize>,
    lanes: usize,
    solver: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let solver = solver_from(solver)?;
    let values = matrix(&values, paths.len())?;
    let work = || {
        let points = Points::new(scenario_json, paths, values, start)?;
        let opts = BatchOptions {
            method: solver.method(),
            threads,
            lanes,
        };
        core_run_batch(&points, 0, start, points.len() as u64, &opts)
    };
    let result = run_interruptible(py, work)?;
    batch_dict(py, result)
}

/// The scenario of one design point (`values`: one per path) as JSON text of the core schema:
/// what its row flew (fly it for the full time history; its summary equals the row).
#[pyfunction]
fn point_scenario(
    py: Python<'_>,
    scenario_json: &str,
    paths: Vec<String>,
    values: Vec<f64>,
) -> PyResult<String> {
    errors::run_detached(py, || {
        if values.len() != paths.len() {
            return Err(chutesim_core::CoreError::value(
                "values",
                values.len(),
                format!("must hold one value per path ({})", paths.len()),
            ));
        }
        Points::new(scenario_json, paths, values, 0)?.point_json(0)
    })
}

/// Checks design-point paths against the scenario (ScenarioError naming the path: unknown,
/// not a number, given twice). Returns `(input_names, output_names)`.
#[pyfunction]
fn validate_points(
    py: Python<'_>,
    scenario_json: &str,
    paths: Vec<String>,
) -> PyResult<(Vec<String>, Vec<String>)> {
    errors::run_detached(py, || {
        let points = Points::new(scenario_json, paths, Vec::new(), 0)?;
        Ok((points.input_names(), points.layout().names()))
    })
}

/// Runs a batch on a thread of its own with the GIL released, while this (the calling) thread
/// looks for signals every 50 ms: on Ctrl-C the batch is cancelled, every flight in progress
/// stops within one integrator step, and the KeyboardInterrupt is raised here. Panics are
/// caught as in `errors::run_detached`.
pub(crate) fn run_interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<T, chutesim_core::CoreError> + Send,
) -> PyResult<T> {
    clear_cancel();
    std::thread::scope(|scope| {
        let handle = scope.spawn(|| errors::catch_panic(work));
        let mut interrupt = None;
        while !handle.is_finished() {
            py.detach(|| std::thread::sleep(std::time::Duration::from_millis(50)));
            if interrupt.is_none() {
                if let Err(e) = py.check_signals() {
                    request_cancel();
                    interrupt = Some(e);
                }
            }
        }
        let out = handle
            .join()
            .unwrap_or_else(|_| Err(errors::Failure::Panic("batch thread".into())));
        clear_cancel();
        match interrupt {
            Some(e) => Err(e),
            None => out.map_err(errors::into_py_err),
        }
    })
}

/// Cancels every batch running in this process (from any thread): their flights stop within
/// one integrator step and each `run_batch` call raises KeyboardInterrupt. For a caller whose
/// batch runs on another thread (where Python delivers no signal).
#[pyfunction]
fn cancel_batches() {
    request_cancel();
}

/// The dispersed scenario of sample `index` as JSON text of the core schema (fly it to get
/// that sample's full time history; its summary equals the batch row).
#[pyfunction]
fn sample_scenario(
    py: Python<'_>,
    scenario_json: &str,
    dispersions_json: &str,
    seed: u64,
    index: u64,
) -> PyResult<String> {
    errors::run_detached(py, || {
        Study::new(scenario_json, dispersions_json)?.sample_json(seed, index)
    })
}

/// The dispersed input values of sample `index`, one per dispersion (the batch's input row).
#[pyfunction]
fn sample_inputs(
    py: Python<'_>,
    scenario_json: &str,
    dispersions_json: &str,
    seed: u64,
    index: u64,
) -> PyResult<Vec<f64>> {
    errors::run_detached(py, || {
        let study = Study::new(scenario_json, dispersions_json)?;
        study.check_indices(index, 1)?;
        Ok(study.inputs(seed, index))
    })
}

/// Checks every dispersion path and parameter against the scenario (and, with `n`, that
/// samples 0..n exist); raises `DispersionError` naming the path. Returns
/// `(input_names, output_names)`.
#[pyfunction]
#[pyo3(signature = (scenario_json, dispersions_json, n=None))]
fn validate_dispersions(
    py: Python<'_>,
    scenario_json: &str,
    dispersions_json: &str,
    n: Option<u64>,
) -> PyResult<(Vec<String>, Vec<String>)> {
    errors::run_detached(py, || {
        let study = Study::new(scenario_json, dispersions_json)?;
        if let Some(n) = n {
            study.check_indices(0, n)?;
        }
        Ok((study.input_names(), study.layout().names()))
    })
}

/// Checks one dispersion entry as written (JSON of an entry of the dispersion document:
/// path or paths, apply, name, `dist` and its parameters) without a scenario; returns the
/// distribution as the study uses it (JSON: a left-out mean filled in), or raises
/// `DispersionError` naming its path.
#[pyfunction]
fn check_dispersion(py: Python<'_>, entry_json: &str) -> PyResult<String> {
    errors::run_detached(py, || check_dispersion_entry(entry_json))
}

/// Checks a dispersion set on its own, without a scenario (JSON of the core's document: each
/// entry as `check_dispersion` does, and no two column names alike); raises `DispersionError`
/// naming the path.
#[pyfunction]
fn check_dispersion_set(py: Python<'_>, set_json: &str) -> PyResult<()> {
    errors::run_detached(py, || study::check_dispersion_set(set_json))
}

/// Checks a dispersion file's `[weather]` table (JSON) and returns it with its defaults filled
/// in (JSON), or raises `DispersionError` naming `weather.<key>`.
#[pyfunction]
fn check_weather(py: Python<'_>, table_json: &str) -> PyResult<String> {
    errors::run_detached(py, || study::check_weather(table_json))
}

/// Checks a distribution on its own (JSON: `{"dist": kind, parameters}`); raises
/// `DispersionError` naming the parameter at fault.
#[pyfunction]
fn check_distribution(py: Python<'_>, dist_json: &str) -> PyResult<()> {
    errors::run_detached(py, || study::check_distribution(dist_json))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_dispersion, m)?)?;
    m.add_function(wrap_pyfunction!(check_distribution, m)?)?;
    m.add_function(wrap_pyfunction!(check_dispersion_set, m)?)?;
    m.add_function(wrap_pyfunction!(check_weather, m)?)?;
    m.add_function(wrap_pyfunction!(run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(cancel_batches, m)?)?;
    m.add_function(wrap_pyfunction!(sample_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(sample_inputs, m)?)?;
    m.add_function(wrap_pyfunction!(validate_dispersions, m)?)?;
    m.add_function(wrap_pyfunction!(run_points, m)?)?;
    m.add_function(wrap_pyfunction!(point_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(validate_points, m)?)?;
    Ok(())
}

//! Probability-estimator bindings (registered by `register`): a study's standard-normal space
//! (its continuous coordinates and discrete factors), batches of points of that space flown
//! by the batch engine, one point's scenario, and a distribution's inverse-CDF transform.

use chutesim_core::mc::batch::{run_batch as core_run_batch, BatchOptions, Source};
use chutesim_core::mc::study::{distribution, NormalPoints, Study};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::batch::{batch_dict, run_interruptible};
use crate::errors;
use crate::solver_from;

/// The standard-normal space of a study: a dict with `coordinates` (the column names of the
/// continuous dispersions, one coordinate each, declared order), `factors` (a list of
/// `(names, levels)`: the discrete inputs, each with its number of equally likely rows),
/// `input_names` and `output_names` (the batch's columns).
#[pyfunction]
fn normal_space<'py>(
    py: Python<'py>,
    scenario_json: &str,
    dispersions_json: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let study = errors::run_detached(py, || Study::new(scenario_json, dispersions_json))?;
    let names = study.input_names();
    let d = PyDict::new(py);
    let coords: Vec<&str> = study
        .normal_dims()
        .iter()
        .map(|&k| names[k].as_str())
        .collect();
    d.set_item("coordinates", PyList::new(py, coords)?)?;
    let factors = PyList::empty(py);
    for f in study.factors() {
        factors.append((f.names.clone(), f.levels))?;
    }
    d.set_item("factors", factors)?;
    d.set_item("input_names", PyList::new(py, &names)?)?;
    d.set_item("output_names", PyList::new(py, study.layout().names())?)?;
    Ok(d)
}

fn rows_of<T: Copy + numpy::Element>(a: &PyReadonlyArray2<'_, T>) -> (usize, usize, Vec<T>) {
    let v = a.as_array();
    (v.nrows(), v.ncols(), v.iter().copied().collect())
}

/// Flies points `start .. start + len(u)` of the study's standard-normal space: row i of `u`
/// (float64, one column per coordinate of `normal_space`) with the factor rows of row i of
/// `levels` (uint64, one column per factor). The same engine, threads, cancel and dict as
/// `run_batch` (the inputs are the dispersed values flown). Identical for any `threads`.
#[pyfunction]
#[pyo3(signature = (scenario_json, dispersions_json, u, levels, start, *, threads=None, lanes=1, solver=None))]
#[allow(clippy::too_many_arguments)]
fn run_normal_points<'py>(
    py: Python<'py>,
    scenario_json: &str,
    dispersions_json: &str,
    u: PyReadonlyArray2<'py, f64>,
    levels: PyReadonlyArray2<'py, u64>,
    start: u64,
    threads: Option<usize>,
    lanes: usize,
    solver: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let solver = solver_from(solver)?;
    let (n, _, u) = rows_of(&u);
    let (_, _, levels) = rows_of(&levels);
    let levels: Vec<usize> = levels.into_iter().map(|l| l as usize).collect();
    let work = || {
        let study = Study::new(scenario_json, dispersions_json)?;
        let points = NormalPoints::new(study, u, levels, n, start)?;
        let opts = BatchOptions {
            method: solver.method(),
            threads,
            lanes,
        };
        core_run_batch(&points, 0, start, n as u64, &opts)
    };
    let result = run_interruptible(py, work)?;
    batch_dict(py, result)
}

/// The scenario of one point of the standard-normal space (`u`: one value per coordinate,
/// `levels`: one row per factor) as JSON text of the core schema: what its row flew.
#[pyfunction]
fn normal_point_scenario(
    py: Python<'_>,
    scenario_json: &str,
    dispersions_json: &str,
    u: Vec<f64>,
    levels: Vec<usize>,
) -> PyResult<String> {
    errors::run_detached(py, || {
        let study = Study::new(scenario_json, dispersions_json)?;
        NormalPoints::new(study, u, levels, 1, 0)?.point_json(0)
    })
}

/// A distribution's (JSON: `{"dist": kind, parameters}`) values at standard-normal
/// coordinates `u`: `F⁻¹(Φ(u))`. Raises `DispersionError` naming the parameter at fault, or
/// for `samples` (a discrete input, not transformed).
#[pyfunction]
fn distribution_from_normal<'py>(
    py: Python<'py>,
    dist_json: &str,
    u: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let u: Vec<f64> = u.as_array().iter().copied().collect();
    let out = errors::run_detached(py, || {
        let dist = distribution(dist_json)?;
        u.iter()
            .map(|&x| {
                dist.from_standard_normal(x).ok_or_else(|| {
                    chutesim_core::CoreError::InvalidDispersion {
                        field: "dist".into(),
                        reason: "samples is a discrete input: it has no inverse-CDF transform"
                            .into(),
                    }
                })
            })
            .collect::<Result<Vec<f64>, _>>()
    })?;
    Ok(PyArray1::from_vec(py, out))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(normal_space, m)?)?;
    m.add_function(wrap_pyfunction!(run_normal_points, m)?)?;
    m.add_function(wrap_pyfunction!(normal_point_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(distribution_from_normal, m)?)?;
    Ok(())
}

//! Core results as Python objects: dicts of floats and numpy arrays.

use chutesim_core::mission::output::{
    channel_values, state_names, Channel, CANOPY_FIELDS, CHANNELS, STAGE_FIELDS, SUMMARY_FIELDS,
};
use chutesim_core::mission::{FiredEvent, Recording, SimResult, StageSummary, Summary};
use chutesim_core::CoreError;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

pub fn stage_summary<'py>(
    py: Python<'py>,
    name: &str,
    s: &StageSummary,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", name)?;
    for f in STAGE_FIELDS {
        d.set_item(f.name, (f.get)(s))?;
    }
    let canopies = PyList::empty(py);
    for c in s.canopies.iter().take(s.n_canopies) {
        let cd = PyDict::new(py);
        for f in CANOPY_FIELDS {
            cd.set_item(f.name, (f.get)(c))?;
        }
        canopies.append(cd)?;
    }
    d.set_item("canopies", canopies)?;
    Ok(d)
}

pub fn summary<'py>(
    py: Python<'py>,
    s: &Summary,
    stage_names: &[String],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in SUMMARY_FIELDS {
        d.set_item(f.name, (f.get)(s))?;
    }
    d.set_item("n_steps", s.n_steps)?;
    d.set_item("n_rhs", s.n_rhs)?;
    d.set_item("n_rhs_peaks", s.n_rhs_peaks)?;
    let warnings: Vec<&str> = s.warnings.iter().map(|w| w.text.as_str()).collect();
    d.set_item("warnings", PyList::new(py, warnings)?)?;
    d.set_item("warning_flags", s.warning_flags())?;
    d.set_item("energy_rise", s.energy_rise)?;
    let stages = PyList::empty(py);
    for (name, st) in stage_names.iter().zip(&s.stages) {
        stages.append(stage_summary(py, name, st)?)?;
    }
    d.set_item("stages", stages)?;
    Ok(d)
}

fn event<'py>(py: Python<'py>, e: &FiredEvent) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", &e.name)?;
    d.set_item("kind", &e.kind)?;
    d.set_item("t_s", e.t_s)?;
    d.set_item("state", PyArray1::from_slice(py, &e.state))?;
    let values = PyDict::new(py);
    for (c, v) in CHANNELS.iter().zip(channel_values(&e.obs)) {
        values.set_item(c.name, v)?;
    }
    d.set_item("values", values)?;
    Ok(d)
}

/// The channels a caller asked for, as indices into `CHANNELS` (None: all, in order); an
/// unknown name is an error naming `channels`.
pub fn channel_selection(names: Option<&[String]>) -> Result<Option<Vec<usize>>, CoreError> {
    let Some(names) = names else {
        return Ok(None);
    };
    let mut out = Vec::with_capacity(names.len());
    for name in names {
        let Some(i) = CHANNELS.iter().position(|c| c.name == name) else {
            let known: Vec<&str> = CHANNELS.iter().map(|c| c.name).collect();
            return Err(CoreError::value(
                "channels",
                name,
                format!("unknown channel; channels are {}", known.join(", ")),
            ));
        };
        if !out.contains(&i) {
            out.push(i);
        }
    }
    Ok(Some(out))
}

fn recording<'py>(
    py: Python<'py>,
    rec: &Recording,
    selection: Option<&[usize]>,
    out: &Bound<'py, PyDict>,
) -> PyResult<()> {
    let n = rec.t_s.len();
    out.set_item("t_s", PyArray1::from_slice(py, &rec.t_s))?;
    let chosen: Vec<&Channel> = match selection {
        None => CHANNELS.iter().collect(),
        Some(idx) => idx.iter().map(|&i| &CHANNELS[i]).collect(),
    };
    // One pass over the observations (each is read once, while it is in cache).
    // (Not `vec![Vec::with_capacity(n); k]`: its clones would not keep the capacity.)
    let mut cols: Vec<Vec<f64>> = (0..chosen.len()).map(|_| Vec::with_capacity(n)).collect();
    for o in &rec.obs {
        for (col, c) in cols.iter_mut().zip(&chosen) {
            col.push((c.get)(o));
        }
    }
    let channels = PyDict::new(py);
    for (c, col) in chosen.iter().zip(cols) {
        channels.set_item(c.name, PyArray1::from_vec(py, col))?;
    }
    out.set_item("channels", channels)?;
    let states = PyArray1::from_slice(py, &rec.states).reshape([n, rec.n_state])?;
    out.set_item("states", states)?;
    out.set_item("state_names", state_names(rec.n_state))?;
    Ok(())
}

/// A flight's result dict; with `selection` (indices into `CHANNELS`) only those channels
/// are converted.
pub fn sim_result<'py>(
    py: Python<'py>,
    r: &SimResult,
    stage_names: &[String],
    selection: Option<&[usize]>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("status", r.status.name())?;
    d.set_item("status_code", r.status as u8)?;
    d.set_item("message", &r.message)?;
    d.set_item("summary", summary(py, &r.summary, stage_names)?)?;
    let events = PyList::empty(py);
    for e in &r.events {
        events.append(event(py, e)?)?;
    }
    d.set_item("events", events)?;
    if let Some(rec) = &r.recording {
        recording(py, rec, selection, &d)?;
    }
    Ok(d)
}

/// (name, unit) of every output channel.
pub fn channel_units() -> Vec<(&'static str, &'static str)> {
    CHANNELS.iter().map(|c| (c.name, c.unit)).collect()
}

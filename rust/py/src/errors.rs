//! One mapping from the core's error enum to the Python exception tree of `chutesim.errors`
//! (defined in Python so it pickles and documents itself; looked up here by name).

use chutesim_core::CoreError;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// The Python class name and (field, value) a core error maps to.
pub fn classify(e: &CoreError) -> (&'static str, Option<String>, Option<String>) {
    match e {
        CoreError::InvalidValue { field, value, .. } => {
            ("ScenarioError", Some(field.clone()), Some(value.clone()))
        }
        CoreError::InvalidTable { field, .. } => ("TableError", Some(field.clone()), None),
        CoreError::InvalidEvents { field, .. } => ("EventError", Some(field.clone()), None),
        CoreError::Parse { field, .. } => ("ScenarioError", field.clone(), None),
        CoreError::InvalidDispersion { field, .. } => {
            ("DispersionError", Some(field.clone()), None)
        }
        CoreError::Integration { .. } => ("IntegrationError", None, None),
    }
}

/// Converts a core error into the matching `chutesim.errors` exception.
pub fn to_py_err(py: Python<'_>, e: CoreError) -> PyErr {
    let (class, field, value) = classify(&e);
    let message = e.to_string();
    let built = (|| -> PyResult<PyErr> {
        let module = py.import("chutesim.errors")?;
        let cls = module.getattr(class)?;
        let exc = if class == "IntegrationError" {
            cls.call1((message.clone(),))?
        } else {
            cls.call1((message.clone(), field, value))?
        };
        Ok(PyErr::from_value(exc))
    })();
    // If the Python side is unavailable, still raise something that says what happened.
    built.unwrap_or_else(|_| PyRuntimeError::new_err(message))
}

/// Runs `f` with the GIL released, catching any panic so none crosses the FFI, and maps
/// core errors to Python exceptions: the one wrapper every long call goes through.
pub fn run_detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, CoreError> + Send,
) -> PyResult<T> {
    let out = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
    match out {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_py_err(py, e)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in chutesim core (please report): {what}"
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variant_has_a_class_and_keeps_the_field() {
        let cases = [
            (
                CoreError::value("stages[0].mass_kg", -1.0, "must be > 0"),
                "ScenarioError",
            ),
            (CoreError::table("forebody.aero.ca", "x"), "TableError"),
            (
                CoreError::events("events[1].action.stage", "x"),
                "EventError",
            ),
            (
                CoreError::parse(
                    Some("stages[1].normal_force.kind".into()),
                    "unknown variant",
                ),
                "ScenarioError",
            ),
            (CoreError::parse(None, "EOF while parsing"), "ScenarioError"),
            (
                CoreError::InvalidDispersion {
                    field: "release.mach".into(),
                    reason: "x".into(),
                },
                "DispersionError",
            ),
            (
                CoreError::Integration {
                    t_s: 1.0,
                    reason: "x".into(),
                    non_finite: false,
                },
                "IntegrationError",
            ),
        ];
        for (e, want) in cases {
            let (class, field, _) = classify(&e);
            assert_eq!(class, want);
            match &e {
                CoreError::InvalidValue { field: f, .. } => {
                    assert_eq!(field.as_deref(), Some(f.as_str()));
                }
                CoreError::Parse { field: f, .. } => assert_eq!(&field, f),
                _ => {}
            }
        }
    }
}

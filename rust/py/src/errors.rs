//! One mapping from the core's error enum to the Python exception tree of `chutesim.errors`
//! (defined in Python so it pickles and documents itself; bound here as typed handles).

use chutesim_core::CoreError;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

pyo3::import_exception!(chutesim.errors, ScenarioError);
pyo3::import_exception!(chutesim.errors, TableError);
pyo3::import_exception!(chutesim.errors, EventError);
pyo3::import_exception!(chutesim.errors, DispersionError);
pyo3::import_exception!(chutesim.errors, IntegrationError);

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
        CoreError::Cancelled => ("KeyboardInterrupt", None, None),
    }
}

/// Converts a core error into the matching `chutesim.errors` exception (message, field,
/// value; an integration error carries its message only).
pub fn to_py_err(_py: Python<'_>, e: CoreError) -> PyErr {
    let (class, field, value) = classify(&e);
    let message = e.to_string();
    let args = (message.clone(), field, value);
    match class {
        "ScenarioError" => ScenarioError::new_err(args),
        "TableError" => TableError::new_err(args),
        "EventError" => EventError::new_err(args),
        "DispersionError" => DispersionError::new_err(args),
        "IntegrationError" => IntegrationError::new_err((message,)),
        "KeyboardInterrupt" => pyo3::exceptions::PyKeyboardInterrupt::new_err(message),
        _ => PyRuntimeError::new_err(message),
    }
}

/// A panic of the core, caught: what any long call gets instead of a panic across the FFI.
pub enum Failure {
    Core(CoreError),
    Panic(String),
}

/// Runs `f`, catching any panic (its message kept).
pub fn catch_panic<T>(f: impl FnOnce() -> Result<T, CoreError>) -> Result<T, Failure> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(Failure::Core(e)),
        Err(panic) => Err(Failure::Panic(
            panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into()),
        )),
    }
}

/// A failure as the Python exception to raise.
pub fn into_py_err(py: Python<'_>, f: Failure) -> PyErr {
    match f {
        Failure::Core(e) => to_py_err(py, e),
        Failure::Panic(what) => internal(&what),
    }
}

/// The RuntimeError of an internal error (a caught panic).
pub fn internal(what: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "internal error in chutesim core (please report): {what}"
    ))
}

/// Runs `f` with the GIL released, catching any panic so none crosses the FFI, and maps
/// core errors to Python exceptions: the one wrapper every long call goes through.
pub fn run_detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, CoreError> + Send,
) -> PyResult<T> {
    py.detach(|| catch_panic(f))
        .map_err(|failure| into_py_err(py, failure))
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
            (CoreError::Cancelled, "KeyboardInterrupt"),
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

//! One mapping from the core's error enum to the Python exception tree of `chutesim.errors`
//! (defined in Python so it pickles and documents itself; bound here as typed handles).

use chutesim_core::CoreError;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;

pyo3::import_exception!(chutesim.errors, ScenarioError);
pyo3::import_exception!(chutesim.errors, TableError);
pyo3::import_exception!(chutesim.errors, EventError);
pyo3::import_exception!(chutesim.errors, DispersionError);
pyo3::import_exception!(chutesim.errors, IntegrationError);

/// The `chutesim.errors` exception of a core error: one match on the variants, each to its
/// imported exception type, with (message, field, value) (an integration error its message
/// only; a cancel is Python's KeyboardInterrupt).
pub fn to_py_err(e: CoreError) -> PyErr {
    let message = e.to_string();
    let no_value: Option<String> = None;
    match e {
        CoreError::InvalidValue { field, value, .. } => {
            ScenarioError::new_err((message, Some(field), Some(value)))
        }
        CoreError::InvalidTable { field, .. } => {
            TableError::new_err((message, Some(field), no_value))
        }
        CoreError::InvalidEvents { field, .. } => {
            EventError::new_err((message, Some(field), no_value))
        }
        CoreError::Parse { field, .. } => ScenarioError::new_err((message, field, no_value)),
        CoreError::InvalidDispersion { field, .. } => {
            DispersionError::new_err((message, Some(field), no_value))
        }
        CoreError::Integration { .. } => IntegrationError::new_err((message,)),
        CoreError::Cancelled => PyKeyboardInterrupt::new_err(message),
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
pub fn into_py_err(f: Failure) -> PyErr {
    match f {
        Failure::Core(e) => to_py_err(e),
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
    py.detach(|| catch_panic(f)).map_err(into_py_err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use pyo3::types::PyModule;

    /// Stand-ins for `chutesim.errors` (the real module needs numpy), with its hierarchy, so
    /// that `import_exception!` binds to them in an embedded interpreter.
    const STAND_INS: &std::ffi::CStr = c"
class ChutesimError(Exception): pass
class ScenarioError(ChutesimError, ValueError): pass
class TableError(ScenarioError): pass
class EventError(ScenarioError): pass
class DispersionError(ChutesimError, ValueError): pass
class IntegrationError(ChutesimError, RuntimeError): pass
";

    fn with_stand_ins(check: impl FnOnce(Python<'_>)) {
        Python::initialize();
        Python::attach(|py| {
            let errors =
                PyModule::from_code(py, STAND_INS, c"chutesim/errors.py", c"chutesim.errors")
                    .unwrap();
            let package = PyModule::new(py, "chutesim").unwrap();
            package.setattr("errors", &errors).unwrap();
            let modules = py.import("sys").unwrap().getattr("modules").unwrap();
            modules.set_item("chutesim", package).unwrap();
            modules.set_item("chutesim.errors", errors).unwrap();
            check(py)
        })
    }

    /// Whether `err` is exactly of the exception type `T`.
    fn is_exactly<T: pyo3::PyTypeInfo>(py: Python<'_>, err: &PyErr) -> bool {
        err.get_type(py).is(T::type_object(py))
    }

    #[test]
    fn every_variant_maps_to_its_exception_type_with_its_field() {
        with_stand_ins(|py| {
            let value = CoreError::value("stages[0].mass_kg", -1.0, "must be > 0");
            let err = to_py_err(value.clone());
            assert!(is_exactly::<ScenarioError>(py, &err));
            let args: (String, Option<String>, Option<String>) =
                err.value(py).getattr("args").unwrap().extract().unwrap();
            assert_eq!(
                args,
                (
                    value.to_string(),
                    Some("stages[0].mass_kg".into()),
                    Some("-1.0".into())
                )
            );
            let field_of = |err: &PyErr| -> Option<String> {
                err.value(py)
                    .getattr("args")
                    .unwrap()
                    .get_item(1)
                    .unwrap()
                    .extract()
                    .unwrap()
            };
            let table = to_py_err(CoreError::table("forebody.aero.ca", "x"));
            assert!(is_exactly::<TableError>(py, &table));
            assert_eq!(field_of(&table).as_deref(), Some("forebody.aero.ca"));
            let events = to_py_err(CoreError::events("events[1].action.stage", "x"));
            assert!(is_exactly::<EventError>(py, &events));
            assert_eq!(field_of(&events).as_deref(), Some("events[1].action.stage"));
            let parse = to_py_err(CoreError::parse(
                Some("stages[1].normal_force.kind".into()),
                "unknown variant",
            ));
            assert!(is_exactly::<ScenarioError>(py, &parse));
            assert_eq!(
                field_of(&parse).as_deref(),
                Some("stages[1].normal_force.kind")
            );
            let whole = to_py_err(CoreError::parse(None, "EOF while parsing"));
            assert!(is_exactly::<ScenarioError>(py, &whole));
            assert_eq!(field_of(&whole), None);
            let dispersion = to_py_err(CoreError::InvalidDispersion {
                field: "release.mach".into(),
                reason: "x".into(),
            });
            assert!(is_exactly::<DispersionError>(py, &dispersion));
            assert_eq!(field_of(&dispersion).as_deref(), Some("release.mach"));
            let integration = to_py_err(CoreError::Integration {
                t_s: 1.0,
                reason: "x".into(),
                non_finite: false,
            });
            assert!(is_exactly::<IntegrationError>(py, &integration));
            let cancelled = to_py_err(CoreError::Cancelled);
            assert!(is_exactly::<PyKeyboardInterrupt>(py, &cancelled));
        });
    }
}

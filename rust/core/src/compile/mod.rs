//! Compiling the scenario document (`crate::config`) into a validated, ready-to-fly model:
//! every rule of the document lives here, with the field it names. One file a part of the
//! scenario: `environment`, `forebody`, `stage` (parachute stages; their `cpas` inflation law
//! and `wake` table), `release`, `events` (the event sequence, checked by `mission::events`),
//! `failure` (the off-nominal cases); `model` holds the `Model` itself and
//! re-exports the compiled types (the crate re-exports it as `crate::model`).

pub mod canopy_aero;
pub mod cluster;
pub mod cpas;
pub mod environment;
pub mod events;
pub mod failure;
pub mod forebody;
mod forebody_aero;
pub mod model;
pub mod release;
pub mod stage;
pub mod wake;

use crate::error::{CoreError, CoreResult, ValueText};

/// An out-of-range entry of a table (a [`CoreError::InvalidTable`] naming the entry).
pub(crate) fn table_entry(field: String, value: impl ValueText, reason: &str) -> CoreError {
    CoreError::table(field, format!("{} ({reason})", value.value_text()))
}

/// Stage and event names are path segments (`stages.descent.ct_scale`) and CSV column and
/// plot labels, so they must be non-empty, free of the path syntax, of control characters
/// (a line break would split a CSV header) and of blanks at either end (a reader that trims
/// cells, or a user typing the path, would name another stage).
pub(crate) fn check_name(field: &str, name: &str) -> CoreResult<()> {
    let reason = if name.is_empty() || name.contains(['.', '[', ']']) {
        "names must be non-empty without '.', '[' or ']'"
    } else if name.chars().any(char::is_control) {
        "names must not hold control characters (line breaks, tabs)"
    } else if name.trim() != name {
        "names must not begin or end with blanks"
    } else {
        return Ok(());
    };
    Err(CoreError::value(field, format!("{name:?}"), reason))
}

//! `[forebody.aero]`'s kinds: the tag `kind` may be left out, meaning `total_alpha` (the
//! document before the kinds existed), in the parser and in the schema.

use std::cell::Cell;

use schemars::Schema;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

use super::ForebodyAeroConfig;

/// The tag of the default kind.
const DEFAULT_KIND: &str = "total_alpha";

thread_local! {
    /// Set while a canonical document (one the core serialised, which always names `kind`)
    /// is deserialised: the tag needs no default, so the table is read straight through
    /// instead of being copied into a `Value` first. A Monte Carlo sample parses its document
    /// each time, and that copy was 5 % of a sample's instructions.
    static CANONICAL: Cell<bool> = const { Cell::new(false) };
}

/// Runs `parse` with the canonical fast path on (reset on return, whatever `parse` returns).
pub(super) fn parsing_canonical<T>(parse: impl FnOnce() -> T) -> T {
    struct Reset(bool);
    impl Drop for Reset {
        fn drop(&mut self) {
            CANONICAL.with(|c| c.set(self.0));
        }
    }
    let _reset = Reset(CANONICAL.with(|c| c.replace(true)));
    parse()
}

/// Deserialises `[forebody.aero]`, reading a table without `kind` as `total_alpha`.
pub(super) fn with_default_kind<'de, D: Deserializer<'de>>(
    de: D,
) -> Result<ForebodyAeroConfig, D::Error> {
    if CANONICAL.with(Cell::get) {
        return ForebodyAeroConfig::deserialize(de);
    }
    let mut value = serde_json::Value::deserialize(de)?;
    if let Some(table) = value.as_object_mut() {
        table
            .entry("kind")
            .or_insert_with(|| serde_json::Value::from(DEFAULT_KIND));
    }
    let mut track = serde_path_to_error::Track::new();
    let de = serde_path_to_error::Deserializer::new(value, &mut track);
    ForebodyAeroConfig::deserialize(de).map_err(|e| {
        let at = track.path().to_string();
        if at.is_empty() || at == "?" {
            D::Error::custom(e)
        } else {
            D::Error::custom(format!("{at}: {e}"))
        }
    })
}

/// The schema's `total_alpha` variant does not require `kind` (the parser defaults it).
pub(super) fn kind_optional_for_total_alpha(schema: &mut Schema) {
    let Some(variants) = schema.get_mut("oneOf").and_then(|v| v.as_array_mut()) else {
        return;
    };
    for v in variants {
        let is_default =
            v.pointer("/properties/kind/const").and_then(|k| k.as_str()) == Some(DEFAULT_KIND);
        if !is_default {
            continue;
        }
        if let Some(required) = v.get_mut("required").and_then(|r| r.as_array_mut()) {
            required.retain(|r| r.as_str() != Some("kind"));
        }
        if let Some(kind) = v.pointer_mut("/properties/kind") {
            kind["default"] = serde_json::Value::from(DEFAULT_KIND);
        }
    }
}

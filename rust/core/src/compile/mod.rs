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

/// Runs `check` on the field `name` of `p` (`stages[0]`, `mass_kg`), writing its path
/// (`stages[0].mass_kg`) only if the check fails: whether a check passes never depends on the
/// name it is given, and a model compiled per Monte Carlo sample checks a few hundred fields.
pub(crate) fn at<T>(p: &str, name: &str, check: impl Fn(&str) -> CoreResult<T>) -> CoreResult<T> {
    lazily(|| format!("{p}.{name}"), check)
}

/// Runs `check` on the field `field()` names, calling `field` only if the check fails (as
/// [`at`]).
pub(crate) fn lazily<T>(
    field: impl FnOnce() -> String,
    check: impl Fn(&str) -> CoreResult<T>,
) -> CoreResult<T> {
    check("").or_else(|_| check(&field()))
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

#[cfg(test)]
mod tests {
    use serde_json::{json, Value};

    use crate::config::ScenarioConfig;
    use crate::error::CoreError;
    use crate::model::Model;

    const BASE: &str = include_str!("../../tests/data/notional_laydown.json");

    /// The field a compile error names.
    fn field_of(e: CoreError) -> String {
        match e {
            CoreError::InvalidValue { field, .. }
            | CoreError::InvalidTable { field, .. }
            | CoreError::InvalidEvents { field, .. } => field,
            other => panic!("unexpected {other:?}"),
        }
    }

    /// The checks whose field is named only on failure (`at`, `lazily`) still name its
    /// whole path: one bad value at a time.
    #[test]
    fn lazily_named_checks_name_the_whole_path() {
        let cases: [(&str, Value); 17] = [
            ("/stages/1/mass_kg", json!(-1.0)),
            ("/stages/0/diameter_m", json!(0.0)),
            ("/stages/1/ct_scale", json!(-0.5)),
            ("/stages/1/ct_mach", json!([0.0, 0.0])),
            ("/stages/1/ct", json!([0.8])),
            ("/stages/1/riser/ea_n", json!(-2.0)),
            ("/stages/1/riser/damping_ratio", json!(-0.1)),
            ("/stages/1/design_factor", json!(0.5)),
            ("/stages/1/torsion_damping_nms_per_rad", json!(-1.0)),
            ("/stages/1/added_mass_coeff", json!(-1.0)),
            ("/stages/1/normal_force/cn_alpha_per_rad", json!(-1.0)),
            ("/stages/1/inflation/fill_constant", json!(0.0)),
            ("/stages/1/inflation/fraction", json!([0.0, 1.0])),
            ("/stages/1/name", json!("de.scent")),
            ("/events/0/trigger/t_s", json!(-1.0)),
            ("/events/2/trigger/dt_s", json!(-1.0)),
            ("/forebody/aero/cm_scale", json!(-1.0)),
        ];
        for (pointer, bad) in cases {
            let mut doc: Value = serde_json::from_str(BASE).unwrap();
            *doc.pointer_mut(pointer).unwrap() = bad;
            let cfg = ScenarioConfig::from_json(&doc.to_string()).unwrap();
            let want = pointer[1..]
                .split('/')
                .map(|s| match s.parse::<usize>() {
                    Ok(i) => format!("[{i}]"),
                    Err(_) => format!(".{s}"),
                })
                .collect::<String>()
                .trim_start_matches('.')
                .replace(".[", "[");
            let e = Model::compile(&cfg).expect_err(pointer);
            assert_eq!(field_of(e), want, "{pointer}");
        }
        assert!(Model::compile(&ScenarioConfig::from_json(BASE).unwrap()).is_ok());
    }

    #[test]
    fn a_passing_check_writes_no_name() {
        let named = std::cell::Cell::new(0);
        let ok = super::lazily(
            || {
                named.set(named.get() + 1);
                "x".into()
            },
            |f| crate::error::positive(f, 1.0),
        );
        assert_eq!((ok.unwrap(), named.get()), (1.0, 0));
        let bad = super::lazily(
            || {
                named.set(named.get() + 1);
                "stages[0].mass_kg".into()
            },
            |f| crate::error::positive(f, -1.0),
        );
        assert_eq!(field_of(bad.unwrap_err()), "stages[0].mass_kg");
        assert_eq!(named.get(), 1);
    }
}

//! Tests of reading the scenario document: errors name the JSON path, defaults fill in.

use super::environment::default_blend_depth;
use super::*;
use serde_json::{json, Value};

const BASE: &str = include_str!("../../tests/data/notional_laydown.json");

fn parse_err(text: &str) -> CoreError {
    ScenarioConfig::from_json(text).unwrap_err()
}

/// The fixture scenario with one edit at a JSON pointer.
fn edited(pointer: &str, value: Value) -> String {
    let mut doc: Value = serde_json::from_str(BASE).unwrap();
    *doc.pointer_mut(pointer)
        .unwrap_or_else(|| panic!("{pointer}")) = value;
    doc.to_string()
}

fn field_of(text: &str) -> Option<String> {
    match parse_err(text) {
        CoreError::Parse { field, .. } => field,
        other => panic!("{text}: {other:?}"),
    }
}

#[test]
fn parse_errors_name_the_json_path() {
    assert!(ScenarioConfig::from_json(BASE).is_ok());
    let cases = [
        ("/release/alt_m", json!("high"), "release.alt_m"),
        ("/stages/1/name", json!(3), "stages[1].name"),
        (
            "/stages/1/normal_force",
            json!({"kind": "nope"}),
            "stages[1].normal_force.kind",
        ),
        (
            "/stages/1/reefing",
            json!([{"fraction": 0.5}, {"fraction": [1]}]),
            "stages[1].reefing[1].fraction",
        ),
        ("/events", json!(5), "events"),
        ("/model", json!("6dof"), "model"),
    ];
    for (pointer, value, want) in cases {
        let text = edited(pointer, value);
        assert_eq!(field_of(&text).as_deref(), Some(want), "{pointer}");
    }
    // An unknown key is named by the path of the table that holds it.
    let mut doc: Value = serde_json::from_str(BASE).unwrap();
    doc["stages"][1]["riser"]["typo_n"] = json!(1.0);
    let text = doc.to_string();
    assert_eq!(field_of(&text).as_deref(), Some("stages[1].riser.typo_n"));
    match parse_err(&text) {
        CoreError::Parse { reason, .. } => {
            assert!(reason.starts_with("unknown field"), "{reason}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn parse_errors_use_the_python_layers_words() {
    let reason = |pointer: &str, value: Value| match parse_err(&edited(pointer, value)) {
        CoreError::Parse { reason, .. } => reason,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        reason("/release/alt_m", json!("high")),
        "must be a number, got string \"high\""
    );
    assert_eq!(
        reason("/end/max_steps", json!(2.5)),
        "must be a whole number, got floating point `2.5`"
    );
    assert_eq!(
        reason("/model", json!("6dof")),
        "unknown value; expected one of: '9dof', '12dof', '3dof'"
    );
    assert_eq!(
        reason("/stages/1/normal_force", json!({"kind": "wing"})),
        "unknown kind; expected one of: 'axisymmetric', 'lifting'"
    );
    assert_eq!(
        reason("/stages", json!(3)),
        "must be a list, got integer `3`"
    );
    let mut doc: Value = serde_json::from_str(BASE).unwrap();
    doc["end"]["typo"] = json!(1);
    match parse_err(&doc.to_string()) {
        CoreError::Parse { reason, .. } => assert!(
            reason.starts_with("unknown field; expected one of: t_max_s, impact_point"),
            "{reason}"
        ),
        other => panic!("{other:?}"),
    }
    let mut doc: Value = serde_json::from_str(BASE).unwrap();
    doc["release"].as_object_mut().unwrap().remove("alt_m");
    match parse_err(&doc.to_string()) {
        CoreError::Parse { field, reason } => {
            assert_eq!(field.as_deref(), Some("release.alt_m"));
            assert_eq!(reason, "required field is missing");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn blend_depth_default_is_the_physics_one() {
    assert_eq!(
        default_blend_depth(),
        crate::physics::sounding::DEFAULT_BLEND_DEPTH_M
    );
}

#[test]
fn whole_document_errors_have_no_path() {
    for text in ["", "not json", "{", "3", &format!("{BASE} x")] {
        assert_eq!(field_of(text), None, "{text:?}");
    }
}

#[test]
fn message_names_the_path() {
    let e = parse_err(&edited("/release/alt_m", json!("high")));
    assert!(
        e.to_string()
            .starts_with("invalid scenario at `release.alt_m`: "),
        "{e}"
    );
    let e = parse_err("{");
    assert!(e.to_string().starts_with("invalid scenario: "), "{e}");
}

#[test]
fn a_canonical_document_parses_as_the_plain_path_does_and_the_fast_path_ends_with_it() {
    let cfg = ScenarioConfig::from_json(BASE).unwrap();
    let canonical = serde_json::to_value(&cfg).unwrap();
    assert_eq!(
        canonical.pointer("/forebody/aero/kind"),
        Some(&json!("total_alpha"))
    );
    assert_eq!(ScenarioConfig::from_canonical(&canonical).unwrap(), cfg);
    assert_eq!(ScenarioConfig::deserialize(&canonical).unwrap(), cfg);
    // The fast path reads no default: an untagged table is refused there ...
    let mut untagged = canonical.clone();
    untagged["forebody"]["aero"]
        .as_object_mut()
        .unwrap()
        .remove("kind");
    assert!(ScenarioConfig::from_canonical(&untagged).is_err());
    // ... and only there: afterwards (after an error too) the default is read again.
    assert_eq!(ScenarioConfig::deserialize(&untagged).unwrap(), cfg);
    assert_eq!(
        ScenarioConfig::from_json(&untagged.to_string()).unwrap(),
        cfg
    );
}

//! The typed route against the document route: the same scenario bit for bit (its JSON text,
//! whose floats are the shortest round-tripping ones), the same inputs and the same errors,
//! over many drawn samples of studies covering every dispersion kind, apply, target shape
//! and failure mode; and every number of several scenarios written by both routes.

use serde_json::{json, Value};

use super::super::super::batch::Source;
use super::super::super::patch::Patch;
use super::super::super::path::{slot_mut, PathStep};
use super::super::Study;
use crate::config::ScenarioConfig;
use crate::error::CoreError;

const BASE: &str = include_str!("../../../tests/data/notional_laydown.json");
const MC_BASE: &str = include_str!("../../../tests/data/mc_default_scenario.json");
const MC_SET: &str = include_str!("../../../tests/data/mc_default_dispersions.json");

/// A scenario (or why there is none) as a comparable text: its JSON, whose floats are written
/// shortest round-tripping (one text per bit pattern).
fn text(config: Result<&ScenarioConfig, &CoreError>) -> String {
    match config {
        Ok(c) => serde_json::to_string(c).unwrap(),
        Err(e) => format!("error: {e}"),
    }
}

fn bits(inputs: &[f64]) -> Vec<u64> {
    inputs.iter().map(|x| x.to_bits()).collect()
}

/// Samples `0..n` of `s` by both routes agree, and the worker's copies are put back.
fn routes_agree(s: &Study, seed: u64, n: u64) {
    let mut work = s.work();
    for i in 0..n {
        let doc = s.sample(seed, i);
        let (inputs, typed) = s.with_row(&mut work, seed, i, text);
        assert_eq!(bits(&inputs), bits(&doc.inputs), "sample {i}: inputs");
        assert_eq!(typed, text(doc.config.as_ref()), "sample {i}");
        assert_eq!(&work.doc, s.base(), "sample {i}: the document is put back");
        assert_eq!(work.cfg, s.typed, "sample {i}: the scenario is put back");
    }
}

/// The notional case with `edits` (JSON pointer, value) made to its document.
fn base_with(edits: &[(&str, Value)]) -> String {
    let mut doc: Value = serde_json::from_str(BASE).unwrap();
    for (pointer, v) in edits {
        let (parent, key) = pointer.rsplit_once('/').unwrap();
        doc.pointer_mut(parent).unwrap()[key] = v.clone();
    }
    doc.to_string()
}

/// The bases of the route tests: the notional case and its variants (cluster, deployment,
/// CPAS, 12-DOF canopy moment and tensor, riser strength, wind, turbulence, spherical
/// Earth, sounding, alpha-beta tables, a base failure).
fn bases() -> Vec<(&'static str, String)> {
    let cluster = json!([{"delay_s": 0.1}, {"delay_s": 0.0, "mass_kg": 13.0},
                         {"delay_s": 0.2, "diameter_m": 7.5}]);
    let table = |v: f64| json!([[[v, v], [v, v]], [[v, v], [v, v]]]);
    let alpha_beta = json!({"kind": "alpha_beta", "alpha_deg": [0.0, 10.0],
        "beta_deg": [0.0, 10.0], "mach": [0.5, 1.0], "ca": table(0.9), "cy": table(0.0),
        "cn": table(0.1), "cl_roll": table(0.0), "cm": table(-0.1), "cn_yaw": table(0.0),
        "cmq_per_rad": -0.5, "cnr_per_rad": -0.4, "cm_scale": 1.1});
    vec![
        ("notional", BASE.to_string()),
        ("mc_default", MC_BASE.to_string()),
        (
            "cluster",
            base_with(&[
                ("/stages/1/canopies", cluster),
                ("/stages/1/cluster_efficiency", json!(0.93)),
            ]),
        ),
        (
            "deploy",
            base_with(&[
                (
                    "/stages/1/deployment",
                    json!({"pack_cds_m2": 0.5, "lines_ea_n": 1e6, "lines_damping_ratio": 0.1}),
                ),
                (
                    "/events/2/action",
                    json!({"kind": "deploy", "stage": "descent"}),
                ),
            ]),
        ),
        (
            "cpas",
            base_with(&[(
                "/stages/1/inflation",
                json!({"kind": "cpas", "fill_distance": 8.0, "expopen": 2.0,
                       "overinflation": 1.1, "ramp_down_s": 0.4}),
            )]),
        ),
        (
            "moment",
            base_with(&[
                ("/model", json!("12dof")),
                (
                    "/stages/1/aero_moment",
                    json!({"alpha_deg": [0.0, 10.0, 30.0, 180.0],
                           "cm": [0.0, -0.02, -0.05, 0.0], "cmq_per_rad": -0.5}),
                ),
                (
                    "/stages/1/apparent_mass",
                    json!({"axial_coeff": 1.0, "normal_coeff": 0.5, "rotational_coeff": 0.1}),
                ),
                (
                    "/stages/1/reefing",
                    json!([{"fraction": 0.2, "disreef_after_s": 1.5}]),
                ),
            ]),
        ),
        (
            "environment",
            base_with(&[
                ("/stages/1/rated_strength_n", json!(60000.0)),
                (
                    "/environment/wind",
                    json!({"alt_m": [0.0, 100.0], "north_mps": [1.0, 2.0],
                           "east_mps": [0.0, -1.0], "speed_scale": 1.2}),
                ),
                (
                    "/environment/turbulence",
                    json!({"kind": "dryden", "seed": 99, "wind_speed_20ft_mps": 5.0}),
                ),
                (
                    "/environment/earth",
                    json!({"kind": "spherical", "radius_m": 6.4e6}),
                ),
                ("/forebody/aero", alpha_beta),
                (
                    "/failures",
                    json!([{"mode": "skip_reef", "stage": "descent"}]),
                ),
            ]),
        ),
        (
            "sounding",
            base_with(&[(
                "/environment/atmosphere",
                json!({"kind": "sounding", "alt_m": [0.0, 1000.0],
                       "temperature_k": [288.0, 281.0], "pressure_pa": [101325.0, 89875.0],
                       "wind_alt_m": [0.0, 1000.0], "wind_north_mps": [1.0, 3.0],
                       "wind_east_mps": [0.0, 2.0]}),
            )]),
        ),
    ]
}

/// Every number (and array, and unset value) of a canonical document, as resolved steps.
fn leaves(v: &Value, at: &mut Vec<PathStep>, out: &mut Vec<Vec<PathStep>>) {
    match v {
        Value::Number(_) | Value::Null => out.push(at.clone()),
        Value::Array(items) if items.is_empty() => {}
        Value::Array(items) => {
            out.push(at.clone());
            for (i, it) in items.iter().enumerate() {
                at.push(PathStep::Index(i));
                leaves(it, at, out);
                at.pop();
            }
        }
        Value::Object(map) => {
            for (k, it) in map {
                at.push(PathStep::Key(k.clone()));
                leaves(it, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

/// A value unlike `v` of its shape (a number for an unset value).
fn unlike(v: &Value) -> Value {
    match v {
        Value::Array(items) => Value::Array(items.iter().map(unlike).collect()),
        Value::Number(n) => {
            let x = n.as_f64().unwrap();
            json!(x + 0.5 + x.abs() / 1024.0)
        }
        _ => json!(0.75),
    }
}

#[test]
fn every_number_is_written_where_the_document_route_writes_it() {
    let mut checked = 0;
    for (name, text) in bases() {
        let cfg = ScenarioConfig::from_json(&text).unwrap();
        let base = serde_json::to_value(&cfg).unwrap();
        let base_cfg = ScenarioConfig::from_canonical(&base).unwrap();
        let mut all = Vec::new();
        leaves(&base, &mut Vec::new(), &mut all);
        for steps in all {
            let mut doc = base.clone();
            let slot = slot_mut(&mut doc, &steps).unwrap();
            let v = unlike(slot);
            *slot = v.clone();
            let mut typed = base_cfg.clone();
            let patched = typed.patch(&steps, &v);
            match ScenarioConfig::from_canonical(&doc) {
                Ok(want) => {
                    assert_eq!(patched, Ok(()), "{name}: {steps:?}");
                    assert_eq!(
                        serde_json::to_string(&typed).unwrap(),
                        serde_json::to_string(&want).unwrap(),
                        "{name}: {steps:?}"
                    );
                    assert_ne!(typed, base_cfg, "{name}: {steps:?} changed nothing");
                    checked += 1;
                }
                // A value its field's type refuses (a whole number, an unset table) is
                // refused by the typed route too: the document route then reports it.
                Err(_) => assert!(patched.is_err(), "{name}: {steps:?}"),
            }
        }
    }
    assert!(checked > 1000, "{checked}");
}

#[test]
fn the_default_study_takes_the_typed_route_and_agrees() {
    let s = Study::new(MC_BASE, MC_SET).unwrap();
    assert!(s.is_typed());
    routes_agree(&s, 1, 200);
    routes_agree(&s, u64::MAX, 50);
}

/// Studies of every dispersion kind, apply and target shape, correlations, groups, failures
/// and turbulence, and out-of-domain and non-finite draws.
fn sets() -> Vec<(&'static str, String)> {
    let huge: Vec<String> = (0..40)
        .map(|i| if i % 7 == 3 { "1e308" } else { "1.0" }.to_string())
        .collect();
    let body: Vec<String> = (0..40)
        .map(|i| format!("[{}, 0, 0, 1, 0, 0, 0, 0, 0, 0]", 30.0 + f64::from(i)))
        .collect();
    vec![
        (
            "notional",
            r#"{"dispersions": [
            {"path": "release.mach", "dist": "normal", "std": 0.01},
            {"paths": ["forebody.iyy_kgm2", "forebody.izz_kgm2"], "name": "transverse",
             "apply": "scale", "dist": "normal", "std": 0.02},
            {"path": "stages.descent.ct_scale", "apply": "scale",
             "dist": "truncated_normal", "std": 0.05, "low": 0.9},
            {"path": "events.stage1_cut_away.trigger.t_s", "dist": "uniform",
             "low": -0.02, "high": 0.02},
            {"path": "events.stage2_line_stretch.trigger.dt_s", "dist": "triangular",
             "low": 0.0, "mode": 0.01, "high": 0.1},
            {"path": "stages.lifting.inflation.fill_constant", "apply": "scale",
             "dist": "log_normal", "mu": 0, "sigma": 0.1},
            {"path": "forebody.aero.ca", "apply": "scale",
             "dist": "triangular", "low": 0.9, "mode": 1.0, "high": 1.1},
            {"path": "forebody.aero.cn[3][2]", "dist": "normal", "std": 0.01},
            {"path": "stages[1].inflation.fraction", "dist": "normal", "std": 0.01},
            {"path": "release.alt_m", "apply": "absolute",
             "dist": "samples", "values": [55, 60, 65], "pick": "random", "group": "g"},
            {"path": "release.q_dps", "apply": "absolute",
             "dist": "samples", "values": [1, 2, 3], "pick": "random", "group": "g"},
            {"path": "release.speed_mps", "apply": "absolute",
             "dist": "uniform", "low": 200, "high": 300},
            {"path": "stages[0].transverse_inertia_kgm2", "apply": "absolute",
             "dist": "normal", "mean": 2.0, "std": 1.5},
            {"path": "stages.lifting.normal_force.trim_alpha_deg", "dist": "normal", "std": 60},
            {"path": "forebody.structure_mass_kg", "dist": "normal", "std": 800}],
           "correlations": [{"inputs": ["release.mach", "transverse"],
                             "correlation": [[1.0, 0.5], [0.5, 1.0]]}],
           "failures": [{"mode": "fail_to_inflate", "stage": "descent", "fraction": 0.3,
                         "probability": 0.3},
                        {"mode": "no_cut_away", "stage": "lifting", "probability": 0.2},
                        {"mode": "roll_control_fails", "t_s": 1.0, "probability": 0.5}]}"#
                .to_string(),
        ),
        (
            "notional",
            format!(
                r#"{{"dispersions": [
                {{"path": "forebody.ixx_kgm2", "apply": "scale", "dist": "samples",
                  "values": [{}]}},
                {{"path": "release.body_state", "apply": "absolute", "dist": "samples",
                  "values": [{}], "pick": "random"}},
                {{"path": "release.mach", "dist": "normal", "std": 0.01}}]}}"#,
                huge.join(","),
                body.join(",")
            ),
        ),
        (
            "environment",
            r#"{"dispersions": [
            {"path": "environment.wind.north_mps", "dist": "normal", "std": 1.0},
            {"path": "environment.wind.speed_scale", "apply": "scale", "dist": "normal",
             "std": 0.1},
            {"path": "environment.turbulence.wind_speed_20ft_mps", "apply": "scale",
             "dist": "log_normal", "sigma": 0.3},
            {"path": "environment.earth.radius_m", "dist": "normal", "std": 1000},
            {"path": "forebody.aero.cm_scale", "apply": "scale", "dist": "normal", "std": 0.1},
            {"path": "forebody.aero.cy[1][0][1]", "dist": "normal", "std": 0.01},
            {"path": "stages.descent.rated_strength_n", "apply": "scale", "dist": "normal",
             "std": 0.5}],
           "failures": [{"mode": "riser_break", "stage": "descent", "probability": 0.5}]}"#
                .to_string(),
        ),
        (
            "cluster",
            r#"{"dispersions": [
            {"path": "stages[1].canopies[2].delay_s", "dist": "uniform", "low": -0.6, "high": 0.6},
            {"path": "stages[1].canopies[1].mass_kg", "apply": "scale", "dist": "normal",
             "std": 0.5},
            {"path": "stages[1].canopies[0].diameter_m", "apply": "absolute",
             "dist": "normal", "mean": 7.0, "std": 3.0},
            {"path": "stages[1].cluster_efficiency", "dist": "normal", "std": 0.2}],
           "failures": [{"mode": "skip_reef", "stage": "descent", "canopy": 1,
                         "probability": 0.5}]}"#
                .to_string(),
        ),
        (
            "deploy",
            r#"{"dispersions": [
            {"path": "stages[1].deployment.pack_cds_m2", "dist": "normal", "std": 0.5},
            {"path": "stages[1].deployment.lines_ea_n", "apply": "scale", "dist": "log_normal",
             "sigma": 0.2},
            {"path": "stages[1].deployment.lines_damping_ratio", "dist": "normal", "std": 0.3}]}"#
                .to_string(),
        ),
        (
            "cpas",
            r#"{"dispersions": [
            {"path": "stages[1].inflation.fill_distance", "dist": "normal", "std": 3.0},
            {"path": "stages[1].inflation.expopen", "dist": "uniform", "low": -1, "high": 1},
            {"path": "stages[1].inflation.overinflation", "dist": "normal", "std": 0.2},
            {"path": "stages[1].inflation.ramp_down_s", "dist": "normal", "std": 0.5}]}"#
                .to_string(),
        ),
        (
            "moment",
            r#"{"dispersions": [
            {"path": "stages[1].aero_moment.cmq_per_rad", "dist": "normal", "std": 1.0},
            {"path": "stages[1].aero_moment.cm", "apply": "scale", "dist": "normal", "std": 0.1},
            {"path": "stages[1].apparent_mass.normal_coeff", "dist": "normal", "std": 0.5},
            {"path": "stages[1].reefing[0].fraction", "dist": "normal", "std": 0.5},
            {"path": "stages[1].reefing[0].disreef_after_s", "dist": "normal", "std": 1.0}]}"#
                .to_string(),
        ),
        (
            "sounding",
            r#"{"dispersions": [
            {"path": "environment.atmosphere.temperature_k", "dist": "normal", "std": 2.0},
            {"path": "environment.atmosphere.wind_north_mps[1]", "dist": "normal", "std": 2.0},
            {"path": "environment.temperature_offset_k", "dist": "normal", "std": 5.0}]}"#
                .to_string(),
        ),
    ]
}

#[test]
fn studies_of_every_kind_agree_sample_for_sample() {
    let bases = bases();
    for (base_name, set) in sets() {
        let base = &bases.iter().find(|(n, _)| *n == base_name).unwrap().1;
        let s = Study::new(base, &set).unwrap_or_else(|e| panic!("{base_name}: {e}"));
        assert!(s.is_typed(), "{base_name}: {set}");
        routes_agree(&s, 7, 40);
    }
}

#[test]
fn out_of_domain_and_non_finite_draws_are_the_same_rows() {
    // The notional set above draws masses below 0, trim angles beyond 80 deg and (by the
    // samples) a non-finite inertia: those samples are built (or refused) alike by both
    // routes, checked sample for sample in `studies_of_every_kind_agree_sample_for_sample`;
    // here, that they occur, so that the check covers them.
    let bases = bases();
    let sets = sets();
    let s = Study::new(&bases[0].1, &sets[1].1).unwrap();
    let mut work = s.work();
    let refused: Vec<String> = (0..40)
        .filter_map(|i| {
            s.with_row(&mut work, 7, i, |c| c.err().map(|e| e.to_string()))
                .1
        })
        .collect();
    assert!(!refused.is_empty());
    assert!(
        refused.iter().all(|m| m.contains("forebody.ixx_kgm2")),
        "{refused:?}"
    );
    let s = Study::new(&bases[0].1, &sets[0].1).unwrap();
    let masses = (0..40).filter(|&i| s.inputs(7, i)[14] <= 0.0).count();
    assert!(masses > 0);
}

#[test]
fn a_study_the_typed_route_cannot_write_takes_the_document_route() {
    // A whole number (the step budget) cannot hold a fractional draw: the probe refuses the
    // typed route and the document route reports the draw.
    let set = r#"{"dispersions": [{"path": "end.max_steps", "dist": "normal", "std": 10}]}"#;
    let s = Study::new(BASE, set).unwrap();
    assert!(!s.is_typed());
    assert!(s.work().cfg.is_none());
    routes_agree(&s, 3, 5);
    let mut work = s.work();
    let (_, e) = s.with_row(&mut work, 3, 0, |c| c.err().map(|e| e.to_string()));
    assert!(e.unwrap().contains("end.max_steps"));
}

#[test]
fn a_refused_value_falls_back_to_the_document_route() {
    // A working scenario that lacks the study's targets (one stage only): the typed write
    // is refused, the sample is built from the document, and the copy is renewed.
    let set = r#"{"dispersions": [{"path": "stages.descent.ct_scale", "apply": "scale",
        "dist": "normal", "std": 0.05}]}"#;
    let s = Study::new(BASE, set).unwrap();
    assert!(s.is_typed());
    let mut work = s.work();
    work.cfg.as_mut().unwrap().stages.truncate(1);
    for i in 0..3 {
        let (inputs, typed) = s.with_row(&mut work, 5, i, text);
        let doc = s.sample(5, i);
        assert_eq!(bits(&inputs), bits(&doc.inputs));
        assert_eq!(typed, text(doc.config.as_ref()));
        assert_eq!(work.cfg, s.typed);
    }
}

//! Failure modes (`[[failures]]`) and structural margins in the core: compile errors name the
//! field, the margin is rated / (design factor x peak) - 1, and a study's failure draws leave
//! the dispersions' draws alone.

use crate::common;

use chutesim_core::mc::study::Study;
use chutesim_core::mission::run::fly;
use chutesim_core::mission::{OutputMode, SimOptions, Status};
use serde_json::json;

use common::{compile_error, with};

#[test]
fn bad_failures_name_their_field() {
    let base = common::notional_json();
    let cases = [
        (
            json!([{"mode": "fail_to_inflate", "stage": "descent", "fraction": 2.0}]),
            "failures[0].fraction",
        ),
        (
            json!([{"mode": "skip_reef", "stage": "nope"}]),
            "failures[0].stage",
        ),
        (json!([{"mode": "skip_reef"}]), "failures[0].stage"),
        (
            json!([{"mode": "riser_break", "stage": "descent"}]),
            "failures[0].stage",
        ),
        (json!([{"mode": "roll_control_fails"}]), "failures[0].t_s"),
        (
            json!([{"mode": "skip_reef", "stage": "descent"}, {"mode": "skip_reef", "stage": "descent"}]),
            "failures[1].mode",
        ),
    ];
    for (failures, field) in cases {
        assert_eq!(
            compile_error(&with(base.clone(), "/failures", failures)),
            field
        );
    }
}

#[test]
fn margin_and_riser_break() {
    let base = with(
        common::notional_json(),
        "/stages/1/rated_strength_n",
        json!(50e3),
    );
    let opts = SimOptions::new(common::dopri(1e-6), OutputMode::None);
    let nominal = fly(&common::scenario(&base), &opts).unwrap();
    let st = nominal.summary.stages[1];
    assert_eq!(
        st.margin_of_safety,
        50e3 / (1.5 * st.peak_riser_force_n) - 1.0
    );
    let broken = with(
        base,
        "/failures",
        json!([{"mode": "riser_break", "stage": "descent"}]),
    );
    let r = fly(&common::scenario(&broken), &opts).unwrap();
    assert_eq!(r.status, Status::Impact);
    let ev = r
        .events
        .iter()
        .find(|e| e.kind == "riser_break:descent")
        .unwrap();
    assert!(ev.t_s > st.line_stretch_time_s && ev.t_s < st.peak_riser_force_time_s);
    assert!((r.summary.stages[1].peak_riser_force_n / 50e3 - 1.0).abs() < 1e-6);
}

#[test]
fn failure_draws_leave_the_dispersions_alone() {
    let base = common::notional_json().to_string();
    let disp = json!({"dispersions": [{"path": "release.mach", "dist": "normal", "std": 0.01}]});
    let mut with_failures = disp.clone();
    with_failures["failures"] =
        json!([{"mode": "skip_reef", "stage": "descent", "probability": 0.5}]);
    let a = Study::new(&base, &disp.to_string()).unwrap();
    let b = Study::new(&base, &with_failures.to_string()).unwrap();
    let mut n_on = 0;
    for i in 0..200 {
        let (x, y) = (a.inputs(9, i), b.inputs(9, i));
        assert_eq!(x[0].to_bits(), y[0].to_bits());
        assert!(y[1] == 0.0 || y[1] == 1.0);
        n_on += y[1] as u32;
        let cfg = b.sample(9, i).config.unwrap();
        assert_eq!(cfg.failures.len(), y[1] as usize);
    }
    assert!((70..=130).contains(&n_on), "{n_on} of 200 at p = 0.5");
    let bad = json!({"failures": [{"mode": "skip_reef", "stage": "descent", "probability": 1.5}]});
    let e = Study::new(&base, &bad.to_string()).unwrap_err().to_string();
    assert!(e.contains("failures[0].probability"), "{e}");
}

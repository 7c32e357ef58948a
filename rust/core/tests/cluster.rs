//! Clusters of canopies in the core (docs/systems.md, "Clusters"): the composite's drag-area
//! fraction against its closed form, the disreef rule, the equal cluster flying as the single
//! canopy, and compile errors naming the field.

use crate::common;

use chutesim_core::dynamics::cluster::{composite_fraction, disreef, drag_shares, start};
use chutesim_core::dynamics::CanopyMode;
use chutesim_core::mission::run::fly;
use chutesim_core::mission::{OutputMode, SimOptions};
use chutesim_core::model::Model;
use serde_json::{json, Value};

use common::{compile_error, with};

/// The notional descent stage as the given cluster fields.
fn cluster(fields: Value) -> Value {
    let mut v = common::notional_json();
    let st = v
        .pointer_mut("/stages/1")
        .and_then(Value::as_object_mut)
        .unwrap();
    for (k, x) in fields.as_object().unwrap() {
        st.insert(k.clone(), x.clone());
    }
    v
}

/// The notional descent stage's inflation shape at tau (linear, 1 past its end).
fn shape(tau: f64) -> f64 {
    let x = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.1, 1.25, 1.5];
    let y = [0.0, 0.04, 0.16, 0.36, 0.64, 1.0, 1.08, 1.03, 1.0];
    if tau <= 0.0 {
        return 0.0;
    }
    let i = x.partition_point(|&v| v <= tau);
    if i >= x.len() {
        return 1.0;
    }
    y[i - 1] + (y[i] - y[i - 1]) * (tau - x[i - 1]) / (x[i] - x[i - 1])
}

#[test]
fn composite_fraction_is_the_weighted_sum_of_the_canopies_histories() {
    // Two canopies: S0 30 and 10 m^2, the second 0.25 s late, the first reefed to 0.4
    // (disreefed by event), efficiency 0.9.
    let v = cluster(json!({
        "cluster_efficiency": 0.9,
        "canopies": [
            {"ref_area_m2": 30.0, "diameter_m": 6.2, "reefing": [{"fraction": 0.4}]},
            {"ref_area_m2": 10.0, "diameter_m": 3.6, "delay_s": 0.25},
        ],
    }));
    let m = Model::compile(&common::scenario(&v)).unwrap();
    let st = &m.stages[1];
    let c = st.cluster.as_ref().unwrap();
    assert_eq!(st.ref_area_m2, 40.0);
    assert_eq!(st.mass_kg, 2.0 * 38.0);
    let (t_ls, speed) = (5.0, 120.0);
    let mut cm = CanopyMode {
        stage: 1,
        t_line_stretch_s: t_ls,
        phase: 0,
        t_phase_s: t_ls,
        f_start: 0.0,
        t_fill_s: 1.0,
        canopies: start(c, &m.failures.stages[1], t_ls, speed),
    };
    let (tf0, tf1) = (8.0 * 6.2 / speed, 8.0 * 3.6 / speed);
    for i in 0..200 {
        let t = t_ls - 0.1 + 0.01 * i as f64;
        let f0 = 0.4 * shape((t - t_ls) / tf0);
        let f1 = shape((t - t_ls - 0.25) / tf1);
        let want = 0.9 * (0.75 * f0 + 0.25 * f1);
        let got = composite_fraction(c, &cm, t);
        assert!((got - want).abs() < 1e-14, "t = {t}: {got} vs {want}");
        let shares = drag_shares(st, &cm, t);
        assert!((shares[0] + shares[1] - 1.0).abs() < 1e-14);
    }
    // The stage's disreef: the untimed canopy 0 opens from its reefed fraction; canopy 1 has
    // no reefed stage and stays as it is.
    let t_d = t_ls + 1.5;
    cm.canopies = disreef(c, &cm, t_d, 100.0);
    assert_eq!(cm.canopies[0].phase, 1);
    assert_eq!(cm.canopies[1].phase, 0);
    let tf_d = 8.0 * 6.2 / 100.0;
    for i in 0..100 {
        let t = t_d + 0.02 * i as f64;
        let f0 = 0.4 + 0.6 * shape((t - t_d) / tf_d);
        let want = 0.9 * (0.75 * f0 + 0.25);
        assert!(
            (composite_fraction(c, &cm, t) - want).abs() < 1e-14,
            "t = {t}"
        );
    }
}

#[test]
fn timed_disreefs_wait_for_each_canopys_own_timer() {
    let v = cluster(json!({
        "reefing": [{"fraction": 0.3, "disreef_after_s": 1.0}],
        "canopies": [{}, {"delay_s": 0.4}],
    }));
    let m = Model::compile(&common::scenario(&v)).unwrap();
    let c = m.stages[1].cluster.as_ref().unwrap();
    let cm = CanopyMode {
        stage: 1,
        t_line_stretch_s: 2.0,
        phase: 0,
        t_phase_s: 2.0,
        f_start: 0.0,
        t_fill_s: 1.0,
        canopies: start(c, &m.failures.stages[1], 2.0, 100.0),
    };
    assert_eq!(
        chutesim_core::dynamics::cluster::disreef_due(c, &cm),
        Some(3.0)
    );
    let after = disreef(c, &cm, 3.0, 100.0);
    assert_eq!((after[0].phase, after[1].phase), (1, 0));
    let cm = CanopyMode {
        canopies: after,
        ..cm
    };
    assert_eq!(
        chutesim_core::dynamics::cluster::disreef_due(c, &cm),
        Some(3.4)
    );
}

#[test]
fn an_equal_cluster_flies_as_the_single_canopy() {
    let base = common::notional_json();
    let n = 3.0_f64;
    let eq = cluster(json!({
        "count": 3,
        "ref_area_m2": 47.78 / n,
        "mass_kg": 38.0 / n,
        "diameter_m": 7.8 / n.sqrt(),
        "inflation": with(
            base.pointer("/stages/1/inflation").unwrap().clone(),
            "/fill_constant",
            json!(8.0 * n.sqrt())
        ),
    }));
    let opts = SimOptions::new(common::dopri(1e-8), OutputMode::None);
    for kind in ["9dof", "12dof"] {
        let one = fly(
            &common::scenario(&with(base.clone(), "/model", json!(kind))),
            &opts,
        )
        .unwrap();
        let three = fly(
            &common::scenario(&with(eq.clone(), "/model", json!(kind))),
            &opts,
        )
        .unwrap();
        let (a, b) = (one.summary, three.summary);
        assert!((a.impact_speed_mps - b.impact_speed_mps).abs() < 1e-9 * a.impact_speed_mps);
        let (pa, pb) = (
            a.stages[1].peak_riser_force_n,
            b.stages[1].peak_riser_force_n,
        );
        assert!((pa - pb).abs() < 1e-9 * pa, "{kind}: {pa} vs {pb}");
        assert_eq!(b.stages[1].n_canopies, 3);
        for c in &b.stages[1].canopies[..3] {
            assert!((c.peak_riser_force_n - pa / 3.0).abs() < 1e-9 * pa);
        }
    }
}

#[test]
fn bad_clusters_name_their_field() {
    let cases = [
        (cluster(json!({"count": 5})), "stages[1].count"),
        (
            cluster(json!({"cluster_efficiency": 0.9})),
            "stages[1].cluster_efficiency",
        ),
        (
            cluster(json!({"count": 2, "cluster_efficiency": 0.0})),
            "stages[1].cluster_efficiency",
        ),
        (
            cluster(json!({"count": 1, "canopies": [{}, {}]})),
            "stages[1].count",
        ),
        (
            cluster(json!({"canopies": [{"mass_kg": -1.0}]})),
            "stages[1].canopies[0].mass_kg",
        ),
        (
            with(
                cluster(json!({"count": 2})),
                "/failures",
                json!([{"mode": "skip_reef", "stage": "descent", "canopy": 2}]),
            ),
            "failures[0].canopy",
        ),
        (
            with(
                cluster(json!({"count": 2})),
                "/failures",
                json!([
                    {"mode": "skip_reef", "stage": "descent", "canopy": 1},
                    {"mode": "skip_reef", "stage": "descent", "canopy": 1},
                ]),
            ),
            "failures[1].mode",
        ),
        (
            with(
                common::notional_json(),
                "/failures",
                json!([{"mode": "skip_reef", "stage": "descent", "canopy": 0}]),
            ),
            "failures[0].canopy",
        ),
    ];
    for (v, field) in cases {
        assert_eq!(compile_error(&v), field);
    }
}

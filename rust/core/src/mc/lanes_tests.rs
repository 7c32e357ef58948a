//! The lane path against the scalar one: every column bit for bit, for any lane count,
//! thread count and split of the index range, with rows that fail to build, flights that end
//! short of the ground and panics.

use proptest::prelude::*;
use serde_json::{json, Value};

use super::test_hook::{PANIC_IN_FLIGHT, PANIC_IN_KERNEL};
use crate::error::CoreError;
use crate::integrator::Method;
use crate::mc::batch::{concat, run_batch, BatchOptions, BatchResult};
use crate::mc::study::Study;
use crate::mission::Status;

const MC_BASE: &str = include_str!("../../tests/data/mc_default_scenario.json");
const MC_SET: &str = include_str!("../../tests/data/mc_default_dispersions.json");

fn opts(threads: usize, lanes: usize) -> BatchOptions {
    BatchOptions {
        method: Method::dopri5(1e-6, true),
        threads: Some(threads),
        lanes,
    }
}

/// The default study with two more dispersions, one value per sample (`samples`, picked by
/// index): `forebody.length_m` moved by `dlength[i]` (negative lengths fail to build) and
/// `end.t_max_s` set to `t_max[i]`.
fn study(dlength: &[f64], t_max: &[f64]) -> Study {
    let mut set: Value = serde_json::from_str(MC_SET).unwrap();
    let list = set["dispersions"].as_array_mut().unwrap();
    list.push(json!({"path": "forebody.length_m", "dist": "samples", "values": dlength}));
    list.push(json!({"path": "end.t_max_s", "apply": "absolute",
                     "dist": "samples", "values": t_max}));
    Study::new(MC_BASE, &set.to_string()).unwrap()
}

/// Sample i: fails to build when i % 11 == 3; a 3 s time limit when i % 7 == 2.
fn mixed_study(n: usize) -> Study {
    let dlength: Vec<f64> = (0..n)
        .map(|i| if i % 11 == 3 { -10.0 } else { 0.0 })
        .collect();
    let t_max: Vec<f64> = (0..n)
        .map(|i| if i % 7 == 2 { 3.0 } else { 120.0 })
        .collect();
    study(&dlength, &t_max)
}

/// Status, message, n_steps, warning flags and the inputs and outputs as bits.
type Columns = (Vec<u8>, Vec<String>, Vec<u64>, Vec<u32>, Vec<Vec<u64>>);

/// Every column of a result as bits (or as they are), row by row comparable.
fn columns(r: &BatchResult) -> Columns {
    let bits = r
        .inputs
        .iter()
        .chain(&r.outputs)
        .map(|c| c.iter().map(|v| v.to_bits()).collect())
        .collect();
    (
        r.status.clone(),
        r.message.clone(),
        r.n_steps.clone(),
        r.warning_flags.clone(),
        bits,
    )
}

/// `r` without its row i.
fn without(r: &BatchResult, i: usize) -> BatchResult {
    let mut out = r.clone();
    out.status.remove(i);
    out.message.remove(i);
    out.n_steps.remove(i);
    out.warning_flags.remove(i);
    for c in out.inputs.iter_mut().chain(&mut out.outputs) {
        c.remove(i);
    }
    out
}

#[test]
fn lanes_fly_every_row_as_the_scalar_path() {
    let n = 48;
    let study = mixed_study(n);
    let scalar = run_batch(&study, 7, 0, n as u64, &opts(1, 1)).unwrap();
    // The study has all three kinds of rows.
    let count = |s: Status| scalar.status.iter().filter(|&&x| x == s as u8).count();
    assert_eq!(count(Status::InvalidInput), 5, "{:?}", scalar.message);
    assert_eq!(count(Status::TimeLimit), 7);
    assert_eq!(count(Status::Impact), n - 12);
    assert!(
        scalar.message[3].contains("length_m"),
        "{}",
        scalar.message[3]
    );
    let want = columns(&scalar);
    for (threads, lanes) in [(1, 4), (2, 4), (1, 2), (2, 3), (2, 1)] {
        let r = run_batch(&study, 7, 0, n as u64, &opts(threads, lanes)).unwrap();
        assert!(columns(&r) == want, "threads {threads}, lanes {lanes}");
    }
    let parts = [
        run_batch(&study, 7, 0, 5, &opts(2, 4)).unwrap(),
        run_batch(&study, 7, 5, 1, &opts(1, 4)).unwrap(),
        run_batch(&study, 7, 6, 29, &opts(1, 3)).unwrap(),
        run_batch(&study, 7, 35, 13, &opts(2, 4)).unwrap(),
    ];
    assert!(columns(&concat(&parts)) == want);
}

#[test]
fn a_panic_in_one_lane_is_that_rows_alone() {
    let n = 12;
    // Sample 5's flight panics inside its coroutine; sample 9's RHS panics inside the
    // group's evaluation (each lane is then evaluated on its own, where it does not).
    let t_max: Vec<f64> = (0..n)
        .map(|i| match i {
            5 => PANIC_IN_FLIGHT,
            9 => PANIC_IN_KERNEL,
            _ => 120.0,
        })
        .collect();
    let study = study(&vec![0.0; n], &t_max);
    let scalar = run_batch(&study, 2, 0, n as u64, &opts(1, 1)).unwrap();
    assert!(scalar.status.iter().all(|&s| s == Status::Impact as u8));
    for threads in [1, 2] {
        let lanes = run_batch(&study, 2, 0, n as u64, &opts(threads, 4)).unwrap();
        assert_eq!(lanes.status[5], Status::IntegratorFailure as u8);
        assert!(
            lanes.message[5].starts_with(
                "internal error in chutesim core (please report): test panic in flight"
            ),
            "{}",
            lanes.message[5]
        );
        assert_eq!(lanes.n_steps[5], 0);
        assert!(lanes.outputs.iter().all(|c| c[5].is_nan()));
        assert!(columns(&without(&lanes, 5)) == columns(&without(&scalar, 5)));
    }
}

#[test]
fn lanes_outside_one_to_four_are_refused() {
    let study = mixed_study(4);
    for lanes in [0, 5, 64] {
        match run_batch(&study, 0, 0, 1, &opts(1, lanes)) {
            Err(CoreError::InvalidValue { field, .. }) => assert_eq!(field, "lanes"),
            other => panic!("lanes = {lanes}: {other:?}"),
        }
    }
}

#[test]
fn other_models_fly_scalar_beside_the_lanes() {
    let mut base: Value = serde_json::from_str(MC_BASE).unwrap();
    base["model"] = json!("12dof");
    let study = Study::new(&base.to_string(), MC_SET).unwrap();
    let scalar = run_batch(&study, 4, 0, 3, &opts(1, 1)).unwrap();
    assert!(scalar.status.iter().all(|&s| s == Status::Impact as u8));
    let lanes = run_batch(&study, 4, 0, 3, &opts(1, 4)).unwrap();
    assert!(columns(&lanes) == columns(&scalar));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]
    /// Any seed, range, thread count and lane count: the scalar path's rows.
    #[test]
    fn any_range_and_lanes_match_the_scalar_path(
        seed in any::<u64>(),
        start in 0u64..40,
        count in 0u64..10,
        threads in 1usize..=2,
        lanes in 2usize..=4,
    ) {
        let study = mixed_study(50);
        let scalar = run_batch(&study, seed, start, count, &opts(1, 1)).unwrap();
        let r = run_batch(&study, seed, start, count, &opts(threads, lanes)).unwrap();
        prop_assert!(columns(&r) == columns(&scalar));
    }
}

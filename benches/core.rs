//! Criterion benches of the core: one right-hand-side evaluation, one nominal trajectory
//! release-to-impact, per model, and a dispersed batch. Run: `cargo bench -p chutesim-bench`.
//!
//! Tolerance: rtol 1e-6 with the scaled absolute tolerance (each component's atol is rtol x
//! its characteristic size), the default of the Python API; the `_uniform_atol` variant
//! holds every component to atol = 1e-6 as well.

use std::hint::black_box;

use chutesim_core::config::{ModelKind, ScenarioConfig};
use chutesim_core::dynamics::nine::{derivatives_lanes, LaneCall, NineDof};
use chutesim_core::dynamics::twelve::TwelveDof;
use chutesim_core::dynamics::{CanopyMode, Dynamics, Loads, Mode, Staging};
use chutesim_core::integrator::Method;
use chutesim_core::mc::batch::{run_batch, BatchOptions};
use chutesim_core::mc::study::Study;
use chutesim_core::mission::run::fly;
use chutesim_core::mission::{OutputMode, SimOptions};
use chutesim_core::model::Model;
use criterion::{criterion_group, criterion_main, Criterion};

fn notional() -> ScenarioConfig {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../rust/core/tests/data/notional_laydown.json"
    );
    ScenarioConfig::from_json(&std::fs::read_to_string(path).expect("notional case"))
        .expect("notional case parses")
}

fn opts_with(scale_atol: bool) -> SimOptions {
    SimOptions::new(Method::dopri5(1e-6, scale_atol), OutputMode::None)
}

fn opts() -> SimOptions {
    opts_with(true)
}

/// The mode and state of `dynamics` just after stage-1 line stretch, during inflation.
fn inflating<const N: usize, D: Dynamics<N> + Staging<N>>(
    dynamics: &D,
) -> (Mode, nalgebra::SVector<f64, N>) {
    let mut mode = Mode::at_release(dynamics.model());
    let y0 = dynamics.initial_state();
    let y = dynamics.line_stretch(&mode, &y0, 0).expect("line stretch");
    mode.canopy = Some(CanopyMode {
        stage: 0,
        t_line_stretch_s: 0.0,
        phase: 0,
        t_phase_s: 0.0,
        f_start: 0.0,
        t_fill_s: 0.09,
        canopies: Default::default(),
    });
    (mode, y)
}

/// One RHS evaluation of `dynamics` just after stage-1 line stretch, during inflation.
fn bench_rhs<const N: usize, D: Dynamics<N> + Staging<N>>(
    c: &mut Criterion,
    name: &str,
    dynamics: D,
) {
    let (mode, y) = inflating(&dynamics);
    c.bench_function(name, |b| {
        b.iter(|| dynamics.derivative(black_box(&mode), black_box(0.05), black_box(&y)))
    });
}

/// Four 9-DOF evaluations of the state of [`bench_rhs`] at once in AVX2 lanes
/// (`derivatives_lanes`), the Monte Carlo path, against the same four one by one.
fn bench_rhs_lanes(c: &mut Criterion, dynamics: &NineDof) {
    let (mode, y) = inflating(dynamics);
    let calls: Vec<LaneCall<'_>> = (0..4)
        .map(|k| LaneCall {
            dynamics,
            mode: &mode,
            t: 0.05 + 0.001 * k as f64,
            y: &y,
        })
        .collect();
    let mut out = vec![(y, Loads::default()); 4];
    c.bench_function("rhs_9dof_canopy_attached_4_lanes", |b| {
        b.iter(|| derivatives_lanes(black_box(&calls), |j, dy, loads| out[j] = (dy, loads)))
    });
    c.bench_function("rhs_9dof_canopy_attached_4_one_by_one", |b| {
        b.iter(|| {
            for (call, o) in black_box(&calls).iter().zip(out.iter_mut()) {
                *o = dynamics.derivative_with_loads(call.mode, call.t, call.y);
            }
        })
    });
}

fn rhs(c: &mut Criterion) {
    let model = Model::compile(&notional()).expect("compiles");
    bench_rhs(c, "rhs_9dof_canopy_attached", NineDof::new(model.clone()));
    bench_rhs_lanes(c, &NineDof::new(model.clone()));
    bench_rhs(c, "rhs_12dof_canopy_attached", TwelveDof::new(model));
}

/// The default dispersion study (python/chutesim/data/dispersions_default.toml, as JSON in
/// tests/data) on 1000 samples, with 1 and 2 threads.
fn batch(c: &mut Criterion) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../rust/core/tests/data/");
    let base = std::fs::read_to_string(format!("{dir}mc_default_scenario.json")).expect("base");
    let disp = std::fs::read_to_string(format!("{dir}mc_default_dispersions.json")).expect("disp");
    let study = Study::new(&base, &disp).expect("study");
    let mut group = c.benchmark_group("batch_1000_dispersed");
    group.sample_size(10);
    for threads in [1usize, 2] {
        let opts = BatchOptions {
            method: opts().method,
            threads: Some(threads),
            lanes: 1,
        };
        group.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| run_batch(&study, 1, 0, 1000, &opts).expect("batch"))
        });
    }
    group.finish();
}

fn trajectory(c: &mut Criterion) {
    let mut cfg = notional();
    c.bench_function("trajectory_9dof_notional", |b| {
        b.iter(|| fly(black_box(&cfg), &opts()).expect("flies"))
    });
    c.bench_function("trajectory_9dof_notional_uniform_atol", |b| {
        b.iter(|| fly(black_box(&cfg), &opts_with(false)).expect("flies"))
    });
    cfg.model = ModelKind::TwelveDof;
    c.bench_function("trajectory_12dof_notional", |b| {
        b.iter(|| fly(black_box(&cfg), &opts()).expect("flies"))
    });
    // The 3-DOF quick sizing mode against the 9-DOF on one flight: from 600 m, where the
    // drag-only 3-DOF lands under its descent canopy too (from 60 m it lands before).
    cfg.release.alt_m = 600.0;
    for (name, kind) in [
        ("trajectory_9dof_notional_600m", ModelKind::NineDof),
        ("trajectory_3dof_notional_600m", ModelKind::ThreeDof),
    ] {
        cfg.model = kind;
        c.bench_function(name, |b| {
            b.iter(|| fly(black_box(&cfg), &opts()).expect("flies"))
        });
    }
}

criterion_group!(benches, rhs, trajectory, batch);
criterion_main!(benches);

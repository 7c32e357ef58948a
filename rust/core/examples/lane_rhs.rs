//! Profiling driver for the lane right-hand side: `lane_rhs N lanes` evaluates four 9-DOF
//! samples N times in lanes (`derivatives_lanes`), `lane_rhs N scalar` the same four one by
//! one (for callgrind: the difference between two N is the cost of N evaluations).
use std::hint::black_box;

use chutesim_core::config::ScenarioConfig;
use chutesim_core::dynamics::nine::{derivatives_lanes, LaneCall, NineDof};
use chutesim_core::dynamics::{CanopyMode, Dynamics, Loads, Mode, Staging};
use chutesim_core::model::Model;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let lanes = args.iter().any(|a| a == "lanes");
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/notional_laydown.json"
    );
    let cfg =
        ScenarioConfig::from_json(&std::fs::read_to_string(path).expect("case")).expect("parses");
    let d = NineDof::new(Model::compile(&cfg).expect("compiles"));
    let mut mode = Mode::at_release(d.model());
    let y = d
        .line_stretch(&mode, &d.initial_state(), 0)
        .expect("line stretch");
    mode.canopy = Some(CanopyMode {
        stage: 0,
        t_line_stretch_s: 0.0,
        phase: 0,
        t_phase_s: 0.0,
        f_start: 0.0,
        t_fill_s: 0.09,
        canopies: Default::default(),
    });
    let calls: Vec<LaneCall<'_>> = (0..4)
        .map(|k| LaneCall {
            dynamics: &d,
            mode: &mode,
            t: 0.05 + 0.001 * k as f64,
            y: &y,
        })
        .collect();
    let mut out = vec![(y, Loads::default()); 4];
    for _ in 0..n {
        if lanes {
            derivatives_lanes(black_box(&calls), |j, dy, loads| out[j] = (dy, loads));
        } else {
            for (c, o) in black_box(&calls).iter().zip(out.iter_mut()) {
                *o = d.derivative_with_loads(c.mode, c.t, c.y);
            }
        }
        black_box(&out);
    }
}

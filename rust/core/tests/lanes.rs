//! The lane path (`BatchOptions::lanes`) through the public API: each row of a batch flown
//! four samples a worker at a time is the single flight of that sample's scenario, bit for
//! bit.

use crate::common;

use chutesim_core::config::ScenarioConfig;
use chutesim_core::integrator::Method;
use chutesim_core::mc::batch::{run_batch, BatchOptions};
use chutesim_core::mc::study::Study;
use chutesim_core::mission::run::fly;
use chutesim_core::mission::{OutputMode, SimOptions};

#[test]
fn each_lane_row_is_the_single_flight_of_its_sample() {
    let read = |name: &str| std::fs::read_to_string(common::data_path(name)).unwrap();
    let study = Study::new(
        &read("mc_default_scenario.json"),
        &read("mc_default_dispersions.json"),
    )
    .unwrap();
    let method = Method::dopri5(1e-6, true);
    let opts = BatchOptions {
        method,
        threads: Some(2),
        lanes: 4,
    };
    let (seed, start, n) = (5, 30, 10);
    let batch = run_batch(&study, seed, start, n, &opts).unwrap();
    let speed = batch
        .output_names
        .iter()
        .position(|n| n == "impact_speed_mps")
        .unwrap();
    for i in 0..n as usize {
        let text = study.sample_json(seed, start + i as u64).unwrap();
        let cfg = ScenarioConfig::from_json(&text).unwrap();
        let r = fly(&cfg, &SimOptions::new(method, OutputMode::None)).unwrap();
        assert_eq!(batch.status[i], r.status as u8, "sample {i}");
        assert_eq!(batch.n_steps[i], r.summary.n_steps, "sample {i}");
        assert_eq!(batch.warning_flags[i], r.summary.warning_flags());
        assert_eq!(
            batch.outputs[speed][i].to_bits(),
            r.summary.impact_speed_mps.to_bits(),
            "sample {i}"
        );
    }
}

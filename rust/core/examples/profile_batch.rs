//! Profiling driver for Monte Carlo samples:
//! `profile_batch BASE.json DISPERSIONS.json N [THREADS] [LANES] [uniform]` (rtol 1e-6 with
//! the scaled absolute tolerance, the Python default, unless `uniform`: atol 1e-6
//! everywhere; LANES: `BatchOptions::lanes`, 1 unless given).
use chutesim_core::integrator::Method;
use chutesim_core::mc::batch::{run_batch, BatchOptions};
use chutesim_core::mc::study::Study;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let base = std::fs::read_to_string(&args[1]).expect("base scenario");
    let disp = std::fs::read_to_string(&args[2]).expect("dispersions");
    let n: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(200);
    let threads: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let rest = args.get(5..).unwrap_or_default();
    let scale_atol = !rest.iter().any(|a| a == "uniform");
    let lanes: usize = rest.iter().find_map(|a| a.parse().ok()).unwrap_or(1);
    let study = Study::new(&base, &disp).expect("study");
    let opts = BatchOptions {
        method: Method::dopri5(1e-6, scale_atol),
        threads: Some(threads),
        lanes,
    };
    let t0 = std::time::Instant::now();
    let r = run_batch(&study, 1, 0, n, &opts).expect("batch");
    let dt = t0.elapsed().as_secs_f64();
    let steps: u64 = r.n_steps.iter().sum();
    println!(
        "{:.0} samples/s, {:.1} steps/sample",
        n as f64 / dt,
        steps as f64 / n as f64
    );
}

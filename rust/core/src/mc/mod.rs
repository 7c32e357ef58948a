//! Monte Carlo: the dispersion declarations and their per-sample random streams
//! (`dispersion`: distributions, paths into the scenario document, the study), and batches of
//! samples flown on a rayon pool (`batch`).

pub mod batch;
pub mod dispersion;

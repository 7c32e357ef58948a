//! Batches of flights: the Monte Carlo dispersion declarations and their per-sample random
//! streams (`dispersion`: distributions, paths into the scenario document, the study), explicit
//! design points (`points`: sweeps and space-filling designs), and the batch engine that flies
//! either on a rayon pool (`batch`).

pub mod batch;
pub mod dispersion;
pub mod points;

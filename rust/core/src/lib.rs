//! chutesim-core: flight of a forebody retarded by a staged parachute system.
//!
//! Pure Rust (nalgebra), no Python. Conventions: `frames`; state layout: `state`; equations:
//! `dynamics` and docs/model.md; the scenario schema: `config`.

pub mod aero;
pub mod atmosphere;
pub mod audit;
pub mod batch;
pub mod config;
pub mod dispersion;
pub mod dynamics;
pub mod error;
pub mod fastmath;
pub mod frames;
pub mod integrator;
pub mod mission;
pub mod model;
pub mod output;
pub mod run;
pub mod state;
pub mod tables;

pub use error::{CoreError, CoreResult};

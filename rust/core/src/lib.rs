//! chutesim-core: flight of a forebody retarded by a staged parachute system.
//!
//! Pure Rust (nalgebra), no Python. See docs/model.md for the equations and conventions.

pub mod atmosphere;
pub mod error;
pub mod integrator;
pub mod tables;

pub use error::{CoreError, CoreResult};

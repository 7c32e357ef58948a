//! chutesim-core: flight of a forebody retarded by a staged parachute system.
//!
//! Pure Rust (nalgebra), no Python. A module a concern:
//! - `config`: the scenario document (serde types, its JSON Schema); `compile`: compiling it
//!   into a validated model, one file a part of the scenario (`environment`, `forebody`,
//!   `stage`, `release`, `events`: every rule) and `compile::model`, the `Model` itself
//!   (re-exported as `model`);
//! - `physics`: atmosphere and gravity, tables, forebody aerodynamics, frames (the conventions),
//!   fast elementary functions;
//! - `dynamics`: the equations of motion: `forebody` (6-DOF), `canopy` (its force model,
//!   added mass, inflation), `nine` (the seed paper's 9-DOF), `twelve` (the 12-DOF reference);
//!   `state`: the state layout;
//! - `integrator`: `dopri5` and `rk4` steppers, `control` (step-size control), `roots` (root and
//!   maximum search);
//! - `mission`: one trajectory from release to its end: `runner` (the step loop), `events`
//!   (their checks, schedule, actions and crossing search), `peaks`, `summary`, `status`, its
//!   `audit` (energy audit, table-clamp record, warnings), `output` (the output names) and
//!   `run` (compile and fly);
//! - `constants`: the physical constants (g0, the US76 atmosphere's), declared once;
//! - `mc`: Monte Carlo: `study` (a base and its dispersions), `dist` (distributions), `path`
//!   (dotted paths into the document), `values` (JSON fixed points), `correlation`, `points`
//!   (design points), `batch` (the batch engine).
//!
//! No unsafe code: the core is safe Rust throughout, so the binding's only FFI risk is a
//! panic (which it catches).
#![forbid(unsafe_code)]

pub mod compile;
pub mod config;
pub mod constants;
pub mod dynamics;
pub mod error;
pub mod integrator;
pub mod mc;
pub mod mission;
pub mod physics;
pub mod state;

/// The compiled model's types, where they have always been found (`model::Model`).
pub use compile::model;

pub use error::{CoreError, CoreResult};

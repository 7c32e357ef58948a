//! The core's integration tests, compiled into one test binary: each `tests/*.rs` file is a
//! module here (declared in rust/core/Cargo.toml with `autotests = false`), so the core and
//! nalgebra's generics are compiled and linked once rather than once per file. Run one file's
//! tests with `cargo test -p chutesim-core --test suite <file>::`.

mod common;

mod apparent_mass_earth;
mod canopy_moment_earth;
mod canopy_payload_pendulum;
mod canopy_pendulum;
mod cluster;
mod earth;
mod energy_terms;
mod failures;
mod figures_record;
mod guards;
mod independent;
mod lanes;
mod peaks;
mod prop_roots;
mod prop_tables;
mod snatch;
mod three_dof;
mod twelve_dof;
mod us76;
mod validation_inputs;
mod validation_nesc;
mod validation_nesc_earth;
mod validation_physics;
mod watched_values;

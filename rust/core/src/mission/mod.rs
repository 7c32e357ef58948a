//! The mission executor: one trajectory from release to its end, firing the declared events
//! (time triggers hit exactly by clipping the step; state crossings root-found on the dense
//! output) and restarting the integrator after each discontinuity. One concern a module:
//! `runner` (the step loop and `simulate`), `events` (scheduling, actions, crossings),
//! `ending` (the limit crossings and the impact), `peaks` (running peaks and their search),
//! `recording` (the time history and the event log), `summary` and `status` (what a
//! trajectory returns), `options`; `audit` (energy audit, table-clamp record, warnings),
//! `output` (the output names) and `run` (compile and fly).

#[macro_use]
mod status;

pub mod audit;
mod ending;
pub mod events;
mod options;
pub mod output;
mod peaks;
mod recording;
pub mod run;
mod runner;
mod summary;

pub use options::{OutputMode, SimOptions};
pub use recording::Recording;
pub use runner::{simulate, FlightModel};
use status::End;
pub use status::Status;
pub use summary::{CanopySummary, FiredEvent, SimResult, StageSummary, Summary, G0};

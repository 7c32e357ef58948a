//! Events, in one place as in nyx-space's `md/events`: the vocabulary (`Event`, its `Trigger`
//! and `Action`), `checks` (the static checks of a sequence, which compiling a scenario runs),
//! `schedule` (when the time-triggered ones are due, the deadlines a step lands on, firing
//! what is due), `actions` (what firing does to the mode and the state) and `crossing` (the
//! state crossings watched and the search for the earliest inside a step).

pub(super) mod actions;
mod checks;
pub(super) mod crossing;
pub(super) mod deploy;
pub(super) mod kinks;
pub(super) mod schedule;

pub use checks::{check_sequence, static_fire_times};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    Altitude,
    DynamicPressure,
    Speed,
}

impl Quantity {
    /// The field of a crossing trigger that holds its threshold.
    pub fn field(self) -> &'static str {
        match self {
            Quantity::Altitude => "alt_m",
            Quantity::DynamicPressure => "q_pa",
            Quantity::Speed => "speed_mps",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Trigger {
    Time {
        t_s: f64,
    },
    AfterEvent {
        event: usize,
        dt_s: f64,
    },
    /// Fires when `quantity` crosses `threshold`: downward if `below`, upward otherwise.
    Crossing {
        quantity: Quantity,
        threshold: f64,
        below: bool,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    LineStretch(usize),
    /// The stage's pack leaves the forebody (`dynamics::deployment`).
    Deploy(usize),
    Release(usize),
    Disreef(usize),
    RollControlOn,
    RollControlOff,
    /// A failure (`[[failures]]`), never an event's action: stage `s`'s riser breaks.
    RiserBreak(usize),
    /// A failure: roll control goes off for good.
    RollControlFails,
}

#[derive(Clone, Debug)]
pub struct Event {
    pub name: String,
    pub trigger: Trigger,
    pub action: Action,
}

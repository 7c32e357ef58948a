//! Events, in one place as in nyx-space's `md/events`: `schedule` (when the time-triggered
//! ones are due, the deadlines a step lands on, firing what is due), `actions` (what firing
//! does to the mode and the state) and `crossing` (the state crossings watched and the
//! search for the earliest inside a step).

pub(super) mod actions;
pub(super) mod crossing;
pub(super) mod schedule;

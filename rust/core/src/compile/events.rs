//! The compiled event sequence: triggers, actions, and the checks of `[[events]]` (unique,
//! well-formed names; one canopy attached at a time; an order the static fire times allow:
//! `check_event_order`).

use super::check_name;
use crate::config::{ActionConfig, ScenarioConfig, TriggerConfig};
use crate::error::{finite, non_negative, CoreError, CoreResult};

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
    Release(usize),
    Disreef(usize),
    RollControlOn,
    RollControlOff,
}

#[derive(Clone, Debug)]
pub struct Event {
    pub name: String,
    pub trigger: Trigger,
    pub action: Action,
}

pub(super) fn compile_events(cfg: &ScenarioConfig) -> CoreResult<Vec<Event>> {
    let mut events = Vec::with_capacity(cfg.events.len());
    for (i, e) in cfg.events.iter().enumerate() {
        let p = format!("events[{i}]");
        check_name(&format!("{p}.name"), &e.name)?;
        if cfg.events[..i].iter().any(|o| o.name == e.name) {
            return Err(CoreError::events(
                format!("{p}.name"),
                format!("event name `{}` is used twice", e.name),
            ));
        }
        let stage = |name: &str| -> CoreResult<usize> {
            cfg.stage_index(name).ok_or_else(|| {
                CoreError::events(
                    format!("{p}.action.stage"),
                    format!("unknown stage `{name}`"),
                )
            })
        };
        let t_nonneg = |field: &str, v: f64| -> CoreResult<f64> {
            non_negative(&format!("{p}.trigger.{field}"), v).map_err(|e| match e {
                CoreError::InvalidValue {
                    field,
                    value,
                    reason,
                } => CoreError::events(field, format!("{value} ({reason})")),
                other => other,
            })
        };
        let crossing = |q: Quantity, v: f64, below: bool| -> CoreResult<Trigger> {
            Ok(Trigger::Crossing {
                quantity: q,
                threshold: finite(&format!("{p}.trigger.{}", q.field()), v)?,
                below,
            })
        };
        let trigger = match &e.trigger {
            TriggerConfig::Time { t_s } => Trigger::Time {
                t_s: t_nonneg("t_s", *t_s)?,
            },
            TriggerConfig::AfterEvent { event, dt_s } => {
                let idx = cfg
                    .events
                    .iter()
                    .position(|o| &o.name == event)
                    .ok_or_else(|| {
                        CoreError::events(
                            format!("{p}.trigger.event"),
                            format!("unknown event `{event}`"),
                        )
                    })?;
                if idx == i {
                    return Err(CoreError::events(
                        format!("{p}.trigger.event"),
                        "an event cannot wait for itself",
                    ));
                }
                Trigger::AfterEvent {
                    event: idx,
                    dt_s: t_nonneg("dt_s", *dt_s)?,
                }
            }
            TriggerConfig::AltitudeBelow { alt_m } => crossing(Quantity::Altitude, *alt_m, true)?,
            TriggerConfig::AltitudeAbove { alt_m } => crossing(Quantity::Altitude, *alt_m, false)?,
            TriggerConfig::DynamicPressureBelow { q_pa } => {
                crossing(Quantity::DynamicPressure, *q_pa, true)?
            }
            TriggerConfig::DynamicPressureAbove { q_pa } => {
                crossing(Quantity::DynamicPressure, *q_pa, false)?
            }
            TriggerConfig::SpeedBelow { speed_mps } => crossing(Quantity::Speed, *speed_mps, true)?,
            TriggerConfig::SpeedAbove { speed_mps } => {
                crossing(Quantity::Speed, *speed_mps, false)?
            }
        };
        let action = match &e.action {
            ActionConfig::LineStretch { stage: s } => Action::LineStretch(stage(s)?),
            ActionConfig::Release { stage: s } => Action::Release(stage(s)?),
            ActionConfig::Disreef { stage: s } => {
                let k = stage(s)?;
                if cfg.stages[k].reefing.is_empty() {
                    return Err(CoreError::events(
                        format!("{p}.action.stage"),
                        format!("stage `{s}` has no reefing to disreef"),
                    ));
                }
                Action::Disreef(k)
            }
            ActionConfig::RollControlOn => Action::RollControlOn,
            ActionConfig::RollControlOff => Action::RollControlOff,
        };
        events.push(Event {
            name: e.name.clone(),
            trigger,
            action,
        });
    }
    let names: Vec<&str> = cfg.stages.iter().map(|s| s.name.as_str()).collect();
    check_event_order(&events, &names)?;
    check_one_canopy_attached(&events, &names)?;
    Ok(events)
}

/// Where the times are known statically: no line stretch while another stage's canopy is
/// still attached (that stage not released at or before it).
fn check_one_canopy_attached(events: &[Event], stage_names: &[&str]) -> CoreResult<()> {
    let times = static_fire_times(events)?;
    let stretches = || {
        events
            .iter()
            .enumerate()
            .filter_map(|(i, e)| match e.action {
                Action::LineStretch(s) => times[i].map(|t| (i, s, t)),
                _ => None,
            })
    };
    for (j, sj, tj) in stretches() {
        for (_, si, ti) in stretches() {
            if si == sj || ti > tj {
                continue;
            }
            // Released before tj by some event; unknown (a state trigger) counts as released.
            let released = events.iter().enumerate().any(|(k, e)| {
                matches!(e.action, Action::Release(s) if s == si)
                    && times[k].is_none_or(|tk| tk <= tj)
            });
            if !released {
                return Err(CoreError::events(
                    format!("events[{j}].action.stage"),
                    format!(
                        "line stretch of `{}` at t = {tj} s while stage `{}` (line stretch at \
                         t = {ti} s) is still attached: no release before it",
                        stage_names[sj], stage_names[si]
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Fire time of each event when it follows from time triggers alone (None if it depends on a
/// state crossing). Errors on a cycle of after_event triggers.
pub fn static_fire_times(events: &[Event]) -> CoreResult<Vec<Option<f64>>> {
    let n = events.len();
    let mut times: Vec<Option<Option<f64>>> = vec![None; n];
    for start in 0..n {
        let mut chain = Vec::new();
        let mut k = start;
        // Walk the after_event chain back to its root.
        let root_time = loop {
            if let Some(t) = times[k] {
                break t;
            }
            if let Some(at) = chain.iter().position(|&c| c == k) {
                let names: Vec<&str> = chain[at..]
                    .iter()
                    .chain([&k])
                    .map(|&c| events[c].name.as_str())
                    .collect();
                return Err(CoreError::events(
                    format!("events[{start}].trigger.event"),
                    format!("after_event cycle: {}", names.join(" -> ")),
                ));
            }
            chain.push(k);
            match events[k].trigger {
                Trigger::Time { t_s } => break Some(t_s),
                Trigger::Crossing { .. } => break None,
                Trigger::AfterEvent { event, .. } => k = event,
            }
        };
        // Unwind: each link adds its delay.
        let mut t = root_time;
        for &j in chain.iter().rev() {
            if let Trigger::AfterEvent { dt_s, .. } = events[j].trigger {
                t = t.map(|x| x + dt_s);
            }
            times[j] = Some(t);
        }
    }
    Ok(times.into_iter().map(|t| t.flatten()).collect())
}

/// Static checks of the staging: stages line-stretch once each, a stage is released or
/// disreefed after its line stretch and not after its release, and stages line-stretch in their
/// declared order (where the times are known statically; checked in that order, so that a
/// moved cut-away is reported at its own event). Errors name the event's `action.stage`.
fn check_event_order(events: &[Event], stage_names: &[&str]) -> CoreResult<()> {
    let times = static_fire_times(events)?;
    let at = |i: usize| format!("events[{i}].action.stage");
    let mut seen_ls: Vec<(usize, usize)> = Vec::new();
    for (i, e) in events.iter().enumerate() {
        if let Action::LineStretch(s) = e.action {
            if let Some(&(j, _)) = seen_ls.iter().find(|(_, st)| *st == s) {
                return Err(CoreError::events(
                    at(i),
                    format!(
                        "stage `{}` is line-stretched twice (also by events[{j}] `{}`)",
                        stage_names[s], events[j].name
                    ),
                ));
            }
            seen_ls.push((i, s));
        }
    }
    for (i, e) in events.iter().enumerate() {
        let (s, what) = match e.action {
            Action::Release(s) => (s, "release"),
            Action::Disreef(s) => (s, "disreef"),
            _ => continue,
        };
        let name = stage_names[s];
        let Some(&(j, _)) = seen_ls.iter().find(|(_, st)| *st == s) else {
            return Err(CoreError::events(
                at(i),
                format!("{what} of stage `{name}`, which is never line-stretched"),
            ));
        };
        let Some(ti) = times[i] else { continue };
        if let Some(tj) = times[j] {
            if ti < tj {
                return Err(CoreError::events(
                    at(i),
                    format!(
                        "{what} of `{name}` at t = {ti} s before its line stretch at t = {tj} s"
                    ),
                ));
            }
        }
        // After the stage's release (by another event) there is nothing left to act on.
        let released = events.iter().enumerate().find(|&(k, o)| {
            k != i
                && matches!(o.action, Action::Release(r) if r == s)
                && times[k].is_some_and(|tk| tk < ti)
        });
        if let Some((k, _)) = released {
            return Err(CoreError::events(
                at(i),
                format!(
                    "{what} of `{name}` at t = {ti} s after its release by events[{k}] `{}`",
                    events[k].name
                ),
            ));
        }
    }
    for &(i, si) in &seen_ls {
        for &(j, sj) in &seen_ls {
            if si < sj {
                if let (Some(ti), Some(tj)) = (times[i], times[j]) {
                    if tj < ti {
                        return Err(CoreError::events(
                            at(j),
                            format!(
                                "line stretch of stage-{} `{}` at t = {tj} s comes before that \
                                 of stage-{} `{}` at t = {ti} s (stage-{} before stage-{})",
                                sj + 1,
                                stage_names[sj],
                                si + 1,
                                stage_names[si],
                                sj + 1,
                                si + 1
                            ),
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const NOTIONAL: &str = include_str!("../../tests/data/notional_laydown.json");

    /// The crossing trigger of `quantity`, downward if `below`, at `v`.
    fn crossing_trigger(quantity: Quantity, below: bool, v: f64) -> TriggerConfig {
        match (quantity, below) {
            (Quantity::Altitude, true) => TriggerConfig::AltitudeBelow { alt_m: v },
            (Quantity::Altitude, false) => TriggerConfig::AltitudeAbove { alt_m: v },
            (Quantity::DynamicPressure, true) => TriggerConfig::DynamicPressureBelow { q_pa: v },
            (Quantity::DynamicPressure, false) => TriggerConfig::DynamicPressureAbove { q_pa: v },
            (Quantity::Speed, true) => TriggerConfig::SpeedBelow { speed_mps: v },
            (Quantity::Speed, false) => TriggerConfig::SpeedAbove { speed_mps: v },
        }
    }

    /// Every crossing trigger compiles to its quantity and direction, and a non-finite
    /// threshold is refused naming the trigger's own field.
    #[test]
    fn crossing_triggers_name_their_threshold_field() {
        let mut cfg = ScenarioConfig::from_json(NOTIONAL).unwrap();
        let last = cfg.events.len() - 1;
        for (quantity, field) in [
            (Quantity::Altitude, "alt_m"),
            (Quantity::DynamicPressure, "q_pa"),
            (Quantity::Speed, "speed_mps"),
        ] {
            for below in [true, false] {
                cfg.events[last].trigger = crossing_trigger(quantity, below, 1.0);
                let threshold = 1.0;
                let want = Trigger::Crossing {
                    quantity,
                    threshold,
                    below,
                };
                assert_eq!(compile_events(&cfg).unwrap()[last].trigger, want);
                for bad in [f64::NAN, f64::INFINITY] {
                    cfg.events[last].trigger = crossing_trigger(quantity, below, bad);
                    match compile_events(&cfg) {
                        Err(CoreError::InvalidValue { field: f, .. }) => {
                            assert_eq!(f, format!("events[{last}].trigger.{field}"))
                        }
                        other => panic!("{field} = {bad}: {other:?}"),
                    }
                }
            }
        }
    }
}

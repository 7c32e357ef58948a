//! Compiling `[[events]]`: each event's name, trigger and action from the document, with the
//! field each rule names; the sequence's static checks are the events module's
//! (`mission::events::check_sequence`).

use super::{check_name, lazily};
use crate::config::{ActionConfig, ScenarioConfig, TriggerConfig};
use crate::error::{finite, non_negative, CoreError, CoreResult};
use crate::mission::events::{check_sequence, Action, Event, Quantity, Trigger};

pub(super) fn compile_events(cfg: &ScenarioConfig) -> CoreResult<Vec<Event>> {
    let mut events = Vec::with_capacity(cfg.events.len());
    for (i, e) in cfg.events.iter().enumerate() {
        lazily(|| format!("events[{i}].name"), |f| check_name(f, &e.name))?;
        if cfg.events[..i].iter().any(|o| o.name == e.name) {
            return Err(CoreError::events(
                format!("events[{i}].name"),
                format!("event name `{}` is used twice", e.name),
            ));
        }
        events.push(Event {
            name: e.name.clone(),
            trigger: compile_trigger(cfg, i, &e.trigger)?,
            action: compile_action(cfg, i, &e.action)?,
        });
    }
    let names: Vec<&str> = cfg.stages.iter().map(|s| s.name.as_str()).collect();
    check_sequence(&events, &names)?;
    Ok(events)
}

/// The trigger of event `i`.
fn compile_trigger(cfg: &ScenarioConfig, i: usize, trigger: &TriggerConfig) -> CoreResult<Trigger> {
    let t_nonneg = |field: &str, v: f64| -> CoreResult<f64> {
        lazily(
            || format!("events[{i}].trigger.{field}"),
            |f| non_negative(f, v),
        )
        .map_err(|e| match e {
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
            threshold: lazily(
                || format!("events[{i}].trigger.{}", q.field()),
                |f| finite(f, v),
            )?,
            below,
        })
    };
    Ok(match trigger {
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
                        format!("events[{i}].trigger.event"),
                        format!("unknown event `{event}`"),
                    )
                })?;
            if idx == i {
                return Err(CoreError::events(
                    format!("events[{i}].trigger.event"),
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
        TriggerConfig::SpeedAbove { speed_mps } => crossing(Quantity::Speed, *speed_mps, false)?,
    })
}

/// The action of event `i`.
fn compile_action(cfg: &ScenarioConfig, i: usize, action: &ActionConfig) -> CoreResult<Action> {
    let field = || format!("events[{i}].action.stage");
    let stage = |name: &str| -> CoreResult<usize> {
        cfg.stage_index(name)
            .ok_or_else(|| CoreError::events(field(), format!("unknown stage `{name}`")))
    };
    Ok(match action {
        ActionConfig::LineStretch { stage: s } => Action::LineStretch(stage(s)?),
        ActionConfig::Deploy { stage: s } => {
            let k = stage(s)?;
            if cfg.stages[k].deployment.is_none() {
                return Err(CoreError::events(
                    field(),
                    format!("stage `{s}` has no `deployment` to deploy"),
                ));
            }
            Action::Deploy(k)
        }
        ActionConfig::Release { stage: s } => Action::Release(stage(s)?),
        ActionConfig::Disreef { stage: s } => {
            let k = stage(s)?;
            if cfg.stages[k].reefing.is_empty() {
                return Err(CoreError::events(
                    field(),
                    format!("stage `{s}` has no reefing to disreef"),
                ));
            }
            Action::Disreef(k)
        }
        ActionConfig::RollControlOn => Action::RollControlOn,
        ActionConfig::RollControlOff => Action::RollControlOff,
    })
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

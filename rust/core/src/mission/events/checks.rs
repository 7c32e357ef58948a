//! The static checks of an event sequence (compiling a scenario runs them; errors name the
//! event's `action.stage` or `trigger.event`): stages line-stretch once each and in their
//! declared order, are released or disreefed only while attached, one canopy is attached at a
//! time, and `after_event` chains have no cycle; where the fire times are known statically.

use super::{Action, Event, Trigger};
use crate::error::{CoreError, CoreResult};

/// Every static check of the sequence `events` over stages named `stage_names`.
pub fn check_sequence(events: &[Event], stage_names: &[&str]) -> CoreResult<()> {
    check_event_order(events, stage_names)?;
    check_one_canopy_attached(events, stage_names)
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
                Action::LineStretch(s) | Action::Deploy(s) => times[i].map(|t| (i, s, t)),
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
        // A `deploy` starts its stage's deployment as a line stretch would (the line stretch
        // it leads to follows it).
        if let Action::LineStretch(s) | Action::Deploy(s) = e.action {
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

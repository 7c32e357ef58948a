//! The typed route of a sample: its drawn values written straight into a working copy of the
//! base [`ScenarioConfig`] (`mc::patch`), instead of into the base document that is then
//! deserialised whole (the document route, [`Study::sample_in_place`]). The two give the same
//! scenario bit for bit: each value written is the document route's own JSON value,
//! deserialised into the field the document route would deserialise it into.
//!
//! A study takes the typed route only if a probe says its targets are where the document
//! route puts them: at [`Study::new`], every target of every dispersion is written with a
//! value unlike its nominal one by both routes, and the two scenarios must be equal. A sample
//! whose value the typed scenario refuses (a field's type) is built by the document route,
//! which reports it in its words. After a sample the working copy is put back: each target
//! gets its nominal value again (deserialised from the base document, as the base was), the
//! turbulence its base seed and realization, the failures list its base length.

use serde_json::Value;

use super::super::batch::Work;
use super::super::dist::Draw;
use super::super::patch::Patch;
use super::super::path::slot_mut;
use super::super::values::{json_fixed_point, number};
use super::draw::{Sink, Unwritten};
use super::{Dispersion, Study, Target, TargetKind};
use crate::config::{ScenarioConfig, TurbulenceConfig};
use crate::error::CoreError;

/// Writes each value into the typed scenario.
struct CfgSink<'a> {
    cfg: &'a mut ScenarioConfig,
}

impl Sink for CfgSink<'_> {
    fn put(&mut self, _k: usize, _j: usize, target: &Target, value: Value) -> bool {
        self.cfg.patch(&target.steps, &value).is_ok()
    }
}

/// What a sample adds besides its dispersions: its turbulence seed and realization (the
/// study's seed and the sample index) and the failures it flies (`flags`, declared order).
pub(super) struct Extras<'a> {
    pub(super) seed: u64,
    pub(super) flags: &'a [bool],
}

/// A value unlike `nominal` everywhere, of its shape (an unset target: a number, or row 0 of
/// its `samples`): what the probe writes.
fn probe_value(d: &Dispersion, t: &Target) -> Option<Value> {
    fn shifted(v: &Value) -> Option<Value> {
        match v {
            Value::Number(n) => {
                let x = n.as_f64()?;
                number(json_fixed_point(x + 0.5 + x.abs() / 1024.0))
            }
            Value::Array(items) => items
                .iter()
                .map(shifted)
                .collect::<Option<_>>()
                .map(Value::Array),
            _ => None,
        }
    }
    match t.kind {
        TargetKind::Unset => match d.dist {
            super::super::dist::Dist::Samples { .. } => d.value_for(t, Draw::Row(0)).ok(),
            _ => number(0.5),
        },
        _ => shifted(&t.nominal),
    }
}

/// The base scenario of the typed route, if the probe finds every target of `dispersions`
/// where the document route writes it (see the module).
pub(super) fn typed_base(base: &Value, dispersions: &[Dispersion]) -> Option<ScenarioConfig> {
    let cfg = ScenarioConfig::from_canonical(base).ok()?;
    let mut doc = base.clone();
    let mut probed = cfg.clone();
    for d in dispersions {
        for t in &d.targets {
            let v = probe_value(d, t)?;
            probed.patch(&t.steps, &v).ok()?;
            *slot_mut(&mut doc, &t.steps)? = v;
        }
    }
    let by_doc = ScenarioConfig::from_canonical(&doc).ok()?;
    (by_doc == probed).then_some(cfg)
}

impl Study {
    /// A worker's working copies: the base document and, on the typed route, the base
    /// scenario.
    pub(super) fn new_work(&self) -> Work {
        Work {
            doc: self.base.clone(),
            cfg: self.typed.clone(),
        }
    }

    /// Builds the sample of `draws` (and `extras`) in `work`, calls `fly` with its scenario
    /// (or why it could not be built) and leaves `work` as it found it; returns the inputs
    /// and what `fly` returned.
    pub(super) fn with_draws<R>(
        &self,
        work: &mut Work,
        draws: &[Draw],
        index: u64,
        extras: Option<Extras>,
        fly: impl FnOnce(Result<&ScenarioConfig, &CoreError>) -> R,
    ) -> (Vec<f64>, R) {
        if let Some(cfg) = work.cfg.as_mut() {
            let (mut inputs, applied) = self.apply_into(&mut CfgSink { cfg }, draws, index);
            if !matches!(applied, Err(Unwritten::Refused)) {
                if let Some(x) = &extras {
                    inputs.extend(x.flags.iter().map(|&on| f64::from(u8::from(on))));
                    self.add_typed_extras(cfg, index, x);
                }
                let out = match applied {
                    Ok(()) => fly(Ok(&*cfg)),
                    Err(Unwritten::Invalid(m)) => fly(Err(&CoreError::parse(None, m))),
                    Err(Unwritten::Refused) => unreachable!("handled above"),
                };
                self.reset_typed(work);
                return (inputs, out);
            }
            self.reset_typed(work);
        }
        let sample = self.sample_doc(&mut work.doc, draws, index, extras);
        let out = fly(sample.config.as_ref());
        (sample.inputs, out)
    }

    fn add_typed_extras(&self, cfg: &mut ScenarioConfig, index: u64, x: &Extras) {
        if self.turbulence {
            if let Some(t) = cfg.environment.turbulence.as_mut() {
                t.seed = x.seed;
                t.realization = index;
            }
        }
        for (f, _) in self.failures.iter().zip(x.flags).filter(|(_, on)| **on) {
            cfg.failures.push(f.config.clone());
        }
    }

    /// Puts the typed working copy back to the base scenario (a fresh copy if a nominal
    /// value could not be written back, which the probe rules out).
    fn reset_typed(&self, work: &mut Work) {
        let (Some(cfg), Some(base)) = (work.cfg.as_mut(), self.typed.as_ref()) else {
            return;
        };
        let mut ok = true;
        for t in self.dispersions.iter().flat_map(|d| &d.targets) {
            ok &= cfg.patch(&t.steps, &t.nominal).is_ok();
        }
        let base_turbulence: Option<&TurbulenceConfig> = base.environment.turbulence.as_ref();
        if let (Some(t), Some(b)) = (cfg.environment.turbulence.as_mut(), base_turbulence) {
            t.seed = b.seed;
            t.realization = b.realization;
        }
        cfg.failures.truncate(base.failures.len());
        if !ok {
            *cfg = base.clone();
        }
    }
}

#[cfg(test)]
#[path = "typed_tests.rs"]
mod tests;

//! Failures drawn per sample (`[[failures]]` of the dispersion document): each entry a
//! scenario failure (`config::FailureConfig`) with the `probability` that a sample flies it.
//!
//! Failure `f` of sample `i` is drawn from sample `i`'s stream of the study's generator (see
//! the module `study`) at word `2^66 + f * 2^32`, far beyond every dispersion's words (`k *
//! 2^32`): the dispersions' draws are the same with or without failures, and a failure's
//! draw depends only on (seed, sample index, its position). The sample flies it when a
//! uniform draw on [0, 1) is below `probability`; its input column (`failure.<mode>`,
//! `failure.<mode>.<stage>` or, striking one canopy of a cluster, `failure.<mode>.<stage>.
//! canopy<k>`) is 1, else 0.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::Deserialize;
use serde_json::Value;

use super::super::dispersion_error;
use super::Study;
use crate::config::{FailureConfig, FailureMode, ScenarioConfig};
use crate::error::{CoreError, CoreResult};

/// Where the failures' draws start in a sample's stream (words).
const FAILURE_WORDS: u128 = 1 << 66;

/// One failure as the dispersion document writes it: the scenario's failure fields and its
/// probability per sample.
#[derive(Clone, Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct FailureDrawDoc {
    pub(crate) mode: FailureMode,
    /// The stage it strikes (every mode but `roll_control_fails`).
    #[serde(default)]
    pub(crate) stage: Option<String>,
    /// `fail_to_inflate` and `skip_reef` of a cluster: the one canopy it strikes (0-based);
    /// none: every canopy of the stage.
    #[serde(default)]
    pub(crate) canopy: Option<usize>,
    /// `fail_to_inflate`: the drag-area fraction the canopy stays at, in [0, 1].
    #[serde(default)]
    pub(crate) fraction: Option<f64>,
    /// `roll_control_fails`: the time after release from which roll control is off, s.
    #[serde(default)]
    pub(crate) t_s: Option<f64>,
    /// Probability that a sample flies this failure, in [0, 1].
    pub(crate) probability: f64,
}

/// A checked failure of the study.
#[derive(Clone, Debug)]
pub(super) struct FailureDraw {
    /// Its input column.
    pub(super) name: String,
    pub(super) probability: f64,
    /// The scenario's `[[failures]]` entry a sample that flies it gets.
    entry: Value,
    /// The same entry as the typed scenario reads it (deserialised from `entry`).
    pub(super) config: FailureConfig,
}

impl FailureDrawDoc {
    fn config(&self) -> FailureConfig {
        FailureConfig {
            mode: self.mode,
            stage: self.stage.clone(),
            canopy: self.canopy,
            fraction: self.fraction,
            t_s: self.t_s,
        }
    }
}

/// The failures checked against the base (as if every one were drawn at once, with the
/// base's own): errors name `failures[k].<field>` of the dispersion document.
pub(super) fn build_failures(
    base: &Value,
    docs: Vec<FailureDrawDoc>,
) -> CoreResult<Vec<FailureDraw>> {
    let mut cfg = ScenarioConfig::from_canonical(base)
        .map_err(|e| CoreError::parse(None, format!("base: {e}")))?;
    let n_base = cfg.failures.len();
    let mut out = Vec::with_capacity(docs.len());
    for (k, d) in docs.iter().enumerate() {
        let field = format!("failures[{k}].probability");
        if !(0.0..=1.0).contains(&d.probability) {
            return Err(dispersion_error(
                &field,
                format!("{} (must be within [0, 1])", d.probability),
            ));
        }
        let config = d.config();
        cfg.failures.push(config.clone());
        let name = match (&d.stage, d.canopy) {
            (Some(s), Some(c)) if d.mode.takes_stage() => {
                format!("failure.{}.{s}.canopy{c}", d.mode.name())
            }
            (Some(s), None) if d.mode.takes_stage() => format!("failure.{}.{s}", d.mode.name()),
            _ => format!("failure.{}", d.mode.name()),
        };
        let entry = serde_json::to_value(&config)
            .map_err(|e| CoreError::parse(None, format!("failures[{k}]: {e}")))?;
        let config = FailureConfig::deserialize(&entry)
            .map_err(|e| CoreError::parse(None, format!("failures[{k}]: {e}")))?;
        out.push(FailureDraw {
            name,
            probability: d.probability,
            entry,
            config,
        });
    }
    if let Err(e) = crate::compile::failure::check_failures(&cfg) {
        return Err(match e {
            CoreError::InvalidValue {
                field,
                value,
                reason,
            } => {
                let renamed = renumber(&field, n_base);
                dispersion_error(&renamed, format!("{value} ({reason})"))
            }
            other => other,
        });
    }
    Ok(out)
}

/// `failures[i].x` of the combined list as `failures[i - n_base].x` of the dispersion
/// document (a base failure's own field is left as it is).
fn renumber(field: &str, n_base: usize) -> String {
    let index = field
        .strip_prefix("failures[")
        .and_then(|r| r.split_once(']'))
        .and_then(|(i, rest)| Some((i.parse::<usize>().ok()?, rest)));
    match index {
        Some((i, rest)) if i >= n_base => format!("failures[{}]{rest}", i - n_base),
        _ => format!("scenario {field}"),
    }
}

impl Study {
    /// Which failures sample `index` flies, in declared order.
    pub(super) fn failure_flags(&self, seed: u64, index: u64) -> Vec<bool> {
        if self.failures.is_empty() {
            return Vec::new();
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(index);
        self.failures
            .iter()
            .enumerate()
            .map(|(f, d)| {
                rng.set_word_pos(FAILURE_WORDS + ((f as u128) << 32));
                rng.random::<f64>() < d.probability
            })
            .collect()
    }

    /// Appends the failures flown (`flags`) to the document's `failures`; returns the list's
    /// length before, for [`Study::remove_failures`].
    pub(super) fn add_failures(&self, doc: &mut Value, flags: &[bool]) -> usize {
        let Some(list) = doc.get_mut("failures").and_then(Value::as_array_mut) else {
            return 0;
        };
        let before = list.len();
        for (d, _) in self.failures.iter().zip(flags).filter(|(_, on)| **on) {
            list.push(d.entry.clone());
        }
        before
    }

    pub(super) fn remove_failures(&self, doc: &mut Value, before: usize) {
        if let Some(list) = doc.get_mut("failures").and_then(Value::as_array_mut) {
            list.truncate(before);
        }
    }
}

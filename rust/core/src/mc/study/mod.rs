//! The study: a base scenario and its declared dispersions, checked once, drawn reproducibly
//! per sample into that sample's scenario.
//!
//! The dispersion document is the one users write (a TOML file, `chutesim schema
//! dispersions`; its types are in `doc`): each entry names its target and has its
//! distribution's parameters beside `dist`. As JSON:
//!
//! ```json
//! {"dispersions": [
//!   {"path": "release.mach", "dist": "normal", "std": 0.01},
//!   {"paths": ["forebody.iyy_kgm2", "forebody.izz_kgm2"], "name": "forebody.iyy_izz_scale",
//!    "apply": "scale", "dist": "normal", "std": 0.02},
//!   {"path": "environment.wind.direction_offset_deg", "apply": "absolute",
//!    "dist": "uniform", "low": 0.0, "high": 360.0}
//! ]}
//! ```
//!
//! - `path`: a dotted path into the scenario document, the same syntax as the Python
//!   `Scenario.get`: `release.mach`, `stages[0].mass_kg`, `stages.descent.ct_scale` (a list item
//!   by its `name`), `events.stage1_cut_away.trigger.t_s`, `forebody.aero.ca[3][2]`. `paths`
//!   applies one draw to several values (e.g. both transverse inertias). A path may end on a
//!   number, on a (nested) array of numbers (a table, a wind profile: delta and scale act
//!   elementwise) or, for `absolute` only, on an unset option (`null`).
//! - `apply`: `delta` (nominal + draw, the default), `scale` (nominal * draw), `absolute`
//!   (draw).
//! - `dist`: `normal {mean?, std}`, `truncated_normal {mean?, std, low?, high?}` (a normal
//!   restricted to [low, high]; an omitted bound is infinite; an omitted mean is 0 for delta,
//!   1 for scale, and absolute needs one), `uniform {low, high}`, `log_normal {mu, sigma}`
//!   (exp of a normal(mu, sigma)), `triangular {low, mode, high}`, `samples {values, pick,
//!   group?}`: user-supplied values, each a number or an array of the target's shape;
//!   `pick = "index"` takes row i for sample i (sample indices must stay below the number of
//!   rows), `"random"` a uniformly random row; dispersions sharing a `group` take the same row
//!   (a joint draw, e.g. matching north and east wind profiles). A file's samples may name a
//!   `csv` file (and `column`) instead, which its reader puts in `values`.
//! - `setup`, `setup_events` and `weather` (a file's nominal changes and weather ensemble) are
//!   applied before the study: a study takes the prepared scenario and refuses them.
//!
//! Correlated normals: an optional `correlations` list of blocks, each naming `normal` or
//! `log_normal` dispersions by column name (or path) with their correlation matrix, or their
//! covariance matrix (whose diagonal must then be the members' variances, `std²` or `sigma²`):
//!
//! ```json
//! {"dispersions": [...],
//!  "correlations": [{"inputs": ["release.mach", "release.flight_path_deg"],
//!                    "correlation": [[1.0, -0.6], [-0.6, 1.0]]}]}
//! ```
//!
//! The members' standard normals `z` (each drawn from its own position in the sample's stream,
//! as if independent) are combined as `y = L z` with `L` the Cholesky factor of the
//! correlation matrix; a member's value is then `mean + std * y` (`exp(mu + sigma * y)`). A
//! log-normal member's correlation is that of its logarithm. The first member of a block
//! keeps its independent draw, and an identity matrix changes no draw at all. The matrix must
//! be symmetric with a unit diagonal and positive definite (errors name
//! `correlations[b].correlation`, or `.covariance`, or `.inputs`).
//!
//! Every path and parameter is checked against the base scenario up front
//! ([`Study::new`]); errors are [`CoreError::InvalidDispersion`] naming the path.
//!
//! Reproducibility: sample `i` draws from stream `i` of a ChaCha8 generator keyed by
//! `seed` (`ChaCha8Rng::seed_from_u64(seed)` + `set_stream(i)`); dispersion `k` (in declared
//! order) starts at word `k * 2^32` of that stream, so a dispersion's draws depend only on
//! (seed, sample index, its position), not on how many words the others consumed. Nothing
//! depends on threads or chunking.
//!
//! Failures: an optional `failures` list, each a scenario failure (`mode`, `stage`, ...) with
//! the `probability` that a sample flies it, drawn from the sample's stream far beyond the
//! dispersions' words (module `failures`): the dispersions' draws do not change.
//!
//! Turbulence: when the base scenario has `environment.turbulence`, sample `i` gets
//! `seed` = the study's seed and `realization` = `i` there, so each sample meets its own gust
//! field, drawn from the turbulence's own stream (`physics::turbulence`), whatever the
//! dispersions and however the batch is split (those two fields cannot be dispersed).
//!
//! Per sample the base document (parsed and canonicalised once) is modified in place at the
//! declared pointers, deserialised into a [`ScenarioConfig`] and restored (the document
//! route, [`Study::sample`]). A batch writes the same values straight into a working copy of
//! the base [`ScenarioConfig`] instead (the typed route, module `typed`: the same scenario bit
//! for bit, without deserialising the whole document per sample). Every number of the
//! base document and every dispersed value is moved to a fixed point of the core's own JSON
//! text round trip, so the scenario flown here and the one re-read from
//! [`Study::sample_json`] (e.g. by `MonteCarlo.rerun`) are bit-identical.

mod build;
mod doc;
mod draw;
mod failures;
mod normals;
mod typed;
mod weather;

pub use normals::{Factor, NormalPoints};

pub use doc::{
    check_dispersion_entry, check_dispersion_set, check_distribution, dispersion_schema,
    distribution,
};
pub use weather::{check_weather, WeatherDoc};

use serde_json::Value;

use super::batch::{Source, Work};
use super::columns::OutputLayout;
use super::correlation::Block;
use super::dispersion_error;
use super::dist::{Apply, Dist, Pick};
use super::path::PathStep;
use crate::config::{json_path, plain_reason, ScenarioConfig};
use crate::error::{CoreError, CoreResult};

#[derive(Clone, Debug, PartialEq)]
enum TargetKind {
    Scalar(f64),
    Array(Vec<usize>),
    Unset,
}

#[derive(Clone, Debug)]
struct Target {
    path: String,
    /// The resolved steps to the value (keys, and indices of arrays).
    steps: Vec<PathStep>,
    nominal: Value,
    kind: TargetKind,
}

/// One validated dispersion.
#[derive(Clone, Debug)]
pub struct Dispersion {
    /// Column name of its input (the path, the declared `name`, or the paths joined by `+`).
    pub name: String,
    pub paths: Vec<String>,
    pub apply: Apply,
    pub dist: Dist,
    targets: Vec<Target>,
    /// Index of its `samples` group (None: not grouped).
    group: Option<usize>,
    /// Its correlation block and position in it (None: independent).
    corr: Option<(usize, usize)>,
}

/// A base scenario with its validated dispersions: draws and builds each sample's scenario.
#[derive(Clone, Debug)]
pub struct Study {
    base: Value,
    dispersions: Vec<Dispersion>,
    blocks: Vec<Block>,
    n_groups: usize,
    layout: OutputLayout,
    /// The base has `environment.turbulence`: each sample sets its seed and realization.
    turbulence: bool,
    /// The failures drawn per sample (`failures`).
    failures: Vec<failures::FailureDraw>,
    /// The base scenario, when its samples take the typed route (module `typed`).
    typed: Option<ScenarioConfig>,
}

/// The keys of `environment.turbulence` a sample sets.
const TURBULENCE_SEED: &str = "seed";
const TURBULENCE_REALIZATION: &str = "realization";

/// A sample's dispersed inputs and its scenario (or why it could not be built).
#[derive(Clone, Debug)]
pub struct Sample {
    /// One value per dispersion, in declared order (see [`Study::input_names`]).
    pub inputs: Vec<f64>,
    pub config: CoreResult<ScenarioConfig>,
}

impl Study {
    /// Sets sample `index`'s turbulence seed and realization in `doc` (when the base has
    /// turbulence); returns the values they replace, for [`Study::unset_turbulence`].
    fn set_turbulence(&self, doc: &mut Value, seed: u64, index: u64) -> Option<[Value; 2]> {
        if !self.turbulence {
            return None;
        }
        let t = doc
            .pointer_mut("/environment/turbulence")?
            .as_object_mut()?;
        let old_seed = t.insert(TURBULENCE_SEED.into(), Value::from(seed));
        let old_real = t.insert(TURBULENCE_REALIZATION.into(), Value::from(index));
        Some([
            old_seed.unwrap_or(Value::Null),
            old_real.unwrap_or(Value::Null),
        ])
    }

    fn unset_turbulence(&self, doc: &mut Value, old: Option<[Value; 2]>) {
        if let (Some([s, r]), Some(t)) = (
            old,
            doc.pointer_mut("/environment/turbulence")
                .and_then(Value::as_object_mut),
        ) {
            t.insert(TURBULENCE_SEED.into(), s);
            t.insert(TURBULENCE_REALIZATION.into(), r);
        }
    }

    pub fn dispersions(&self) -> &[Dispersion] {
        &self.dispersions
    }

    /// Sample `index`'s inputs and scenario.
    pub fn sample(&self, seed: u64, index: u64) -> Sample {
        let mut work = self.base.clone();
        self.sample_in_place(&mut work, seed, index)
    }

    /// Sample `index`'s dispersed scenario document (what a re-run flies).
    pub fn sample_value(&self, seed: u64, index: u64) -> CoreResult<Value> {
        self.check_indices(index, 1)?;
        let mut doc = self.base.clone();
        let mut undo = Vec::new();
        let (_, applied) = self.apply(&mut doc, seed, index, &mut undo);
        applied.map_err(|m| {
            let field = self
                .dispersions
                .iter()
                .find(|d| m.contains(&format!("`{}`", d.paths[0])))
                .map(|d| d.paths[0].clone())
                .unwrap_or_else(|| "dispersions".into());
            dispersion_error(&field, m)
        })?;
        self.set_turbulence(&mut doc, seed, index);
        let flags = self.failure_flags(seed, index);
        self.add_failures(&mut doc, &flags);
        Ok(doc)
    }

    /// Sample `index`'s dispersed scenario as JSON text of [`ScenarioConfig`].
    pub fn sample_json(&self, seed: u64, index: u64) -> CoreResult<String> {
        let doc = self.sample_value(seed, index)?;
        serde_json::to_string(&doc).map_err(|e| CoreError::parse(None, e.to_string()))
    }
}

impl Source for Study {
    /// Input column names, one per dispersion in declared order, then one per failure (1:
    /// the sample flies it).
    fn input_names(&self) -> Vec<String> {
        let dispersions = self.dispersions.iter().map(|d| d.name.clone());
        dispersions
            .chain(self.failures.iter().map(|f| f.name.clone()))
            .collect()
    }

    fn layout(&self) -> &OutputLayout {
        &self.layout
    }

    /// The base document and, on the typed route, the base scenario.
    fn work(&self) -> Work {
        self.new_work()
    }

    /// Checks that samples `[start, start + count)` exist (`samples` with `pick = "index"`
    /// have as many as their rows).
    fn check_indices(&self, start: u64, count: u64) -> CoreResult<()> {
        let end = start
            .checked_add(count)
            .ok_or_else(|| dispersion_error("index", "start + count overflows"))?;
        for d in &self.dispersions {
            if let Dist::Samples {
                rows,
                pick: Pick::Index,
                ..
            } = &d.dist
            {
                if end > rows.len() as u64 {
                    return Err(dispersion_error(
                        &d.paths[0],
                        format!(
                            "has {} sample values (pick = \"index\"), sample index {} needs at \
                             least {end}",
                            rows.len(),
                            end - 1
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Sample `index`, built in `work` (typed when the study is, see module `typed`) and
    /// handed to `fly`.
    fn with_row<R>(
        &self,
        work: &mut Work,
        seed: u64,
        index: u64,
        fly: impl FnOnce(Result<&ScenarioConfig, &CoreError>) -> R,
    ) -> (Vec<f64>, R) {
        let draws = self.draws(seed, index);
        let flags = self.failure_flags(seed, index);
        let extras = typed::Extras {
            seed,
            flags: &flags,
        };
        self.with_draws(work, &draws, index, Some(extras), fly)
    }
}

impl Study {
    /// The canonical base document.
    pub fn base(&self) -> &Value {
        &self.base
    }

    /// Whether the study's samples take the typed route (module `typed`).
    pub fn is_typed(&self) -> bool {
        self.typed.is_some()
    }

    /// Sample `index`'s inputs and scenario by the document route, built in `work` (a copy
    /// of [`Study::base`], left unchanged on return).
    pub fn sample_in_place(&self, work: &mut Value, seed: u64, index: u64) -> Sample {
        let flags = self.failure_flags(seed, index);
        let extras = typed::Extras {
            seed,
            flags: &flags,
        };
        self.sample_doc(work, &self.draws(seed, index), index, Some(extras))
    }

    /// The document route of the sample of `draws` (and `extras`): written into `work` (a
    /// copy of [`Study::base`], left unchanged on return) and deserialised.
    fn sample_doc(
        &self,
        work: &mut Value,
        draws: &[super::dist::Draw],
        index: u64,
        extras: Option<typed::Extras>,
    ) -> Sample {
        let mut undo = Vec::with_capacity(self.dispersions.len());
        let (mut inputs, applied) = self.apply_draws(work, draws, index, &mut undo);
        let mut turbulence = None;
        let mut n_failures = None;
        if let Some(x) = &extras {
            turbulence = self.set_turbulence(work, x.seed, index);
            inputs.extend(x.flags.iter().map(|&on| f64::from(u8::from(on))));
            n_failures = Some(self.add_failures(work, x.flags));
        }
        let config = match applied {
            Ok(()) => ScenarioConfig::from_canonical(work).map_err(|_| dispersed_parse_error(work)),
            Err(m) => Err(CoreError::parse(None, m)),
        };
        if let Some(n) = n_failures {
            self.remove_failures(work, n);
        }
        self.unset_turbulence(work, turbulence);
        self.restore(work, &mut undo);
        Sample { inputs, config }
    }
}

/// The parse error of a dispersed scenario document that failed to deserialise, with its path
/// (found by deserialising once more with path tracking: the cost is paid only on failure).
pub(crate) fn dispersed_parse_error(doc: &Value) -> CoreError {
    match serde_path_to_error::deserialize::<_, ScenarioConfig>(doc) {
        Ok(_) => CoreError::parse(None, "dispersed scenario: does not parse"),
        Err(e) => {
            let path = json_path(e.path());
            let reason = plain_reason(&e.into_inner().to_string(), path.as_deref());
            CoreError::parse(path, format!("dispersed scenario: {reason}"))
        }
    }
}

#[cfg(test)]
mod tests;

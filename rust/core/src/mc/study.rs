//! The study: a base scenario and its declared dispersions, checked once, drawn reproducibly
//! per sample into that sample's scenario.
//!
//! A dispersion set arrives as JSON (built by `chutesim.dispersions`):
//!
//! ```json
//! {"dispersions": [
//!   {"path": "release.mach", "apply": "delta", "dist": {"kind": "normal", "mean": 0.0, "std": 0.01}},
//!   {"paths": ["forebody.iyy_kgm2", "forebody.izz_kgm2"], "name": "forebody.iyy_izz_scale",
//!    "apply": "scale", "dist": {"kind": "normal", "mean": 1.0, "std": 0.02}},
//!   {"path": "environment.wind.direction_offset_deg", "apply": "absolute",
//!    "dist": {"kind": "uniform", "low": 0.0, "high": 360.0}}
//! ]}
//! ```
//!
//! - `path`: a dotted path into the scenario document, the same syntax as the Python
//!   `Scenario.get`: `release.mach`, `stages[0].mass_kg`, `stages.descent.ct_scale` (a list item
//!   by its `name`), `events.stage1_cut_away.trigger.t_s`, `forebody.aero.ca[3][2]`. `paths`
//!   applies one draw to several values (e.g. both transverse inertias). A path may end on a number, on a
//!   (nested) array of numbers (a table, a wind profile: delta and scale act elementwise) or, for
//!   `absolute` only, on an unset option (`null`).
//! - `apply`: `delta` (nominal + draw), `scale` (nominal * draw), `absolute` (draw).
//! - `dist`: `normal {mean, std}`, `truncated_normal {mean, std, low?, high?}` (a normal
//!   restricted to [low, high]; an omitted bound is infinite), `uniform {low, high}`,
//!   `log_normal {mu, sigma}` (exp of a normal(mu, sigma)), `triangular {low, mode, high}`,
//!   `samples {values, pick, group?}`: user-supplied values, each a number or an array of the
//!   target's shape; `pick = "index"` takes row i for sample i (sample indices must stay below
//!   the number of rows), `"random"` a uniformly random row; dispersions sharing a `group` take
//!   the same row (a joint draw, e.g. matching north and east wind profiles).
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
//! Turbulence: when the base scenario has `environment.turbulence`, sample `i` gets
//! `seed` = the study's seed and `realization` = `i` there, so each sample meets its own gust
//! field, drawn from the turbulence's own stream (`physics::turbulence`), whatever the
//! dispersions and however the batch is split (those two fields cannot be dispersed).
//!
//! Per sample the base document (parsed and canonicalised once) is modified in place at the
//! declared pointers, deserialised into a [`ScenarioConfig`] and restored. Every number of the
//! base document and every dispersed value is moved to a fixed point of the core's own JSON
//! text round trip, so the scenario flown here and the one re-read from
//! [`Study::sample_json`] (e.g. by `MonteCarlo.rerun`) are bit-identical.

use std::collections::HashMap;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use schemars::JsonSchema;
use serde::Deserialize;
use serde_json::Value;

use super::batch::Source;
use super::correlation::{check_block, Block, CorrelationDoc};
use super::dispersion_error;
use super::dist::{check_dist, Apply, Dist, DistDoc, Draw, Pick, Rows};
use super::path::{describe, resolve, slot_mut, PathStep};
use super::values::{
    canonical_base, combine_elementwise, combine_rows, json_fixed_point, number, numeric_shape,
};
use crate::config::{json_path, parse_json, plain_reason, ScenarioConfig};
use crate::error::{CoreError, CoreResult};

/// The JSON Schema of the dispersion-set document the core reads (generated from these types):
/// what `chutesim schema dispersions` prints. In a dispersion TOML file each entry's
/// distribution parameters sit beside `dist = "<kind>"`; here they are nested under `dist`.
pub fn dispersion_schema() -> Value {
    serde_json::to_value(schemars::schema_for!(DispersionSetDoc)).unwrap_or_default()
}

#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct DispersionSetDoc {
    #[serde(default)]
    #[allow(dead_code)]
    version: Option<u32>,
    dispersions: Vec<DispersionDoc>,
    /// Blocks of correlated `normal` / `log_normal` dispersions.
    #[serde(default)]
    correlations: Vec<CorrelationDoc>,
}

#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct DispersionDoc {
    #[serde(default)]
    path: Option<String>,
    #[serde(default)]
    paths: Option<Vec<String>>,
    #[serde(default)]
    name: Option<String>,
    #[serde(default = "default_apply")]
    apply: Apply,
    dist: DistDoc,
}

fn default_apply() -> Apply {
    Apply::Delta
}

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

impl Dispersion {
    /// The recorded input value: the dispersed value itself for one numeric target, else the
    /// draw (the factor, offset or absolute value; the row index of array-valued samples).
    fn column_value(&self, draw: Draw) -> f64 {
        let value = match (draw, &self.dist) {
            (Draw::Value(x), _) => Some(x),
            (Draw::Row(r), Dist::Samples { rows, .. }) => match rows {
                Rows::Scalar(v) => Some(v.get(r).copied().unwrap_or(f64::NAN)),
                Rows::Array(_) => None,
            },
            (Draw::Row(r), _) => return r as f64,
        };
        match (value, draw) {
            (Some(x), _) => match (self.targets.as_slice(), self.apply) {
                ([t], apply) => match t.kind {
                    TargetKind::Scalar(nominal) => json_fixed_point(apply.combine(nominal, x)),
                    TargetKind::Unset => json_fixed_point(x),
                    TargetKind::Array(_) => x,
                },
                _ => x,
            },
            (None, Draw::Row(r)) => r as f64,
            (None, Draw::Value(x)) => x,
        }
    }
}

/// Checks one dispersion declaration on its own (its apply mode and its distribution's
/// parameters, not its path, which needs a scenario): the Python layer's check of a
/// `Dispersion` when it is built, so that both layers apply the core's one rule set. Errors
/// are `InvalidDispersion` naming the (first) path.
pub fn check_dispersion_entry(entry_json: &str) -> CoreResult<()> {
    let field_of = |text: &str| -> String {
        serde_json::from_str::<Value>(text)
            .ok()
            .and_then(|v| {
                v.get("path")
                    .and_then(Value::as_str)
                    .or_else(|| v.pointer("/paths/0").and_then(Value::as_str))
                    .map(str::to_string)
            })
            .unwrap_or_else(|| "dispersion".to_string())
    };
    let doc: DispersionDoc = parse_json(entry_json).map_err(|(path, e)| {
        let at = path.map(|p| format!(" at `{p}`")).unwrap_or_default();
        dispersion_error(
            &field_of(entry_json),
            format!("not a valid dispersion{at}: {e}"),
        )
    })?;
    let field = doc
        .path
        .clone()
        .or_else(|| doc.paths.as_ref().and_then(|p| p.first().cloned()))
        .unwrap_or_else(|| "dispersion".to_string());
    check_dist(&field, doc.dist).map(|_| ())
}

/// A base scenario with its validated dispersions: draws and builds each sample's scenario.
#[derive(Clone, Debug)]
pub struct Study {
    base: Value,
    dispersions: Vec<Dispersion>,
    blocks: Vec<Block>,
    n_groups: usize,
    stage_names: Vec<String>,
    /// The base has `environment.turbulence`: each sample sets its seed and realization.
    turbulence: bool,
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
    /// Parses the base scenario (JSON of [`ScenarioConfig`]) and the dispersion set and checks
    /// every path and parameter. The base must parse; it is not compiled here (a study over an
    /// invalid base reports `invalid_input` per sample).
    pub fn new(base_json: &str, dispersions_json: &str) -> CoreResult<Study> {
        let (base, stage_names) = canonical_base(base_json)?;

        let doc: DispersionSetDoc = parse_json(dispersions_json).map_err(|(path, e)| {
            dispersion_error(
                path.as_deref().unwrap_or("dispersions"),
                format!("not a valid dispersion set: {e}"),
            )
        })?;
        let DispersionSetDoc {
            dispersions: docs,
            correlations,
            ..
        } = doc;
        let mut dispersions: Vec<Dispersion> = Vec::with_capacity(docs.len());
        let mut groups: HashMap<String, (usize, usize, Pick)> = HashMap::new();
        let mut seen_pointers: HashMap<String, String> = HashMap::new();
        for (k, d) in docs.into_iter().enumerate() {
            let paths = match (d.path, d.paths) {
                (Some(p), None) => vec![p],
                (None, Some(ps)) if !ps.is_empty() => ps,
                (Some(_), Some(_)) => {
                    return Err(dispersion_error(
                        &format!("dispersions[{k}]"),
                        "give one of `path` and `paths`, not both",
                    ))
                }
                _ => {
                    return Err(dispersion_error(
                        &format!("dispersions[{k}]"),
                        "needs a `path`",
                    ))
                }
            };
            let name = d.name.unwrap_or_else(|| paths.join("+"));
            let field = paths[0].clone();
            if name.is_empty() {
                return Err(dispersion_error(
                    &field,
                    "the column name must not be empty",
                ));
            }
            let dist = check_dist(&field, d.dist)?;
            let row_shape: Option<Vec<usize>> = match &dist {
                Dist::Samples {
                    rows: Rows::Array(v),
                    ..
                } => numeric_shape(&v[0]),
                Dist::Samples { .. } => Some(Vec::new()),
                _ => None,
            };
            let mut targets = Vec::with_capacity(paths.len());
            for path in &paths {
                let (pointer, steps, value) =
                    resolve(&base, path).map_err(|r| dispersion_error(path, r))?;
                let kind = match value {
                    Value::Number(n) => TargetKind::Scalar(n.as_f64().unwrap_or(f64::NAN)),
                    Value::Null => TargetKind::Unset,
                    v @ Value::Array(_) => {
                        TargetKind::Array(numeric_shape(v).ok_or_else(|| {
                            dispersion_error(
                            path,
                            "the value there is an array that is not all numbers: not dispersible",
                        )
                        })?)
                    }
                    other => {
                        return Err(dispersion_error(
                            path,
                            format!(
                                "the value there is a {}, not a number: not dispersible",
                                describe(other)
                            ),
                        ))
                    }
                };
                match (&kind, &row_shape) {
                    (TargetKind::Unset, _) if d.apply != Apply::Absolute => {
                        return Err(dispersion_error(
                            path,
                            format!(
                                "the value is unset (null) in the base scenario: only \
                                 apply = \"absolute\" can set it, not {:?}",
                                d.apply.name()
                            ),
                        ))
                    }
                    (TargetKind::Array(_), None) if d.apply == Apply::Absolute => {
                        return Err(dispersion_error(
                            path,
                            "the value is an array: apply = \"absolute\" needs samples rows \
                             of its shape (delta and scale act elementwise)",
                        ))
                    }
                    (TargetKind::Array(shape), Some(rs)) if !rs.is_empty() && rs != shape => {
                        return Err(dispersion_error(
                            path,
                            format!(
                                "samples rows have shape {rs:?} but the value there has shape \
                                 {shape:?}"
                            ),
                        ))
                    }
                    (TargetKind::Scalar(_), Some(rs)) if !rs.is_empty() => {
                        return Err(dispersion_error(
                            path,
                            format!(
                                "samples rows have shape {rs:?} but the value there is a number"
                            ),
                        ))
                    }
                    _ => {}
                }
                if pointer == "/environment/turbulence/seed"
                    || pointer == "/environment/turbulence/realization"
                {
                    return Err(dispersion_error(
                        path,
                        "set per sample by the study (its seed and the sample index): not \
                         dispersible",
                    ));
                }
                if let Some(prev) = seen_pointers.insert(pointer, path.clone()) {
                    return Err(dispersion_error(
                        path,
                        format!("dispersed twice (also by `{prev}`); combine them into one"),
                    ));
                }
                targets.push(Target {
                    path: path.clone(),
                    steps,
                    nominal: value.clone(),
                    kind,
                });
            }
            if dispersions.iter().any(|o| o.name == name) {
                return Err(dispersion_error(
                    &field,
                    format!("duplicate column name {name:?}"),
                ));
            }
            let group = match &dist {
                Dist::Samples {
                    rows,
                    pick,
                    group: Some(g),
                } => {
                    let next = groups.len();
                    let entry = groups.entry(g.clone()).or_insert((next, rows.len(), *pick));
                    if entry.1 != rows.len() || entry.2 != *pick {
                        return Err(dispersion_error(
                            &field,
                            format!(
                                "samples group {g:?}: every member needs the same number of rows \
                                 and the same pick"
                            ),
                        ));
                    }
                    Some(entry.0)
                }
                _ => None,
            };
            dispersions.push(Dispersion {
                name,
                paths,
                apply: d.apply,
                dist,
                targets,
                group,
                corr: None,
            });
        }
        let mut taken = vec![None; dispersions.len()];
        let mut blocks = Vec::with_capacity(correlations.len());
        for (b, c) in correlations.into_iter().enumerate() {
            let block = check_block(b, c, &dispersions, &mut taken)?;
            for (j, &k) in block.members.iter().enumerate() {
                dispersions[k].corr = Some((b, j));
            }
            blocks.push(block);
        }
        let turbulence = base
            .pointer("/environment/turbulence")
            .is_some_and(Value::is_object);
        Ok(Study {
            base,
            dispersions,
            blocks,
            n_groups: groups.len(),
            stage_names,
            turbulence,
        })
    }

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

    /// The draws of sample `index`, one per dispersion.
    pub fn draws(&self, seed: u64, index: u64) -> Vec<Draw> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(index);
        let mut group_rows: Vec<Option<usize>> = vec![None; self.n_groups];
        let mut out = Vec::with_capacity(self.dispersions.len());
        // The standard normals of the correlated members, per block.
        let mut z: Vec<Vec<f64>> = self
            .blocks
            .iter()
            .map(|b| vec![0.0; b.members.len()])
            .collect();
        for (k, d) in self.dispersions.iter().enumerate() {
            rng.set_word_pos((k as u128) << 32);
            if let Some((b, j)) = d.corr {
                z[b][j] = StandardNormal.sample(&mut rng);
                out.push(Draw::Value(f64::NAN)); // set below, from the block
                continue;
            }
            let draw = match &d.dist {
                Dist::Samples {
                    pick: Pick::Index, ..
                } => Draw::Row(index as usize),
                Dist::Samples {
                    pick: Pick::Random, ..
                } => match d.group {
                    Some(g) => match group_rows[g] {
                        Some(r) => Draw::Row(r),
                        None => {
                            let r = d.dist.sample(&mut rng);
                            if let Draw::Row(r) = r {
                                group_rows[g] = Some(r);
                            }
                            r
                        }
                    },
                    None => d.dist.sample(&mut rng),
                },
                dist => dist.sample(&mut rng),
            };
            out.push(draw);
        }
        for (block, z) in self.blocks.iter().zip(&z) {
            for (&k, y) in block.members.iter().zip(block.correlate(z)) {
                // The same arithmetic as an independent draw (`Dist::sample`) with z = y.
                out[k] = Draw::Value(match self.dispersions[k].dist {
                    Dist::Normal { mean, std } => mean + std * y,
                    Dist::LogNormal { mu, sigma } => (mu + sigma * y).exp(),
                    _ => f64::NAN,
                });
            }
        }
        out
    }

    /// The dispersed input values of sample `index` (the table's input columns).
    pub fn inputs(&self, seed: u64, index: u64) -> Vec<f64> {
        self.dispersions
            .iter()
            .zip(self.draws(seed, index))
            .map(|(d, draw)| d.column_value(draw))
            .collect()
    }

    /// Writes sample `index`'s values into `doc` (a copy of [`Study::base`]); returns the
    /// inputs and the undo list, or the message of a non-finite dispersed value.
    fn apply(
        &self,
        doc: &mut Value,
        seed: u64,
        index: u64,
        undo: &mut Vec<(usize, usize, Value)>,
    ) -> (Vec<f64>, Result<(), String>) {
        let draws = self.draws(seed, index);
        let mut inputs = Vec::with_capacity(draws.len());
        let mut outcome = Ok(());
        for (k, (d, draw)) in self.dispersions.iter().zip(&draws).enumerate() {
            if outcome.is_err() {
                inputs.push(d.column_value(*draw));
                continue;
            }
            if let (Draw::Row(r), Dist::Samples { rows, .. }) = (*draw, &d.dist) {
                if r >= rows.len() {
                    outcome = Err(format!(
                        "`{}` has {} sample values (pick = \"index\"): none for sample {index}",
                        d.paths[0],
                        rows.len()
                    ));
                    inputs.push(f64::NAN);
                    continue;
                }
            }
            // The column of a single numeric target is the value written there.
            let mut column = None;
            let single = d.targets.len() == 1;
            for (j, t) in d.targets.iter().enumerate() {
                let new = match (*draw, &d.dist) {
                    (Draw::Value(x), _) => match t.kind {
                        TargetKind::Unset => {
                            let v = json_fixed_point(x);
                            number(v).ok_or(v)
                        }
                        _ => combine_elementwise(&t.nominal, d.apply, x),
                    },
                    (Draw::Row(r), Dist::Samples { rows, .. }) => match rows {
                        Rows::Scalar(v) => match t.kind {
                            TargetKind::Unset => number(v[r]).ok_or(v[r]),
                            _ => combine_elementwise(&t.nominal, d.apply, v[r]),
                        },
                        Rows::Array(v) => combine_rows(&t.nominal, d.apply, &v[r]),
                    },
                    (Draw::Row(_), _) => Ok(t.nominal.clone()),
                };
                match new {
                    Ok(v) => {
                        if single && !matches!(t.kind, TargetKind::Array(_)) {
                            column = v.as_f64();
                        }
                        if let Some(slot) = slot_mut(doc, &t.steps) {
                            let old = std::mem::replace(slot, v);
                            undo.push((k, j, old));
                        }
                    }
                    Err(bad) => {
                        outcome = Err(format!(
                            "dispersed value of `{}` is not finite ({bad}; {} {} of {})",
                            t.path,
                            d.dist.kind(),
                            d.apply.name(),
                            d.name
                        ));
                        break;
                    }
                }
            }
            inputs.push(column.unwrap_or_else(|| d.column_value(*draw)));
        }
        (inputs, outcome)
    }

    fn restore(&self, doc: &mut Value, undo: &mut Vec<(usize, usize, Value)>) {
        while let Some((k, j, old)) = undo.pop() {
            if let Some(slot) = slot_mut(doc, &self.dispersions[k].targets[j].steps) {
                *slot = old;
            }
        }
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
        Ok(doc)
    }

    /// Sample `index`'s dispersed scenario as JSON text of [`ScenarioConfig`].
    pub fn sample_json(&self, seed: u64, index: u64) -> CoreResult<String> {
        let doc = self.sample_value(seed, index)?;
        serde_json::to_string(&doc).map_err(|e| CoreError::parse(None, e.to_string()))
    }
}

impl Source for Study {
    /// Input column names, one per dispersion in declared order.
    fn input_names(&self) -> Vec<String> {
        self.dispersions.iter().map(|d| d.name.clone()).collect()
    }

    fn stage_names(&self) -> &[String] {
        &self.stage_names
    }

    /// The canonical base document (a per-thread working copy for [`Study::sample_in_place`]).
    fn base(&self) -> &Value {
        &self.base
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

    /// Sample `index`'s inputs and scenario, built in `work` (a copy of [`Study::base`], left
    /// unchanged on return): the cheap per-sample path of a batch.
    fn sample_in_place(&self, work: &mut Value, seed: u64, index: u64) -> Sample {
        let mut undo = Vec::with_capacity(self.dispersions.len());
        let (inputs, applied) = self.apply(work, seed, index, &mut undo);
        let turbulence = self.set_turbulence(work, seed, index);
        let config = match applied {
            Ok(()) => ScenarioConfig::deserialize(&*work).map_err(|_| dispersed_parse_error(work)),
            Err(m) => Err(CoreError::parse(None, m)),
        };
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
mod tests {
    use super::*;

    const BASE: &str = include_str!("../../tests/data/notional_laydown.json");

    fn study(disp: &str) -> CoreResult<Study> {
        Study::new(BASE, disp)
    }

    #[test]
    fn each_sample_gets_its_own_turbulence_realisation() {
        let mut doc: Value = serde_json::from_str(BASE).unwrap();
        doc["environment"]["turbulence"] = serde_json::json!({"kind": "dryden", "seed": 99});
        let base = doc.to_string();
        let disp = one(
            "release.mach",
            "delta",
            r#"{"kind": "normal", "mean": 0, "std": 0.01}"#,
        );
        let st = Study::new(&base, &disp).unwrap();
        for (seed, index) in [(7u64, 0u64), (7, 5), (u64::MAX, 3)] {
            let cfg = st.sample(seed, index).config.unwrap();
            let t = cfg.environment.turbulence.unwrap();
            assert_eq!((t.seed, t.realization), (seed, index));
            // The re-run document says the same, and the base is left as it was.
            let v = st.sample_value(seed, index).unwrap();
            assert_eq!(v["environment"]["turbulence"]["realization"], index);
            assert_eq!(st.base()["environment"]["turbulence"]["seed"], 99);
        }
        // The dispersions' draws do not depend on the turbulence.
        let calm = Study::new(BASE, &disp).unwrap();
        assert_eq!(calm.inputs(7, 5), st.inputs(7, 5));
        // Its seed and realization are not dispersible.
        let bad = one(
            "environment.turbulence.realization",
            "absolute",
            r#"{"kind": "uniform", "low": 0, "high": 9}"#,
        );
        let e = Study::new(&base, &bad).unwrap_err();
        assert_eq!(field_of(e), "environment.turbulence.realization");
    }

    fn one(path: &str, apply: &str, dist: &str) -> String {
        format!(r#"{{"dispersions": [{{"path": "{path}", "apply": "{apply}", "dist": {dist}}}]}}"#)
    }

    fn field_of(e: CoreError) -> String {
        match e {
            CoreError::InvalidDispersion { field, .. } => field,
            other => panic!("expected InvalidDispersion, got {other:?}"),
        }
    }

    /// The field named by the refusal of one standard-normal dispersion of `path`.
    fn refused_field(path: &str, apply: &str) -> String {
        let set = one(path, apply, r#"{"kind":"normal","mean":0,"std":1}"#);
        field_of(study(&set).unwrap_err())
    }

    #[test]
    fn unknown_paths_are_named() {
        for path in [
            "release.mac",
            "stages.nope.ct_scale",
            "stages[5].mass_kg",
            "events.stage1_cut_away.trigger.dt_s",
            "environment.wind.speed_scale",
            "release.mach.x",
            "release..mach",
            "forebody.aero.ca[99][0]",
        ] {
            assert_eq!(refused_field(path, "delta"), path);
        }
        // Not numeric.
        assert_eq!(refused_field("name", "absolute"), "name");
    }

    #[test]
    fn parse_errors_of_the_set_name_the_json_path() {
        let cases = [
            (
                one("release.mach", "delta", r#"{"kind":"weibull"}"#),
                "dispersions[0].dist.kind",
            ),
            (
                one("release.mach", "sideways", r#"{"kind":"normal","std":1}"#),
                "dispersions[0].apply",
            ),
            (r#"{"dispersions": 3}"#.to_string(), "dispersions"),
            (r#"{"dispersions": [], "extra": 1}"#.to_string(), "extra"),
            ("{".to_string(), "dispersions"),
        ];
        for (doc, want) in cases {
            assert_eq!(field_of(study(&doc).unwrap_err()), want, "{doc}");
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        let cases = [
            r#"{"kind":"normal","mean":0,"std":-1}"#,
            r#"{"kind":"uniform","low":2,"high":1}"#,
            r#"{"kind":"truncated_normal","mean":0,"std":1,"low":1,"high":-1}"#,
            r#"{"kind":"log_normal","mu":0,"sigma":-0.1}"#,
            r#"{"kind":"triangular","low":0,"mode":3,"high":2}"#,
            r#"{"kind":"samples","values":[]}"#,
            r#"{"kind":"samples","values":[1, [2]]}"#,
            r#"{"kind":"normal","mean":0}"#,
            r#"{"kind":"weibull","k":1}"#,
        ];
        for dist in cases {
            let e = study(&one("release.mach", "delta", dist)).unwrap_err();
            match e {
                CoreError::InvalidDispersion { field, .. } => {
                    assert!(
                        field == "release.mach" || field.starts_with("dispersions[0]"),
                        "{dist}: {field}"
                    )
                }
                other => panic!("{dist}: {other:?}"),
            }
        }
        // Unparseable documents name the set.
        let e = study("{\"dispersions\": 3}").unwrap_err();
        assert_eq!(field_of(e), "dispersions");
        // Duplicate target (by index and by name).
        let e = study(
            r#"{"dispersions": [
            {"path": "stages[1].ct_scale", "dist": {"kind":"normal","mean":0,"std":1}},
            {"path": "stages.descent.ct_scale", "dist": {"kind":"normal","mean":0,"std":1}}]}"#,
        )
        .unwrap_err();
        assert_eq!(field_of(e), "stages.descent.ct_scale");
        // Delta on an unset value; absolute on a table without rows.
        assert_eq!(
            refused_field("release.speed_mps", "delta"),
            "release.speed_mps"
        );
        assert_eq!(
            refused_field("forebody.aero.ca", "absolute"),
            "forebody.aero.ca"
        );
    }

    const SET: &str = r#"{"dispersions": [
        {"path": "release.mach", "apply": "delta", "dist": {"kind":"normal","mean":0,"std":0.01}},
        {"paths": ["forebody.iyy_kgm2", "forebody.izz_kgm2"], "name": "transverse",
         "apply": "scale", "dist": {"kind":"normal","mean":1,"std":0.02}},
        {"path": "stages.descent.ct_scale", "apply": "scale",
         "dist": {"kind":"truncated_normal","mean":1,"std":0.05,"low":0.9}},
        {"path": "events.stage1_cut_away.trigger.t_s", "dist": {"kind":"uniform","low":-0.02,"high":0.02}},
        {"path": "stages.lifting.inflation.fill_constant", "apply": "scale",
         "dist": {"kind":"log_normal","mu":0,"sigma":0.1}},
        {"path": "forebody.aero.ca", "apply": "scale",
         "dist": {"kind":"triangular","low":0.9,"mode":1.0,"high":1.1}},
        {"path": "release.alt_m", "apply": "absolute",
         "dist": {"kind":"samples","values":[55, 60, 65],"pick":"random"}}
    ]}"#;

    #[test]
    fn draws_depend_only_on_seed_and_index() {
        let s = study(SET).unwrap();
        assert_eq!(s.input_names()[1], "transverse");
        let a = s.inputs(42, 17);
        assert_eq!(a, s.inputs(42, 17));
        assert_eq!(a, s.clone().inputs(42, 17));
        assert_ne!(a, s.inputs(42, 18));
        assert_ne!(a, s.inputs(43, 17));
        // Dispersion k's draws do not depend on the ones before it.
        let tail = Study::new(
            BASE,
            &SET.replacen(
                r#""dist": {"kind":"normal","mean":0,"std":0.01}"#,
                r#""dist": {"kind":"uniform","low":-0.5,"high":0.5}"#,
                1,
            ),
        )
        .unwrap();
        assert_eq!(a[1..], tail.inputs(42, 17)[1..]);
    }

    #[test]
    fn a_sample_applies_every_dispersion() {
        let s = study(SET).unwrap();
        let nominal = ScenarioConfig::from_json(BASE).unwrap();
        let sample = s.sample(5, 3);
        let cfg = sample.config.unwrap();
        let x = &sample.inputs;
        assert_eq!(cfg.release.mach, Some(x[0]));
        assert_eq!(cfg.forebody.iyy_kgm2, json_fixed_point(1150.0 * x[1]));
        assert_eq!(cfg.forebody.izz_kgm2, json_fixed_point(1150.0 * x[1]));
        assert_eq!(cfg.stages[1].ct_scale, x[2]);
        assert!(x[2] >= 0.9);
        assert_eq!(cfg.events[1].trigger, {
            crate::config::TriggerConfig::Time { t_s: x[3] }
        });
        assert_eq!(
            cfg.forebody.aero.ca[3][2],
            json_fixed_point(nominal.forebody.aero.ca[3][2] * x[5])
        );
        assert!([55.0, 60.0, 65.0].contains(&cfg.release.alt_m));
        // Untouched values stay nominal.
        assert_eq!(cfg.forebody.ixx_kgm2, nominal.forebody.ixx_kgm2);
        // The JSON of a sample re-reads as the same scenario, bit for bit.
        let text = s.sample_json(5, 3).unwrap();
        assert_eq!(ScenarioConfig::from_json(&text).unwrap(), cfg);
        // The in-place path leaves the working copy as it found it.
        let mut work = s.base().clone();
        let again = s.sample_in_place(&mut work, 5, 3);
        assert_eq!(&work, s.base());
        assert_eq!(again.config.unwrap(), cfg);
    }

    #[test]
    fn grouped_and_indexed_samples() {
        let set = r#"{"dispersions": [
            {"path": "release.alt_m", "apply": "absolute",
             "dist": {"kind":"samples","values":[50, 60, 70, 80],"pick":"random","group":"g"}},
            {"path": "release.mach", "apply": "absolute",
             "dist": {"kind":"samples","values":[0.5, 0.6, 0.7, 0.8],"pick":"random","group":"g"}},
            {"path": "release.q_dps", "apply": "delta",
             "dist": {"kind":"samples","values":[1, 2, 3]}}
        ]}"#;
        let s = study(set).unwrap();
        for i in 0..3 {
            let x = s.inputs(1, i);
            assert_eq!(x[1], x[0] / 100.0);
            assert_eq!(x[2], (i + 1) as f64);
        }
        assert!(s.check_indices(0, 3).is_ok());
        assert_eq!(
            field_of(s.check_indices(1, 3).unwrap_err()),
            "release.q_dps"
        );
        // Array-valued rows for a profile.
        let set = r#"{"dispersions": [{"path": "forebody.aero.mach", "apply": "absolute",
            "dist": {"kind":"samples","values":[[1,2],[3,4]]}}]}"#;
        let e = study(set).unwrap_err();
        assert_eq!(field_of(e), "forebody.aero.mach");
    }

    const CORR_SET: &str = r#"{"dispersions": [
        {"path": "release.mach", "apply": "delta", "dist": {"kind":"normal","mean":0,"std":0.01}},
        {"path": "release.alt_m", "apply": "delta", "dist": {"kind":"uniform","low":-1,"high":1}},
        {"path": "release.flight_path_deg", "apply": "delta",
         "dist": {"kind":"normal","mean":0,"std":0.5}},
        {"path": "stages.descent.ct_scale", "name": "ct", "apply": "scale",
         "dist": {"kind":"log_normal","mu":0,"sigma":0.05}}
    ], "correlations": [CORR]}"#;

    fn corr_set(block: &str) -> String {
        CORR_SET.replace("CORR", block)
    }

    fn field_of_block(block: &str) -> String {
        field_of(study(&corr_set(block)).unwrap_err())
    }

    /// Sample correlation of two columns.
    fn pearson(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
        let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
        for (x, y) in a.iter().zip(b) {
            sab += (x - ma) * (y - mb);
            saa += (x - ma) * (x - ma);
            sbb += (y - mb) * (y - mb);
        }
        sab / (saa * sbb).sqrt()
    }

    #[test]
    fn correlated_normals_have_the_declared_correlation() {
        let rho = [[1.0, -0.6, 0.3], [-0.6, 1.0, 0.2], [0.3, 0.2, 1.0]];
        let s = study(&corr_set(
            r#"{"inputs": ["release.mach", "release.flight_path_deg", "ct"],
                "correlation": [[1, -0.6, 0.3], [-0.6, 1, 0.2], [0.3, 0.2, 1]]}"#,
        ))
        .unwrap();
        let n = 20_000usize;
        let rows: Vec<Vec<f64>> = (0..n as u64).map(|i| s.inputs(11, i)).collect();
        // Correlated values: mach and flight path (delta), ln of the scale factor's value.
        let cols: Vec<Vec<f64>> = [0usize, 2, 3]
            .iter()
            .map(|&c| {
                rows.iter()
                    .map(|r| if c == 3 { r[c].ln() } else { r[c] })
                    .collect()
            })
            .collect();
        // Fisher's z: atanh(r) has standard error 1/sqrt(n - 3); 4.5 of them (a false
        // alarm about once in 10^5 per pair).
        let se = 1.0 / ((n - 3) as f64).sqrt();
        for i in 0..3 {
            for j in 0..i {
                let r = pearson(&cols[i], &cols[j]);
                let want: f64 = rho[i][j];
                assert!(
                    (r.atanh() - want.atanh()).abs() < 4.5 * se,
                    "corr[{i}][{j}] = {r}, declared {want}"
                );
            }
        }
        // The marginals keep their spread (std within 3 %).
        let alt: Vec<f64> = rows.iter().map(|r| r[1]).collect();
        assert!(
            pearson(&alt, &cols[0]).abs() < 4.5 * se,
            "uniform member uncorrelated"
        );
        for (c, std) in [(0usize, 0.01), (1, 0.5), (2, 0.05)] {
            let m = cols[c].iter().sum::<f64>() / n as f64;
            let sd =
                (cols[c].iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
            assert!(
                (sd / std - 1.0).abs() < 0.03,
                "std of column {c}: {sd} vs {std}"
            );
        }
        // Reproducible, and the sample's scenario carries the correlated values.
        assert_eq!(s.inputs(11, 7), rows[7]);
        let cfg = s.sample(11, 7).config.unwrap();
        assert_eq!(cfg.release.mach, Some(rows[7][0]));
        assert_eq!(cfg.release.flight_path_deg, rows[7][2]);
    }

    #[test]
    fn an_identity_block_changes_no_draw_and_the_first_member_keeps_its_own() {
        let plain = study(&CORR_SET.replace(r#", "correlations": [CORR]"#, "")).unwrap();
        let identity = study(&corr_set(
            r#"{"inputs": ["release.mach", "release.flight_path_deg", "ct"],
                "correlation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}"#,
        ))
        .unwrap();
        let correlated = study(&corr_set(
            r#"{"inputs": ["release.flight_path_deg", "release.mach"],
                "correlation": [[1, 0.8], [0.8, 1]]}"#,
        ))
        .unwrap();
        for i in 0..50 {
            let (a, b, c) = (
                plain.inputs(3, i),
                identity.inputs(3, i),
                correlated.inputs(3, i),
            );
            assert_eq!(a, b);
            // Flight path is first in its block: unchanged; so are the others outside it.
            assert_eq!(a[1..], c[1..]);
            assert_ne!(a[0], c[0]);
        }
    }

    #[test]
    fn a_covariance_block_equals_its_correlation_block() {
        // std 0.01 and 0.5: cov = rho * 0.01 * 0.5.
        let cov = study(&corr_set(
            r#"{"inputs": ["release.mach", "release.flight_path_deg"],
                "covariance": [[1e-4, -0.003], [-0.003, 0.25]]}"#,
        ))
        .unwrap();
        let cor = study(&corr_set(
            r#"{"inputs": ["release.mach", "release.flight_path_deg"],
                "correlation": [[1, -0.6], [-0.6, 1]]}"#,
        ))
        .unwrap();
        for i in 0..50 {
            let (a, b) = (cov.inputs(5, i), cor.inputs(5, i));
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{a:?} {b:?}");
            }
        }
    }

    #[test]
    fn bad_correlation_blocks_are_named() {
        let ok_inputs = r#""inputs": ["release.mach", "release.flight_path_deg"]"#;
        let cases = [
            // Not positive definite (|rho| = 1, and an inconsistent 3 x 3).
            (
                format!(r#"{{{ok_inputs}, "correlation": [[1, 1], [1, 1]]}}"#),
                "correlations[0].correlation",
            ),
            (
                r#"{"inputs": ["release.mach", "release.flight_path_deg", "ct"],
                    "correlation": [[1, 0.9, -0.9], [0.9, 1, 0.9], [-0.9, 0.9, 1]]}"#
                    .to_string(),
                "correlations[0].correlation",
            ),
            (
                format!(r#"{{{ok_inputs}, "correlation": [[1, 0.5], [0.4, 1]]}}"#),
                "correlations[0].correlation[1][0]",
            ),
            (
                format!(r#"{{{ok_inputs}, "correlation": [[2, 0.5], [0.5, 1]]}}"#),
                "correlations[0].correlation[0][0]",
            ),
            (
                format!(r#"{{{ok_inputs}, "correlation": [[1, 1.5], [1.5, 1]]}}"#),
                "correlations[0].correlation[0][1]",
            ),
            (
                format!(r#"{{{ok_inputs}, "correlation": [[1, 0.5, 0], [0.5, 1, 0]]}}"#),
                "correlations[0].correlation",
            ),
            (
                format!(r#"{{{ok_inputs}, "covariance": [[2e-4, 0], [0, 0.25]]}}"#),
                "correlations[0].covariance[0][0]",
            ),
            (format!(r#"{{{ok_inputs}}}"#), "correlations[0]"),
            (
                format!(
                    r#"{{{ok_inputs}, "correlation": [[1, 0], [0, 1]],
                        "covariance": [[1e-4, 0], [0, 0.25]]}}"#
                ),
                "correlations[0]",
            ),
            (
                r#"{"inputs": ["release.mach"], "correlation": [[1]]}"#.to_string(),
                "correlations[0].inputs",
            ),
            (
                r#"{"inputs": ["release.mach", "release.nope"], "correlation": [[1, 0], [0, 1]]}"#
                    .to_string(),
                "correlations[0].inputs",
            ),
            (
                r#"{"inputs": ["release.mach", "release.mach"], "correlation": [[1, 0], [0, 1]]}"#
                    .to_string(),
                "correlations[0].inputs",
            ),
            // A uniform member.
            (
                r#"{"inputs": ["release.mach", "release.alt_m"], "correlation": [[1, 0], [0, 1]]}"#
                    .to_string(),
                "correlations[0].inputs",
            ),
            // The same member in two blocks.
            (
                format!(
                    r#"{{{ok_inputs}, "correlation": [[1, 0], [0, 1]]}},
                       {{"inputs": ["ct", "release.mach"], "correlation": [[1, 0], [0, 1]]}}"#
                ),
                "correlations[1].inputs",
            ),
            (
                format!(r#"{{{ok_inputs}, "correlation": [[1, 0], [0, 1]], "rho": 0.5}}"#),
                "correlations[0].rho",
            ),
        ];
        for (block, want) in cases {
            assert_eq!(field_of_block(&block), want, "{block}");
        }
        // The message says why.
        let e = study(&corr_set(&format!(
            r#"{{{ok_inputs}, "correlation": [[1, 1], [1, 1]]}}"#
        )))
        .unwrap_err();
        assert!(e.to_string().contains("not positive definite"), "{e}");
    }

    /// The study of one (valid) dispersion and its sample 0.
    fn first_sample(path: &str, apply: &str, dist: &str) -> (Study, Sample) {
        let s = study(&one(path, apply, dist)).unwrap();
        let sample = s.sample(0, 0);
        (s, sample)
    }

    #[test]
    fn invalid_dispersed_values_fail_the_sample_not_the_study() {
        let uniform = r#"{"kind":"uniform","low":-5000,"high":-4000}"#;
        let (_, sample) = first_sample("forebody.structure_mass_kg", "delta", uniform);
        let err = crate::model::Model::compile(&sample.config.unwrap()).unwrap_err();
        assert!(err.to_string().contains("structure_mass_kg"), "{err}");
        // Non-finite draws: the sample fails with a message naming the path.
        let log_normal = r#"{"kind":"log_normal","mu":800,"sigma":0}"#;
        let (s, sample) = first_sample("release.mach", "scale", log_normal);
        let msg = sample.config.unwrap_err().to_string();
        assert!(msg.contains("release.mach"), "{msg}");
        assert!(s.sample_json(0, 0).is_err());
    }
}

//! Explicit design points: a base scenario, `paths` to scalar values in it and a matrix of
//! values, one row per point (a sweep's grid, a Latin hypercube, a Saltelli design...).
//!
//! Row `i` of the matrix is point `first + i`: its values replace the base values at the paths
//! (`absolute`; a path may also set an unset option, `null` in the base). Points are flown by
//! the batch engine of [`crate::mc::batch`] exactly as Monte Carlo samples are (the same
//! workers, pools, cancel flag, failure rows and columns), so a point's row depends only on the
//! base, the paths and its values: bit-identical for any thread count and any split of the
//! rows into batches. Paths have the syntax of `chutesim.Scenario.get` (`release.mach`,
//! `stages.descent.ct_scale`, `forebody.aero.ca[3][2]`).
//!
//! Every value is moved to a fixed point of the core's JSON text round trip
//! ([`json_fixed_point`]), as dispersed values are: the input column holds the value flown,
//! and the point's scenario re-read from [`Points::point_json`] flies bit-identically.

use std::collections::HashMap;

use serde_json::Value;

use crate::config::ScenarioConfig;
use crate::error::{CoreError, CoreResult};
use crate::mc::batch::{Source, Work};
use crate::mc::columns::OutputLayout;
use crate::mc::path::{describe, resolve, slot_mut, PathStep};
use crate::mc::study::{dispersed_parse_error, Sample};
use crate::mc::values::{canonical_base, json_fixed_point, number};

/// A base scenario with validated parameter paths and the values of a block of points.
#[derive(Clone, Debug)]
pub struct Points {
    base: Value,
    paths: Vec<String>,
    steps: Vec<Vec<PathStep>>,
    /// Row-major: `values[i * k + j]` is parameter `j` of point `first + i`.
    values: Vec<f64>,
    first: u64,
    layout: OutputLayout,
}

fn path_error(path: &str, reason: impl Into<String>) -> CoreError {
    CoreError::parse(Some(path.to_string()), reason)
}

impl Points {
    /// Parses the base scenario (JSON of [`ScenarioConfig`]), resolves every path (each must
    /// end on a number or an unset option of the base, and no two may name the same value)
    /// and checks the values: `values.len()` a multiple of `paths.len()`, every value finite.
    /// Errors name the path (a scenario parse error at that field, or an invalid value).
    pub fn new(
        base_json: &str,
        paths: Vec<String>,
        values: Vec<f64>,
        first: u64,
    ) -> CoreResult<Self> {
        let (base, layout) = canonical_base(base_json)?;
        if paths.is_empty() {
            return Err(CoreError::value(
                "paths",
                "[]",
                "give at least one parameter path",
            ));
        }
        let k = paths.len();
        if !values.len().is_multiple_of(k) {
            return Err(CoreError::value(
                "values",
                values.len(),
                format!("must be a matrix with one column per path ({k}), row after row"),
            ));
        }
        let mut steps = Vec::with_capacity(k);
        let mut seen: HashMap<String, &str> = HashMap::new();
        for path in &paths {
            let (pointer, st, value) = resolve(&base, path).map_err(|r| path_error(path, r))?;
            match value {
                Value::Number(_) | Value::Null => {}
                other => {
                    return Err(path_error(
                        path,
                        format!(
                            "the value there is a {}, not a number: a design parameter must be \
                             one number (sweep a table through its scale factor, e.g. \
                             `ct_scale`)",
                            describe(other)
                        ),
                    ))
                }
            }
            if let Some(prev) = seen.insert(pointer, path) {
                return Err(path_error(
                    path,
                    format!("given twice (also as `{prev}`): one column per value"),
                ));
            }
            steps.push(st);
        }
        let mut values = values;
        for (i, v) in values.iter_mut().enumerate() {
            if !v.is_finite() {
                let path = &paths[i % k];
                return Err(CoreError::value(
                    path.as_str(),
                    *v,
                    format!("point {} has a non-finite value", first + (i / k) as u64),
                ));
            }
            *v = json_fixed_point(*v);
        }
        Ok(Points {
            base,
            paths,
            steps,
            values,
            first,
            layout,
        })
    }

    /// Number of points held.
    pub fn len(&self) -> usize {
        self.values.len() / self.paths.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Index of the first point held.
    pub fn first(&self) -> u64 {
        self.first
    }

    /// The values (at their JSON fixed points) of point `index` (which must be held).
    pub fn row(&self, index: u64) -> &[f64] {
        let k = self.paths.len();
        let i = (index - self.first) as usize;
        &self.values[i * k..(i + 1) * k]
    }

    fn apply(&self, doc: &mut Value, index: u64, undo: &mut Vec<(usize, Value)>) {
        for (j, (st, &v)) in self.steps.iter().zip(self.row(index)).enumerate() {
            if let (Some(slot), Some(new)) = (slot_mut(doc, st), number(v)) {
                undo.push((j, std::mem::replace(slot, new)));
            }
        }
    }

    /// Point `index`'s scenario document (what a re-run flies).
    pub fn point_value(&self, index: u64) -> CoreResult<Value> {
        self.check_indices(index, 1)?;
        let mut doc = self.base.clone();
        self.apply(&mut doc, index, &mut Vec::new());
        Ok(doc)
    }

    /// Point `index`'s scenario as JSON text of [`ScenarioConfig`].
    pub fn point_json(&self, index: u64) -> CoreResult<String> {
        let doc = self.point_value(index)?;
        serde_json::to_string(&doc).map_err(|e| CoreError::parse(None, e.to_string()))
    }
}

impl Source for Points {
    /// The base document (points take the document route).
    fn work(&self) -> Work {
        Work {
            doc: self.base.clone(),
            cfg: None,
        }
    }

    /// Input column names: the paths, in order.
    fn input_names(&self) -> Vec<String> {
        self.paths.clone()
    }

    fn layout(&self) -> &OutputLayout {
        &self.layout
    }

    /// Checks that points `[start, start + count)` are held.
    fn check_indices(&self, start: u64, count: u64) -> CoreResult<()> {
        check_held(self.first, self.len() as u64, start, count)
    }

    /// Point `index`, built in the working document and handed to `fly`.
    fn with_row<R>(
        &self,
        work: &mut Work,
        seed: u64,
        index: u64,
        fly: impl FnOnce(Result<&ScenarioConfig, &CoreError>) -> R,
    ) -> (Vec<f64>, R) {
        let sample = self.sample_in_place(&mut work.doc, seed, index);
        let out = fly(sample.config.as_ref());
        (sample.inputs, out)
    }
}

impl Points {
    /// The canonical base document.
    pub fn base(&self) -> &Value {
        &self.base
    }

    /// Point `index`'s inputs and scenario, built in `work` (a copy of [`Points::base`], left
    /// unchanged on return). A point outside the block is a row that cannot be built.
    pub fn sample_in_place(&self, work: &mut Value, _seed: u64, index: u64) -> Sample {
        if self.check_indices(index, 1).is_err() {
            return Sample {
                inputs: vec![f64::NAN; self.paths.len()],
                config: Err(CoreError::value("index", index, "no such point")),
            };
        }
        let mut undo = Vec::with_capacity(self.paths.len());
        self.apply(work, index, &mut undo);
        let config = ScenarioConfig::from_canonical(work).map_err(|_| dispersed_parse_error(work));
        while let Some((j, old)) = undo.pop() {
            if let Some(slot) = slot_mut(work, &self.steps[j]) {
                *slot = old;
            }
        }
        Sample {
            inputs: self.row(index).to_vec(),
            config,
        }
    }
}

/// Checks that rows `[start, start + count)` lie in a block holding `first..first + len`.
pub(crate) fn check_held(first: u64, len: u64, start: u64, count: u64) -> CoreResult<()> {
    let end = start
        .checked_add(count)
        .ok_or_else(|| CoreError::value("count", count, "start + count overflows"))?;
    let held = first + len;
    if start < first || end > held {
        return Err(CoreError::value(
            "start",
            start,
            format!("points {start}..{end} asked for, points {first}..{held} held"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::Method;
    use crate::mc::batch::{run_batch, BatchOptions};
    use crate::mission::run::fly;
    use crate::mission::{OutputMode, SimOptions, Status};

    const BASE: &str = include_str!("../../tests/data/notional_laydown.json");
    const CT: &str = "stages.descent.ct_scale";

    fn opts(threads: Option<usize>) -> BatchOptions {
        BatchOptions {
            method: Method::dopri5(1e-6, true),
            threads,
            lanes: 1,
        }
    }

    fn column(r: &crate::mc::batch::BatchResult, name: &str) -> Vec<f64> {
        let j = r.output_names.iter().position(|n| n == name).unwrap();
        r.outputs[j].clone()
    }

    fn grid(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| 0.7 + 0.6 * i as f64 / (n - 1) as f64)
            .collect()
    }

    #[test]
    fn rows_are_identical_for_any_threads_and_split_and_match_single_flights() {
        let vals = grid(9);
        let all = Points::new(BASE, vec![CT.into()], vals.clone(), 0).unwrap();
        let one = run_batch(&all, 0, 0, 9, &opts(Some(1))).unwrap();
        let two = run_batch(&all, 0, 0, 9, &opts(Some(2))).unwrap();
        // Bit for bit (as text: a margin of safety without a rated strength is NaN).
        assert_eq!(format!("{one:?}"), format!("{two:?}"));
        // The same points held as two blocks (as a chunked sweep sends them).
        let a = Points::new(BASE, vec![CT.into()], vals[..4].to_vec(), 0).unwrap();
        let b = Points::new(BASE, vec![CT.into()], vals[4..].to_vec(), 4).unwrap();
        let ra = run_batch(&a, 0, 0, 4, &opts(None)).unwrap();
        let rb = run_batch(&b, 0, 4, 5, &opts(Some(2))).unwrap();
        let speed = column(&one, "impact_speed_mps");
        let joined: Vec<f64> = column(&ra, "impact_speed_mps")
            .into_iter()
            .chain(column(&rb, "impact_speed_mps"))
            .collect();
        assert_eq!(
            speed.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            joined.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert!(one.status.iter().all(|&s| s == Status::Impact as u8));
        assert_eq!(one.inputs[0], vals);
        // A row equals a single flight of the point's scenario document.
        for i in [0u64, 5, 8] {
            let cfg = ScenarioConfig::from_json(&all.point_json(i).unwrap()).unwrap();
            let r = fly(&cfg, &SimOptions::new(opts(None).method, OutputMode::None)).unwrap();
            assert_eq!(
                r.summary.impact_speed_mps.to_bits(),
                speed[i as usize].to_bits()
            );
        }
        // More drag, slower landing: the sweep is monotone.
        assert!(speed.windows(2).all(|w| w[1] < w[0]), "{speed:?}");
    }

    #[test]
    fn invalid_points_are_rows_and_bad_declarations_are_errors() {
        let paths = vec![CT.to_string(), "forebody.structure_mass_kg".to_string()];
        let pts = Points::new(BASE, paths, vec![1.0, 100.0, 1.0, -5.0], 10).unwrap();
        let r = run_batch(&pts, 0, 10, 2, &opts(Some(2))).unwrap();
        assert_eq!(r.status[0], Status::Impact as u8);
        assert_eq!(r.status[1], Status::InvalidInput as u8);
        assert!(
            r.message[1].contains("structure_mass_kg"),
            "{}",
            r.message[1]
        );
        assert_eq!(r.inputs[1], vec![100.0, -5.0]);
        // Rows outside the block are an error of the batch.
        assert!(run_batch(&pts, 0, 0, 2, &opts(None)).is_err());
        assert!(run_batch(&pts, 0, 11, 2, &opts(None)).is_err());

        let field = |e: CoreError| match e {
            CoreError::Parse { field, .. } => field.unwrap_or_default(),
            CoreError::InvalidValue { field, .. } => field,
            other => panic!("{other:?}"),
        };
        let err = |paths: &[&str], vals: Vec<f64>| {
            field(
                Points::new(BASE, paths.iter().map(|p| p.to_string()).collect(), vals, 0)
                    .unwrap_err(),
            )
        };
        assert_eq!(err(&["release.nope"], vec![1.0]), "release.nope");
        assert_eq!(err(&["forebody.aero.ca"], vec![1.0]), "forebody.aero.ca");
        assert_eq!(
            err(&[CT, "stages[1].ct_scale"], vec![1.0, 1.0]),
            "stages[1].ct_scale"
        );
        assert_eq!(err(&[CT], vec![f64::NAN]), CT);
        assert_eq!(err(&[CT, "release.mach"], vec![1.0, 0.5, 1.0]), "values");
        assert_eq!(err(&[], vec![]), "paths");
    }
}

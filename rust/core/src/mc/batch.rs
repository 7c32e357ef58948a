//! Batches: rows `[start, start + count)` of a [`Source`] flown on a rayon pool. A source is a
//! Monte Carlo [`Study`](crate::mc::study::Study) (dispersed samples) or a set of explicit
//! design [`Points`](crate::mc::points::Points) (sweeps); both share everything here
//! (workers, pools, cancel, rows).
//!
//! Each sample is independent: its inputs come from its own random stream (see
//! `crate::mc::dispersion`) or its row of the points matrix, its scenario is built from the
//! shared base, and it is flown with [`OutputMode::None`]. Rows come back in index order as a struct of arrays, so the result
//! is bit-identical for any number of threads and any split of the index range into batches.
//! A sample that cannot be built or flown is a row with a status and a message, never an
//! error of the batch; only settings that would fail every sample (integrator, threads,
//! index range) are.

use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use nalgebra::SVector;
use rayon::prelude::*;
use rayon::{ThreadPool, ThreadPoolBuilder};
use serde_json::Value;

use crate::config::ModelKind;
use crate::config::ScenarioConfig;
use crate::error::{CoreError, CoreResult};
use crate::integrator::{Method, Stepper};
use crate::mc::columns::OutputLayout;
use crate::mc::lanes::{self, Group, Outcome};
use crate::mission::run::fly_model;
use crate::mission::{OutputMode, SimOptions, Status};
use crate::model::Model;

/// Asks every running batch to stop: each flight in progress ends within one integrator step
/// (`SimOptions::watch_cancel`), no new sample starts, and the batches return
/// `CoreError::Cancelled`. Process-wide, so that an interrupt stops them all.
static CANCEL: AtomicBool = AtomicBool::new(false);

pub fn request_cancel() {
    CANCEL.store(true, Ordering::Relaxed);
}

/// Clears a cancel request (before a new batch starts).
pub fn clear_cancel() {
    CANCEL.store(false, Ordering::Relaxed);
}

#[inline]
pub fn cancel_requested() -> bool {
    CANCEL.load(Ordering::Relaxed)
}

/// What a batch flies: a canonical base document (see `values::canonical_base`) and, per
/// row index, the inputs written into a worker's working copy of it (or of its typed
/// scenario). A source's rows must depend only on (seed, index), never on the thread or the
/// batch split that builds them.
pub trait Source: Sync {
    /// A worker's working copies of the base (each worker thread has its own).
    fn work(&self) -> Work;
    /// Input column names, one per value a row writes.
    fn input_names(&self) -> Vec<String>;
    /// The output columns (fixed by the base scenario's stages).
    fn layout(&self) -> &OutputLayout;
    /// Checks that rows `[start, start + count)` exist.
    fn check_indices(&self, start: u64, count: u64) -> CoreResult<()>;
    /// Builds row `index` in `work`, calls `fly` with its scenario (or why it could not be
    /// built) and leaves `work` as it found it; returns the row's inputs and what `fly`
    /// returned.
    fn with_row<R>(
        &self,
        work: &mut Work,
        seed: u64,
        index: u64,
        fly: impl FnOnce(Result<&ScenarioConfig, &CoreError>) -> R,
    ) -> (Vec<f64>, R);
}

/// A worker's working copies of a source's base, which it builds each row in and puts back:
/// the canonical document and, for a source whose rows take the typed route
/// (`study::typed`), the base scenario.
#[derive(Clone, Debug)]
pub struct Work {
    pub(crate) doc: Value,
    pub(crate) cfg: Option<ScenarioConfig>,
}

/// How a batch is flown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatchOptions {
    pub method: Method,
    /// Worker threads; `None` uses rayon's global pool (one per core).
    pub threads: Option<usize>,
    /// 9-DOF samples each worker flies at once (`mc::lanes`; 1..=4): 1 flies each sample on
    /// its own, as always; more evaluate their RHS together. The results are the same.
    pub lanes: usize,
}

/// One row per sample, as columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchResult {
    pub start: u64,
    pub seed: u64,
    /// `Status` codes.
    pub status: Vec<u8>,
    /// Empty for a sample that reached the ground.
    pub message: Vec<String>,
    pub n_steps: Vec<u64>,
    /// Each sample's warning flag bits (`mission::audit::WarningCode::bit`).
    pub warning_flags: Vec<u32>,
    pub input_names: Vec<String>,
    /// `inputs[k][i]`: dispersion k of sample start + i.
    pub inputs: Vec<Vec<f64>>,
    pub output_names: Vec<String>,
    /// `outputs[j][i]`: output j of sample start + i (NaN where the flight never got there).
    pub outputs: Vec<Vec<f64>>,
}

impl BatchResult {
    pub fn len(&self) -> usize {
        self.status.len()
    }
    pub fn is_empty(&self) -> bool {
        self.status.is_empty()
    }
}

/// One flown sample.
#[derive(Clone, Debug)]
pub struct SampleRow {
    pub status: Status,
    pub message: String,
    pub n_steps: u64,
    pub warning_flags: u32,
    pub inputs: Vec<f64>,
    pub outputs: Vec<f64>,
}

fn failed(status: Status, message: String, inputs: Vec<f64>, n_out: usize) -> SampleRow {
    SampleRow {
        status,
        message,
        n_steps: 0,
        warning_flags: 0,
        inputs,
        outputs: vec![f64::NAN; n_out],
    }
}

/// Builds and flies row `index` of `study` in `work` (the worker's copies of its base,
/// unchanged on return).
pub fn run_sample<S: Source + ?Sized>(
    study: &S,
    work: &mut Work,
    seed: u64,
    index: u64,
    opts: &SimOptions,
) -> SampleRow {
    match build_sample(study, work, seed, index) {
        Built::Row(row) => row,
        Built::Ready { inputs, model } => {
            let flown = catch_unwind(AssertUnwindSafe(|| fly_model(model, opts)));
            sample_row(study, inputs, flown)
        }
    }
}

/// A row built and compiled, ready to fly, or its row already (cancelled, or it could not
/// be built or compiled). Returned and matched at once, so the model is not boxed.
#[allow(clippy::large_enum_variant)]
enum Built {
    Ready { inputs: Vec<f64>, model: Model },
    Row(SampleRow),
}

/// Builds and compiles row `index` of `study` in `work` (unchanged on return).
fn build_sample<S: Source + ?Sized>(study: &S, work: &mut Work, seed: u64, index: u64) -> Built {
    let n_out = study.layout().len();
    if cancel_requested() {
        // The batch is being cancelled: start nothing new. The row keeps the batch's shape
        // (NaN inputs and outputs), so a batch that still returned rows would stay aligned.
        let inputs = vec![f64::NAN; study.input_names().len()];
        return Built::Row(failed(
            Status::InvalidInput,
            "cancelled".into(),
            inputs,
            n_out,
        ));
    }
    let (inputs, compiled) = study.with_row(work, seed, index, |cfg| match cfg {
        Ok(cfg) => Ok(catch_unwind(AssertUnwindSafe(|| Model::compile(cfg)))),
        Err(e) => Err(e.to_string()),
    });
    match compiled {
        Ok(Ok(Ok(model))) => Built::Ready { inputs, model },
        Ok(Ok(Err(e))) => Built::Row(sample_row(study, inputs, Ok(Err(e)))),
        Ok(Err(panic)) => Built::Row(sample_row(study, inputs, Err(panic))),
        Err(m) => Built::Row(failed(Status::InvalidInput, m, inputs, n_out)),
    }
}

/// The row of a sample with `inputs` whose compilation and flight ended with `outcome`.
fn sample_row<S: Source + ?Sized>(study: &S, inputs: Vec<f64>, outcome: Outcome) -> SampleRow {
    let n_out = study.layout().len();
    let result = match outcome {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => {
            let status = match e {
                CoreError::Integration {
                    non_finite: true, ..
                } => Status::NonFinite,
                CoreError::Integration { .. } => Status::IntegratorFailure,
                _ => Status::InvalidInput,
            };
            return failed(status, e.to_string(), inputs, n_out);
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            return failed(
                Status::IntegratorFailure,
                format!("internal error in chutesim core (please report): {what}"),
                inputs,
                n_out,
            );
        }
    };
    let mut outputs = Vec::with_capacity(n_out);
    outputs.extend(study.layout().values(&result.summary));
    SampleRow {
        status: result.status,
        message: if result.status.is_ok() {
            String::new()
        } else {
            result.message
        },
        n_steps: result.summary.n_steps,
        warning_flags: result.summary.warning_flags(),
        inputs,
        outputs,
    }
}

/// Checks integrator settings once (they would fail every sample otherwise).
fn check_method(method: Method) -> CoreResult<()> {
    Stepper::<1>::new(method, 0.0, SVector::zeros()).map(|_| ())
}

/// A cached pool per thread count (building one per batch would cost thread spawns).
fn pool(threads: usize) -> CoreResult<Arc<ThreadPool>> {
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<ThreadPool>>>> = OnceLock::new();
    let pools = POOLS.get_or_init(|| Mutex::new(HashMap::new()));
    let mut map = pools.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(p) = map.get(&threads) {
        return Ok(p.clone());
    }
    let p = ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("chutesim-mc-{i}"))
        .build()
        .map_err(|e| CoreError::value("threads", threads, format!("cannot start pool: {e}")))?;
    let p = Arc::new(p);
    map.insert(threads, p.clone());
    Ok(p)
}

/// Flies rows `[start, start + count)` of `study` (a [`Study`](crate::mc::study::Study) or
/// [`Points`](crate::mc::points::Points)) with `seed` (not used by points).
pub fn run_batch<S: Source + ?Sized>(
    study: &S,
    seed: u64,
    start: u64,
    count: u64,
    opts: &BatchOptions,
) -> CoreResult<BatchResult> {
    check_method(opts.method)?;
    study.check_indices(start, count)?;
    let n = usize::try_from(count).map_err(|_| CoreError::value("count", count, "too large"))?;
    if let Some(t) = opts.threads {
        if t == 0 {
            return Err(CoreError::value("threads", t, "must be >= 1"));
        }
    }
    if !(1..=lanes::MAX_LANES).contains(&opts.lanes) {
        let why = format!("must be 1 to {}", lanes::MAX_LANES);
        return Err(CoreError::value("lanes", opts.lanes, why));
    }
    let mut sim = SimOptions::new(opts.method, OutputMode::None);
    sim.watch_cancel = true;
    let input_names = study.input_names();
    let output_names = study.layout().names();
    let mut out = BatchResult {
        start,
        seed,
        status: vec![0; n],
        message: vec![String::new(); n],
        n_steps: vec![0; n],
        warning_flags: vec![0; n],
        inputs: vec![vec![f64::NAN; n]; input_names.len()],
        outputs: vec![vec![f64::NAN; n]; output_names.len()],
        input_names,
        output_names,
    };
    // Each worker flies its blocks of rows straight into their slices of the columns: no
    // row is kept apart from the columns, so a batch holds n x (columns) values and nothing
    // per sample besides.
    let rows = if opts.lanes > 1 {
        let workers = opts.threads.unwrap_or_else(rayon::current_num_threads);
        lane_block_rows(n, workers, opts.lanes)
    } else {
        BLOCK_ROWS
    };
    let blocks = Block::split(&mut out, rows);
    let fly = || {
        blocks.into_par_iter().for_each_init(
            || Worker {
                work: study.work(),
                group: (opts.lanes > 1).then(|| Group::new(opts.lanes)),
            },
            |worker, mut block| {
                // A cancelled batch returns no rows: its remaining blocks are skipped whole
                // (writing a "cancelled" row per sample took seconds at 10^6 samples).
                if !cancel_requested() {
                    match &mut worker.group {
                        None => block.fly(study, &mut worker.work, seed, start, &sim),
                        Some(group) => {
                            block.fly_lanes(study, &mut worker.work, group, seed, start, &sim)
                        }
                    }
                }
            },
        )
    };
    match opts.threads {
        None => fly(),
        Some(t) => pool(t)?.install(fly),
    }
    if cancel_requested() {
        return Err(CoreError::Cancelled);
    }
    Ok(out)
}

/// Rows a worker flies at a time (rayon splits the blocks between the workers; small, so
/// that the last block of a batch leaves the other workers idle only briefly).
const BLOCK_ROWS: usize = 4;

/// Rows a worker flies at a time on the lane path: enough that its lanes stay full (a
/// block's last flights run with fewer lanes than it has), few enough to share the work
/// (`lane_block_rows`).
const LANE_BLOCK_ROWS: usize = 64;

/// Rows per block on the lane path: [`LANE_BLOCK_ROWS`], but no more than a quarter of each
/// worker's share of the `n` rows (so that a small batch still has blocks for every worker)
/// and no fewer than the `lanes`.
fn lane_block_rows(n: usize, workers: usize, lanes: usize) -> usize {
    LANE_BLOCK_ROWS
        .min(n.div_ceil(4 * workers.max(1)))
        .max(lanes)
}

/// What a worker keeps between its blocks: its copies of the source's base and, on the lane
/// path, its group of lanes (with their stacks).
struct Worker {
    work: Work,
    group: Option<Group<(usize, Vec<f64>)>>,
}

/// One block of a batch's rows: its slices of every column of the result.
struct Block<'a> {
    /// Its first row, counted from the batch's start.
    first: usize,
    status: &'a mut [u8],
    message: &'a mut [String],
    n_steps: &'a mut [u64],
    warning_flags: &'a mut [u32],
    inputs: Vec<&'a mut [f64]>,
    outputs: Vec<&'a mut [f64]>,
}

impl<'a> Block<'a> {
    /// The columns of `out` cut into blocks of `rows` rows, in order.
    fn split(out: &'a mut BatchResult, rows: usize) -> Vec<Block<'a>> {
        let n_blocks = out.len().div_ceil(rows);
        let mut status = out.status.chunks_mut(rows);
        let mut message = out.message.chunks_mut(rows);
        let mut n_steps = out.n_steps.chunks_mut(rows);
        let mut flags = out.warning_flags.chunks_mut(rows);
        let cut = |cols: &'a mut Vec<Vec<f64>>| -> Vec<_> {
            cols.iter_mut().map(|c| c.chunks_mut(rows)).collect()
        };
        let (mut inputs, mut outputs) = (cut(&mut out.inputs), cut(&mut out.outputs));
        let next = |cols: &mut Vec<std::slice::ChunksMut<'a, f64>>| -> Vec<&'a mut [f64]> {
            cols.iter_mut().filter_map(Iterator::next).collect()
        };
        (0..n_blocks)
            .filter_map(|b| {
                Some(Block {
                    first: b * rows,
                    status: status.next()?,
                    message: message.next()?,
                    n_steps: n_steps.next()?,
                    warning_flags: flags.next()?,
                    inputs: next(&mut inputs),
                    outputs: next(&mut outputs),
                })
            })
            .collect()
    }

    /// Flies the block's rows (`work`: the worker's copies of the study's base).
    fn fly<S: Source + ?Sized>(
        &mut self,
        study: &S,
        work: &mut Work,
        seed: u64,
        start: u64,
        sim: &SimOptions,
    ) {
        for j in 0..self.status.len() {
            let index = start + (self.first + j) as u64;
            self.put(j, run_sample(study, work, seed, index, sim));
        }
    }

    /// Flies the block's rows with the 9-DOF samples in `group`'s lanes: each lane freed by
    /// a flight's end takes the next row, and the others fly on their own as on the scalar
    /// path. Every row is what `fly` would write.
    fn fly_lanes<S: Source + ?Sized>(
        &mut self,
        study: &S,
        work: &mut Work,
        group: &mut Group<(usize, Vec<f64>)>,
        seed: u64,
        start: u64,
        sim: &SimOptions,
    ) {
        let mut next = 0;
        loop {
            while !group.is_full() && next < self.status.len() {
                let j = next;
                next += 1;
                let index = start + (self.first + j) as u64;
                match build_sample(study, work, seed, index) {
                    Built::Row(row) => self.put(j, row),
                    Built::Ready { inputs, model } if model.kind == ModelKind::NineDof => {
                        if let Some(((j, inputs), flown)) = group.start((j, inputs), model, sim) {
                            self.put(j, sample_row(study, inputs, flown));
                        }
                    }
                    Built::Ready { inputs, model } => {
                        let flown = catch_unwind(AssertUnwindSafe(|| fly_model(model, sim)));
                        self.put(j, sample_row(study, inputs, flown));
                    }
                }
            }
            if group.is_empty() {
                return;
            }
            group.step(|(j, inputs), flown| self.put(j, sample_row(study, inputs, flown)));
        }
    }

    /// Writes `row` as the block's row j.
    fn put(&mut self, j: usize, row: SampleRow) {
        self.status[j] = row.status as u8;
        self.message[j] = row.message;
        self.n_steps[j] = row.n_steps;
        self.warning_flags[j] = row.warning_flags;
        for (col, v) in self.inputs.iter_mut().zip(row.inputs) {
            col[j] = v;
        }
        for (col, v) in self.outputs.iter_mut().zip(row.outputs) {
            col[j] = v;
        }
    }
}

/// Batches of consecutive ranges joined into one (tests: a split batch against the whole).
#[cfg(test)]
pub(crate) fn concat(parts: &[BatchResult]) -> BatchResult {
    let mut out = parts[0].clone();
    for p in &parts[1..] {
        out.status.extend(&p.status);
        out.message.extend(p.message.iter().cloned());
        out.n_steps.extend(&p.n_steps);
        out.warning_flags.extend(&p.warning_flags);
        for (a, b) in out.inputs.iter_mut().zip(&p.inputs) {
            a.extend(b);
        }
        for (a, b) in out.outputs.iter_mut().zip(&p.outputs) {
            a.extend(b);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mc::study::Study;

    const BASE: &str = include_str!("../../tests/data/notional_laydown.json");

    const SET: &str = r#"{"dispersions": [
        {"path": "release.mach", "dist": "normal","mean":0,"std":0.01},
        {"path": "release.q_dps", "dist": "normal","mean":0,"std":2},
        {"path": "stages.descent.ct_scale", "apply": "scale",
         "dist": "normal","mean":1,"std":0.05},
        {"path": "events.stage1_cut_away.trigger.t_s", "dist": "normal","mean":0,"std":0.02}
    ]}"#;

    fn opts(threads: Option<usize>) -> BatchOptions {
        BatchOptions {
            method: Method::Dopri5 {
                rtol: 1e-6,
                atol: 1e-6,
                h_max: 0.05,
                h_init: 0.0,
                scale_atol: false,
            },
            threads,
            lanes: 1,
        }
    }

    fn bits(r: &BatchResult) -> Vec<Vec<u64>> {
        r.inputs
            .iter()
            .chain(&r.outputs)
            .map(|c| c.iter().map(|v| v.to_bits()).collect())
            .collect()
    }

    #[test]
    fn identical_for_any_thread_count_and_chunking() {
        let study = Study::new(BASE, SET).unwrap();
        let one = run_batch(&study, 11, 0, 24, &opts(Some(1))).unwrap();
        let two = run_batch(&study, 11, 0, 24, &opts(Some(2))).unwrap();
        let global = run_batch(&study, 11, 0, 24, &opts(None)).unwrap();
        assert_eq!(one.len(), 24);
        assert!(one.status.iter().all(|&s| s == Status::Impact as u8));
        assert_eq!(bits(&one), bits(&two));
        assert_eq!(bits(&one), bits(&global));
        assert_eq!(one.n_steps, two.n_steps);
        let parts = [
            run_batch(&study, 11, 0, 7, &opts(Some(2))).unwrap(),
            run_batch(&study, 11, 7, 1, &opts(Some(1))).unwrap(),
            run_batch(&study, 11, 8, 16, &opts(Some(2))).unwrap(),
        ];
        let joined = concat(&parts);
        assert_eq!(bits(&one), bits(&joined));
        assert_eq!(one.status, joined.status);
        // A different seed gives different samples.
        let other = run_batch(&study, 12, 0, 24, &opts(Some(2))).unwrap();
        assert_ne!(bits(&one), bits(&other));
    }

    #[test]
    fn rows_match_single_flights_of_the_sample_json() {
        let study = Study::new(BASE, SET).unwrap();
        let batch = run_batch(&study, 3, 100, 3, &opts(Some(2))).unwrap();
        let names = batch.output_names.clone();
        let j_speed = names.iter().position(|n| n == "impact_speed_mps").unwrap();
        let j_riser = names
            .iter()
            .position(|n| n == "descent.peak_riser_force_n")
            .unwrap();
        for i in 0..3 {
            let text = study.sample_json(3, 100 + i as u64).unwrap();
            let cfg = crate::config::ScenarioConfig::from_json(&text).unwrap();
            let r = crate::mission::run::fly(
                &cfg,
                &SimOptions::new(opts(None).method, OutputMode::None),
            )
            .unwrap();
            assert_eq!(
                r.summary.impact_speed_mps.to_bits(),
                batch.outputs[j_speed][i].to_bits()
            );
            assert_eq!(
                r.summary.stages[1].peak_riser_force_n.to_bits(),
                batch.outputs[j_riser][i].to_bits()
            );
            assert_eq!(r.summary.n_steps, batch.n_steps[i]);
        }
    }

    #[test]
    fn failures_are_rows_with_status_and_message() {
        // Sample i: negative mass when i % 3 == 0, a 3 s time limit when i % 3 == 1.
        let mass: Vec<String> = (0..12)
            .map(|i| if i % 3 == 0 { "-2000" } else { "0" }.to_string())
            .collect();
        let t_max: Vec<String> = (0..12)
            .map(|i| if i % 3 == 1 { "3" } else { "120" }.to_string())
            .collect();
        let set = format!(
            r#"{{"dispersions": [
            {{"path": "forebody.structure_mass_kg", "dist": "samples","values":[{}]}},
            {{"path": "end.t_max_s", "apply": "absolute",
              "dist": "samples","values":[{}]}}]}}"#,
            mass.join(","),
            t_max.join(",")
        );
        let study = Study::new(BASE, &set).unwrap();
        let r = run_batch(&study, 1, 0, 12, &opts(Some(2))).unwrap();
        for i in 0..12 {
            match i % 3 {
                0 => {
                    assert_eq!(r.status[i], Status::InvalidInput as u8);
                    assert!(
                        r.message[i].contains("structure_mass_kg"),
                        "{}",
                        r.message[i]
                    );
                    assert_eq!(r.inputs[0][i], -960.0);
                    assert!(r.outputs[0][i].is_nan());
                }
                1 => {
                    assert_eq!(r.status[i], Status::TimeLimit as u8);
                    assert!(!r.message[i].is_empty());
                    assert_eq!(r.inputs[1][i], 3.0);
                    // Outputs reached before the end are kept.
                    let apex = r
                        .output_names
                        .iter()
                        .position(|n| n == "apex_alt_m")
                        .unwrap();
                    assert!(r.outputs[apex][i].is_finite());
                }
                _ => {
                    assert_eq!(r.status[i], Status::Impact as u8);
                    assert!(r.message[i].is_empty());
                    assert!(r.outputs[0][i].is_finite());
                }
            }
        }
        // More samples than rows with pick = "index" is an error of the batch.
        assert!(run_batch(&study, 1, 10, 3, &opts(None)).is_err());
    }

    #[test]
    fn lane_blocks_leave_every_worker_some() {
        assert_eq!(lane_block_rows(2000, 2, 4), LANE_BLOCK_ROWS);
        assert_eq!(lane_block_rows(100, 8, 4), 4);
        assert_eq!(lane_block_rows(100, 2, 4), 13);
        assert_eq!(lane_block_rows(1, 2, 3), 3);
        assert_eq!(lane_block_rows(0, 1, 2), 2);
    }

    #[test]
    fn batch_level_errors() {
        let study = Study::new(BASE, SET).unwrap();
        let bad = BatchOptions {
            method: Method::Rk4 { h: -1.0 },
            threads: None,
            lanes: 1,
        };
        assert!(run_batch(&study, 0, 0, 1, &bad).is_err());
        assert!(run_batch(&study, 0, 0, 1, &opts(Some(0))).is_err());
        assert!(run_batch(&study, 0, u64::MAX, 2, &opts(None)).is_err());
        let empty = run_batch(&study, 0, 5, 0, &opts(None)).unwrap();
        assert!(empty.is_empty());
        assert_eq!(empty.inputs.len(), 4);
    }
}

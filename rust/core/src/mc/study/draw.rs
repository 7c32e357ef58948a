//! A sample's draws (one per dispersion, from its own position in the sample's stream, the
//! correlated blocks combined) and how they are written into the sample's document.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde_json::Value;

use super::super::dist::{Dist, Draw, Pick, Rows};
use super::super::path::slot_mut;
use super::super::values::{combine_elementwise, combine_rows, json_fixed_point, number};
use super::{Dispersion, Study, Target, TargetKind};

/// The undo list of a sample written in place: (dispersion, target, the value replaced).
pub(super) type Undo = Vec<(usize, usize, Value)>;

/// Why a sample's values were not all written.
#[derive(Debug)]
pub(super) enum Unwritten {
    /// A dispersed value that is not finite, or a missing `samples` row: the sample's row is
    /// `invalid_input` with this message.
    Invalid(String),
    /// The sink could not take a value (the typed scenario: build the sample from the
    /// document instead).
    Refused,
}

/// Where a sample's values are written: its scenario document ([`DocSink`]) or its typed
/// scenario (`typed::CfgSink`).
pub(super) trait Sink {
    /// Writes `value` at `target` (target `j` of dispersion `k`); false if it cannot.
    fn put(&mut self, k: usize, j: usize, target: &Target, value: Value) -> bool;
}

/// The document route: each value replaces the one at its target, which goes on the undo
/// list.
pub(super) struct DocSink<'a> {
    pub(super) doc: &'a mut Value,
    pub(super) undo: &'a mut Undo,
}

impl Sink for DocSink<'_> {
    fn put(&mut self, k: usize, j: usize, target: &Target, value: Value) -> bool {
        if let Some(slot) = slot_mut(self.doc, &target.steps) {
            let old = std::mem::replace(slot, value);
            self.undo.push((k, j, old));
        }
        true
    }
}

impl Dispersion {
    /// The recorded input value: the dispersed value itself for one numeric target, else the
    /// draw (the factor, offset or absolute value; the row index of array-valued samples).
    pub(super) fn column_value(&self, draw: Draw) -> f64 {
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

    /// One draw from `rng` (already at this dispersion's position); a grouped `samples` row
    /// is drawn once per sample and shared through `group_rows`.
    fn draw(&self, rng: &mut ChaCha8Rng, index: u64, group_rows: &mut [Option<usize>]) -> Draw {
        match (&self.dist, self.group) {
            (
                Dist::Samples {
                    pick: Pick::Index, ..
                },
                _,
            ) => Draw::Row(index as usize),
            (
                Dist::Samples {
                    pick: Pick::Random, ..
                },
                Some(g),
            ) => match group_rows[g] {
                Some(r) => Draw::Row(r),
                None => {
                    let r = self.dist.sample(rng);
                    if let Draw::Row(r) = r {
                        group_rows[g] = Some(r);
                    }
                    r
                }
            },
            (dist, _) => dist.sample(rng),
        }
    }

    /// The new value of target `t` for `draw` (`Err`: the non-finite value, for the message).
    pub(super) fn value_for(&self, t: &Target, draw: Draw) -> Result<Value, f64> {
        match (draw, &self.dist) {
            (Draw::Value(x), _) => match t.kind {
                TargetKind::Unset => {
                    let v = json_fixed_point(x);
                    number(v).ok_or(v)
                }
                _ => combine_elementwise(&t.nominal, self.apply, x),
            },
            (Draw::Row(r), Dist::Samples { rows, .. }) => match rows {
                Rows::Scalar(v) => match t.kind {
                    TargetKind::Unset => number(v[r]).ok_or(v[r]),
                    _ => combine_elementwise(&t.nominal, self.apply, v[r]),
                },
                Rows::Array(v) => combine_rows(&t.nominal, self.apply, &v[r]),
            },
            (Draw::Row(_), _) => Ok(t.nominal.clone()),
        }
    }
}

impl Study {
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
            out.push(d.draw(&mut rng, index, &mut group_rows));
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

    /// The dispersed input values of sample `index` (the table's input columns: the dispersions',
    /// then a 0/1 per failure).
    pub fn inputs(&self, seed: u64, index: u64) -> Vec<f64> {
        let mut out: Vec<f64> = self
            .dispersions
            .iter()
            .zip(self.draws(seed, index))
            .map(|(d, draw)| d.column_value(draw))
            .collect();
        let flags = self.failure_flags(seed, index);
        out.extend(flags.iter().map(|&on| f64::from(u8::from(on))));
        out
    }

    /// Writes sample `index`'s values into `doc` (a copy of [`Study::base`]); returns the
    /// inputs and the undo list, or the message of a non-finite dispersed value.
    pub(super) fn apply(
        &self,
        doc: &mut Value,
        seed: u64,
        index: u64,
        undo: &mut Undo,
    ) -> (Vec<f64>, Result<(), String>) {
        self.apply_draws(doc, &self.draws(seed, index), index, undo)
    }

    /// Writes the given `draws` (one per dispersion) of sample `index` into `doc`, as
    /// [`Study::apply`] does with the drawn ones.
    pub(super) fn apply_draws(
        &self,
        doc: &mut Value,
        draws: &[Draw],
        index: u64,
        undo: &mut Undo,
    ) -> (Vec<f64>, Result<(), String>) {
        let (inputs, outcome) = self.apply_into(&mut DocSink { doc, undo }, draws, index);
        let outcome = outcome.map_err(|u| match u {
            Unwritten::Invalid(m) => m,
            // A document takes every value.
            Unwritten::Refused => "dispersed scenario: a value could not be written".into(),
        });
        (inputs, outcome)
    }

    /// Writes the given `draws` of sample `index` into `sink`; returns the inputs and, if it
    /// did not write them all, why: the message of a dispersed value that is not finite (or
    /// of a missing `samples` row), or the sink's refusal of a value (it then stops).
    pub(super) fn apply_into<S: Sink>(
        &self,
        sink: &mut S,
        draws: &[Draw],
        index: u64,
    ) -> (Vec<f64>, Result<(), Unwritten>) {
        let mut inputs = Vec::with_capacity(draws.len());
        let mut outcome = Ok(());
        for (k, (d, draw)) in self.dispersions.iter().zip(draws).enumerate() {
            if outcome.is_err() {
                inputs.push(d.column_value(*draw));
                continue;
            }
            if let (Draw::Row(r), Dist::Samples { rows, .. }) = (*draw, &d.dist) {
                if r >= rows.len() {
                    outcome = Err(Unwritten::Invalid(format!(
                        "`{}` has {} sample values (pick = \"index\"): none for sample {index}",
                        d.paths[0],
                        rows.len()
                    )));
                    inputs.push(f64::NAN);
                    continue;
                }
            }
            match self.write_dispersion(sink, k, *draw) {
                Ok(column) => inputs.push(column.unwrap_or_else(|| d.column_value(*draw))),
                Err(Unwritten::Refused) => return (inputs, Err(Unwritten::Refused)),
                Err(u) => {
                    outcome = Err(u);
                    inputs.push(d.column_value(*draw));
                }
            }
        }
        (inputs, outcome)
    }

    /// Writes dispersion `k`'s `draw` at each of its targets in `sink`; returns the value
    /// written for a single numeric target (its column), or why it was not written.
    fn write_dispersion<S: Sink>(
        &self,
        sink: &mut S,
        k: usize,
        draw: Draw,
    ) -> Result<Option<f64>, Unwritten> {
        let d = &self.dispersions[k];
        let single = d.targets.len() == 1;
        let mut column = None;
        for (j, t) in d.targets.iter().enumerate() {
            let v = d.value_for(t, draw).map_err(|bad| {
                Unwritten::Invalid(format!(
                    "dispersed value of `{}` is not finite ({bad}; {} {} of {})",
                    t.path,
                    d.dist.kind(),
                    d.apply.name(),
                    d.name
                ))
            })?;
            if single && !matches!(t.kind, TargetKind::Array(_)) {
                column = v.as_f64();
            }
            if !sink.put(k, j, t, v) {
                return Err(Unwritten::Refused);
            }
        }
        Ok(column)
    }

    /// Puts back the values [`Study::apply`] replaced.
    pub(super) fn restore(&self, doc: &mut Value, undo: &mut Undo) {
        while let Some((k, j, old)) = undo.pop() {
            if let Some(slot) = slot_mut(doc, &self.dispersions[k].targets[j].steps) {
                *slot = old;
            }
        }
    }
}

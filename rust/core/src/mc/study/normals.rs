//! A study's samples at given coordinates of its standard-normal space, for the probability
//! estimators (`chutesim.probability`): each continuous dispersion is one coordinate `u`
//! (declared order), mapped to its value by the inverse-CDF transform of
//! [`Dist::from_standard_normal`]; a correlated block's coordinates are its members'
//! independent standard normals, combined by the block's Cholesky factor exactly as a Monte
//! Carlo sample's are (`y = L u`). Discrete inputs (`samples` dispersions) are not coordinates
//! but [`Factor`]s: each point gives the row (level) of every factor.
//!
//! A point's row depends only on the base, the set and its coordinates: the same for any
//! thread count or split, like every [`Source`].

use super::super::batch::{Source, Work};
use super::super::columns::OutputLayout;
use super::super::dist::{Dist, Draw, Pick};
use super::super::points::check_held;
use super::Study;
use crate::config::ScenarioConfig;
use crate::error::{CoreError, CoreResult};

/// A discrete input of the study: the `samples` dispersions that take one row together (all
/// `pick = "index"` ones share the sample index; a `group` of `pick = "random"` ones shares
/// its row; any other is a factor of its own). Each of its `levels` rows is equally likely.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Factor {
    /// Column names of its dispersions.
    pub names: Vec<String>,
    /// Number of rows (the fewest of its dispersions').
    pub levels: usize,
    members: Vec<usize>,
}

impl Study {
    /// The dispersions that are coordinates of the standard-normal space (every one but the
    /// `samples`), in declared order.
    pub fn normal_dims(&self) -> Vec<usize> {
        (0..self.dispersions.len())
            .filter(|&k| !matches!(self.dispersions[k].dist, Dist::Samples { .. }))
            .collect()
    }

    /// The study's discrete inputs, in the order of their first dispersion.
    pub fn factors(&self) -> Vec<Factor> {
        let mut out: Vec<Factor> = Vec::new();
        // The key a dispersion's factor is found by: the index rows, a group, or itself.
        let mut keys: Vec<(u8, usize)> = Vec::new();
        for (k, d) in self.dispersions.iter().enumerate() {
            let Dist::Samples { rows, pick, .. } = &d.dist else {
                continue;
            };
            let key = match (pick, d.group) {
                (Pick::Index, _) => (0, 0),
                (Pick::Random, Some(g)) => (1, g),
                (Pick::Random, None) => (2, k),
            };
            match keys.iter().position(|&x| x == key) {
                Some(f) => {
                    out[f].names.push(d.name.clone());
                    out[f].levels = out[f].levels.min(rows.len());
                    out[f].members.push(k);
                }
                None => {
                    keys.push(key);
                    out.push(Factor {
                        names: vec![d.name.clone()],
                        levels: rows.len(),
                        members: vec![k],
                    });
                }
            }
        }
        out
    }

    /// The draws at coordinates `u` (one per [`Study::normal_dims`]) with `levels` (one row
    /// per factor of `factors`).
    fn draws_at(
        &self,
        dims: &[usize],
        factors: &[Factor],
        u: &[f64],
        levels: &[usize],
    ) -> Vec<Draw> {
        let mut out = vec![Draw::Value(f64::NAN); self.dispersions.len()];
        let mut z: Vec<Vec<f64>> = self
            .blocks
            .iter()
            .map(|b| vec![0.0; b.members.len()])
            .collect();
        for (&k, &uk) in dims.iter().zip(u) {
            let d = &self.dispersions[k];
            match d.corr {
                Some((b, j)) => z[b][j] = uk,
                None => out[k] = Draw::Value(d.dist.from_standard_normal(uk).unwrap_or(f64::NAN)),
            }
        }
        for (block, z) in self.blocks.iter().zip(&z) {
            for (&k, y) in block.members.iter().zip(block.correlate(z)) {
                out[k] = Draw::Value(
                    self.dispersions[k]
                        .dist
                        .from_standard_normal(y)
                        .unwrap_or(f64::NAN),
                );
            }
        }
        for (f, &level) in factors.iter().zip(levels) {
            for &k in &f.members {
                out[k] = Draw::Row(level);
            }
        }
        out
    }
}

/// A study with a block of points in its standard-normal space: `count` points from `first`,
/// point `i` at coordinates `u[i * d .. (i + 1) * d]` (`d` = the study's
/// [`Study::normal_dims`]) with factor rows `levels[i * f .. (i + 1) * f]`.
#[derive(Clone, Debug)]
pub struct NormalPoints {
    study: Study,
    dims: Vec<usize>,
    factors: Vec<Factor>,
    u: Vec<f64>,
    levels: Vec<usize>,
    count: usize,
    first: u64,
}

impl NormalPoints {
    /// Checks the block: `u` and `levels` of `count` rows, finite coordinates, each level
    /// below its factor's rows. A scenario with turbulence is refused (its gusts would be a
    /// random input outside the space).
    pub fn new(
        study: Study,
        u: Vec<f64>,
        levels: Vec<usize>,
        count: usize,
        first: u64,
    ) -> CoreResult<Self> {
        if study.turbulence {
            return Err(CoreError::value(
                "environment.turbulence",
                "set",
                "a probability estimate needs every random input in its space: switch the \
                 turbulence off (its gusts are random outside the dispersions)",
            ));
        }
        let dims = study.normal_dims();
        let factors = study.factors();
        let (d, f) = (dims.len(), factors.len());
        if u.len() != count * d {
            return Err(CoreError::value(
                "u",
                u.len(),
                format!(
                    "must hold {count} rows of {d} coordinates (one per continuous dispersion)"
                ),
            ));
        }
        if let Some(i) = u.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::value(
                "u",
                u[i],
                format!(
                    "point {} has a non-finite coordinate",
                    first + (i / d.max(1)) as u64
                ),
            ));
        }
        if levels.len() != count * f {
            return Err(CoreError::value(
                "levels",
                levels.len(),
                format!("must hold {count} rows of {f} levels (one per discrete input)"),
            ));
        }
        for (i, &l) in levels.iter().enumerate() {
            let factor = &factors[i % f];
            if l >= factor.levels {
                return Err(CoreError::value(
                    factor.names[0].as_str(),
                    l,
                    format!("has {} rows: level {l} does not exist", factor.levels),
                ));
            }
        }
        Ok(NormalPoints {
            study,
            dims,
            factors,
            u,
            levels,
            count,
            first,
        })
    }

    pub fn len(&self) -> usize {
        self.count
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    fn draws(&self, index: u64) -> Vec<Draw> {
        let i = (index - self.first) as usize;
        let (d, f) = (self.dims.len(), self.factors.len());
        self.study.draws_at(
            &self.dims,
            &self.factors,
            &self.u[i * d..(i + 1) * d],
            &self.levels[i * f..(i + 1) * f],
        )
    }

    /// Point `index`'s scenario as JSON text of [`ScenarioConfig`] (what its row flew).
    pub fn point_json(&self, index: u64) -> CoreResult<String> {
        self.check_indices(index, 1)?;
        let mut doc = self.study.base.clone();
        let (_, applied) =
            self.study
                .apply_draws(&mut doc, &self.draws(index), index, &mut Vec::new());
        applied.map_err(|m| CoreError::parse(None, m))?;
        serde_json::to_string(&doc).map_err(|e| CoreError::parse(None, e.to_string()))
    }
}

impl Source for NormalPoints {
    fn work(&self) -> Work {
        self.study.new_work()
    }

    fn input_names(&self) -> Vec<String> {
        self.study.input_names()
    }

    fn layout(&self) -> &OutputLayout {
        self.study.layout()
    }

    fn check_indices(&self, start: u64, count: u64) -> CoreResult<()> {
        check_held(self.first, self.count as u64, start, count)
    }

    /// Point `index`: its draws written as a study's sample's are (typed when the study is),
    /// without turbulence realizations or failures.
    fn with_row<R>(
        &self,
        work: &mut Work,
        _seed: u64,
        index: u64,
        fly: impl FnOnce(Result<&ScenarioConfig, &CoreError>) -> R,
    ) -> (Vec<f64>, R) {
        self.study
            .with_draws(work, &self.draws(index), index, None, fly)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::Method;
    use crate::mc::batch::{run_batch, BatchOptions};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    const BASE: &str = include_str!("../../../tests/data/notional_laydown.json");

    fn opts() -> BatchOptions {
        BatchOptions {
            method: Method::dopri5(1e-6, true),
            threads: Some(2),
            lanes: 1,
        }
    }

    /// The study's own normal draws, read back as coordinates, give the study's own inputs:
    /// the transform of a normal (and a correlated block) is the draw's arithmetic.
    #[test]
    fn normal_coordinates_of_a_sample_give_its_inputs() {
        let set = r#"{"dispersions": [
            {"path": "release.mach", "dist": "normal", "std": 0.01},
            {"path": "release.flight_path_deg", "dist": "normal", "std": 0.5},
            {"path": "stages.descent.ct_scale", "apply": "scale", "dist": "log_normal", "sigma": 0.05}],
          "correlations": [{"inputs": ["release.mach", "release.flight_path_deg"],
                            "correlation": [[1.0, -0.6], [-0.6, 1.0]]}]}"#;
        let study = Study::new(BASE, set).unwrap();
        let (seed, index) = (3u64, 5u64);
        // The standard normals sample `index` draws, each from its own stream position.
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(index);
        let u: Vec<f64> = (0..3u128)
            .map(|k| {
                rng.set_word_pos(k << 32);
                StandardNormal.sample(&mut rng)
            })
            .collect();
        let pts = NormalPoints::new(study.clone(), u, vec![], 1, 0).unwrap();
        let a = run_batch(&pts, 0, 0, 1, &opts()).unwrap();
        let b = run_batch(&study, seed, index, 1, &opts()).unwrap();
        assert_eq!(a.inputs, b.inputs);
        assert_eq!(a.outputs[3][0].to_bits(), b.outputs[3][0].to_bits());
    }

    #[test]
    fn factors_are_conditioned_rows_and_bad_blocks_are_errors() {
        let set = r#"{"dispersions": [
            {"path": "stages.descent.ct_scale", "apply": "scale", "dist": "normal", "std": 0.05},
            {"path": "release.mach", "apply": "absolute", "dist": "samples", "values": [0.9, 0.95], "pick": "random"},
            {"path": "release.alt_m", "apply": "absolute", "dist": "samples", "values": [50.0, 60.0, 70.0], "pick": "random", "group": "g"},
            {"path": "release.q_dps", "apply": "absolute", "dist": "samples", "values": [1.0, 2.0, 3.0], "pick": "random", "group": "g"}]}"#;
        let study = Study::new(BASE, set).unwrap();
        assert_eq!(study.normal_dims(), vec![0]);
        let f = study.factors();
        assert_eq!(f.len(), 2);
        assert_eq!(f[0].levels, 2);
        assert_eq!(f[1].names, vec!["release.alt_m", "release.q_dps"]);
        assert_eq!(f[1].levels, 3);
        let pts =
            NormalPoints::new(study.clone(), vec![0.5, -0.5], vec![1, 0, 0, 1], 2, 7).unwrap();
        let r = run_batch(&pts, 0, 7, 2, &opts()).unwrap();
        assert_eq!(r.inputs[1], vec![0.95, 0.9]);
        assert_eq!(r.inputs[2], vec![50.0, 60.0]);
        assert_eq!(r.inputs[3], vec![1.0, 2.0]);
        assert!((r.inputs[0][0] - (1.0 + 0.05 * 0.5) * 1.0).abs() < 1e-12);
        let field = |e: CoreError| match e {
            CoreError::InvalidValue { field, .. } => field,
            other => panic!("{other:?}"),
        };
        let bad = |u: Vec<f64>, l: Vec<usize>| {
            field(NormalPoints::new(study.clone(), u, l, 1, 0).unwrap_err())
        };
        assert_eq!(bad(vec![0.0, 1.0], vec![0, 0]), "u");
        assert_eq!(bad(vec![f64::NAN], vec![0, 0]), "u");
        assert_eq!(bad(vec![0.0], vec![0]), "levels");
        assert_eq!(bad(vec![0.0], vec![2, 0]), "release.mach");
        assert_eq!(bad(vec![0.0], vec![0, 3]), "release.alt_m");
    }
}

//! The output columns of a batch: the summary's scalar fields, then per stage its fields
//! (`<stage>.<field>`) and, for a cluster stage, each canopy's (`<stage>.canopy<i>.<field>`,
//! i from 0; a cluster of two or more). The layout is fixed by the base scenario's stages, so every row of a batch has
//! the same columns; a stage's canopy count therefore cannot vary between samples (see
//! `path::check_varies`).

use crate::config::ScenarioConfig;
use crate::dynamics::cluster::MAX_CANOPIES;
use crate::mission::output::{CANOPY_FIELDS, STAGE_FIELDS, SUMMARY_FIELDS};
use crate::mission::{StageSummary, Summary};

/// One stage as the columns see it: its name and, for a cluster, its number of canopies.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StageColumns {
    pub name: String,
    /// Canopies with columns of their own: the cluster's size (at most `MAX_CANOPIES`); 0
    /// for a single canopy or a cluster of one, whose peaks are the stage's.
    pub canopies: usize,
}

/// The output columns of a batch over a scenario with these stages.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct OutputLayout {
    pub stages: Vec<StageColumns>,
}

impl OutputLayout {
    /// The layout of a scenario's flights.
    pub fn of(cfg: &ScenarioConfig) -> Self {
        let stages = cfg
            .stages
            .iter()
            .map(|s| StageColumns {
                name: s.name.clone(),
                canopies: match s.cluster_size() {
                    Some(n) if n >= 2 => n.min(MAX_CANOPIES),
                    _ => 0,
                },
            })
            .collect();
        OutputLayout { stages }
    }

    /// The number of output columns.
    pub fn len(&self) -> usize {
        SUMMARY_FIELDS.len()
            + self
                .stages
                .iter()
                .map(|s| STAGE_FIELDS.len() + s.canopies * CANOPY_FIELDS.len())
                .sum::<usize>()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column names, in order.
    pub fn names(&self) -> Vec<String> {
        let mut names: Vec<String> = SUMMARY_FIELDS.iter().map(|f| f.name.to_string()).collect();
        for stage in &self.stages {
            let s = &stage.name;
            names.extend(STAGE_FIELDS.iter().map(|f| format!("{s}.{}", f.name)));
            for i in 0..stage.canopies {
                names.extend(
                    CANOPY_FIELDS
                        .iter()
                        .map(|f| format!("{s}.canopy{i}.{}", f.name)),
                );
            }
        }
        names
    }

    /// A flight's values of the columns, in order (NaN where it never got there, e.g. a
    /// stage that did not fly).
    pub fn values<'a>(&'a self, summary: &'a Summary) -> impl Iterator<Item = f64> + 'a {
        let scalars = SUMMARY_FIELDS.iter().map(|f| (f.get)(summary));
        let stages = self.stages.iter().enumerate().flat_map(|(k, stage)| {
            let st = summary.stages.get(k).copied().unwrap_or_default();
            let own = STAGE_FIELDS.iter().map(move |f| (f.get)(&st));
            let canopies = (0..stage.canopies)
                .flat_map(move |i| CANOPY_FIELDS.iter().map(move |f| canopy_value(&st, i, f)));
            own.chain(canopies)
        });
        scalars.chain(stages)
    }
}

/// Canopy `i`'s field `f` in stage summary `st` (NaN for a canopy the flight did not have).
fn canopy_value(st: &StageSummary, i: usize, f: &crate::mission::output::CanopyField) -> f64 {
    if i < st.n_canopies {
        (f.get)(&st.canopies[i])
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::Method;
    use crate::mission::run::fly_model;
    use crate::mission::{OutputMode, SimOptions};
    use crate::model::Model;

    /// The notional flight's summary, with `stages` stage entries.
    fn summary(stages: usize) -> Summary {
        let json = include_str!("../../tests/data/notional_laydown.json");
        let model = Model::compile(&ScenarioConfig::from_json(json).unwrap()).unwrap();
        let opts = SimOptions::new(Method::dopri5(1e-6, true), OutputMode::None);
        let mut s = fly_model(model, &opts).unwrap().summary;
        s.stages = vec![StageSummary::default(); stages];
        s
    }

    fn layout(canopies: &[usize]) -> OutputLayout {
        OutputLayout {
            stages: canopies
                .iter()
                .enumerate()
                .map(|(k, &n)| StageColumns {
                    name: format!("s{k}"),
                    canopies: n,
                })
                .collect(),
        }
    }

    #[test]
    fn names_values_and_len_agree() {
        let l = layout(&[0, 3]);
        let names = l.names();
        assert_eq!(names.len(), l.len());
        let mut s = summary(2);
        s.stages[1].n_canopies = 3;
        s.stages[1].canopies[2].peak_riser_force_n = 42.0;
        let values: Vec<f64> = l.values(&s).collect();
        assert_eq!(values.len(), l.len());
        let at = names
            .iter()
            .position(|n| n == "s1.canopy2.peak_riser_force_n")
            .unwrap();
        assert_eq!(values[at], 42.0);
        assert!(!names.iter().any(|n| n.starts_with("s0.canopy")));
    }

    #[test]
    fn a_flight_with_fewer_canopies_than_columns_writes_nan() {
        let l = layout(&[2]);
        let mut s = summary(1);
        s.stages[0].canopies[1].peak_riser_force_n = 7.0; // not one of its canopies
        let names = l.names();
        let values: Vec<f64> = l.values(&s).collect();
        let at = names
            .iter()
            .position(|n| n == "s0.canopy1.peak_riser_force_n")
            .unwrap();
        assert!(values[at].is_nan());
    }
}

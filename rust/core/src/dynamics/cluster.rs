//! A cluster of canopies flown as one composite canopy (docs/systems.md, "Clusters"): each
//! canopy's inflation history of its own (its delay, reefing, failures), the composite's drag
//! area their sum times the cluster efficiency, CdS(t) = eta sum_k CT S0_k f_k(t).
//!
//! The models fly the composite through `CanopyMode::fraction` (its drag-area fraction of the
//! canopies' summed reference area, `Cluster::area_shares`) and `canopy::added_mass` (the
//! canopies' summed volumes); everything else of the stage (force coefficients, riser,
//! inertia, wake) is the cluster's as a whole. Per-canopy outputs split the composite's drag
//! area and riser force in proportion to each canopy's drag area (`drag_shares`): each
//! canopy's riser carries its own drag in the quasi-static limit. (The 12-DOF's independent
//! cluster, `cluster_model = "independent"`, flies each canopy as a body of its own on its
//! own riser instead: `dynamics::independent`.)

use crate::compile::failure::StageFailures;
use crate::dynamics::canopy::{phase_fraction, CanopyMode};
use crate::dynamics::{Mode, Observation};
use crate::mission::{CanopySummary, StageSummary};
use crate::model::{Cluster, InflationShape, Model, StageModel};

/// The most canopies a cluster may have (the per-canopy channels are declared for these).
pub const MAX_CANOPIES: usize = 4;

/// One canopy's inflation phase: as `CanopyMode`'s, per canopy.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CanopyPhase {
    /// Index into the canopy's reefing stages; `reefing.len()` is the full inflation.
    pub phase: usize,
    /// When the phase began (phase 0: the canopy's own line stretch, after its delay).
    pub t_phase_s: f64,
    pub f_start: f64,
    pub t_fill_s: f64,
}

impl CanopyPhase {
    /// The canopy's drag-area fraction at t (its fraction at the phase start before it).
    #[inline]
    pub fn fraction(&self, canopy: &StageModel, t: f64) -> f64 {
        if t < self.t_phase_s {
            return self.f_start;
        }
        phase_fraction(
            canopy,
            self.phase,
            self.t_phase_s,
            self.f_start,
            self.t_fill_s,
            t,
        )
    }
}

/// The composite's drag-area fraction: eta sum_k (S0_k / S0) f_k(t).
#[inline]
pub fn composite_fraction(c: &Cluster, cm: &CanopyMode, t: f64) -> f64 {
    let mut sum = 0.0;
    for (k, canopy) in c.canopies.iter().enumerate() {
        sum += c.area_shares[k] * cm.canopies[k].fraction(canopy, t);
    }
    c.efficiency * sum
}

/// Each canopy's share of the composite's drag area at t (their reference-area shares while
/// none has any drag area); a single canopy's share is 1.
pub fn drag_shares(stage: &StageModel, cm: &CanopyMode, t: f64) -> [f64; MAX_CANOPIES] {
    let mut out = [0.0; MAX_CANOPIES];
    let Some(c) = &stage.cluster else {
        out[0] = 1.0;
        return out;
    };
    let mut sum = 0.0;
    for (k, canopy) in c.canopies.iter().enumerate() {
        out[k] = c.area_shares[k] * cm.canopies[k].fraction(canopy, t).max(0.0);
        sum += out[k];
    }
    for (k, v) in out.iter_mut().enumerate().take(c.canopies.len()) {
        *v = if sum > 0.0 {
            *v / sum
        } else {
            c.area_shares[k]
        };
    }
    out
}

/// The canopies' phases at the stage's line stretch t (air speed `speed_mps`): each starts
/// after its delay, in its first reefed stage or, if its reefing fails, full; its fill time
/// from the speed at the stage's line stretch.
pub fn start(
    c: &Cluster,
    failures: &StageFailures,
    t: f64,
    speed_mps: f64,
) -> [CanopyPhase; MAX_CANOPIES] {
    let mut out = [CanopyPhase::default(); MAX_CANOPIES];
    for (k, canopy) in c.canopies.iter().enumerate() {
        out[k] = CanopyPhase {
            phase: if failures.skip_reef_of(k) {
                canopy.reefing.len()
            } else {
                0
            },
            t_phase_s: t + c.delays_s[k],
            f_start: 0.0,
            t_fill_s: canopy.fill_time_s(0, speed_mps),
        };
    }
    out
}

/// When canopy k's current reefed stage disreefs by its timer (from its own line stretch).
fn timer_s(c: &Cluster, cm: &CanopyMode, k: usize) -> Option<f64> {
    let p = &cm.canopies[k];
    let d = c.canopies[k].reefing.get(p.phase)?.disreef_after_s?;
    Some(cm.t_line_stretch_s + c.delays_s[k] + d)
}

/// The earliest timed disreef of any canopy.
pub fn disreef_due(c: &Cluster, cm: &CanopyMode) -> Option<f64> {
    (0..c.canopies.len())
        .filter_map(|k| timer_s(c, cm, k))
        .reduce(f64::min)
}

/// The phases after a disreef at t (air speed `speed_mps`): a canopy whose reefed stage has a
/// timer disreefs when it is due, one without at the stage's disreef event; one not yet
/// stretched enters its next stage at its line stretch.
pub fn disreef(
    c: &Cluster,
    cm: &CanopyMode,
    t: f64,
    speed_mps: f64,
) -> [CanopyPhase; MAX_CANOPIES] {
    let mut out = cm.canopies;
    for (k, canopy) in c.canopies.iter().enumerate() {
        let p = cm.canopies[k];
        if p.phase >= canopy.reefing.len() || timer_s(c, cm, k).is_some_and(|td| td > t) {
            continue;
        }
        out[k] = CanopyPhase {
            phase: p.phase + 1,
            t_phase_s: t.max(p.t_phase_s),
            f_start: p.fraction(canopy, t),
            t_fill_s: canopy.fill_time_s(p.phase + 1, speed_mps),
        };
    }
    out
}

/// The next breakpoint after t of canopy `canopy`'s drag-area history in phase `p` (its line
/// stretch, its table's grid, its CPAS law's peak and ramp end), as the single canopy's
/// (`mission::events::schedule`).
fn phase_kink(canopy: &StageModel, p: &CanopyPhase, t: f64) -> Option<f64> {
    let after = t * (1.0 + 1e-12) + 1e-12;
    if p.t_phase_s > after {
        return Some(p.t_phase_s);
    }
    let cpas;
    let (grid, t_unit) = match &canopy.inflation {
        InflationShape::Tau { shape, .. } => (shape.x(), p.t_fill_s),
        InflationShape::Time { shape } => (shape.x(), 1.0),
        InflationShape::Cpas(_) => {
            let law = canopy.cpas_law(p.phase)?;
            let b = law.breaks(p.f_start, canopy.phase_target(p.phase), p.t_fill_s);
            cpas = [b.peak_s, b.end_s];
            (&cpas[..], 1.0)
        }
    };
    let at = |x: f64| p.t_phase_s + x * t_unit;
    let i = grid.partition_point(|&x| at(x) <= after);
    grid.get(i).map(|&x| at(x))
}

/// The next breakpoint after t of any canopy's drag-area history.
pub fn next_kink(c: &Cluster, cm: &CanopyMode, t: f64) -> Option<f64> {
    c.canopies
        .iter()
        .enumerate()
        .filter_map(|(k, canopy)| phase_kink(canopy, &cm.canopies[k], t))
        .reduce(f64::min)
}

/// The per-canopy outputs of `obs` (its drag area and riser force already the stage's).
pub fn fill_canopies(m: &Model, mode: &Mode, t: f64, obs: &mut Observation) {
    let Some(cm) = mode.canopy else {
        return;
    };
    let shares = drag_shares(&m.stages[cm.stage], &cm, t);
    for (k, s) in shares.iter().enumerate() {
        obs.canopy_drag_area_m2[k] = obs.drag_area_m2 * s;
        obs.canopy_riser_force_n[k] = obs.riser_force_n * s;
    }
}

/// Raises each canopy's peak riser force in `ss` with the stage's riser force `force_n` at
/// t, split by the canopies' drag shares; an independent cluster's with each canopy's own
/// riser force `own_n` (at the samples and at the stage force's refined peaks; none: not raised).
pub fn raise_canopy_peaks(
    stage: &StageModel,
    cm: &CanopyMode,
    ss: &mut StageSummary,
    t: f64,
    force_n: f64,
    own_n: Option<&[f64; MAX_CANOPIES]>,
) {
    let independent = stage.cluster.as_ref().is_some_and(|c| c.independent);
    let forces = match (independent, own_n) {
        (false, _) => drag_shares(stage, cm, t).map(|s| force_n * s),
        (true, Some(own)) => *own,
        (true, None) => return,
    };
    for (c, f) in ss.canopies.iter_mut().zip(forces).take(ss.n_canopies) {
        if c.peak_riser_force_n.is_nan() || f > c.peak_riser_force_n {
            *c = CanopySummary {
                peak_riser_force_n: f,
                peak_riser_force_time_s: t,
            };
        }
    }
}

//! Compiling `[[failures]]`: each entry's mode, stage and parameter checked (errors name
//! `failures[i].<field>`), gathered per stage for the runner.

use crate::config::{FailureConfig, FailureMode, ScenarioConfig};
use crate::dynamics::cluster::MAX_CANOPIES;
use crate::error::{within, CoreError, CoreResult};

/// The failures that strike one stage (all off by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageFailures {
    /// The largest drag-area fraction the canopy reaches (`fail_to_inflate`; infinite: none).
    pub max_fraction: f64,
    pub skip_reef: bool,
    pub no_cut_away: bool,
    /// The riser breaks at this force, N (`riser_break`: the stage's `rated_strength_n`).
    pub riser_break_n: Option<f64>,
    /// A cluster's failures of one canopy (`canopy = k`): its largest drag-area fraction
    /// (infinite: none) and whether its reefing fails.
    pub canopy_max_fraction: [f64; MAX_CANOPIES],
    pub canopy_skip_reef: [bool; MAX_CANOPIES],
}

impl StageFailures {
    /// The largest drag-area fraction of canopy `k` of a cluster (its own or the stage's).
    pub fn max_fraction_of(&self, k: usize) -> f64 {
        self.max_fraction.min(self.canopy_max_fraction[k])
    }
    /// Whether the reefing of canopy `k` of a cluster fails (its own or the stage's).
    pub fn skip_reef_of(&self, k: usize) -> bool {
        self.skip_reef || self.canopy_skip_reef[k]
    }
}

impl Default for StageFailures {
    fn default() -> Self {
        StageFailures {
            max_fraction: f64::INFINITY,
            skip_reef: false,
            no_cut_away: false,
            riser_break_n: None,
            canopy_max_fraction: [f64::INFINITY; MAX_CANOPIES],
            canopy_skip_reef: [false; MAX_CANOPIES],
        }
    }
}

/// The scenario's failures, compiled.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Failures {
    /// One entry per stage, in stage order.
    pub stages: Vec<StageFailures>,
    /// Roll control is off from this time on (`roll_control_fails`).
    pub roll_control_fails_at_s: Option<f64>,
    /// The modes flown, in declared order (for the result's `failure_mode`).
    pub modes: Vec<FailureMode>,
}

impl Failures {
    pub fn none(n_stages: usize) -> Self {
        Failures {
            stages: vec![StageFailures::default(); n_stages],
            ..Failures::default()
        }
    }
}

pub(super) fn compile_failures(cfg: &ScenarioConfig) -> CoreResult<Failures> {
    let mut out = Failures::none(cfg.stages.len());
    for (i, f) in cfg.failures.iter().enumerate() {
        compile_failure(cfg, &format!("failures[{i}]"), f, &mut out)?;
        out.modes.push(f.mode);
    }
    Ok(out)
}

/// A field that the mode does not take.
fn not_applicable(p: &str, field: &str, mode: FailureMode) -> CoreError {
    CoreError::value(
        format!("{p}.{field}"),
        "set",
        format!("does not apply to mode `{}`", mode.name()),
    )
}

/// A field that the mode needs.
fn required(p: &str, field: &str, mode: FailureMode) -> CoreError {
    CoreError::value(
        format!("{p}.{field}"),
        "none",
        format!("required for mode `{}`", mode.name()),
    )
}

fn compile_failure(
    cfg: &ScenarioConfig,
    p: &str,
    f: &FailureConfig,
    out: &mut Failures,
) -> CoreResult<()> {
    let mode = f.mode;
    let per_canopy = matches!(mode, FailureMode::FailToInflate | FailureMode::SkipReef);
    if !per_canopy && f.canopy.is_some() {
        return Err(not_applicable(p, "canopy", mode));
    }
    if mode != FailureMode::FailToInflate && f.fraction.is_some() {
        return Err(not_applicable(p, "fraction", mode));
    }
    if mode != FailureMode::RollControlFails && f.t_s.is_some() {
        return Err(not_applicable(p, "t_s", mode));
    }
    if !mode.takes_stage() {
        if f.stage.is_some() {
            return Err(not_applicable(p, "stage", mode));
        }
        let t = f.t_s.ok_or_else(|| required(p, "t_s", mode))?;
        let t = within(
            &format!("{p}.t_s"),
            t,
            0.0..=f64::MAX,
            "must be finite and >= 0",
        )?;
        if out.roll_control_fails_at_s.is_some() {
            return Err(CoreError::value(
                format!("{p}.mode"),
                mode.name(),
                "given twice",
            ));
        }
        out.roll_control_fails_at_s = Some(t);
        return Ok(());
    }
    let name = f
        .stage
        .as_deref()
        .ok_or_else(|| required(p, "stage", mode))?;
    let s = cfg.stage_index(name).ok_or_else(|| {
        let names: Vec<&str> = cfg.stages.iter().map(|s| s.name.as_str()).collect();
        CoreError::value(
            format!("{p}.stage"),
            format!("{name:?}"),
            format!("no stage of that name; stages are {}", names.join(", ")),
        )
    })?;
    let twice = || {
        CoreError::value(
            format!("{p}.mode"),
            mode.name(),
            format!("given twice for stage `{name}`"),
        )
    };
    if let Some(k) = f.canopy {
        return compile_canopy_failure(cfg, p, f, s, k, &mut out.stages[s]);
    }
    let st = &mut out.stages[s];
    match mode {
        FailureMode::FailToInflate => {
            let v = f.fraction.ok_or_else(|| required(p, "fraction", mode))?;
            let v = within(
                &format!("{p}.fraction"),
                v,
                0.0..=1.0,
                "must be within [0, 1]",
            )?;
            if st.max_fraction.is_finite() {
                return Err(twice());
            }
            st.max_fraction = v;
        }
        FailureMode::SkipReef if st.skip_reef => return Err(twice()),
        FailureMode::SkipReef => st.skip_reef = true,
        FailureMode::NoCutAway if st.no_cut_away => return Err(twice()),
        FailureMode::NoCutAway => st.no_cut_away = true,
        FailureMode::RiserBreak => {
            let rated = cfg.stages[s].rated_strength_n.ok_or_else(|| {
                CoreError::value(
                    format!("{p}.stage"),
                    format!("{name:?}"),
                    "mode `riser_break` needs the stage's rated_strength_n",
                )
            })?;
            if st.riser_break_n.is_some() {
                return Err(twice());
            }
            st.riser_break_n = Some(rated);
        }
        FailureMode::RollControlFails => {}
    }
    Ok(())
}

/// A `fail_to_inflate` or `skip_reef` of canopy `k` of cluster stage `s` (entry `p`).
fn compile_canopy_failure(
    cfg: &ScenarioConfig,
    p: &str,
    f: &FailureConfig,
    s: usize,
    k: usize,
    st: &mut StageFailures,
) -> CoreResult<()> {
    let stage = &cfg.stages[s];
    let n = stage.cluster_size().ok_or_else(|| {
        CoreError::value(
            format!("{p}.canopy"),
            k,
            format!(
                "stage `{}` is a single canopy: `canopy` applies only to a cluster (`count` \
                 or `canopies`)",
                stage.name
            ),
        )
    })?;
    if k >= n.min(MAX_CANOPIES) {
        return Err(CoreError::value(
            format!("{p}.canopy"),
            k,
            format!("stage `{}` has {n} canopies (0-based index)", stage.name),
        ));
    }
    let twice = |already: bool| {
        already.then(|| {
            CoreError::value(
                format!("{p}.mode"),
                f.mode.name(),
                format!("given twice for canopy {k} of stage `{}`", stage.name),
            )
        })
    };
    if f.mode == FailureMode::SkipReef {
        if let Some(e) = twice(st.canopy_skip_reef[k]) {
            return Err(e);
        }
        st.canopy_skip_reef[k] = true;
        return Ok(());
    }
    let v = f.fraction.ok_or_else(|| required(p, "fraction", f.mode))?;
    let v = within(
        &format!("{p}.fraction"),
        v,
        0.0..=1.0,
        "must be within [0, 1]",
    )?;
    if let Some(e) = twice(st.canopy_max_fraction[k].is_finite()) {
        return Err(e);
    }
    st.canopy_max_fraction[k] = v;
    Ok(())
}

/// The checks of the scenario's `[[failures]]` alone (a study checks its drawn failures with
/// them, every one at once).
pub fn check_failures(cfg: &ScenarioConfig) -> CoreResult<Failures> {
    compile_failures(cfg)
}

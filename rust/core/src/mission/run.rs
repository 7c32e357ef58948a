//! One entry point that compiles a scenario and flies it with the model it asks for.

use crate::config::{ModelKind, ScenarioConfig};
use crate::dynamics::independent::IndependentDof;
use crate::dynamics::nine::NineDof;
use crate::dynamics::three::ThreeDof;
use crate::dynamics::twelve::TwelveDof;
use crate::error::{CoreError, CoreResult};
use crate::mission::{simulate, OutputMode, SimOptions, SimResult};
use crate::model::Model;
use crate::state::independent as layout;

/// Most output samples a recorded trajectory on a uniform grid may ask for (`end.t_max_s /
/// dt_out`): about 0.9 KB each in the core (observation and state), so the cap bounds a
/// recording to some GB rather than letting an allocation abort the process.
pub const MAX_OUTPUT_SAMPLES: u64 = 10_000_000;

/// Refuses an output grid of more than [`MAX_OUTPUT_SAMPLES`] samples over `t_max_s` (and a
/// spacing that is not finite and > 0), before anything is integrated or allocated.
pub fn check_output_size(t_max_s: f64, output: OutputMode) -> CoreResult<()> {
    let OutputMode::Interval(dt) = output else {
        return Ok(());
    };
    if !(dt.is_finite() && dt > 0.0) {
        return Err(CoreError::value("dt_out", dt, "must be finite and > 0"));
    }
    let samples = t_max_s / dt;
    if samples.is_nan() || samples > MAX_OUTPUT_SAMPLES as f64 {
        return Err(CoreError::value(
            "dt_out",
            dt,
            format!(
                "end.t_max_s / dt_out = {t_max_s} s / {dt} s = {samples:.3e} output samples, \
                 more than the limit of {MAX_OUTPUT_SAMPLES}; use dt_out >= {} s",
                t_max_s / MAX_OUTPUT_SAMPLES as f64
            ),
        ));
    }
    Ok(())
}

/// Compiles (validating every input) and flies a scenario.
pub fn fly(cfg: &ScenarioConfig, opts: &SimOptions) -> CoreResult<SimResult> {
    let model = Model::compile(cfg)?;
    fly_model(model, opts)
}

/// Flies an already compiled model (refusing an output grid that is too large up front).
pub fn fly_model(model: Model, opts: &SimOptions) -> CoreResult<SimResult> {
    check_output_size(model.t_max_s, opts.output)?;
    match model.kind {
        ModelKind::NineDof => simulate(&NineDof::new(model), opts),
        ModelKind::TwelveDof => match independent_blocks(&model) {
            0 => simulate(&TwelveDof::new(model), opts),
            1 => simulate(&IndependentDof::<{ layout::n(1) }>::new(model), opts),
            2 => simulate(&IndependentDof::<{ layout::n(2) }>::new(model), opts),
            3 => simulate(&IndependentDof::<{ layout::n(3) }>::new(model), opts),
            _ => simulate(&IndependentDof::<{ layout::n(4) }>::new(model), opts),
        },
        ModelKind::ThreeDof => simulate(&ThreeDof::new(model), opts),
    }
}

/// The canopy bodies of the largest independent cluster of the flight (0: none, the
/// 12-DOF flies as it always has).
pub fn independent_blocks(model: &Model) -> usize {
    model
        .stages
        .iter()
        .filter_map(|s| s.cluster.as_ref().filter(|c| c.independent))
        .map(|c| c.canopies.len())
        .max()
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_size_is_bounded_up_front() {
        assert!(check_output_size(120.0, OutputMode::Interval(0.01)).is_ok());
        assert!(check_output_size(120.0, OutputMode::Steps).is_ok());
        assert!(check_output_size(120.0, OutputMode::None).is_ok());
        // Exactly at the cap is allowed, one spacing finer is not.
        assert!(check_output_size(100.0, OutputMode::Interval(1e-5)).is_ok());
        for dt in [
            1e-9,
            1e-300,
            f64::MIN_POSITIVE,
            0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
        ] {
            match check_output_size(120.0, OutputMode::Interval(dt)) {
                Err(CoreError::InvalidValue { field, .. }) => assert_eq!(field, "dt_out"),
                other => panic!("dt_out = {dt}: {other:?}"),
            }
        }
        let e = check_output_size(120.0, OutputMode::Interval(1e-9)).unwrap_err();
        assert!(e.to_string().contains("1.200e11 output samples"), "{e}");
    }
}

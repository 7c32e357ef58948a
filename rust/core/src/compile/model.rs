//! The compiled model: a scenario checked and made ready to fly (`Model::compile`), and the
//! types it is made of (re-exported here from their concern's file), plus the roll
//! controller. Nothing here runs in the integration loop except small accessors.

use super::check_name;
use super::environment::compile_environment;
use super::events::compile_events;
use super::failure::compile_failures;
use super::forebody::compile_forebody;
use super::release::compile_release;
use super::stage::compile_stage;
use crate::config::{ImpactPoint, ModelKind, ScenarioConfig};
use crate::error::{finite, non_negative, positive, within, CoreError, CoreResult};

pub use super::canopy_aero::{ApparentMass, CanopyMoment};
pub use super::cluster::Cluster;
pub use super::cpas::Cpas;
pub use super::environment::{EarthModel, Environment};
pub use super::failure::{Failures, StageFailures};
pub use super::forebody::ForebodyModel;
pub use super::release::ReleaseState;
pub use super::stage::{CanopyNormalForce, InflationShape, ReefStage, StageModel};
pub use super::wake::Wake;
pub use crate::mission::events::{static_fire_times, Action, Event, Quantity, Trigger};

/// The compiled roll controller: a saturated PD law on the forebody's bank about its axis
/// from the local vertical plane (`frames::bank_from_dcm_nf`, heading-independent).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollControl {
    pub kp: f64,
    pub kd: f64,
    pub max_moment_nm: f64,
    pub bank_cmd_rad: f64,
    pub active_at_release: bool,
}

impl RollControl {
    /// Saturating PD moment about x_F on the bank angle and the roll rate p.
    #[inline]
    pub fn moment(&self, bank: f64, p: f64) -> f64 {
        let err = wrap_pi(bank - self.bank_cmd_rad);
        (-self.kp * err - self.kd * p).clamp(-self.max_moment_nm, self.max_moment_nm)
    }
}

/// Angle wrapped into (-pi, pi].
#[inline]
pub fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    // The roll-control case, a difference of two angles in (-pi, pi]: at most one shift by
    // 2 pi, the same value as the general form below without its libm round() call.
    let w = if a > PI {
        a - TAU
    } else if a <= -PI {
        a + TAU
    } else {
        a
    };
    if w > -PI && w <= PI {
        return w;
    }
    let w = a - TAU * (a / TAU).round();
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// A scenario compiled into a validated, ready-to-fly model.
#[derive(Clone, Debug)]
pub struct Model {
    pub kind: ModelKind,
    pub env: Environment,
    pub forebody: ForebodyModel,
    pub stages: Vec<StageModel>,
    pub roll_control: RollControl,
    pub release: ReleaseState,
    pub events: Vec<Event>,
    /// The off-nominal cases flown (`[[failures]]`; none by default).
    pub failures: Failures,
    pub t_max_s: f64,
    pub impact_point: ImpactPoint,
    /// sin^2 of the largest canopy swing from trailing before the run ends.
    pub max_swing_sin2: f64,
    /// cos of the largest canopy total angle of attack before the run ends (`canopy_reversed`).
    pub max_canopy_alpha_cos: f64,
    /// Step budget (`step_limit`).
    pub max_steps: u64,
    /// The energy audit's tolerance (`mission::audit::EnergyAudit`; 0: off).
    pub energy_tolerance: f64,
    /// Warnings about the scenario itself (`mission::audit::scenario_warnings`).
    pub warnings: Vec<crate::mission::audit::Warning>,
}

impl Model {
    /// Mass of the forebody at release: structure plus every packed canopy.
    pub fn release_mass_kg(&self) -> f64 {
        self.forebody.structure_mass_kg + self.stages.iter().map(|s| s.mass_kg).sum::<f64>()
    }

    pub fn compile(cfg: &ScenarioConfig) -> CoreResult<Model> {
        let env = compile_environment(cfg)?;
        let forebody = compile_forebody(cfg)?;
        let mut stages = Vec::with_capacity(cfg.stages.len());
        for (i, s) in cfg.stages.iter().enumerate() {
            stages.push(compile_stage(
                &format!("stages[{i}]"),
                s,
                cfg.forebody.diameter_m,
            )?);
        }
        for (i, s) in cfg.stages.iter().enumerate() {
            let p = format!("stages[{i}]");
            super::canopy_aero::check_scope(&p, s, cfg.model)?;
            super::cluster::check_model(&p, s, cfg.model)?;
            super::at(&p, "name", |f| check_name(f, &s.name))?;
            if cfg.stages[..i].iter().any(|o| o.name == s.name) {
                return Err(CoreError::value(
                    format!("stages[{i}].name"),
                    format!("{:?}", s.name),
                    "stage names must be unique",
                ));
            }
        }
        let rc = &cfg.roll_control;
        let roll_control = RollControl {
            kp: non_negative("roll_control.kp_nm_per_rad", rc.kp_nm_per_rad)?,
            kd: non_negative("roll_control.kd_nms_per_rad", rc.kd_nms_per_rad)?,
            max_moment_nm: non_negative("roll_control.max_moment_nm", rc.max_moment_nm)?,
            bank_cmd_rad: finite("roll_control.bank_cmd_deg", rc.bank_cmd_deg)?.to_radians(),
            active_at_release: rc.active_at_release,
        };
        let release = compile_release(cfg, &env)?;
        let events = compile_events(cfg)?;
        let failures = compile_failures(cfg)?;
        for (st, f) in stages.iter_mut().zip(&failures.stages) {
            st.max_fraction = f.max_fraction;
            if let Some(c) = st.cluster.as_mut() {
                for (k, canopy) in c.canopies.iter_mut().enumerate() {
                    canopy.max_fraction = f.max_fraction_of(k);
                }
            }
        }
        let end = &cfg.end;
        let t_max_s = positive("end.t_max_s", end.t_max_s)?;
        let swing = within(
            "end.max_canopy_swing_deg",
            end.max_canopy_swing_deg,
            1.0..=89.9,
            "must be within [1, 89.9] deg (90 deg is the singular gamma1 = 0)",
        )?;
        let max_alpha = within(
            "end.max_canopy_alpha_deg",
            end.max_canopy_alpha_deg,
            1.0..=180.0,
            "must be within [1, 180] deg",
        )?;
        if end.max_steps == 0 {
            return Err(CoreError::value("end.max_steps", 0, "must be >= 1"));
        }
        let energy_tolerance = non_negative("end.energy_tolerance", end.energy_tolerance)?;
        if release.position_m.z >= 0.0 {
            return Err(CoreError::value(
                "release.alt_m",
                -release.position_m.z,
                "must be above the ground (> 0)",
            ));
        }
        let mut model = Model {
            kind: cfg.model,
            env,
            forebody,
            stages,
            roll_control,
            release,
            events,
            failures,
            t_max_s,
            impact_point: end.impact_point,
            max_swing_sin2: swing.to_radians().sin().powi(2),
            max_canopy_alpha_cos: max_alpha.to_radians().cos(),
            max_steps: end.max_steps,
            energy_tolerance,
            warnings: Vec::new(),
        };
        model.warnings = crate::mission::audit::scenario_warnings(&model);
        Ok(model)
    }
}

#[cfg(test)]
mod tests {
    use super::wrap_pi;
    use std::f64::consts::{PI, TAU};

    #[test]
    fn wrap_pi_into_half_open_interval() {
        // The general form, as the reference for the fast path.
        let general = |a: f64| {
            let w = a - TAU * (a / TAU).round();
            if w <= -PI {
                w + TAU
            } else {
                w
            }
        };
        let mut a = -40.0;
        while a < 40.0 {
            let w = wrap_pi(a);
            assert!(w > -PI && w <= PI, "wrap_pi({a}) = {w}");
            assert_eq!(w, general(a), "a = {a}");
            // Same angle: a differs from w by a whole number of turns.
            let turns = (a - w) / TAU;
            assert!((turns - turns.round()).abs() < 1e-12, "a = {a}");
            a += 0.0137;
        }
        assert_eq!(wrap_pi(PI), PI);
        assert_eq!(wrap_pi(-PI), PI);
        assert_eq!(wrap_pi(0.0), 0.0);
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-15);
        assert!(wrap_pi(f64::NAN).is_nan());
    }
}

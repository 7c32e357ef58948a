//! The canopy: its aerodynamic force over the whole angle-of-attack range (docs/model.md
//! §6.2), its added air mass, and the bookkeeping of its inflation (the drag-area fraction of
//! each reefing phase over time, docs/model.md §7). Both models' equations call on these.

use nalgebra::Vector3;

use crate::dynamics::cluster::{composite_fraction, CanopyPhase, MAX_CANOPIES};
use crate::model::{CanopyNormalForce, StageModel};
use crate::physics::aero::MIN_AIRSPEED_MPS;
use crate::physics::atmosphere::AtmosphereSample;
use crate::physics::fastmath::atan2;

/// The attached canopy's bookkeeping (inflation phase and the times it started).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CanopyMode {
    pub stage: usize,
    pub t_line_stretch_s: f64,
    /// Index into the reefing stages; `reefing.len()` is the final, full inflation.
    pub phase: usize,
    pub t_phase_s: f64,
    /// Drag-area fraction when the phase began.
    pub f_start: f64,
    pub t_fill_s: f64,
    /// A cluster's canopies' own phases (`dynamics::cluster`; unused for a single canopy).
    pub canopies: [CanopyPhase; MAX_CANOPIES],
}

impl CanopyMode {
    /// Drag-area fraction CdS(t)/CdS_full at time t (a cluster's: its composite's,
    /// `cluster::composite_fraction`).
    #[inline]
    pub fn fraction(&self, stage: &StageModel, t: f64) -> f64 {
        if let Some(c) = &stage.cluster {
            return composite_fraction(c, self, t);
        }
        phase_fraction(
            stage,
            self.phase,
            self.t_phase_s,
            self.f_start,
            self.t_fill_s,
            t,
        )
    }
}

/// Drag-area fraction at time t of a canopy in inflation phase `phase`, begun at
/// `t_phase_s` from `f_start` with fill time `t_fill_s`.
#[inline(always)]
pub fn phase_fraction(
    stage: &StageModel,
    phase: usize,
    t_phase_s: f64,
    f_start: f64,
    t_fill_s: f64,
    t: f64,
) -> f64 {
    let target = stage.phase_target(phase);
    let dt = (t - t_phase_s).max(0.0);
    // The cap is infinite unless the stage fails to inflate (`StageModel::max_fraction`).
    if let Some(law) = stage.cpas_law(phase) {
        return law
            .fraction(f_start, target, t_fill_s, dt)
            .min(stage.max_fraction);
    }
    let s = stage.inflation.progress(dt, t_fill_s);
    (f_start + (target - f_start) * s).min(stage.max_fraction)
}

#[derive(Clone, Copy, Debug, Default)]
pub struct CanopyLoads {
    /// Aerodynamic force, P axes, N.
    pub force: Vector3<f64>,
    /// Angle of attack the normal force works on (lifting: in-plane angle; else total), rad.
    pub alpha: f64,
    pub mach: f64,
    pub q_pa: f64,
    /// CdS actually acting: CT * S0 * fraction, m^2.
    pub drag_area_m2: f64,
}

/// Canopy loads for its air-relative velocity in P axes (x_P points from the canopy toward the
/// forebody, so a trailing canopy sees u > 0) in the air `air`. `fraction` is the inflated
/// drag-area fraction, `q_ratio` the forebody wake's dynamic-pressure ratio at the canopy
/// (`StageModel::wake_q_ratio`; 1 in the free stream): it scales the dynamic pressure, and
/// so every force, not the Mach number.
#[inline(always)]
pub fn canopy_loads(
    stage: &StageModel,
    air: &AtmosphereSample,
    v_rel_p: &Vector3<f64>,
    fraction: f64,
    q_ratio: f64,
) -> CanopyLoads {
    let (rho, sound_mps) = (air.density_kg_m3, air.speed_of_sound_mps);
    let speed = v_rel_p.norm();
    if speed < MIN_AIRSPEED_MPS {
        return CanopyLoads::default();
    }
    let mach = speed / sound_mps;
    let q = 0.5 * rho * speed * speed * q_ratio;
    let qsf = q * stage.ref_area_m2 * fraction;
    let (u, v, w) = (v_rel_p.x, v_rel_p.y, v_rel_p.z);
    let ct = stage.ct.eval(mach) * tangential_factor(u / speed);
    // Tangential force along -x_P: it pulls the canopy away from the forebody (toward it, in
    // reversed flow: `tangential_factor` < 0).
    let mut force = Vector3::new(-ct * qsf, 0.0, 0.0);
    let alpha = match stage.normal_force {
        CanopyNormalForce::Axisymmetric { cn_alpha_per_rad } => {
            let lateral = (v * v + w * w).sqrt();
            let alpha_total = atan2(lateral, u);
            if lateral > 1e-12 * speed {
                // Symmetric about 90 deg: no normal force in axial flow from either side.
                let alpha_n = alpha_total.min(std::f64::consts::PI - alpha_total);
                let n = -cn_alpha_per_rad * alpha_n * qsf / lateral;
                force.y = n * v;
                force.z = n * w;
            }
            alpha_total
        }
        CanopyNormalForce::Lifting {
            cn_alpha_per_rad,
            trim_alpha_rad,
            cy_beta_per_rad,
        } => {
            // In the lift plane (x_P, z_P) the canopy trims at alpha_z = trim (axis below the
            // wind); out of plane it restores toward trailing.
            let alpha_z = atan2(w, u);
            let beta = atan2(v, u);
            force.z = -cn_alpha_per_rad * (alpha_z - trim_alpha_rad) * qsf;
            force.y = -cy_beta_per_rad * beta * qsf;
            alpha_z
        }
    };
    CanopyLoads {
        force,
        alpha,
        mach,
        q_pa: q,
        drag_area_m2: ct * stage.ref_area_m2 * fraction,
    }
}

/// cos of the total angle of attack up to which the canopy's tangential coefficient is its
/// tabulated CT (60 deg: beyond the swing of a stable canopy, and beyond the notional flights,
/// which stay below 36 deg, so their results do not change).
pub const CT_FULL_COS_ALPHA: f64 = 0.5;
/// Tangential coefficient in flow from behind (alpha = 180 deg) over CT at alpha = 0: the
/// hollow hemisphere's drag with its convex side to the flow over its concave side,
/// 0.38 / 1.42 (the values usually quoted from Hoerner, Fluid-Dynamic Drag, 1965, ch. 3).
pub const CT_REVERSED_RATIO: f64 = 0.38 / 1.42;

/// Share of the tabulated CT that acts along -x_P at a total angle of attack alpha, from
/// `cos_alpha` = u / V: 1 up to 60 deg, falling smoothly (a C1 smoothstep in cos alpha) to 0
/// broadside (90 deg) and reversing to -`CT_REVERSED_RATIO` in flow from behind (180 deg).
/// It has the sign of cos alpha, so the tangential force never does positive work on the
/// canopy relative to the air: -CT f(cos a) q S u <= 0 for every alpha (docs/model.md §6).
#[inline(always)]
pub fn tangential_factor(cos_alpha: f64) -> f64 {
    if cos_alpha >= CT_FULL_COS_ALPHA {
        return 1.0;
    }
    let smoothstep = |s: f64| s * s * (3.0 - 2.0 * s);
    if cos_alpha >= 0.0 {
        smoothstep(cos_alpha / CT_FULL_COS_ALPHA)
    } else {
        -CT_REVERSED_RATIO * smoothstep((-cos_alpha).min(1.0))
    }
}

/// Apparent (added) air mass of the inflated canopy: k * rho * (pi/6) * Dp^3 * fraction^1.5,
/// with the projected diameter Dp = 0.7 D0 (the fraction scales the canopy's area); a
/// cluster's, k * rho * (pi/6) * sum_k Dp_k^3 * (fraction / eta)^1.5.
pub fn added_mass(stage: &StageModel, rho: f64, fraction: f64) -> f64 {
    if stage.added_mass_coeff == 0.0 {
        return 0.0;
    }
    let dp = 0.7 * stage.diameter_m;
    // A cluster's: its canopies' summed volumes at its fraction of their full drag area.
    let (dp3, f) = match &stage.cluster {
        None => (dp.powi(3), fraction.max(0.0)),
        Some(c) => (c.dp_cubed_m3, (fraction / c.efficiency).max(0.0)),
    };
    // f^1.5 as f sqrt(f): pow() was 5 % of a trajectory.
    stage.added_mass_coeff * rho * std::f64::consts::FRAC_PI_6 * dp3 * (f * f.sqrt())
}

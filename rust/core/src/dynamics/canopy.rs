//! The canopy: its aerodynamic force over the whole angle-of-attack range (docs/model.md
//! §6.2), its added air mass, and the bookkeeping of its inflation (the drag-area fraction of
//! each reefing phase over time, docs/model.md §7). Both models' equations call on these.

use nalgebra::Vector3;

use crate::blend_fields;
use crate::dynamics::cluster::{composite_fraction, CanopyPhase, MAX_CANOPIES};
use crate::model::{CanopyNormalForce, StageModel};
use crate::physics::aero::MIN_AIRSPEED_MPS;
use crate::physics::atmosphere::AtmosphereSample;
use crate::physics::lanes::{branch, norm, Models, Real};
use num_traits::Zero;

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
pub struct CanopyLoads<T: Real = f64> {
    /// Aerodynamic force, P axes, N.
    pub force: Vector3<T>,
    /// Angle of attack the normal force works on (lifting: in-plane angle; else total), rad.
    pub alpha: T,
    pub mach: T,
    pub q_pa: T,
    /// CdS actually acting: CT * S0 * fraction, m^2.
    pub drag_area_m2: T,
}
impl<T: Real> CanopyLoads<T> {
    /// No loads (below the minimum air speed, or no canopy).
    #[inline(always)]
    pub fn none() -> Self {
        CanopyLoads {
            force: Vector3::zeros(),
            alpha: T::zero(),
            mach: T::zero(),
            q_pa: T::zero(),
            drag_area_m2: T::zero(),
        }
    }
}

blend_fields!(CanopyLoads {
    force,
    alpha,
    mach,
    q_pa,
    drag_area_m2
});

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
    let air = (air.density_kg_m3, air.speed_of_sound_mps);
    canopy_loads_in(stage, air, v_rel_p, fraction, q_ratio)
}

/// [`canopy_loads`] of one sample or of lanes of them (`physics::lanes`), in air of density
/// and speed of sound `(rho, sound_mps)`.
#[inline(always)]
pub fn canopy_loads_in<'a, P: Models<'a, StageModel>>(
    stage: P,
    (rho, sound_mps): (P::T, P::T),
    v_rel_p: &Vector3<P::T>,
    fraction: P::T,
    q_ratio: P::T,
) -> CanopyLoads<P::T> {
    let speed = norm(v_rel_p);
    branch(
        speed.lt(P::T::splat(MIN_AIRSPEED_MPS)),
        #[inline(always)]
        || CanopyLoads {
            force: Vector3::zeros(),
            alpha: P::T::zero(),
            mach: P::T::zero(),
            q_pa: P::T::zero(),
            drag_area_m2: P::T::zero(),
        },
        #[inline(always)]
        || {
            let mach = speed / sound_mps;
            let q = P::T::splat(0.5) * rho * speed * speed * q_ratio;
            let ref_area = stage.each(|s| s.ref_area_m2);
            let qsf = q * ref_area * fraction;
            let (u, v, w) = (v_rel_p.x, v_rel_p.y, v_rel_p.z);
            let [ct_table] = stage.per_lane(
                #[inline(always)]
                |s, i| [s.ct.eval(mach.lane(i))],
            );
            let ct = ct_table * tangential_factor(u / speed);
            // Tangential force along -x_P: it pulls the canopy away from the forebody (toward
            // it, in reversed flow: `tangential_factor` < 0).
            let (lateral_force, alpha) = normal_force(stage, (u, v, w), speed, qsf);
            CanopyLoads {
                force: Vector3::new(-ct * qsf, lateral_force.0, lateral_force.1),
                alpha,
                mach,
                q_pa: q,
                drag_area_m2: ct * ref_area * fraction,
            }
        },
    )
}

/// The canopy's normal force (y and z in P axes) and the angle of attack it works on, at the
/// air-relative velocity (u, v, w) of magnitude `speed` > 0, with q S fraction = `qsf`.
#[inline(always)]
fn normal_force<'a, P: Models<'a, StageModel>>(
    stage: P,
    (u, v, w): (P::T, P::T, P::T),
    speed: P::T,
    qsf: P::T,
) -> ((P::T, P::T), P::T) {
    let zero = P::T::zero();
    // Each lane's own force model (the lanes may fly different stages).
    let lifting = P::T::mask_from(|i| {
        matches!(
            stage.lane_model(i).normal_force,
            CanopyNormalForce::Lifting { .. }
        )
    });
    branch(
        lifting,
        #[inline(always)]
        || {
            let [cn_alpha, trim_alpha, cy_beta] = stage.per_lane(
                #[inline(always)]
                |s, _| match s.normal_force {
                    CanopyNormalForce::Lifting {
                        cn_alpha_per_rad,
                        trim_alpha_rad,
                        cy_beta_per_rad,
                    } => [cn_alpha_per_rad, trim_alpha_rad, cy_beta_per_rad],
                    CanopyNormalForce::Axisymmetric { .. } => [0.0; 3],
                },
            );
            // In the lift plane (x_P, z_P) the canopy trims at alpha_z = trim (axis below the
            // wind); out of plane it restores toward trailing.
            let alpha_z = w.atan2(u);
            let beta = v.atan2(u);
            let fz = -cn_alpha * (alpha_z - trim_alpha) * qsf;
            let fy = -cy_beta * beta * qsf;
            ((fy, fz), alpha_z)
        },
        #[inline(always)]
        || {
            let cn_alpha = stage.each(|s| match s.normal_force {
                CanopyNormalForce::Axisymmetric { cn_alpha_per_rad } => cn_alpha_per_rad,
                CanopyNormalForce::Lifting { .. } => 0.0,
            });
            let lateral = (v * v + w * w).sqrt();
            let alpha_total = lateral.atan2(u);
            let force = branch(
                lateral.gt(speed * 1e-12),
                #[inline(always)]
                || {
                    // Symmetric about 90 deg: no normal force in axial flow from either side.
                    let alpha_n = alpha_total.min(P::T::splat(std::f64::consts::PI) - alpha_total);
                    let n = -cn_alpha * alpha_n * qsf / lateral;
                    (n * v, n * w)
                },
                #[inline(always)]
                || (zero, zero),
            );
            (force, alpha_total)
        },
    )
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
pub fn tangential_factor<T: Real>(cos_alpha: T) -> T {
    let smoothstep = |s: T| s * s * (T::splat(3.0) - T::splat(2.0) * s);
    branch(
        cos_alpha.ge(T::splat(CT_FULL_COS_ALPHA)),
        T::one,
        #[inline(always)]
        || {
            branch(
                cos_alpha.ge(T::zero()),
                #[inline(always)]
                || smoothstep(cos_alpha / CT_FULL_COS_ALPHA),
                #[inline(always)]
                || T::splat(-CT_REVERSED_RATIO) * smoothstep((-cos_alpha).min(T::one())),
            )
        },
    )
}

/// Apparent (added) air mass of the inflated canopy: k * rho * (pi/6) * Dp^3 * fraction^1.5,
/// with the projected diameter Dp = 0.7 D0 (the fraction scales the canopy's area); a
/// cluster's, k * rho * (pi/6) * sum_k Dp_k^3 * (fraction / eta)^1.5.
pub fn added_mass<'a, P: Models<'a, StageModel>>(stage: P, rho: P::T, fraction: P::T) -> P::T {
    let coeff = stage.each(|s| s.added_mass_coeff);
    branch(
        coeff.eq_mask(P::T::zero()),
        P::T::zero,
        #[inline(always)]
        || {
            // A cluster's: its canopies' summed volumes at its fraction of their full drag area.
            let cluster = P::T::mask_from(|i| stage.lane_model(i).cluster.is_some());
            let [dp3, efficiency] = stage.per_lane(
                #[inline(always)]
                |s, _| match &s.cluster {
                    None => [(0.7 * s.diameter_m).powi(3), 1.0],
                    Some(c) => [c.dp_cubed_m3, c.efficiency],
                },
            );
            let f = branch(
                cluster,
                #[inline(always)]
                || (fraction / efficiency).max(P::T::zero()),
                #[inline(always)]
                || fraction.max(P::T::zero()),
            );
            // f^1.5 as f sqrt(f): pow() was 5 % of a trajectory.
            coeff * rho * std::f64::consts::FRAC_PI_6 * dp3 * (f * f.sqrt())
        },
    )
}

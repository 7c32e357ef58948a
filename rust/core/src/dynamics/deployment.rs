//! Deployment and snatch (docs/model.md §5.4): the pack leaving the forebody at a `deploy`
//! action, decelerating on its own drag area while the lines pay out with no tension, the
//! line stretch where the lines reach their length, and the snatch load when they pull taut.
//!
//! # 12-DOF: the pack flown
//! The canopy block of the 12-DOF state carries the pack from `deploy` on: a point mass m_P
//! (the stage's `mass_kg`, shed by the forebody at `deploy`) leaving the forebody base with the
//! base's inertial velocity, under its drag D = -rho |v_rel| v_rel CdS_pack / 2 at its own
//! altitude and gravity; its attitude block is frozen (no rates). The lines are slack: nothing
//! acts between pack and forebody. Line stretch is the located crossing of
//!
//!   g = l - |r_P - r_B|   (positive before; l = `riser_length_m`, r_B the base),
//!
//! root-found on the dense output as the other state events. There the canopy takes the
//! pack's position (snapped onto the line at l) and velocity, its axis along the lines, and
//! the lines become the 12-DOF's tension-only spring-damper with k = EA_lines / l and
//! c = 2 zeta sqrt(k m_red): the snatch force is the riser force of the first tension pulse,
//! the largest within half a period of the line spring, pi sqrt(m_red / k), after line
//! stretch (`snatch_window_s`). The inflation history starts at line stretch.
//!
//! # 9-DOF (and 3-DOF): the closed-form estimate
//! A rigid riser cannot fly the pack. At `deploy` the line stretch is scheduled from the
//! closed-form pack deceleration relative to the forebody, with these assumptions: the
//! forebody keeps its velocity V0 (its airspeed at `deploy`) through the deployment, the pack
//! leaves it at V0 and decelerates along the relative wind on its drag alone (gravity acts on
//! both alike; the density is the forebody's at `deploy`, no line-payout friction). With the
//! ballistic length L_b = 2 m_P / (rho CdS_pack), the pack's airspeed is
//! v(t) = V0 / (1 + V0 t / L_b), and its distance behind the forebody
//!
//!   s(t) = V0 t - L_b ln(1 + V0 t / L_b).
//!
//! Line stretch is s = l: with tau = V0 t / L_b, tau - ln(1 + tau) = l / L_b (solved by
//! Newton's method, `closed_form_stretch`), t_ls = tau L_b / V0, and the closing speed of the
//! lines there is dV = V0 - v = V0 tau / (1 + tau). The pack's mass rides in the forebody
//! until line stretch (as with a `line_stretch` action). The snatch force reported is the
//! undamped spring-mass estimate F = dV sqrt(k m_red), k = EA_lines / l (`snatch_estimate_n`),
//! and the summary says so (`snatch_is_estimate` = 1).

use nalgebra::Vector3;

use crate::dynamics::evaluation::canopy_air;
use crate::dynamics::forebody::Kinematics;
use crate::model::{Model, StageModel};
use crate::state::{forebody, twelve, State12};

/// A stage's deployment (`stages[].deployment`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deployment {
    /// Drag area of the pack in flight, pilot chute included, m^2.
    pub pack_cds_m2: f64,
    /// Axial stiffness EA of the lines from line stretch on, N.
    pub lines_ea_n: f64,
    /// Damping ratio of the lines' axial mode.
    pub lines_damping_ratio: f64,
}

/// Ballistic length L_b = 2 m / (rho CdS), m, of a body of mass `mass_kg` and drag area
/// `cds_m2` in air of `density_kg_m3` (under drag alone v = V0 / (1 + V0 t / L_b)).
#[inline]
pub fn ballistic_length_m(mass_kg: f64, density_kg_m3: f64, cds_m2: f64) -> f64 {
    2.0 * mass_kg / (density_kg_m3 * cds_m2)
}

/// The closed-form distance of the pack behind a forebody at constant velocity `v0_mps`, a
/// time `t_s` after it left it: V0 t - L_b ln(1 + V0 t / L_b).
#[inline]
pub fn separation_m(v0_mps: f64, lb_m: f64, t_s: f64) -> f64 {
    let tau = v0_mps * t_s / lb_m;
    lb_m * (tau - tau.ln_1p())
}

/// Line stretch of the closed-form pack deceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackStretch {
    /// Time from `deploy` to line stretch, s.
    pub t_s: f64,
    /// Closing speed of the lines at line stretch (forebody less pack), m/s.
    pub delta_v_mps: f64,
}

/// Line stretch of a pack of ballistic length `lb_m` leaving a forebody at constant speed
/// `v0_mps`, with lines `length_m` long (None when the pack never falls behind: no speed, or
/// no drag).
pub fn closed_form_stretch(v0_mps: f64, lb_m: f64, length_m: f64) -> Option<PackStretch> {
    if !(v0_mps > 0.0 && lb_m > 0.0 && lb_m.is_finite() && length_m > 0.0) {
        return None;
    }
    let a = length_m / lb_m;
    let f = |tau: f64| tau - tau.ln_1p() - a;
    // f is increasing and convex for tau > 0: Newton from a point where f >= 0 converges
    // monotonically from above.
    let mut tau = (2.0 * a).sqrt().max(a);
    while f(tau) < 0.0 {
        tau *= 2.0;
    }
    for _ in 0..100 {
        let step = f(tau) * (1.0 + tau) / tau;
        tau -= step;
        if step.abs() <= 1e-15 * tau {
            break;
        }
    }
    Some(PackStretch {
        t_s: tau * lb_m / v0_mps,
        delta_v_mps: v0_mps * tau / (1.0 + tau),
    })
}

/// Two-body reduced mass m_F m_P / (m_F + m_P), kg.
#[inline]
pub fn reduced_mass_kg(forebody_kg: f64, pack_kg: f64) -> f64 {
    forebody_kg * pack_kg / (forebody_kg + pack_kg)
}

/// The undamped spring-mass snatch force dV sqrt(k m_red), N: the peak of a spring of
/// stiffness `k_n_per_m` between two bodies of reduced mass `m_red_kg` closing at
/// `delta_v_mps` when it starts to stretch.
#[inline]
pub fn snatch_estimate_n(delta_v_mps: f64, k_n_per_m: f64, m_red_kg: f64) -> f64 {
    delta_v_mps * (k_n_per_m * m_red_kg).sqrt()
}

/// Half a period of the undamped line spring, pi sqrt(m_red / k), s: the window after line
/// stretch in which the 12-DOF's snatch peak is sought.
#[inline]
pub fn snatch_window_s(k_n_per_m: f64, m_red_kg: f64) -> f64 {
    std::f64::consts::PI * (m_red_kg / k_n_per_m).sqrt()
}

/// The pack's acceleration (inertial axes): its drag on the air-relative velocity `v_rel`
/// in air of `density_kg_m3`, plus the gravity force `gravity_n`, over its mass.
#[inline]
pub fn pack_acceleration(
    dep: &Deployment,
    mass_kg: f64,
    density_kg_m3: f64,
    v_rel: &Vector3<f64>,
    gravity_n: &Vector3<f64>,
) -> Vector3<f64> {
    let drag = v_rel * (-0.5 * density_kg_m3 * v_rel.norm() * dep.pack_cds_m2);
    (drag + gravity_n) / mass_kg
}

/// The pack's position and inertial velocity in the 12-DOF's canopy block.
#[inline]
fn pack_of(y: &State12) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::new(y[twelve::X], y[twelve::Y], y[twelve::Z]),
        Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]),
    )
}

/// The 12-DOF state just after `stage`'s pack leaves the base at `deploy`: the canopy block
/// holds it at the base with the base's inertial velocity, its attitude the forebody's, no
/// rates.
pub(super) fn deploy_state(model: &Model, kin: &Kinematics, y: &State12) -> State12 {
    let base = model.forebody.base_m;
    let r = kin.point_position(&base);
    let v = kin.c_if * (kin.velocity + kin.omega.cross(&base));
    let mut out = *y;
    for k in 0..3 {
        out[twelve::X + k] = r[k];
        out[twelve::VX + k] = v[k];
        out[twelve::P + k] = 0.0;
    }
    out[twelve::QW] = y[forebody::QW];
    out[twelve::QX] = y[forebody::QX];
    out[twelve::QY] = y[forebody::QY];
    out[twelve::QZ] = y[forebody::QZ];
    out
}

/// The lines' length `length_m` less the pack's distance from the base (line stretch at 0).
pub(super) fn pack_slack_m(model: &Model, kin: &Kinematics, y: &State12, length_m: f64) -> f64 {
    let (r, _) = pack_of(y);
    length_m - (r - kin.point_position(&model.forebody.base_m)).norm()
}

/// The deploying pack's derivative into the canopy block of `dy` (position, velocity; the
/// attitude block stays frozen): drag and gravity at its own altitude.
pub(super) fn write_pack_derivative<const ROUND: bool>(
    model: &Model,
    stage: &StageModel,
    dep: &Deployment,
    y: &State12,
    dy: &mut State12,
) {
    let env = &model.env;
    let (r, v) = pack_of(y);
    let (alt, air, wind) = canopy_air::<ROUND>(env, &r, |w| w);
    let gravity = match env.rotating().filter(|_| ROUND) {
        None => Vector3::new(0.0, 0.0, env.gravity_mps2(alt) * stage.mass_kg),
        Some(e) => e.gravitation(&r) * stage.mass_kg,
    };
    let a = pack_acceleration(dep, stage.mass_kg, air.density_kg_m3, &(v - wind), &gravity);
    for k in 0..3 {
        dy[twelve::X + k] = v[k];
        dy[twelve::VX + k] = a[k];
    }
}

/// Where the canopy appears at a line stretch: the riser direction (F axes), its CM and its
/// velocity (inertial).
pub(super) type StretchPlace = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

/// At the flown line stretch: the riser direction e (base toward the pack, F axes), the
/// canopy CM on that line at `length_m` from the base, and the pack's velocity (inertial);
/// or why the lines cannot stretch there (the pack beyond the canopy swing limit).
pub(super) fn pack_at_stretch(
    model: &Model,
    kin: &Kinematics,
    y: &State12,
    length_m: f64,
) -> Result<StretchPlace, String> {
    let (r, v) = pack_of(y);
    let r_b = kin.point_position(&model.forebody.base_m);
    let d_vec = r - r_b;
    let d = d_vec.norm();
    if d.is_nan() || d <= 0.0 {
        return Err("the pack is at the base at line stretch".into());
    }
    let u = d_vec / d;
    let e = kin.c_fi * u;
    if e.x >= 0.0 || e.y * e.y + e.z * e.z >= model.max_swing_sin2 {
        return Err(format!(
            "the pack is {:.1} deg off the forebody axis at line stretch, beyond the canopy \
             swing limit",
            (-e.x).clamp(-1.0, 1.0).acos().to_degrees()
        ));
    }
    Ok((e, r_b + u * length_m, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_stretch_solves_the_separation() {
        for (v0, lb, l) in [(80.0, 30.0, 10.0), (200.0, 5.0, 12.0), (15.0, 400.0, 0.5)] {
            let ps = closed_form_stretch(v0, lb, l).unwrap();
            assert!((separation_m(v0, lb, ps.t_s) - l).abs() < 1e-9 * l);
            let v_pack = v0 / (1.0 + v0 * ps.t_s / lb);
            assert!((ps.delta_v_mps - (v0 - v_pack)).abs() < 1e-12 * v0);
        }
        assert!(closed_form_stretch(0.0, 30.0, 10.0).is_none());
        assert!(closed_form_stretch(50.0, f64::INFINITY, 10.0).is_none());
    }

    #[test]
    fn separation_is_quadratic_at_first() {
        // s ~ V0^2 t^2 / (2 L_b): the pack's drag deceleration V0^2 / L_b.
        let (v0, lb, t) = (60.0, 40.0, 1e-4);
        let want = v0 * v0 * t * t / (2.0 * lb);
        assert!((separation_m(v0, lb, t) - want).abs() < 1e-3 * want);
    }
}

//! The canopy's aerodynamic moment about its CM (`stages[k].aero_moment`, 12-DOF only;
//! docs/model.md §12.1): a static pitching moment Cm(alpha) and the pitch/yaw damping Cmq,
//!
//!   M = q S0 f D0 [Cm(alpha) n + Cmq (D0 / 2V) (0, q_C, r_C)],
//!
//! in canopy axes C (x_C from the canopy toward the forebody, along the air-relative velocity
//! of a trailing canopy; y_C, z_C across). For an axisymmetric canopy alpha is the total angle
//! of attack and n = (0, w, -v) / sqrt(v^2 + w^2) the normal of the plane of the wind (a pure
//! pitch about y_C when v = 0); for a lifting canopy alpha = atan2(w, u), the in-plane angle
//! its lift works on, and n = y_C. Cm > 0 turns x_C away from the relative wind (nose up):
//! dCm/dalpha < 0 at a zero of Cm is a stable trim.

use nalgebra::Vector3;

use crate::model::{CanopyMoment, CanopyNormalForce, StageModel};
use crate::physics::aero::MIN_AIRSPEED_MPS;
use crate::physics::fastmath::atan2;

/// The moment's two parts, C axes, N m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CanopyMomentLoads {
    /// q S0 f D0 Cm(alpha) n.
    pub static_nm: Vector3<f64>,
    /// q S0 f D0 Cmq (D0 / 2V) (0, q_C, r_C).
    pub damping_nm: Vector3<f64>,
}

impl CanopyMomentLoads {
    #[inline]
    pub fn total(&self) -> Vector3<f64> {
        self.static_nm + self.damping_nm
    }
}

/// The moment of `stage`'s canopy (its `aero_moment`, `cm`) at the air-relative velocity
/// `v_rel_c` and body rates `omega_c` (C axes), dynamic pressure `q_pa` (with the wake's
/// ratio, as the forces) and drag-area fraction `fraction`.
#[inline]
pub fn canopy_moment(
    stage: &StageModel,
    cm: &CanopyMoment,
    v_rel_c: &Vector3<f64>,
    omega_c: &Vector3<f64>,
    q_pa: f64,
    fraction: f64,
) -> CanopyMomentLoads {
    let speed = v_rel_c.norm();
    if speed < MIN_AIRSPEED_MPS {
        return CanopyMomentLoads::default();
    }
    let d = stage.diameter_m;
    let qsd = q_pa * stage.ref_area_m2 * fraction * d;
    let (u, v, w) = (v_rel_c.x, v_rel_c.y, v_rel_c.z);
    let static_nm = match stage.normal_force {
        CanopyNormalForce::Axisymmetric { .. } => {
            let lateral = (v * v + w * w).sqrt();
            if lateral > 1e-12 * speed {
                let c = cm.cm.eval(atan2(lateral, u)) * qsd / lateral;
                Vector3::new(0.0, c * w, -c * v)
            } else {
                Vector3::zeros()
            }
        }
        CanopyNormalForce::Lifting { .. } => Vector3::new(0.0, cm.cm.eval(atan2(w, u)) * qsd, 0.0),
    };
    let damping = cm.cmq_per_rad * qsd * d / (2.0 * speed);
    CanopyMomentLoads {
        static_nm,
        damping_nm: Vector3::new(0.0, damping * omega_c.y, damping * omega_c.z),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioConfig;
    use crate::model::Model;
    use crate::physics::tables::Table1;
    use nalgebra::Rotation3;
    use proptest::prelude::*;

    const NOTIONAL: &str = include_str!("../../tests/data/notional_laydown.json");

    fn stage(k: usize) -> StageModel {
        let cfg = ScenarioConfig::from_json(NOTIONAL).unwrap();
        Model::compile(&cfg).unwrap().stages[k].clone()
    }

    /// A solid canopy: unstable about axial flow, trimming at 20 deg.
    fn solid() -> CanopyMoment {
        CanopyMoment {
            cm: Table1::new(
                "cm",
                [0.0f64, 10.0, 20.0, 40.0, 180.0]
                    .iter()
                    .map(|a| a.to_radians())
                    .collect(),
                vec![0.0, 0.03, 0.0, -0.1, 0.0],
            )
            .unwrap(),
            cmq_per_rad: -0.4,
        }
    }

    #[test]
    fn pitch_sign_convention() {
        let st = stage(1);
        let m = solid();
        let at = |alpha_deg: f64| {
            let a = f64::to_radians(alpha_deg);
            let v = Vector3::new(a.cos(), 0.0, a.sin()) * 30.0;
            canopy_moment(&st, &m, &v, &Vector3::zeros(), 500.0, 1.0).static_nm
        };
        let qsd = 500.0 * st.ref_area_m2 * st.diameter_m;
        // Below the trim Cm > 0 turns the axis away from the wind (about +y_C for w > 0),
        // beyond it back; at the trim nothing.
        assert!((at(10.0).y - 0.03 * qsd).abs() < 1e-9 * qsd);
        assert!(at(20.0).norm() < 1e-9 * qsd);
        assert!((at(40.0).y + 0.1 * qsd).abs() < 1e-9 * qsd);
        assert_eq!(at(0.0), Vector3::zeros());
        // Damping opposes the transverse rates only, scaled by D0 / 2V.
        let v = Vector3::new(30.0, 0.0, 0.0);
        let w = Vector3::new(3.0, 0.2, -0.5);
        let d = canopy_moment(&st, &m, &v, &w, 500.0, 0.5).damping_nm;
        let c = -0.4 * 0.5 * qsd * st.diameter_m / 60.0;
        assert_eq!(d.x, 0.0);
        assert!((d.y - c * 0.2).abs() < 1e-9 && (d.z + c * 0.5).abs() < 1e-9);
        assert!(d.dot(&w) < 0.0);
    }

    proptest! {
        /// Axisymmetry: turning the wind about x_C turns the moment with it; the moment is
        /// normal to the plane of the wind and, for Cm > 0, turns x_C away from it.
        #[test]
        fn axisymmetric_moment_turns_with_the_wind(
            u in -40.0f64..40.0, v in -40.0f64..40.0, w in -40.0f64..40.0,
            phi in -3.2f64..3.2,
        ) {
            let st = stage(1);
            let m = solid();
            let vel = Vector3::new(u, v, w);
            prop_assume!(v.hypot(w) > 1e-3);
            let rot = Rotation3::from_axis_angle(&Vector3::x_axis(), phi);
            let a = canopy_moment(&st, &m, &vel, &Vector3::zeros(), 400.0, 1.0).static_nm;
            let b = canopy_moment(&st, &m, &(rot * vel), &Vector3::zeros(), 400.0, 1.0)
                .static_nm;
            let scale = 1.0 + a.norm();
            prop_assert!((rot * a - b).norm() < 1e-9 * scale);
            prop_assert!(a.dot(&vel).abs() < 1e-9 * scale * vel.norm());
            prop_assert_eq!(a.x, 0.0);
            // x_C turns by (M x x_C); away from the wind when its dot with v is negative.
            let alpha = v.hypot(w).atan2(u);
            let turn = a.cross(&Vector3::x()).dot(&vel);
            let cm = m.cm.eval(alpha);
            prop_assert!(turn * cm <= 1e-9 * scale * vel.norm());
        }
    }
}

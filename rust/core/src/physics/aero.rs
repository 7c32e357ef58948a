//! Aerodynamic loads of the forebody, from its tables (the canopy's are in
//! `dynamics::canopy`).
//!
//! Tables are interpolated linearly and clamped at their edges (see `tables`).

use nalgebra::Vector3;

use crate::blend_fields;
use crate::compile::forebody::{AeroTables, BodyAxisTables, Incidence};
use crate::model::ForebodyModel;
use crate::physics::lanes::{branch, norm, vec_lane, vec_of, Models, Real};
use num_traits::{One, Zero};

/// Below this air speed the aerodynamic angles are undefined and the loads are dropped.
pub const MIN_AIRSPEED_MPS: f64 = 1e-6;

#[derive(Clone, Copy, Debug, Default)]
pub struct AeroAngles<T: Real = f64> {
    /// Total angle of attack, rad, in [0, pi].
    pub alpha_total: T,
    /// The two incidence angles the body-axis tables are looked up at, deg ((alpha, beta) or
    /// (alpha_t, phi_a)); zero with the `total_alpha` tables.
    pub incidence_deg: [T; 2],
}
blend_fields!(AeroAngles {
    alpha_total,
    incidence_deg
});

/// Angle of attack atan2(w, u) and sideslip asin(v / V), rad, of an air-relative velocity in
/// body axes (outputs only: the loads use the total angle of attack).
pub fn alpha_beta(v_rel: &Vector3<f64>) -> (f64, f64) {
    let speed = v_rel.norm();
    if speed < MIN_AIRSPEED_MPS {
        return (0.0, 0.0);
    }
    (
        v_rel.z.atan2(v_rel.x),
        (v_rel.y / speed).clamp(-1.0, 1.0).asin(),
    )
}

#[derive(Clone, Copy, Debug, Default)]
pub struct ForebodyLoads<T: Real = f64> {
    /// Aerodynamic force, F axes, N.
    pub force: Vector3<T>,
    /// Aerodynamic moment about the CM, F axes, N m.
    pub moment: Vector3<T>,
    pub angles: AeroAngles<T>,
    pub mach: T,
    pub q_pa: T,
}
blend_fields!(ForebodyLoads {
    force,
    moment,
    angles,
    mach,
    q_pa
});

impl<T: Real> ForebodyLoads<T> {
    /// No loads (below [`MIN_AIRSPEED_MPS`]).
    #[inline(always)]
    pub fn none() -> Self {
        ForebodyLoads {
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
            angles: AeroAngles {
                alpha_total: T::zero(),
                incidence_deg: [T::zero(); 2],
            },
            mach: T::zero(),
            q_pa: T::zero(),
        }
    }
}

/// Forebody loads for the air-relative velocity `v_rel` and body rates `omega` (F axes), of
/// one sample (`&ForebodyModel`) or of lanes of them (`physics::lanes`).
///
/// CN acts in the plane of total angle of attack against the lateral velocity; Cm (about the
/// aerodynamic reference point) in that plane, negative restoring; damping on q d / 2V.
#[inline(always)]
pub fn forebody_loads<'a, P: Models<'a, ForebodyModel>>(
    forebody: P,
    rho: P::T,
    sound_mps: P::T,
    v_rel: &Vector3<P::T>,
    omega: &Vector3<P::T>,
) -> ForebodyLoads<P::T> {
    let speed = norm(v_rel);
    branch(
        speed.lt(P::T::splat(MIN_AIRSPEED_MPS)),
        ForebodyLoads::none,
        #[inline(always)]
        || moving_forebody_loads(forebody, rho, sound_mps, v_rel, omega, speed),
    )
}

/// [`forebody_loads`] at an air speed `speed` of at least [`MIN_AIRSPEED_MPS`].
#[inline(always)]
fn moving_forebody_loads<'a, P: Models<'a, ForebodyModel>>(
    forebody: P,
    rho: P::T,
    sound_mps: P::T,
    v_rel: &Vector3<P::T>,
    omega: &Vector3<P::T>,
    speed: P::T,
) -> ForebodyLoads<P::T> {
    let lateral = (v_rel.y * v_rel.y + v_rel.z * v_rel.z).sqrt();
    let alpha_total = lateral.atan2(v_rel.x);
    let mach = speed / sound_mps;
    let q = P::T::splat(0.5) * rho * speed * speed;
    let qs = q * forebody.each(|f| f.ref_area_m2);
    let ref_length = forebody.each(|f| f.ref_length_m);
    let qsd = qs * ref_length;
    let (force, mut moment, incidence_deg) = match &forebody.lead().aero {
        AeroTables::TotalAlpha { .. } => {
            let (force, moment) = total_alpha_loads(
                forebody,
                v_rel,
                lateral,
                alpha_total,
                mach,
                [qs, qsd, speed],
            );
            (force, moment, [P::T::zero(); 2])
        }
        AeroTables::BodyAxis(_) => {
            // Per lane: the body-axis tables' cells are each lane's own.
            let [fx, fy, fz, mx, my, mz, a0, a1] = forebody.per_lane(
                #[inline(always)]
                |f, i| {
                    let AeroTables::BodyAxis(b) = &f.aero else {
                        unreachable!("lanes share their table kind")
                    };
                    let (fo, mo, an) = body_axis_loads(
                        b,
                        &vec_lane(v_rel, i),
                        speed.lane(i),
                        mach.lane(i),
                        [qs.lane(i), qsd.lane(i)],
                    );
                    [fo.x, fo.y, fo.z, mo.x, mo.y, mo.z, an[0], an[1]]
                },
            );
            (Vector3::new(fx, fy, fz), Vector3::new(mx, my, mz), [a0, a1])
        }
    };
    // Rate damping on the non-dimensional rates omega d / 2V.
    let k = qsd * ref_length / (P::T::splat(2.0) * speed);
    moment.x += forebody.each(|f| f.clp_per_rad) * omega.x * k;
    moment.y += forebody.each(|f| f.cmq_per_rad) * omega.y * k;
    moment.z += forebody.each(|f| f.cnr_per_rad) * omega.z * k;
    // Forces act at the aerodynamic reference point (the axis), not at an offset CG.
    moment += vec_of(forebody, |f| f.aero_ref_m).cross(&force);
    ForebodyLoads {
        force,
        moment,
        angles: AeroAngles {
            alpha_total,
            incidence_deg,
        },
        mach,
        q_pa: q,
    }
}

/// The `total_alpha` tables' force and moment (F axes, about the aerodynamic reference
/// point, before damping): CN in the plane of total angle of attack against the lateral
/// velocity, Cm in that plane.
#[inline(always)]
fn total_alpha_loads<'a, P: Models<'a, ForebodyModel>>(
    forebody: P,
    v_rel: &Vector3<P::T>,
    lateral: P::T,
    alpha_total: P::T,
    mach: P::T,
    [qs, qsd, speed]: [P::T; 3],
) -> (Vector3<P::T>, Vector3<P::T>) {
    // CA, CN and Cm share one (alpha, Mach) grid (checked at compile): locate once.
    let [ca, cn, cm] = forebody.per_lane(
        #[inline(always)]
        |f, i| {
            let AeroTables::TotalAlpha { ca, cn, cm } = &f.aero else {
                unreachable!("lanes share their table kind")
            };
            let cell = ca.cell(alpha_total.lane(i).to_degrees(), mach.lane(i));
            [
                ca.eval_cell(&cell),
                cn.eval_cell(&cell),
                cm.eval_cell(&cell),
            ]
        },
    );
    let zero = P::T::zero();
    let axial = Vector3::new(-ca * qs, zero, zero);
    branch(
        lateral.gt(speed * 1e-12),
        #[inline(always)]
        || {
            let inv_lateral = P::T::one() / lateral;
            let (ny, nz) = (v_rel.y * inv_lateral, v_rel.z * inv_lateral);
            // Moment axis e_x x n rotated: positive Cm pitches the nose away from the wind.
            (
                Vector3::new(axial.x, -cn * qs * ny, -cn * qs * nz),
                Vector3::new(zero, cm * qsd * nz, -cm * qsd * ny),
            )
        },
        #[inline(always)]
        || (axial, Vector3::zeros()),
    )
}

/// The incidence angles (deg) of the air-relative velocity `v_rel` (F axes, |v_rel| =
/// `speed` > 0) for the body-axis tables.
#[inline]
pub fn incidence_deg(incidence: Incidence, v_rel: &Vector3<f64>, speed: f64) -> [f64; 2] {
    match incidence {
        Incidence::AlphaBeta => [
            v_rel.z.atan2(v_rel.x).to_degrees(),
            (v_rel.y / speed).clamp(-1.0, 1.0).asin().to_degrees(),
        ],
        Incidence::AlphaPhi => [
            (v_rel.y.hypot(v_rel.z)).atan2(v_rel.x).to_degrees(),
            v_rel.y.atan2(v_rel.z).to_degrees(),
        ],
    }
}

/// The body-axis tables' force q S (-CA, CY, -CN) and moment q S d (Cl, Cm, Cn) (F axes,
/// about the aerodynamic reference point, before damping) and the incidence angles.
#[inline(never)]
fn body_axis_loads(
    b: &BodyAxisTables,
    v_rel: &Vector3<f64>,
    speed: f64,
    mach: f64,
    [qs, qsd]: [f64; 2],
) -> (Vector3<f64>, Vector3<f64>, [f64; 2]) {
    let angles = incidence_deg(b.incidence, v_rel, speed);
    let cell = b.c[0].cell([angles[0], angles[1], mach]);
    let c = |i: usize| b.c[i].eval_cell(&cell);
    let force = Vector3::new(-c(0) * qs, c(1) * qs, -c(2) * qs);
    let moment = Vector3::new(c(3) * qsd, c(4) * qsd, c(5) * qsd);
    (force, moment, angles)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ForebodyAeroConfig, ScenarioConfig};
    use crate::model::Model;
    use crate::physics::tables::Table3;

    const NOTIONAL: &str = include_str!("../../tests/data/notional_laydown.json");

    /// The body-axis coefficients (ca, cy, cn, cl, cm, cn_yaw) of the axisymmetric total-alpha
    /// tables at the wind direction `dir` (unit, F axes) and `mach`: the exact transformation.
    fn body_axis_of(fb: &ForebodyModel, dir: Vector3<f64>, mach: f64) -> [f64; 6] {
        let AeroTables::TotalAlpha { ca, cn, cm } = &fb.aero else {
            panic!("total_alpha expected")
        };
        let lateral = dir.y.hypot(dir.z);
        let alpha_t = lateral.atan2(dir.x).to_degrees();
        let (ny, nz) = if lateral > 1e-15 {
            (dir.y / lateral, dir.z / lateral)
        } else {
            (0.0, 0.0)
        };
        let (a, n, m) = (
            ca.eval(alpha_t, mach),
            cn.eval(alpha_t, mach),
            cm.eval(alpha_t, mach),
        );
        [a, -n * ny, n * nz, 0.0, m * nz, -m * ny]
    }

    /// The notional scenario with its tables rewritten as `kind` on the grids `g1`, `g2` (deg)
    /// and the notional Mach grid.
    fn rewritten(kind: Incidence, g1: &[f64], g2: &[f64]) -> (ForebodyModel, ForebodyModel) {
        let mut cfg = ScenarioConfig::from_json(NOTIONAL).unwrap();
        let axi = Model::compile(&cfg).unwrap().forebody;
        let (_, _, mach) = axi.aero.grids();
        let mach = mach.to_vec();
        let dir = |a: f64, b: f64| match kind {
            Incidence::AlphaBeta => {
                let (a, b) = (a.to_radians(), b.to_radians());
                Vector3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos())
            }
            Incidence::AlphaPhi => {
                let (a, p) = (a.to_radians(), b.to_radians());
                Vector3::new(a.cos(), a.sin() * p.sin(), a.sin() * p.cos())
            }
        };
        let mut t: [Vec<Vec<Vec<f64>>>; 6] = Default::default();
        for table in t.iter_mut() {
            *table = vec![vec![vec![0.0; mach.len()]; g2.len()]; g1.len()];
        }
        for (i, &a) in g1.iter().enumerate() {
            for (j, &b) in g2.iter().enumerate() {
                for (k, &m) in mach.iter().enumerate() {
                    let c = body_axis_of(&axi, dir(a, b), m);
                    for n in 0..6 {
                        t[n][i][j][k] = c[n];
                    }
                }
            }
        }
        let [ca, cy, cn, cl_roll, cm, cn_yaw] = t;
        let ForebodyAeroConfig::TotalAlpha {
            cmq_per_rad,
            clp_per_rad,
            cnr_per_rad,
            ..
        } = cfg.forebody.aero.clone()
        else {
            panic!()
        };
        let (g1, g2) = (g1.to_vec(), g2.to_vec());
        cfg.forebody.aero = match kind {
            Incidence::AlphaBeta => ForebodyAeroConfig::AlphaBeta {
                alpha_deg: g1,
                beta_deg: g2,
                mach,
                ca,
                cy,
                cn,
                cl_roll,
                cm,
                cn_yaw,
                cmq_per_rad,
                clp_per_rad,
                cnr_per_rad,
                ca_scale: 1.0,
                cy_scale: 1.0,
                cn_scale: 1.0,
                cl_roll_scale: 1.0,
                cm_scale: 1.0,
                cn_yaw_scale: 1.0,
            },
            Incidence::AlphaPhi => ForebodyAeroConfig::AlphaPhi {
                alpha_t_deg: g1,
                phi_a_deg: g2,
                mach,
                ca,
                cy,
                cn,
                cl_roll,
                cm,
                cn_yaw,
                cmq_per_rad,
                clp_per_rad,
                cnr_per_rad,
                ca_scale: 1.0,
                cy_scale: 1.0,
                cn_scale: 1.0,
                cl_roll_scale: 1.0,
                cm_scale: 1.0,
                cn_yaw_scale: 1.0,
            },
        };
        (axi, Model::compile(&cfg).unwrap().forebody)
    }

    fn grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
        let n = ((hi - lo) / step).round() as usize;
        (0..=n).map(|i| lo + step * i as f64).collect()
    }

    /// At wind directions on the body-axis grid's nodes (any Mach, any rates), the rewritten
    /// tables give the axisymmetric tables' loads: the transformation and both load paths
    /// agree to rounding.
    fn same_loads_at_nodes(kind: Incidence, g1: &[f64], g2: &[f64]) {
        let (axi, body) = rewritten(kind, g1, g2);
        let omega = Vector3::new(0.3, -0.2, 0.1);
        let mut checked = 0;
        for (i, &a) in g1.iter().enumerate().step_by(3) {
            for &b in g2.iter().skip(i % 2).step_by(2) {
                for mach in [0.05, 0.5, 0.93, 1.15, 1.4] {
                    let speed = 300.0 * mach;
                    let (ar, br) = (a.to_radians(), b.to_radians());
                    let v = match kind {
                        Incidence::AlphaBeta => {
                            Vector3::new(ar.cos() * br.cos(), br.sin(), ar.sin() * br.cos())
                        }
                        Incidence::AlphaPhi => {
                            Vector3::new(ar.cos(), ar.sin() * br.sin(), ar.sin() * br.cos())
                        }
                    } * speed;
                    let want = forebody_loads(&axi, 1.1, 300.0, &v, &omega);
                    let got = forebody_loads(&body, 1.1, 300.0, &v, &omega);
                    let scale = want.force.norm().max(1.0);
                    assert!(
                        (got.force - want.force).norm() <= 1e-9 * scale,
                        "{kind:?} ({a}, {b}) M {mach}: {:?} vs {:?}",
                        got.force,
                        want.force
                    );
                    let mscale = want.moment.norm().max(1.0);
                    assert!(
                        (got.moment - want.moment).norm() <= 1e-9 * mscale,
                        "{kind:?} ({a}, {b}) M {mach}: {:?} vs {:?}",
                        got.moment,
                        want.moment
                    );
                    let inc = got.angles.incidence_deg;
                    assert!((inc[0] - a).abs() < 1e-9 && (inc[1] - b).abs() < 1e-9);
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "{checked}");
    }

    #[test]
    fn alpha_beta_tables_of_an_axisymmetric_body_give_its_loads() {
        // Beta short of +-90 deg, where alpha is undefined (atan2(0, 0)).
        same_loads_at_nodes(
            Incidence::AlphaBeta,
            &grid(-180.0, 180.0, 7.5),
            &grid(-82.5, 82.5, 7.5),
        );
    }

    #[test]
    fn alpha_phi_tables_of_an_axisymmetric_body_give_its_loads() {
        // phi short of +-180 deg, where atan2's branch cut would put the node at either end.
        same_loads_at_nodes(
            Incidence::AlphaPhi,
            &grid(2.5, 177.5, 5.0),
            &grid(-165.0, 165.0, 15.0),
        );
    }

    #[test]
    fn body_axis_signs() {
        // A single table per coefficient, constant: force q S (-CA, CY, -CN), moment
        // q S d (Cl, Cm, Cn) about the reference point, whatever the incidence.
        let g = vec![-10.0, 10.0];
        let (_, mut body) = rewritten(Incidence::AlphaBeta, &g, &g);
        let AeroTables::BodyAxis(b) = &mut body.aero else {
            panic!()
        };
        let one = |v: f64| {
            Table3::new(
                "t",
                ["a", "b", "m"],
                [g.clone(), g.clone(), vec![0.0]],
                &[vec![vec![v]; 2], vec![vec![v]; 2]],
            )
            .unwrap()
        };
        b.c = [one(0.1), one(0.2), one(0.3), one(0.4), one(0.5), one(0.6)];
        body.aero_ref_m = Vector3::zeros();
        let v = Vector3::new(100.0, 5.0, -3.0);
        let l = forebody_loads(&body, 1.2, 340.0, &v, &Vector3::zeros());
        let qs = 0.5 * 1.2 * v.norm_squared() * body.ref_area_m2;
        let qsd = qs * body.ref_length_m;
        let close = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() <= 1e-12 * b.norm();
        assert!(
            close(l.force, Vector3::new(-0.1, 0.2, -0.3) * qs),
            "{:?}",
            l.force
        );
        assert!(
            close(l.moment, Vector3::new(0.4, 0.5, 0.6) * qsd),
            "{:?}",
            l.moment
        );
    }
}

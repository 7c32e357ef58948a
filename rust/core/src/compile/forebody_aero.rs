//! `[forebody.aero]` compiled: the coefficient tables of each kind, checked (grids, shapes,
//! angle ranges, scale factors) with the field named.

use super::{lazily, table_entry};
use crate::config::ForebodyAeroConfig;
use crate::error::{finite, CoreError, CoreResult};
use crate::physics::tables::{check_grid_field, Table2, Table3};

/// The forebody's aerodynamic coefficient tables, by kind. The default kind's tables are held
/// inline (its hot path reads them without an indirection); one per model, so the size is
/// of no account.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum AeroTables {
    /// Axisymmetric: CA, CN, Cm over (total angle of attack deg, Mach), sharing one grid.
    TotalAlpha { ca: Table2, cn: Table2, cm: Table2 },
    /// The six body-axis coefficients over two incidence angles and Mach.
    BodyAxis(Box<BodyAxisTables>),
}

/// Which two incidence angles the body-axis tables are over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Incidence {
    /// alpha = atan2(w, u) in [-180, 180] deg, beta = asin(v / V) in [-90, 90] deg.
    AlphaBeta,
    /// alpha_t = acos(u / V) in [0, 180] deg, phi_a = atan2(v, w) in [-180, 180] deg.
    AlphaPhi,
}

impl Incidence {
    /// The scenario names of the two angle grids.
    pub fn grid_names(self) -> [&'static str; 2] {
        match self {
            Incidence::AlphaBeta => ["alpha_deg", "beta_deg"],
            Incidence::AlphaPhi => ["alpha_t_deg", "phi_a_deg"],
        }
    }

    /// The range each angle grid must lie in, deg.
    fn ranges(self) -> [(f64, f64); 2] {
        match self {
            Incidence::AlphaBeta => [(-180.0, 180.0), (-90.0, 90.0)],
            Incidence::AlphaPhi => [(0.0, 180.0), (-180.0, 180.0)],
        }
    }
}

/// CA, CY, CN, Cl, Cm, Cn over (angle 1 deg, angle 2 deg, Mach), all on one grid.
#[derive(Clone, Debug)]
pub struct BodyAxisTables {
    pub incidence: Incidence,
    /// In the order ca, cy, cn, cl_roll, cm, cn_yaw.
    pub c: [Table3; 6],
}

impl AeroTables {
    /// The axial force coefficient at zero incidence (the flow on the body's axis) at `mach`:
    /// the drag the 3-DOF's store flies with.
    pub fn axial_at_zero_incidence(&self, mach: f64) -> f64 {
        match self {
            AeroTables::TotalAlpha { ca, .. } => ca.eval_cell(&ca.cell(0.0, mach)),
            AeroTables::BodyAxis(b) => b.c[0].eval([0.0, 0.0, mach]),
        }
    }

    /// A copy with every coefficient multiplied by `k`.
    pub fn scaled(&self, k: f64) -> AeroTables {
        match self {
            AeroTables::TotalAlpha { ca, cn, cm } => AeroTables::TotalAlpha {
                ca: ca.scaled(k),
                cn: cn.scaled(k),
                cm: cm.scaled(k),
            },
            AeroTables::BodyAxis(b) => AeroTables::BodyAxis(Box::new(BodyAxisTables {
                incidence: b.incidence,
                c: b.c.clone().map(|t| t.scaled(k)),
            })),
        }
    }

    /// The incidence grids (deg) and the Mach grid of the tables: (names, grids).
    pub fn grids(&self) -> ([&'static str; 2], [&[f64]; 2], &[f64]) {
        match self {
            AeroTables::TotalAlpha { ca, .. } => (["alpha_deg", ""], [ca.rows(), &[]], ca.cols()),
            AeroTables::BodyAxis(b) => (
                b.incidence.grid_names(),
                [b.c[0].grid(0), b.c[0].grid(1)],
                b.c[0].grid(2),
            ),
        }
    }
}

/// The body-axis tables' names in `BodyAxisTables::c` order.
const BODY_TABLES: [&str; 6] = ["ca", "cy", "cn", "cl_roll", "cm", "cn_yaw"];

/// Scale factors are finite and >= 0.
fn scale(field: &str, k: f64) -> CoreResult<f64> {
    let k = finite(field, k)?;
    if k < 0.0 {
        return Err(CoreError::value(field, k, "scale factors must be >= 0"));
    }
    Ok(k)
}

/// Every node of the grid held by `field` lies in `[lo, hi]`.
fn check_range(field: &str, grid: &[f64], (lo, hi): (f64, f64), what: &str) -> CoreResult<()> {
    match grid
        .iter()
        .enumerate()
        .find(|(_, v)| !(lo..=hi).contains(*v))
    {
        Some((i, v)) => Err(table_entry(
            format!("{field}[{i}]"),
            v,
            &format!("{what} grid must lie within [{lo}, {hi}]"),
        )),
        None => Ok(()),
    }
}

/// The tables and the damping derivatives (Clp... as [cmq, clp, cnr], per rad).
pub(super) fn compile_aero(a: &ForebodyAeroConfig) -> CoreResult<(AeroTables, [f64; 3])> {
    match a {
        ForebodyAeroConfig::TotalAlpha {
            alpha_deg,
            mach,
            ca,
            cn,
            cm,
            cmq_per_rad,
            clp_per_rad,
            cnr_per_rad,
            ca_scale,
            cn_scale,
            cm_scale,
        } => {
            let tables = total_alpha(
                alpha_deg,
                mach,
                [ca, cn, cm],
                [*ca_scale, *cn_scale, *cm_scale],
            )?;
            Ok((tables, damping(*cmq_per_rad, *clp_per_rad, *cnr_per_rad)?))
        }
        // The two body-axis kinds differ only in their angle grids.
        ForebodyAeroConfig::AlphaBeta {
            alpha_deg: first,
            beta_deg: second,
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
            ca_scale,
            cy_scale,
            cn_scale,
            cl_roll_scale,
            cm_scale,
            cn_yaw_scale,
        }
        | ForebodyAeroConfig::AlphaPhi {
            alpha_t_deg: first,
            phi_a_deg: second,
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
            ca_scale,
            cy_scale,
            cn_scale,
            cl_roll_scale,
            cm_scale,
            cn_yaw_scale,
        } => {
            let incidence = if matches!(a, ForebodyAeroConfig::AlphaBeta { .. }) {
                Incidence::AlphaBeta
            } else {
                Incidence::AlphaPhi
            };
            let tables = body_axis(
                incidence,
                [first, second, mach],
                [ca, cy, cn, cl_roll, cm, cn_yaw],
                [
                    *ca_scale,
                    *cy_scale,
                    *cn_scale,
                    *cl_roll_scale,
                    *cm_scale,
                    *cn_yaw_scale,
                ],
            )?;
            Ok((tables, damping(*cmq_per_rad, *clp_per_rad, *cnr_per_rad)?))
        }
    }
}

fn damping(cmq: f64, clp: f64, cnr: Option<f64>) -> CoreResult<[f64; 3]> {
    Ok([
        finite("forebody.aero.cmq_per_rad", cmq)?,
        finite("forebody.aero.clp_per_rad", clp)?,
        finite("forebody.aero.cnr_per_rad", cnr.unwrap_or(cmq))?,
    ])
}

fn check_mach(mach: &[f64]) -> CoreResult<()> {
    check_grid_field("forebody.aero.mach", mach)?;
    if let Some((i, m)) = mach.iter().enumerate().find(|(_, m)| **m < 0.0) {
        return Err(table_entry(
            format!("forebody.aero.mach[{i}]"),
            m,
            "Mach grid must be >= 0",
        ));
    }
    Ok(())
}

/// The `total_alpha` kind: CA, CN, Cm [alpha][mach], each times its scale factor.
fn total_alpha(
    alpha_deg: &[f64],
    mach: &[f64],
    values: [&Vec<Vec<f64>>; 3],
    scales: [f64; 3],
) -> CoreResult<AeroTables> {
    check_grid_field("forebody.aero.alpha_deg", alpha_deg)?;
    check_grid_field("forebody.aero.mach", mach)?;
    let table = |name: &str, values: &[Vec<f64>], k: f64| -> CoreResult<Table2> {
        let t = lazily(
            || format!("forebody.aero.{name}"),
            |f| Table2::from_rows(f, alpha_deg.to_vec(), mach.to_vec(), values),
        )?;
        let k = lazily(|| format!("forebody.aero.{name}_scale"), |f| scale(f, k))?;
        Ok(t.scaled(k))
    };
    let ca = table("ca", values[0], scales[0])?;
    let cn = table("cn", values[1], scales[1])?;
    let cm = table("cm", values[2], scales[2])?;
    check_range(
        "forebody.aero.alpha_deg",
        alpha_deg,
        (0.0, 180.0),
        "total angle of attack",
    )?;
    check_mach(mach)?;
    Ok(AeroTables::TotalAlpha { ca, cn, cm })
}

/// The `alpha_beta` / `alpha_phi` kinds: six tables [angle 1][angle 2][mach] on one grid.
fn body_axis(
    incidence: Incidence,
    grids: [&Vec<f64>; 3],
    values: [&Vec<Vec<Vec<f64>>>; 6],
    scales: [f64; 6],
) -> CoreResult<AeroTables> {
    let [n1, n2] = incidence.grid_names();
    let names = [n1, n2, "mach"];
    for (name, grid) in names.iter().zip(grids) {
        check_grid_field(&format!("forebody.aero.{name}"), grid)?;
    }
    for ((name, grid), range) in names.iter().zip(grids).zip(incidence.ranges()) {
        check_range(&format!("forebody.aero.{name}"), grid, range, name)?;
    }
    check_mach(grids[2])?;
    let mut tables = Vec::with_capacity(6);
    for ((name, v), k) in BODY_TABLES.iter().zip(values).zip(scales) {
        let t = lazily(
            || format!("forebody.aero.{name}"),
            |f| {
                let grids = [grids[0].clone(), grids[1].clone(), grids[2].clone()];
                Table3::new(f, names, grids, v)
            },
        )?;
        let k = lazily(|| format!("forebody.aero.{name}_scale"), |f| scale(f, k))?;
        tables.push(t.scaled(k));
    }
    let c: [Table3; 6] = tables
        .try_into()
        .map_err(|_| CoreError::table("forebody.aero", "six tables"))?;
    Ok(AeroTables::BodyAxis(Box::new(BodyAxisTables {
        incidence,
        c,
    })))
}

//! The canopy's aerodynamic moment and apparent-mass tensor (`stages[k].aero_moment`,
//! `stages[k].apparent_mass`; 12-DOF only, docs/model.md §12.1 and §12.2), checked.

use crate::config::{ApparentMassConfig, CanopyMomentConfig, ModelKind, StageConfig};
use crate::error::{non_negative, CoreError, CoreResult};
use crate::physics::tables::{check_grid_field, check_len_field, Table1};

/// Cm(alpha) and Cmq of a canopy (`stages[k].aero_moment`).
#[derive(Clone, Debug, PartialEq)]
pub struct CanopyMoment {
    /// Cm over the angle of attack in radians (linear between, clamped beyond).
    pub cm: Table1,
    /// Cmq = Cnr, per rad (<= 0).
    pub cmq_per_rad: f64,
}

/// The apparent-mass coefficients of a canopy (`stages[k].apparent_mass`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApparentMass {
    pub axial_coeff: f64,
    pub normal_coeff: f64,
    pub rotational_coeff: f64,
}

/// The moment table of stage `p`; `axisymmetric` for a canopy whose moment works on its
/// total angle of attack (its table must then start at 0 deg with Cm = 0).
pub(super) fn compile_moment(
    p: &str,
    c: &CanopyMomentConfig,
    axisymmetric: bool,
) -> CoreResult<CanopyMoment> {
    let f = |name: &str| format!("{p}.aero_moment.{name}");
    check_grid_field(&f("alpha_deg"), &c.alpha_deg)?;
    check_len_field(&f("cm"), c.cm.len(), &f("alpha_deg"), c.alpha_deg.len())?;
    let (lo, hi) = if axisymmetric {
        (0.0, 180.0)
    } else {
        (-180.0, 180.0)
    };
    let first = c.alpha_deg[0];
    let last = c.alpha_deg[c.alpha_deg.len() - 1];
    if first < lo || last > hi {
        return Err(CoreError::table(
            f("alpha_deg"),
            format!("must lie within [{lo}, {hi}] deg (it spans [{first}, {last}])"),
        ));
    }
    if axisymmetric && (first != 0.0 || c.cm[0] != 0.0) {
        return Err(CoreError::table(
            f("cm"),
            "an axisymmetric canopy's table must start at alpha_deg = 0 with cm = 0 (its \
             moment turns with the plane of the wind, which is undefined in axial flow)",
        ));
    }
    let cmq = c.cmq_per_rad;
    if !(cmq.is_finite() && cmq <= 0.0) {
        return Err(CoreError::value(
            f("cmq_per_rad"),
            cmq,
            "must be finite and <= 0 (a positive Cmq feeds the oscillation)",
        ));
    }
    let alpha_rad = c.alpha_deg.iter().map(|a| a.to_radians()).collect();
    Ok(CanopyMoment {
        cm: Table1::new(&f("cm"), alpha_rad, c.cm.clone())?,
        cmq_per_rad: cmq,
    })
}

/// The apparent-mass coefficients of stage `p`.
pub(super) fn compile_apparent_mass(p: &str, c: &ApparentMassConfig) -> CoreResult<ApparentMass> {
    let f = |name: &str| format!("{p}.apparent_mass.{name}");
    Ok(ApparentMass {
        axial_coeff: non_negative(&f("axial_coeff"), c.axial_coeff)?,
        normal_coeff: non_negative(&f("normal_coeff"), c.normal_coeff)?,
        rotational_coeff: non_negative(&f("rotational_coeff"), c.rotational_coeff)?,
    })
}

/// The rules that tie stage `p`'s moment and tensor to the rest of the scenario: both need
/// the 12-DOF (the 9-DOF's and 3-DOF's canopies have no attitude of their own to turn), the
/// tensor excludes the scalar `added_mass_coeff` (one added mass, not two).
pub(super) fn check_scope(p: &str, s: &StageConfig, model: ModelKind) -> CoreResult<()> {
    let needs_12dof = |name: &str| {
        CoreError::value(
            format!("{p}.{name}"),
            "{...}",
            format!(
                "applies only to model = \"12dof\" (this scenario's is {:?}: its canopy has \
                 no attitude of its own for a moment or a tensor to act on)",
                model_name(model)
            ),
        )
    };
    if model != ModelKind::TwelveDof {
        if s.aero_moment.is_some() {
            return Err(needs_12dof("aero_moment"));
        }
        if s.apparent_mass.is_some() {
            return Err(needs_12dof("apparent_mass"));
        }
    }
    if s.apparent_mass.is_some() && s.added_mass_coeff != 0.0 {
        return Err(CoreError::value(
            format!("{p}.apparent_mass"),
            "{...}",
            format!(
                "excludes added_mass_coeff = {} (the tensor replaces the scalar added mass: \
                 set it to 0)",
                s.added_mass_coeff
            ),
        ));
    }
    Ok(())
}

fn model_name(m: ModelKind) -> &'static str {
    match m {
        ModelKind::NineDof => "9dof",
        ModelKind::TwelveDof => "12dof",
        ModelKind::ThreeDof => "3dof",
    }
}

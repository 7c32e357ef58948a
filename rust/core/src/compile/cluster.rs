//! Compiling a cluster stage (`count`, `cluster_efficiency`, `[[stages.canopies]]`): each
//! canopy as a stage of its own (the stage's entry with the canopy's overrides), and the
//! composite canopy the models fly (docs/systems.md, "Clusters").

use super::stage::{compile_stage, StageModel};
use crate::config::{ClusterModel, ModelKind, StageConfig};
use crate::dynamics::cluster::MAX_CANOPIES;
use crate::error::{within, CoreError, CoreResult};

/// The canopies of a cluster stage.
#[derive(Clone, Debug)]
pub struct Cluster {
    /// Each canopy as a stage: its diameter, reference area, mass, inflation, reefing and
    /// (from the failures, `Model::compile`) its largest drag-area fraction.
    pub canopies: Vec<StageModel>,
    /// Each canopy's line stretch after the stage's, s.
    pub delays_s: Vec<f64>,
    /// Each canopy's reference area over the cluster's (the sum), summing to 1.
    pub area_shares: Vec<f64>,
    /// The cluster's drag area over the sum of its canopies'.
    pub efficiency: f64,
    /// Sum of the canopies' projected diameters cubed, (0.7 D0)^3, m^3 (the added mass).
    pub dp_cubed_m3: f64,
    /// `cluster_model = "independent"`: the 12-DOF flies each canopy as its own body on its
    /// own riser (`dynamics::independent`); `canopies[k]`'s riser is then its own.
    pub independent: bool,
}

/// Canopy `k`'s entry: the stage's with the canopy's overrides, as a single canopy.
fn canopy_config(s: &StageConfig, k: usize) -> StageConfig {
    let mut c = s.clone();
    c.count = None;
    c.cluster_efficiency = 1.0;
    c.canopies = Vec::new();
    c.cluster_model = ClusterModel::Composite;
    if let Some(o) = s.canopies.get(k) {
        c.diameter_m = o.diameter_m.unwrap_or(s.diameter_m);
        c.ref_area_m2 = o.ref_area_m2.unwrap_or(s.ref_area_m2);
        c.mass_kg = o.mass_kg.unwrap_or(s.mass_kg);
        if let Some(i) = &o.inflation {
            c.inflation = i.clone();
        }
        if let Some(r) = &o.reefing {
            c.reefing = r.clone();
        }
        c.riser_length_m = o.riser_length_m.unwrap_or(s.riser_length_m);
        c.riser.ea_n = o.riser_ea_n.unwrap_or(s.riser.ea_n);
        c.riser.damping_ratio = o.riser_damping_ratio.unwrap_or(s.riser.damping_ratio);
    }
    c
}

/// The per-canopy riser overrides are the independent model's only: refused on a composite.
fn check_riser_overrides(p: &str, s: &StageConfig) -> CoreResult<()> {
    if s.cluster_model == ClusterModel::Independent {
        return Ok(());
    }
    for (k, c) in s.canopies.iter().enumerate() {
        for (field, given) in [
            ("riser_length_m", c.riser_length_m.is_some()),
            ("riser_ea_n", c.riser_ea_n.is_some()),
            ("riser_damping_ratio", c.riser_damping_ratio.is_some()),
        ] {
            if given {
                return Err(CoreError::value(
                    format!("{p}.canopies[{k}].{field}"),
                    "given",
                    "a canopy's own riser applies only to `cluster_model = \"independent\"` \
                     (a composite cluster flies on the stage's one riser)",
                ));
            }
        }
    }
    Ok(())
}

/// `cluster_model = "independent"` needs a cluster, and flies no deployment (the pack is
/// one body; its line stretch would have to split it into the canopies).
fn check_independent(p: &str, s: &StageConfig, n: Option<usize>) -> CoreResult<()> {
    if s.cluster_model != ClusterModel::Independent {
        return Ok(());
    }
    let why = if n.is_none() {
        "applies only to a cluster (`count` or `canopies`)"
    } else if s.deployment.is_some() {
        "does not fly a `deployment` (the pack is one body): use `composite`, or a \
         `line_stretch` action"
    } else {
        return Ok(());
    };
    Err(CoreError::value(
        format!("{p}.cluster_model"),
        "\"independent\"",
        why,
    ))
}

/// The number of canopies of stage `p`, checked (1..=`MAX_CANOPIES`, `count` agreeing with
/// `canopies`), or none for a single canopy (with `cluster_efficiency` then 1).
fn cluster_size(p: &str, s: &StageConfig) -> CoreResult<Option<usize>> {
    if let (Some(n), false) = (s.count, s.canopies.is_empty()) {
        if n != s.canopies.len() {
            return Err(CoreError::value(
                format!("{p}.count"),
                n,
                format!("{} canopies are listed in `canopies`", s.canopies.len()),
            ));
        }
    }
    let Some(n) = s.cluster_size() else {
        if s.cluster_efficiency != 1.0 {
            return Err(CoreError::value(
                format!("{p}.cluster_efficiency"),
                s.cluster_efficiency,
                "applies only to a cluster (`count` or `canopies`)",
            ));
        }
        return Ok(None);
    };
    if !(1..=MAX_CANOPIES).contains(&n) {
        return Err(CoreError::value(
            format!("{p}.count"),
            n,
            format!("a cluster has 1 to {MAX_CANOPIES} canopies"),
        ));
    }
    Ok(Some(n))
}

/// The cluster of stage `p` (`s`), if it is one, and the composite canopy `single` (the
/// stage compiled as one canopy) made from it: reference area and mass the canopies' sums,
/// diameter the area-equivalent one, sqrt(sum D0^2) (the transverse inertia's default with
/// them).
pub(super) fn compile_cluster(
    p: &str,
    s: &StageConfig,
    forebody_diameter_m: f64,
    single: &mut StageModel,
) -> CoreResult<()> {
    let size = cluster_size(p, s)?;
    check_independent(p, s, size)?;
    check_riser_overrides(p, s)?;
    let Some(n) = size else {
        return Ok(());
    };
    // The 12-DOF canopy's moment and apparent-mass tensor are one canopy's (about its own CM,
    // on its own inflated volume); the composite has neither, so a cluster refuses them.
    for (field, given) in [
        ("aero_moment", s.aero_moment.is_some()),
        ("apparent_mass", s.apparent_mass.is_some()),
    ] {
        if given {
            return Err(CoreError::value(
                format!("{p}.{field}"),
                "given",
                "is one canopy's: a cluster (`count` or `canopies`) flies as a composite \
                 canopy, which has no moment or apparent-mass tensor",
            ));
        }
    }
    let efficiency = within(
        &format!("{p}.cluster_efficiency"),
        s.cluster_efficiency,
        f64::MIN_POSITIVE..=1.0,
        "must be within (0, 1]",
    )?;
    let mut canopies = Vec::with_capacity(n);
    let mut delays_s = Vec::with_capacity(n);
    for k in 0..n {
        let q = format!("{p}.canopies[{k}]");
        canopies.push(compile_stage(
            &q,
            &canopy_config(s, k),
            forebody_diameter_m,
        )?);
        let delay = s.canopies.get(k).map_or(0.0, |c| c.delay_s);
        delays_s.push(within(
            &format!("{q}.delay_s"),
            delay,
            0.0..=f64::MAX,
            "must be finite and >= 0",
        )?);
    }
    let area: f64 = canopies.iter().map(|c| c.ref_area_m2).sum();
    single.ref_area_m2 = area;
    single.mass_kg = canopies.iter().map(|c| c.mass_kg).sum();
    single.diameter_m = canopies
        .iter()
        .map(|c| c.diameter_m.powi(2))
        .sum::<f64>()
        .sqrt();
    if s.transverse_inertia_kgm2.is_none() {
        single.transverse_inertia_kgm2 = single.mass_kg * (0.35 * single.diameter_m).powi(2);
    }
    single.cluster = Some(Cluster {
        area_shares: canopies.iter().map(|c| c.ref_area_m2 / area).collect(),
        dp_cubed_m3: canopies.iter().map(|c| (0.7 * c.diameter_m).powi(3)).sum(),
        canopies,
        delays_s,
        efficiency,
        independent: s.cluster_model == ClusterModel::Independent,
    });
    Ok(())
}

/// `cluster_model = "independent"` is the 12-DOF's only (the others have one canopy body).
pub(super) fn check_model(p: &str, s: &StageConfig, model: ModelKind) -> CoreResult<()> {
    if s.cluster_model == ClusterModel::Independent && model != ModelKind::TwelveDof {
        let name = match model {
            ModelKind::NineDof => "9dof",
            _ => "3dof",
        };
        return Err(CoreError::value(
            format!("{p}.cluster_model"),
            "\"independent\"",
            format!(
                "applies only to model = \"12dof\" (this scenario's is \"{name}\", whose \
                 canopy is one body: use \"composite\")"
            ),
        ));
    }
    Ok(())
}

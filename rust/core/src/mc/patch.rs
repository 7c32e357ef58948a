//! Writing a value at a resolved path straight into a typed [`ScenarioConfig`], the typed
//! twin of writing it into the scenario document and deserialising the whole document again.
//!
//! [`Patch::patch`] walks the resolved steps (`Key` to a field, or to a field of a tagged
//! enum's current variant; `Index` to a list item) and deserialises the new value's JSON
//! into the field it ends on (`T::deserialize(&value)`). serde's derived deserialisers read
//! every field from its own part of the document, so the field gets the bits a whole-document
//! parse would give it. A step the scenario does not have (a missing item, an enum in another
//! variant, an unset option walked into) or a value the field's type refuses is `Err(Miss)`:
//! the caller then builds the sample from the document, which reports the error in its words.
//!
//! Every struct and variant is destructured without `..`, so a field added to the scenario
//! and not listed here is a compile error, never a silently missed path.

use serde::de::DeserializeOwned;
use serde_json::Value;

use super::path::PathStep;
use crate::config::{
    ActionConfig, ApparentMassConfig, AtmosphereConfig, CanopyMomentConfig,
    CanopyNormalForceConfig, ClusterCanopyConfig, ClusterModel, CpasPhaseConfig, DeploymentConfig,
    EarthConfig, EndConfig, EnvironmentConfig, EventConfig, FailureConfig, FailureMode,
    ForebodyAeroConfig, ForebodyConfig, GravityConfig, ImpactPoint, InflationConfig, ModelKind,
    ReefStageConfig, ReleaseConfig, RiserConfig, RollControlConfig, ScenarioConfig, StageConfig,
    TriggerConfig, TurbulenceConfig, TurbulenceKind, TurbulenceSeverity, WakeConfig, WindConfig,
    WindPerturbationConfig,
};

/// The path is not one this scenario has, or the value does not fit the field's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Miss;

pub(crate) type Patched = Result<(), Miss>;

/// A part of the scenario a value can be written into at a resolved path.
pub(crate) trait Patch {
    /// Writes `value` at `steps` below `self` (`steps` empty: `self` itself).
    fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched;
}

/// `*slot` = `value` deserialised as its type.
fn leaf<T: DeserializeOwned>(slot: &mut T, value: &Value) -> Patched {
    *slot = T::deserialize(value).map_err(|_| Miss)?;
    Ok(())
}

/// Types written whole: numbers, flags, names and the enums without fields.
macro_rules! patch_leaf {
    ($($ty:ty),* $(,)?) => {$(
        impl Patch for $ty {
            fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched {
                if steps.is_empty() {
                    leaf(self, value)
                } else {
                    Err(Miss)
                }
            }
        }
    )*};
}

patch_leaf!(
    f64,
    u64,
    usize,
    bool,
    String,
    ModelKind,
    TurbulenceKind,
    TurbulenceSeverity,
    ImpactPoint,
    ClusterModel,
    FailureMode,
);

impl<T: Patch + DeserializeOwned> Patch for Option<T> {
    /// An option is transparent in the document: its steps are its value's.
    fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched {
        match (steps.is_empty(), self) {
            (true, slot) => leaf(slot, value),
            (false, Some(inner)) => inner.patch(steps, value),
            (false, None) => Err(Miss),
        }
    }
}

impl<T: Patch + DeserializeOwned> Patch for Vec<T> {
    fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched {
        match steps.split_first() {
            None => leaf(self, value),
            Some((PathStep::Index(i), rest)) => self.get_mut(*i).ok_or(Miss)?.patch(rest, value),
            Some((PathStep::Key(_), _)) => Err(Miss),
        }
    }
}

/// A struct: the first step names one of its fields (every field listed, none renamed).
macro_rules! patch_struct {
    ($ty:ident { $($field:ident),* $(,)? }) => {
        impl Patch for $ty {
            fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched {
                let $ty { $($field),* } = self;
                match steps.split_first() {
                    Some((PathStep::Key(key), rest)) => match key.as_str() {
                        $(stringify!($field) => $field.patch(rest, value),)*
                        _ => Err(Miss),
                    },
                    _ => Err(Miss),
                }
            }
        }
    };
}

/// A tagged enum: the first step names a field of its current variant (its `kind` tag is
/// not a number, so never a target).
macro_rules! patch_enum {
    ($ty:ident { $($variant:ident { $($field:ident),* }),* $(,)? }) => {
        impl Patch for $ty {
            #[allow(unused_variables)]
            fn patch(&mut self, steps: &[PathStep], value: &Value) -> Patched {
                let Some((PathStep::Key(key), rest)) = steps.split_first() else {
                    return Err(Miss);
                };
                match self {
                    $($ty::$variant { $($field),* } => match key.as_str() {
                        $(stringify!($field) => $field.patch(rest, value),)*
                        _ => Err(Miss),
                    },)*
                }
            }
        }
    };
}

patch_struct!(ScenarioConfig {
    name,
    model,
    environment,
    forebody,
    stages,
    roll_control,
    release,
    events,
    end,
    failures,
});

patch_struct!(EnvironmentConfig {
    atmosphere,
    temperature_offset_k,
    ground_alt_msl_m,
    gravity,
    wind,
    wind_perturbation,
    turbulence,
    earth,
});

patch_enum!(AtmosphereConfig {
    Us76 {},
    Sounding {
        alt_m,
        temperature_k,
        pressure_pa,
        virtual_temperature_k,
        wind_alt_m,
        wind_north_mps,
        wind_east_mps,
        blend_depth_m,
        source
    },
});

patch_struct!(TurbulenceConfig {
    kind,
    severity,
    wind_speed_20ft_mps,
    seed,
    realization,
    vertical,
});

patch_enum!(EarthConfig {
    Flat {},
    Wgs84 {},
    Spherical {
        radius_m,
        mu_m3_s2,
        rotation_rps
    },
});

patch_enum!(GravityConfig {
    Constant { g_mps2 },
    InverseSquare { mu_m3_s2, radius_m },
});

patch_struct!(WindConfig {
    alt_m,
    north_mps,
    east_mps,
    speed_scale,
    direction_offset_deg,
});

patch_struct!(WindPerturbationConfig {
    speed_mps,
    toward_deg
});

patch_struct!(ForebodyConfig {
    structure_mass_kg,
    ixx_kgm2,
    iyy_kgm2,
    izz_kgm2,
    length_m,
    diameter_m,
    ref_area_m2,
    ref_length_m,
    cm_to_base_m,
    cg_offset_y_m,
    cg_offset_z_m,
    aero,
});

patch_enum!(ForebodyAeroConfig {
    TotalAlpha {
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
        cm_scale
    },
    AlphaBeta {
        alpha_deg,
        beta_deg,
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
        cn_yaw_scale
    },
    AlphaPhi {
        alpha_t_deg,
        phi_a_deg,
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
        cn_yaw_scale
    },
});

patch_enum!(CanopyNormalForceConfig {
    Axisymmetric { cn_alpha_per_rad },
    Lifting {
        cn_alpha_per_rad,
        trim_alpha_deg,
        cy_beta_per_rad
    },
});

patch_enum!(InflationConfig {
    Shape {
        fill_constant,
        tau,
        fraction
    },
    Time { t_s, fraction },
    Cpas {
        fill_distance,
        expopen,
        overinflation,
        ramp_down_s
    },
});

patch_struct!(WakeConfig { x_over_d, q_ratio });

patch_struct!(CanopyMomentConfig {
    alpha_deg,
    cm,
    cmq_per_rad
});

patch_struct!(ApparentMassConfig {
    axial_coeff,
    normal_coeff,
    rotational_coeff,
});

patch_struct!(CpasPhaseConfig {
    fill_distance,
    expopen,
    overinflation,
    ramp_down_s,
});

patch_struct!(ReefStageConfig {
    fraction,
    disreef_after_s,
    cpas
});

patch_struct!(RiserConfig {
    ea_n,
    damping_ratio
});

patch_struct!(DeploymentConfig {
    pack_cds_m2,
    lines_ea_n,
    lines_damping_ratio,
});

patch_struct!(StageConfig {
    name,
    diameter_m,
    ref_area_m2,
    mass_kg,
    roll_inertia_kgm2,
    transverse_inertia_kgm2,
    riser_length_m,
    ct_mach,
    ct,
    ct_scale,
    normal_force,
    torsion_stiffness_nm_per_rad,
    torsion_damping_nms_per_rad,
    inflation,
    reefing,
    added_mass_coeff,
    aero_moment,
    apparent_mass,
    riser,
    wake,
    rated_strength_n,
    design_factor,
    deployment,
    count,
    cluster_efficiency,
    canopies,
    cluster_model,
});

patch_struct!(ClusterCanopyConfig {
    diameter_m,
    ref_area_m2,
    mass_kg,
    inflation,
    reefing,
    delay_s,
    riser_length_m,
    riser_ea_n,
    riser_damping_ratio,
});

patch_struct!(RollControlConfig {
    kp_nm_per_rad,
    kd_nms_per_rad,
    max_moment_nm,
    bank_cmd_deg,
    active_at_release,
});

patch_struct!(ReleaseConfig {
    alt_m,
    mach,
    speed_mps,
    flight_path_deg,
    heading_deg,
    alpha_deg,
    beta_deg,
    roll_deg,
    p_dps,
    q_dps,
    r_dps,
    downrange_m,
    crossrange_m,
    lat_deg,
    lon_deg,
    body_state,
});

patch_struct!(EventConfig {
    name,
    trigger,
    action
});

patch_enum!(TriggerConfig {
    Time { t_s },
    AfterEvent { event, dt_s },
    AltitudeBelow { alt_m },
    AltitudeAbove { alt_m },
    DynamicPressureBelow { q_pa },
    DynamicPressureAbove { q_pa },
    SpeedBelow { speed_mps },
    SpeedAbove { speed_mps },
});

patch_enum!(ActionConfig {
    LineStretch { stage },
    Deploy { stage },
    Release { stage },
    Disreef { stage },
    RollControlOn {},
    RollControlOff {},
});

patch_struct!(EndConfig {
    t_max_s,
    impact_point,
    max_canopy_swing_deg,
    max_canopy_alpha_deg,
    max_steps,
    energy_tolerance,
});

patch_struct!(FailureConfig {
    mode,
    stage,
    canopy,
    fraction,
    t_s
});

//! The vehicle in the scenario document: `[forebody]` (mass properties, aerodynamic tables),
//! `[[stages]]` (each parachute: force coefficients, inflation, reefing, riser) and
//! `[roll_control]`.

use chutesim_derive::Patch;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::one;

/// Forebody aerodynamic tables, by `kind`: `total_alpha` (the default when `kind` is absent:
/// an axisymmetric body, tables [alpha_total][mach] in the plane of total angle of attack),
/// `alpha_beta` or `alpha_phi` (any body: the six body-axis coefficients over two incidence
/// angles and Mach, [angle 1][angle 2][mach]). Body-axis forces are q S (-ca, cy, -cn) (axial
/// toward -x_F, side toward +y_F, normal toward -z_F) and moments q S d (cl_roll, cm, cn_yaw)
/// about the aerodynamic reference point, right-handed about x_F, y_F, z_F.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[schemars(transform = super::forebody_aero::kind_optional_for_total_alpha)]
pub enum ForebodyAeroConfig {
    /// Axisymmetric body: rows are total angle of attack (deg, 0..180), columns Mach.
    TotalAlpha {
        alpha_deg: Vec<f64>,
        mach: Vec<f64>,
        /// Axial force coefficient (positive pushes toward -x_F), [alpha][mach].
        ca: Vec<Vec<f64>>,
        /// Normal force coefficient in the plane of total angle of attack, [alpha][mach].
        cn: Vec<Vec<f64>>,
        /// Pitching moment about the CM in that plane (negative restores), [alpha][mach].
        cm: Vec<Vec<f64>>,
        /// Pitch/yaw damping Cmq + Cmalphadot on q*d/(2V), per rad.
        #[serde(default)]
        cmq_per_rad: f64,
        /// Roll damping Clp on p*d/(2V), per rad.
        #[serde(default)]
        clp_per_rad: f64,
        /// Yaw damping Cnr on r*d/(2V), per rad, when it differs from pitch (non-axisymmetric
        /// bodies); none means `cmq_per_rad`.
        #[serde(default)]
        cnr_per_rad: Option<f64>,
        #[serde(default = "one")]
        ca_scale: f64,
        #[serde(default = "one")]
        cn_scale: f64,
        #[serde(default = "one")]
        cm_scale: f64,
    },
    /// Body-axis tables [alpha][beta][mach]: alpha = atan2(w, u) in [-180, 180] deg, beta =
    /// asin(v / V) in [-90, 90] deg, of the air-relative velocity (u, v, w) in F axes.
    AlphaBeta {
        alpha_deg: Vec<f64>,
        beta_deg: Vec<f64>,
        mach: Vec<f64>,
        /// Axial force coefficient, positive toward -x_F.
        ca: Vec<Vec<Vec<f64>>>,
        /// Side force coefficient, positive toward +y_F.
        cy: Vec<Vec<Vec<f64>>>,
        /// Normal force coefficient, positive toward -z_F.
        cn: Vec<Vec<Vec<f64>>>,
        /// Rolling moment coefficient about +x_F.
        cl_roll: Vec<Vec<Vec<f64>>>,
        /// Pitching moment coefficient about +y_F (nose up).
        cm: Vec<Vec<Vec<f64>>>,
        /// Yawing moment coefficient about +z_F (nose right).
        cn_yaw: Vec<Vec<Vec<f64>>>,
        /// Pitch damping Cmq + Cmalphadot on q*d/(2V), per rad.
        #[serde(default)]
        cmq_per_rad: f64,
        /// Roll damping Clp on p*d/(2V), per rad.
        #[serde(default)]
        clp_per_rad: f64,
        /// Yaw damping Cnr on r*d/(2V), per rad; none means `cmq_per_rad`.
        #[serde(default)]
        cnr_per_rad: Option<f64>,
        #[serde(default = "one")]
        ca_scale: f64,
        #[serde(default = "one")]
        cy_scale: f64,
        #[serde(default = "one")]
        cn_scale: f64,
        #[serde(default = "one")]
        cl_roll_scale: f64,
        #[serde(default = "one")]
        cm_scale: f64,
        #[serde(default = "one")]
        cn_yaw_scale: f64,
    },
    /// Body-axis tables [alpha_t][phi_a][mach]: alpha_t = acos(u / V) in [0, 180] deg, the
    /// aerodynamic roll phi_a = atan2(v, w) in [-180, 180] deg (0: the wind from below, in
    /// the x-z plane with w > 0; 90: from the +y_F side).
    AlphaPhi {
        alpha_t_deg: Vec<f64>,
        phi_a_deg: Vec<f64>,
        mach: Vec<f64>,
        /// Axial force coefficient, positive toward -x_F.
        ca: Vec<Vec<Vec<f64>>>,
        /// Side force coefficient, positive toward +y_F.
        cy: Vec<Vec<Vec<f64>>>,
        /// Normal force coefficient, positive toward -z_F.
        cn: Vec<Vec<Vec<f64>>>,
        /// Rolling moment coefficient about +x_F.
        cl_roll: Vec<Vec<Vec<f64>>>,
        /// Pitching moment coefficient about +y_F (nose up).
        cm: Vec<Vec<Vec<f64>>>,
        /// Yawing moment coefficient about +z_F (nose right).
        cn_yaw: Vec<Vec<Vec<f64>>>,
        /// Pitch damping Cmq + Cmalphadot on q*d/(2V), per rad.
        #[serde(default)]
        cmq_per_rad: f64,
        /// Roll damping Clp on p*d/(2V), per rad.
        #[serde(default)]
        clp_per_rad: f64,
        /// Yaw damping Cnr on r*d/(2V), per rad; none means `cmq_per_rad`.
        #[serde(default)]
        cnr_per_rad: Option<f64>,
        #[serde(default = "one")]
        ca_scale: f64,
        #[serde(default = "one")]
        cy_scale: f64,
        #[serde(default = "one")]
        cn_scale: f64,
        #[serde(default = "one")]
        cl_roll_scale: f64,
        #[serde(default = "one")]
        cm_scale: f64,
        #[serde(default = "one")]
        cn_yaw_scale: f64,
    },
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct ForebodyConfig {
    /// Mass without the packed canopies (each stage's `mass_kg` rides in the forebody until its
    /// line stretch).
    pub structure_mass_kg: f64,
    pub ixx_kgm2: f64,
    pub iyy_kgm2: f64,
    pub izz_kgm2: f64,
    pub length_m: f64,
    pub diameter_m: f64,
    pub ref_area_m2: f64,
    pub ref_length_m: f64,
    /// Distance from the CM to the centre of the base (the riser attachment), X-bar.
    pub cm_to_base_m: f64,
    /// Lateral CG offset (y_F, z_F) from the axis, a dispersion handle.
    #[serde(default)]
    pub cg_offset_y_m: f64,
    #[serde(default)]
    pub cg_offset_z_m: f64,
    /// The aerodynamic tables; a table without `kind` is `total_alpha` (files written before
    /// the kinds existed read unchanged).
    #[serde(deserialize_with = "super::forebody_aero::with_default_kind")]
    pub aero: ForebodyAeroConfig,
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CanopyNormalForceConfig {
    /// Axisymmetric canopy: normal force CN_alpha*alpha_P in the plane of total angle of attack,
    /// restoring toward trailing.
    Axisymmetric { cn_alpha_per_rad: f64 },
    /// Lifting (gliding) canopy: in its lift plane it trims with its axis `trim_alpha_deg` below
    /// its relative wind; out of plane a side force restores toward trailing.
    Lifting {
        cn_alpha_per_rad: f64,
        trim_alpha_deg: f64,
        cy_beta_per_rad: f64,
    },
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum InflationConfig {
    /// Normalised drag-area shape over tau = (t - t_ls)/t_fill, t_fill = n*D0/V at line stretch.
    Shape {
        fill_constant: f64,
        tau: Vec<f64>,
        fraction: Vec<f64>,
    },
    /// Measured history of CdS(t)/CdS_full over time since line stretch.
    Time { t_s: Vec<f64>, fraction: Vec<f64> },
    /// The CPAS inflation law, each phase (line stretch to the first reefed stage, every
    /// disreef) alike: from its drag area at the phase start CdS_i the drag area grows as
    /// CdS_i + (CdS_f - CdS_i) ((t - t_i)/t_f)^expopen, t_f = n D0 / V_i, through the phase's
    /// CdS_f at t_f on to `overinflation` * CdS_f, then falls linearly back to CdS_f over
    /// `ramp_down_s` (docs/model.md §7.1).
    Cpas {
        /// Fill distance n (fill constant) in nominal diameters: t_f = n D0 / V_i.
        fill_distance: f64,
        /// Exponent of the drag-area growth over t / t_f (> 0).
        expopen: f64,
        /// Overinflation factor C_k >= 1: the peak drag area over the phase's own.
        overinflation: f64,
        /// Time t_k of the linear fall from the peak to the phase's drag area, s (>= 0).
        ramp_down_s: f64,
    },
}

/// The forebody's wake on the canopy: the canopy's dynamic pressure over the free stream's
/// at trailing distances x (forebody base to canopy CM) over the forebody diameter d.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct WakeConfig {
    pub x_over_d: Vec<f64>,
    /// q_canopy / q_free-stream at each x_over_d (linear between, clamped beyond).
    pub q_ratio: Vec<f64>,
}

/// The canopy's aerodynamic moment about its CM (12-DOF only; docs/model.md §12.1): a
/// pitching-moment table Cm(alpha) on q S0 D0 (times the inflated fraction, as the forces)
/// and the pitch/yaw damping Cmq on q S0 D0 per rad of omega D0 / (2 V).
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct CanopyMomentConfig {
    /// The canopy's angle of attack, deg, strictly increasing (the total angle in [0, 180]
    /// for an axisymmetric canopy; the in-plane angle alpha_z in [-180, 180] for a lifting
    /// one); linear between, clamped beyond.
    pub alpha_deg: Vec<f64>,
    /// Pitching-moment coefficient at each alpha_deg, positive nose up (turning x_C away
    /// from the relative wind: > 0 beyond a trim point is unstable).
    pub cm: Vec<f64>,
    /// Damping derivative Cmq = Cnr (< 0 damps), per rad.
    #[serde(default)]
    pub cmq_per_rad: f64,
}

/// The canopy's apparent (added) air mass as a tensor (12-DOF only; docs/model.md §12.2,
/// Lissaman & Brown 1993): axial and normal apparent masses on rho V, the transverse apparent
/// inertia on rho V (D_p/2)^2, with V = (pi/6) D_p^3 f^1.5 the inflated volume (D_p = 0.7 D0,
/// f the drag-area fraction) and the growth's momentum term d(A v)/dt.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct ApparentMassConfig {
    /// Apparent mass along the canopy axis x_C over rho V.
    pub axial_coeff: f64,
    /// Apparent mass across the axis (y_C and z_C) over rho V.
    pub normal_coeff: f64,
    /// Apparent inertia about y_C and z_C over rho V (D_p/2)^2 f (none about the axis).
    #[serde(default)]
    pub rotational_coeff: f64,
}

/// The CPAS law's parameters for one phase (`reefing[k].cpas`): as `inflation`'s.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct CpasPhaseConfig {
    pub fill_distance: f64,
    pub expopen: f64,
    pub overinflation: f64,
    pub ramp_down_s: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct ReefStageConfig {
    /// Drag-area fraction of the full canopy held by this reefing stage.
    pub fraction: f64,
    /// Time after line stretch at which this stage disreefs; none means an explicit `disreef` event.
    #[serde(default)]
    pub disreef_after_s: Option<f64>,
    /// The CPAS parameters of the fill into this reefed stage (only for an `inflation` of
    /// kind `cpas`); none: the stage's `inflation` parameters.
    #[serde(default)]
    pub cpas: Option<CpasPhaseConfig>,
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct RiserConfig {
    /// Axial stiffness EA of the riser and suspension lines, N (strain 1 doubles the length).
    #[serde(default = "default_riser_ea")]
    pub ea_n: f64,
    /// Damping ratio of the riser's axial mode (two-body reduced mass).
    #[serde(default = "default_riser_zeta")]
    pub damping_ratio: f64,
}

impl Default for RiserConfig {
    fn default() -> Self {
        RiserConfig {
            ea_n: default_riser_ea(),
            damping_ratio: default_riser_zeta(),
        }
    }
}

serde_defaults! {
    default_riser_ea: f64 = 2.0e6;
    default_riser_zeta: f64 = 0.2;
}

/// A deployment flown from the forebody (`deploy` action): the pack leaves the base and
/// decelerates on its own drag area; the lines pay out with no tension until their length
/// (`riser_length_m`) is reached, then they are a spring-damper of `lines_ea_n`,
/// `lines_damping_ratio` (in place of `riser`), and the snatch force follows (docs/model.md
/// §5.4).
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct DeploymentConfig {
    /// Drag area CdS of the pack in flight, pilot chute included, m^2.
    pub pack_cds_m2: f64,
    /// Axial stiffness EA of the lines (and riser) from line stretch on, N.
    pub lines_ea_n: f64,
    /// Damping ratio of the lines' axial mode (two-body reduced mass).
    #[serde(default = "default_riser_zeta")]
    pub lines_damping_ratio: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct StageConfig {
    pub name: String,
    /// Nominal diameter D0 (for the fill time) and reference area S0 of CT and CN.
    pub diameter_m: f64,
    pub ref_area_m2: f64,
    /// Canopy mass: packed in the forebody until line stretch, then the canopy body's mass.
    pub mass_kg: f64,
    /// Canopy roll inertia about its axis.
    pub roll_inertia_kgm2: f64,
    /// Transverse inertia of the canopy about its own CM (12-DOF only; the 9-DOF canopy is a
    /// point mass for pitch and yaw).
    #[serde(default)]
    pub transverse_inertia_kgm2: Option<f64>,
    /// Distance l from the forebody base to the canopy CM.
    pub riser_length_m: f64,
    /// Tangential (axial) force coefficient vs Mach.
    pub ct_mach: Vec<f64>,
    pub ct: Vec<f64>,
    #[serde(default = "one")]
    pub ct_scale: f64,
    pub normal_force: CanopyNormalForceConfig,
    /// Riser torsion on the relative roll xi (0 for a swivel).
    #[serde(default)]
    pub torsion_stiffness_nm_per_rad: f64,
    #[serde(default)]
    pub torsion_damping_nms_per_rad: f64,
    pub inflation: InflationConfig,
    #[serde(default)]
    pub reefing: Vec<ReefStageConfig>,
    /// Apparent (added) air mass as a fraction of rho * (pi/6) * D_p^3 of the inflated canopy
    /// (D_p = 0.7*D0 projected); 0 = off.
    #[serde(default)]
    pub added_mass_coeff: f64,
    /// The canopy's aerodynamic moment (12-DOF only); none: no moment.
    #[serde(default)]
    pub aero_moment: Option<CanopyMomentConfig>,
    /// The apparent-mass tensor (12-DOF only, excludes `added_mass_coeff` > 0); none: off.
    #[serde(default)]
    pub apparent_mass: Option<ApparentMassConfig>,
    #[serde(default)]
    pub riser: RiserConfig,
    /// The forebody's wake on this canopy; none: the free stream's dynamic pressure.
    #[serde(default)]
    pub wake: Option<WakeConfig>,
    /// Rated (breaking) strength of the riser and suspension lines, N; none: no structural
    /// margin is computed.
    #[serde(default)]
    pub rated_strength_n: Option<f64>,
    /// Design factor on the peak riser force (Knacke 1992, 1.5 to 2.0): margin of safety =
    /// rated_strength_n / (design_factor * peak riser force) - 1.
    #[serde(default = "default_design_factor")]
    pub design_factor: f64,
    /// The deployment of the pack before line stretch (`deploy` action); none: the canopy
    /// appears at a `line_stretch` action.
    #[serde(default)]
    pub deployment: Option<DeploymentConfig>,
    /// A cluster of this many identical canopies (each one as this entry describes it); none:
    /// one canopy, or as many as `canopies` lists. At most `MAX_CANOPIES` (4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// The cluster's drag area over the sum of its canopies' (their crowding), in (0, 1]; only
    /// for a cluster (`count` or `canopies`).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub cluster_efficiency: f64,
    /// The canopies of a cluster, each this entry with its own overrides; empty: `count`
    /// identical canopies (or a single canopy).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub canopies: Vec<ClusterCanopyConfig>,
    /// How the 12-DOF flies a cluster: `composite` (default), one canopy body of the
    /// canopies' summed drag area on one riser; `independent`, each canopy its own rigid body
    /// on its own riser from the forebody's attachment point (docs/systems.md, "Clusters";
    /// 12-DOF only).
    #[serde(default, skip_serializing_if = "ClusterModel::is_composite")]
    pub cluster_model: ClusterModel,
}

/// How the 12-DOF flies a cluster stage (`stages[k].cluster_model`).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Eq, Default, Patch)]
#[serde(rename_all = "snake_case")]
pub enum ClusterModel {
    /// One composite canopy: drag area eta sum CT S0_k f_k(t), one riser (every model).
    #[default]
    Composite,
    /// Each canopy its own rigid body on its own elastic riser (12-DOF only).
    Independent,
}

impl ClusterModel {
    /// Whether this is the default (`composite`; it is then not written out).
    pub fn is_composite(&self) -> bool {
        *self == ClusterModel::Composite
    }
}

impl StageConfig {
    /// The number of canopies of a cluster stage (`canopies`' length, else `count`); none for
    /// a single canopy (neither given).
    pub fn cluster_size(&self) -> Option<usize> {
        if self.canopies.is_empty() {
            self.count
        } else {
            Some(self.canopies.len())
        }
    }
}

/// Whether a defaulted-to-one field is at its default (it is then not written out).
fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// One canopy of a cluster (`[[stages.canopies]]`): the stage's own values, except those it
/// gives. The rest of the stage (force coefficients, riser, inertia, wake, strength) is the
/// cluster's as a whole.
#[derive(Clone, Debug, Default, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct ClusterCanopyConfig {
    /// Nominal diameter D0 (fill time, added mass); none: the stage's.
    #[serde(default)]
    pub diameter_m: Option<f64>,
    /// Reference area S0 of this canopy's CT and CN; none: the stage's.
    #[serde(default)]
    pub ref_area_m2: Option<f64>,
    /// This canopy's mass; none: the stage's.
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// This canopy's inflation; none: the stage's.
    #[serde(default)]
    pub inflation: Option<InflationConfig>,
    /// This canopy's reefing (its timers from its own line stretch); none: the stage's.
    #[serde(default)]
    pub reefing: Option<Vec<ReefStageConfig>>,
    /// A lagging canopy: its line stretch (the start of its inflation) this long after the
    /// stage's, s (>= 0).
    #[serde(default)]
    pub delay_s: f64,
    /// This canopy's riser: base to its CM, its EA and damping ratio (`cluster_model =
    /// "independent"` only); none: the stage's `riser_length_m` and `riser`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub riser_length_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub riser_ea_n: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub riser_damping_ratio: Option<f64>,
}

serde_defaults! {
    default_design_factor: f64 = 1.5;
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct RollControlConfig {
    #[serde(default = "default_kp")]
    pub kp_nm_per_rad: f64,
    #[serde(default = "default_kd")]
    pub kd_nms_per_rad: f64,
    #[serde(default = "default_max_moment")]
    pub max_moment_nm: f64,
    /// Commanded bank of the forebody about its x axis from the local vertical plane
    /// (`frames::bank_from_dcm_nf`: 0 = lift plane vertical, lift up), deg.
    #[serde(default)]
    pub bank_cmd_deg: f64,
    /// Active at release (later windows by `roll_control_on` / `roll_control_off` events).
    #[serde(default)]
    pub active_at_release: bool,
}

impl Default for RollControlConfig {
    fn default() -> Self {
        RollControlConfig {
            kp_nm_per_rad: default_kp(),
            kd_nms_per_rad: default_kd(),
            max_moment_nm: default_max_moment(),
            bank_cmd_deg: 0.0,
            active_at_release: false,
        }
    }
}

serde_defaults! {
    default_kp: f64 = 2000.0;
    default_kd: f64 = 400.0;
    default_max_moment: f64 = 600.0;
}

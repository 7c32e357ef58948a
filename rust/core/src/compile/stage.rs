//! The compiled parachute stages (canopy force coefficients, inflation, reefing, risers)
//! and the rules that check each `[[stages]]` entry.

use super::canopy_aero::{compile_apparent_mass, compile_moment, ApparentMass, CanopyMoment};
use super::cpas::{compile_cpas, Cpas};
use super::wake::{compile_wake, Wake};
use super::{at, table_entry};
use crate::config::{
    CanopyNormalForceConfig, DeploymentConfig, InflationConfig, ReefStageConfig, StageConfig,
};
use crate::dynamics::deployment::Deployment;
use crate::error::{finite, non_negative, positive, within, CoreError, CoreResult};
use crate::physics::tables::{check_grid_field, check_len_field, Table1};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CanopyNormalForce {
    Axisymmetric {
        cn_alpha_per_rad: f64,
    },
    /// Trim angle stored as the canopy-axis pitch angle in P axes (negative: axis below the wind).
    Lifting {
        cn_alpha_per_rad: f64,
        trim_alpha_rad: f64,
        cy_beta_per_rad: f64,
    },
}

#[derive(Clone, Debug)]
pub enum InflationShape {
    /// Over tau = dt / t_fill with t_fill = n * D0 / V at the start of the phase.
    Tau { fill_constant: f64, shape: Table1 },
    /// Over time since the start of the phase, s.
    Time { shape: Table1 },
    /// The CPAS law (power-law fill, overinflation, linear ramp down), `compile::cpas`.
    Cpas(Cpas),
}

impl InflationShape {
    /// Normalised growth s in the phase begun `dt_s` ago (t_fill only used for `Tau`).
    #[inline]
    pub fn progress(&self, dt_s: f64, t_fill_s: f64) -> f64 {
        match self {
            InflationShape::Tau { shape, .. } => shape.eval(dt_s / t_fill_s),
            InflationShape::Time { shape } => shape.eval(dt_s),
            // Not a normalised growth: `CanopyMode::fraction` evaluates the law itself.
            InflationShape::Cpas(_) => 1.0,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReefStage {
    pub fraction: f64,
    pub disreef_after_s: Option<f64>,
    /// The CPAS law of the fill into this stage, if it overrides the stage's.
    pub cpas: Option<Cpas>,
}

#[derive(Clone, Debug)]
pub struct StageModel {
    pub name: String,
    pub diameter_m: f64,
    pub ref_area_m2: f64,
    pub mass_kg: f64,
    pub roll_inertia_kgm2: f64,
    pub transverse_inertia_kgm2: f64,
    pub riser_length_m: f64,
    pub ct: Table1,
    pub normal_force: CanopyNormalForce,
    pub torsion_stiffness: f64,
    pub torsion_damping: f64,
    pub inflation: InflationShape,
    pub reefing: Vec<ReefStage>,
    pub added_mass_coeff: f64,
    /// The canopy's aerodynamic moment (12-DOF; none: no moment).
    pub aero_moment: Option<CanopyMoment>,
    /// The apparent-mass tensor (12-DOF; none: off).
    pub apparent_mass: Option<ApparentMass>,
    pub riser_ea_n: f64,
    pub riser_damping_ratio: f64,
    /// The forebody's wake on the canopy (none: the free stream).
    pub wake: Option<Wake>,
    /// Rated riser strength, N (None: no margin), and the design factor on the peak force.
    pub rated_strength_n: Option<f64>,
    pub design_factor: f64,
    /// The pack's deployment before line stretch (`deploy`), if modelled.
    pub deployment: Option<Deployment>,
    /// The largest drag-area fraction the canopy reaches: infinite unless the scenario's
    /// failures say it fails to inflate (`fail_to_inflate`, set by `Model::compile`).
    pub max_fraction: f64,
    /// A cluster's canopies (`count`, `canopies`; none: a single canopy). The fields above are
    /// then the composite canopy's (`compile::cluster`).
    pub cluster: Option<super::cluster::Cluster>,
}

impl StageModel {
    /// Fill time of phase `phase` starting at air speed `speed_mps` (Knacke: t_f = n D0 / V).
    pub fn fill_time_s(&self, phase: usize, speed_mps: f64) -> f64 {
        match &self.inflation {
            InflationShape::Tau { fill_constant, .. } => {
                fill_constant * self.diameter_m / speed_mps.max(1.0)
            }
            InflationShape::Cpas(_) => {
                self.cpas_law(phase).map_or(1.0, |c| c.fill_distance) * self.diameter_m
                    / speed_mps.max(1.0)
            }
            InflationShape::Time { .. } => 1.0,
        }
    }
    /// The CPAS law of phase `phase`: its reefed stage's override, else the stage's (none if
    /// the inflation is not of kind `cpas`).
    #[inline]
    pub fn cpas_law(&self, phase: usize) -> Option<&Cpas> {
        let InflationShape::Cpas(law) = &self.inflation else {
            return None;
        };
        Some(
            self.reefing
                .get(phase)
                .and_then(|r| r.cpas.as_ref())
                .unwrap_or(law),
        )
    }
    /// The canopy's dynamic pressure over the free stream's at trailing distance `x_m`
    /// (forebody base to canopy CM): 1 without a wake.
    #[inline(always)]
    pub fn wake_q_ratio(&self, x_m: f64) -> f64 {
        self.wake.as_ref().map_or(1.0, |w| w.q_ratio(x_m))
    }
    /// Drag-area fraction targeted by inflation phase `phase` (the reefed stages, then full).
    pub fn phase_target(&self, phase: usize) -> f64 {
        self.reefing.get(phase).map_or(1.0, |r| r.fraction)
    }
}

/// Stage `s` at path `p`, behind a forebody of diameter `forebody_diameter_m` (its wake's
/// length unit).
pub(crate) fn compile_stage(
    p: &str,
    s: &StageConfig,
    forebody_diameter_m: f64,
) -> CoreResult<StageModel> {
    let f = |name: &str| format!("{p}.{name}");
    let ct_scale = at(p, "ct_scale", |n| finite(n, s.ct_scale))?;
    if ct_scale < 0.0 {
        return Err(CoreError::value(f("ct_scale"), ct_scale, "must be >= 0"));
    }
    if let Some((i, v)) = s.ct.iter().enumerate().find(|(_, v)| **v < 0.0) {
        return Err(table_entry(format!("{p}.ct[{i}]"), v, "CT must be >= 0"));
    }
    at(p, "ct_mach", |n| check_grid_field(n, &s.ct_mach))?;
    at(p, "ct", |n| {
        check_len_field(n, s.ct.len(), "ct_mach", s.ct_mach.len())
    })?;
    let ct = at(p, "ct", |n| Table1::new(n, s.ct_mach.clone(), s.ct.clone()))?.scaled(ct_scale);
    let normal_force = compile_normal_force(p, &s.normal_force)?;
    let inflation = compile_inflation(p, &s.inflation)?;
    let reefing = compile_reefing(p, &s.reefing, matches!(inflation, InflationShape::Cpas(_)))?;
    let mass = at(p, "mass_kg", |n| positive(n, s.mass_kg))?;
    let diameter = at(p, "diameter_m", |n| positive(n, s.diameter_m))?;
    let transverse = match s.transverse_inertia_kgm2 {
        Some(v) => at(p, "transverse_inertia_kgm2", |n| positive(n, v))?,
        // A thin hemispherical shell of the inflated canopy's size, a reasonable default.
        None => mass * (0.35 * diameter).powi(2),
    };
    Ok(StageModel {
        name: s.name.clone(),
        diameter_m: diameter,
        ref_area_m2: at(p, "ref_area_m2", |n| positive(n, s.ref_area_m2))?,
        mass_kg: mass,
        roll_inertia_kgm2: at(p, "roll_inertia_kgm2", |n| positive(n, s.roll_inertia_kgm2))?,
        transverse_inertia_kgm2: transverse,
        riser_length_m: at(p, "riser_length_m", |n| positive(n, s.riser_length_m))?,
        ct,
        normal_force,
        torsion_stiffness: at(p, "torsion_stiffness_nm_per_rad", |n| {
            non_negative(n, s.torsion_stiffness_nm_per_rad)
        })?,
        torsion_damping: at(p, "torsion_damping_nms_per_rad", |n| {
            non_negative(n, s.torsion_damping_nms_per_rad)
        })?,
        inflation,
        reefing,
        added_mass_coeff: at(p, "added_mass_coeff", |n| {
            non_negative(n, s.added_mass_coeff)
        })?,
        aero_moment: s
            .aero_moment
            .as_ref()
            .map(|c| {
                let axisymmetric = matches!(normal_force, CanopyNormalForce::Axisymmetric { .. });
                compile_moment(p, c, axisymmetric)
            })
            .transpose()?,
        apparent_mass: s
            .apparent_mass
            .as_ref()
            .map(|c| compile_apparent_mass(p, c))
            .transpose()?,
        riser_ea_n: at(p, "riser.ea_n", |n| positive(n, s.riser.ea_n))?,
        riser_damping_ratio: at(p, "riser.damping_ratio", |n| {
            non_negative(n, s.riser.damping_ratio)
        })?,
        wake: s
            .wake
            .as_ref()
            .map(|w| compile_wake(&f("wake"), w, forebody_diameter_m))
            .transpose()?,
        rated_strength_n: match s.rated_strength_n {
            Some(v) => Some(at(p, "rated_strength_n", |n| positive(n, v))?),
            None => None,
        },
        design_factor: at(p, "design_factor", |n| {
            within(
                n,
                s.design_factor,
                1.0..=f64::MAX,
                "must be finite and >= 1",
            )
        })?,
        deployment: s
            .deployment
            .as_ref()
            .map(|d| compile_deployment(&f("deployment"), d))
            .transpose()?,
        max_fraction: f64::INFINITY,
        cluster: None,
    })
    .and_then(|mut st| {
        super::cluster::compile_cluster(p, s, forebody_diameter_m, &mut st)?;
        Ok(st)
    })
}

/// The deployment at path `p`: a positive pack drag area and line stiffness, a damping ratio
/// >= 0.
fn compile_deployment(p: &str, d: &DeploymentConfig) -> CoreResult<Deployment> {
    Ok(Deployment {
        pack_cds_m2: at(p, "pack_cds_m2", |n| positive(n, d.pack_cds_m2))?,
        lines_ea_n: at(p, "lines_ea_n", |n| positive(n, d.lines_ea_n))?,
        lines_damping_ratio: at(p, "lines_damping_ratio", |n| {
            non_negative(n, d.lines_damping_ratio)
        })?,
    })
}

/// The canopy's normal-force model of stage `p`.
fn compile_normal_force(p: &str, nf: &CanopyNormalForceConfig) -> CoreResult<CanopyNormalForce> {
    Ok(match *nf {
        CanopyNormalForceConfig::Axisymmetric { cn_alpha_per_rad } => {
            CanopyNormalForce::Axisymmetric {
                cn_alpha_per_rad: at(p, "normal_force.cn_alpha_per_rad", |n| {
                    non_negative(n, cn_alpha_per_rad)
                })?,
            }
        }
        CanopyNormalForceConfig::Lifting {
            cn_alpha_per_rad,
            trim_alpha_deg,
            cy_beta_per_rad,
        } => {
            let trim = at(p, "normal_force.trim_alpha_deg", |n| {
                within(
                    n,
                    trim_alpha_deg,
                    -80.0..=80.0,
                    "must be within [-80, 80] deg",
                )
            })?;
            CanopyNormalForce::Lifting {
                cn_alpha_per_rad: at(p, "normal_force.cn_alpha_per_rad", |n| {
                    non_negative(n, cn_alpha_per_rad)
                })?,
                trim_alpha_rad: -trim.to_radians(),
                cy_beta_per_rad: at(p, "normal_force.cy_beta_per_rad", |n| {
                    non_negative(n, cy_beta_per_rad)
                })?,
            }
        }
    })
}

/// The inflation history of stage `p`.
fn compile_inflation(p: &str, inflation: &InflationConfig) -> CoreResult<InflationShape> {
    let f = |name: &str| format!("{p}.{name}");
    Ok(match inflation {
        InflationConfig::Shape {
            fill_constant,
            tau,
            fraction,
        } => InflationShape::Tau {
            fill_constant: at(p, "inflation.fill_constant", |n| {
                positive(n, *fill_constant)
            })?,
            shape: {
                at(p, "inflation.tau", |n| check_grid_field(n, tau))?;
                at(p, "inflation.fraction", |n| {
                    check_len_field(n, fraction.len(), "tau", tau.len())
                })?;
                at(p, "inflation", |n| fraction_table(n, "tau", tau, fraction))?
            },
        },
        InflationConfig::Time { t_s, fraction } => InflationShape::Time {
            shape: {
                at(p, "inflation.t_s", |n| check_grid_field(n, t_s))?;
                at(p, "inflation.fraction", |n| {
                    check_len_field(n, fraction.len(), "t_s", t_s.len())
                })?;
                at(p, "inflation", |n| fraction_table(n, "t_s", t_s, fraction))?
            },
        },
        InflationConfig::Cpas {
            fill_distance,
            expopen,
            overinflation,
            ramp_down_s,
        } => InflationShape::Cpas(compile_cpas(
            &f("inflation"),
            *fill_distance,
            *expopen,
            *overinflation,
            *ramp_down_s,
        )?),
    })
}

/// The reefing phases of stage `p`: fractions that do not decrease, disreef timers that
/// increase, CPAS overrides only for a `cpas` inflation (`is_cpas`).
fn compile_reefing(
    p: &str,
    reefing_config: &[ReefStageConfig],
    is_cpas: bool,
) -> CoreResult<Vec<ReefStage>> {
    let mut reefing = Vec::with_capacity(reefing_config.len());
    let mut last_disreef = 0.0;
    for (k, r) in reefing_config.iter().enumerate() {
        let field = format!("{p}.reefing[{k}]");
        let fr = within(
            &format!("{field}.fraction"),
            r.fraction,
            0.0..=1.0,
            "must be within [0, 1]",
        )?;
        if let Some(prev) = reefing.last().map(|r: &ReefStage| r.fraction) {
            if fr < prev {
                return Err(CoreError::value(
                    format!("{field}.fraction"),
                    fr,
                    format!("reefed drag-area fractions must not decrease (previous {prev})"),
                ));
            }
        }
        if let Some(t) = r.disreef_after_s {
            let t = positive(&format!("{field}.disreef_after_s"), t)?;
            if t <= last_disreef {
                return Err(CoreError::value(
                    format!("{field}.disreef_after_s"),
                    t,
                    format!("must be later than the previous stage's {last_disreef} s"),
                ));
            }
            last_disreef = t;
        }
        let cpas = match &r.cpas {
            None => None,
            Some(_) if !is_cpas => {
                return Err(CoreError::value(
                    format!("{field}.cpas"),
                    "{...}",
                    "applies only to an inflation of kind \"cpas\"",
                ))
            }
            Some(c) => Some(compile_cpas(
                &format!("{field}.cpas"),
                c.fill_distance,
                c.expopen,
                c.overinflation,
                c.ramp_down_s,
            )?),
        };
        reefing.push(ReefStage {
            fraction: fr,
            disreef_after_s: r.disreef_after_s,
            cpas,
        });
    }
    Ok(reefing)
}

/// The inflation table of `field` (`stages[0].inflation`) on its grid `grid` (`tau`, `t_s`).
fn fraction_table(field: &str, grid: &str, x: &[f64], y: &[f64]) -> CoreResult<Table1> {
    if let Some((i, v)) = y.iter().enumerate().find(|(_, v)| v.is_nan() || **v < 0.0) {
        return Err(table_entry(
            format!("{field}.fraction[{i}]"),
            v,
            "drag-area fractions must be finite and >= 0",
        ));
    }
    if let Some(&x0) = x.first() {
        if x0 < 0.0 {
            return Err(table_entry(
                format!("{field}.{grid}[0]"),
                x0,
                "inflation grid starts at line stretch (>= 0)",
            ));
        }
    }
    Table1::new(field, x.to_vec(), y.to_vec())
}

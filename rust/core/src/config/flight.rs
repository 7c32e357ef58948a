//! How the flight runs in the scenario document: `[release]` (the initial state),
//! `[[events]]` (triggers and actions) and `[end]` (stop conditions, step budget, energy audit).

use chutesim_derive::Patch;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct ReleaseConfig {
    /// Altitude of the forebody CM above ground (above the terrain at
    /// `environment.ground_alt_msl_m` over the ellipsoid, with a round Earth).
    pub alt_m: f64,
    /// Exactly one of `mach` and `speed_mps` (air-relative speed).
    #[serde(default)]
    pub mach: Option<f64>,
    #[serde(default)]
    pub speed_mps: Option<f64>,
    #[serde(default)]
    pub flight_path_deg: f64,
    /// Heading of the velocity, clockwise from north (+x).
    #[serde(default)]
    pub heading_deg: f64,
    /// Forebody angle of attack and sideslip relative to the release velocity.
    #[serde(default)]
    pub alpha_deg: f64,
    #[serde(default)]
    pub beta_deg: f64,
    /// Roll of the body about its velocity-aligned axis.
    #[serde(default)]
    pub roll_deg: f64,
    #[serde(default)]
    pub p_dps: f64,
    #[serde(default)]
    pub q_dps: f64,
    #[serde(default)]
    pub r_dps: f64,
    /// The release point's coordinates in its local tangent plane (north, east), m: where
    /// `downrange_m`/`crossrange_m` start.
    #[serde(default)]
    pub downrange_m: f64,
    #[serde(default)]
    pub crossrange_m: f64,
    /// Geodetic (WGS-84) latitude of the release point, deg, in [-90, 90].
    #[serde(default)]
    pub lat_deg: f64,
    /// Geodetic longitude of the release point, deg (east positive).
    #[serde(default)]
    pub lon_deg: f64,
    /// A full forebody state instead of the velocity and attitude fields: velocity in body
    /// axes (u, v, w) m/s, attitude quaternion q_IF (w, x, y, z), body rates (p, q, r) rad/s,
    /// all relative to the local NED axes at release (on a rotating Earth the core adds the
    /// Earth's rotation) — the layout of `state::forebody` after the position, which stays `downrange_m`,
    /// `crossrange_m`, `alt_m`. Excludes `mach`/`speed_mps`.
    #[serde(default)]
    pub body_state: Option<Vec<f64>>,
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct EventConfig {
    pub name: String,
    pub trigger: TriggerConfig,
    pub action: ActionConfig,
}

/// What makes an event fire. Each event fires at most once.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TriggerConfig {
    /// Time since release.
    Time {
        t_s: f64,
    },
    /// Time since another event fired.
    AfterEvent {
        event: String,
        dt_s: f64,
    },
    /// Altitude above ground crosses the value going down / going up.
    AltitudeBelow {
        alt_m: f64,
    },
    AltitudeAbove {
        alt_m: f64,
    },
    /// Forebody dynamic pressure crosses the value.
    DynamicPressureBelow {
        q_pa: f64,
    },
    DynamicPressureAbove {
        q_pa: f64,
    },
    /// Forebody air-relative speed crosses the value.
    SpeedBelow {
        speed_mps: f64,
    },
    SpeedAbove {
        speed_mps: f64,
    },
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActionConfig {
    LineStretch {
        stage: String,
    },
    /// The stage's pack leaves the forebody (a stage with a `deployment`); its line stretch
    /// follows where the pack's flight puts it.
    Deploy {
        stage: String,
    },
    Release {
        stage: String,
    },
    Disreef {
        stage: String,
    },
    RollControlOn,
    RollControlOff,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Eq, Default, Patch)]
#[serde(rename_all = "snake_case")]
pub enum ImpactPoint {
    /// The forebody CM reaches the ground.
    #[default]
    Cm,
    /// The forebody nose reaches the ground.
    Nose,
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct EndConfig {
    #[serde(default = "default_t_max")]
    pub t_max_s: f64,
    #[serde(default)]
    pub impact_point: ImpactPoint,
    /// Canopy swing beyond this angle from trailing ends the run (gamma_1 -> 0 is singular).
    #[serde(default = "default_max_swing")]
    pub max_canopy_swing_deg: f64,
    /// A canopy whose total angle of attack (between its axis and its own relative wind)
    /// exceeds this ends the run as `canopy_reversed` (past 90 deg the air meets the canopy
    /// from behind).
    #[serde(default = "default_max_canopy_alpha")]
    pub max_canopy_alpha_deg: f64,
    /// Step budget: a run that needs more accepted integrator steps ends as `step_limit`.
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// Energy audit: a rise of the mechanical energy relative to the air, beyond what the
    /// modelled sources can supply, by more than this fraction of the stretch's largest
    /// energy ends the run as `energy_gain` (0 switches the audit off).
    #[serde(default = "default_energy_tolerance")]
    pub energy_tolerance: f64,
}

impl Default for EndConfig {
    fn default() -> Self {
        EndConfig {
            t_max_s: default_t_max(),
            impact_point: ImpactPoint::Cm,
            max_canopy_swing_deg: default_max_swing(),
            max_canopy_alpha_deg: default_max_canopy_alpha(),
            max_steps: default_max_steps(),
            energy_tolerance: default_energy_tolerance(),
        }
    }
}

serde_defaults! {
    default_t_max: f64 = 120.0;
    default_max_swing: f64 = 85.0;
    default_max_canopy_alpha: f64 = 90.0;
    default_max_steps: u64 = 200_000;
    default_energy_tolerance: f64 = 1e-3;
}

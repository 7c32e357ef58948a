//! The scenario's `[environment]`: the atmosphere (US76 or a sounding), wind and its
//! perturbation, turbulence, gravity and the Earth model.

use chutesim_derive::Patch;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::one;

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentConfig {
    /// Temperature and pressure: US76 (default) or a sounding's profile.
    #[serde(default)]
    pub atmosphere: AtmosphereConfig,
    /// Added to the atmosphere's temperature at every altitude (US76's or the sounding's;
    /// the pressure is kept).
    #[serde(default)]
    pub temperature_offset_k: f64,
    /// Height of the ground above mean sea level (with a round Earth: of the terrain above the
    /// ellipsoid); altitudes above ground are outputs.
    #[serde(default)]
    pub ground_alt_msl_m: f64,
    #[serde(default)]
    pub gravity: GravityConfig,
    /// Wind toward which the air moves, (north, east) components vs altitude above ground.
    #[serde(default)]
    pub wind: Option<WindConfig>,
    /// A uniform wind added at every altitude on top of `wind` (on calm air when `wind` is
    /// unset): the handle by which a dispersion study perturbs the scenario's own wind. Zero by
    /// default, which leaves the scenario's wind exactly as it is.
    #[serde(default)]
    pub wind_perturbation: WindPerturbationConfig,
    /// Turbulence (a frozen gust field added to the wind); none by default.
    #[serde(default)]
    pub turbulence: Option<TurbulenceConfig>,
    /// The Earth: flat and still (the default), or a rotating WGS-84 ellipsoid (or sphere),
    /// with its own gravity (then `gravity` must stay at its default).
    #[serde(default)]
    pub earth: EarthConfig,
}

impl Default for EnvironmentConfig {
    fn default() -> Self {
        EnvironmentConfig {
            atmosphere: AtmosphereConfig::default(),
            temperature_offset_k: 0.0,
            ground_alt_msl_m: 0.0,
            gravity: GravityConfig::default(),
            wind: None,
            wind_perturbation: WindPerturbationConfig::default(),
            turbulence: None,
            earth: EarthConfig::default(),
        }
    }
}

/// The air's temperature and pressure (hence density and speed of sound), and a sounding's
/// wind.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Default, Patch)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AtmosphereConfig {
    /// U.S. Standard Atmosphere 1976.
    #[default]
    Us76,
    /// A measured or forecast profile (a radiosonde sounding, a model column), as the Python
    /// layer reads it from a file. Temperature linear and pressure hydrostatic between levels,
    /// isothermal below the lowest level, blended into US76 above the top
    /// (`physics::sounding`).
    Sounding {
        /// Geometric altitude of each level above mean sea level, m (strictly increasing).
        alt_m: Vec<f64>,
        temperature_k: Vec<f64>,
        /// Pressure per level, Pa (not increasing with altitude: equal pressures may repeat).
        pressure_pa: Vec<f64>,
        /// Moist air: the virtual temperature per level, K (at least `temperature_k`), which
        /// the density, the speed of sound and the hydrostatic pressure between levels use
        /// (the temperature reported stays `temperature_k`). None is dry air.
        #[serde(default)]
        virtual_temperature_k: Option<Vec<f64>>,
        /// The wind's own levels: geometric altitude above mean sea level, m (strictly
        /// increasing), when the wind was measured at other levels than the temperature
        /// (IGRA 2's wind-only levels). None puts the wind on `alt_m`.
        #[serde(default)]
        wind_alt_m: Option<Vec<f64>>,
        /// The wind TOWARD which the air moves, north and east components per level (of
        /// `wind_alt_m`, else of `alt_m`), m/s (both or neither). Used unless
        /// `environment.wind` is given (which then wins, with a `wind_overridden` warning).
        #[serde(default)]
        wind_north_mps: Option<Vec<f64>>,
        #[serde(default)]
        wind_east_mps: Option<Vec<f64>>,
        /// Depth over which the profile blends into US76 above its top, m.
        #[serde(default = "default_blend_depth")]
        blend_depth_m: f64,
        /// Where the profile came from (informational: `"wyoming:file.txt"`); never read.
        #[serde(default)]
        source: Option<String>,
    },
}

serde_defaults! {
    /// `physics::sounding::DEFAULT_BLEND_DEPTH_M`
    /// (`tests::blend_depth_default_is_the_physics_one`).
    pub(super) default_blend_depth: f64 = 5_000.0;
}

/// The turbulence's spectral form (MIL-HDBK-1797).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Eq, Patch)]
#[serde(rename_all = "snake_case")]
pub enum TurbulenceKind {
    Dryden,
    VonKarman,
}

/// MIL-HDBK-1797 turbulence severity: W20 = 15 / 30 / 45 kt at low altitude, exceedance
/// probability 1e-2 / 1e-3 / 1e-5 above 2000 ft.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Eq, Default, Patch)]
#[serde(rename_all = "snake_case")]
pub enum TurbulenceSeverity {
    #[default]
    Light,
    Moderate,
    Severe,
}

/// A frozen field of gusts vs altitude above ground (`physics::turbulence`): horizontal and
/// vertical components, added to the wind. One realisation per (`seed`, `realization`); a
/// Monte Carlo study sets both per sample (its seed and the sample index), so each sample
/// meets its own gusts.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceConfig {
    pub kind: TurbulenceKind,
    #[serde(default)]
    pub severity: TurbulenceSeverity,
    /// Wind speed at 20 ft of the low-altitude model, m/s (>= 0); none takes the severity's.
    #[serde(default)]
    pub wind_speed_20ft_mps: Option<f64>,
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub realization: u64,
    /// Whether the field has its vertical component (MIL-HDBK-1797's w, from its own random
    /// stream); false keeps the horizontal gusts only.
    #[serde(default = "default_true")]
    pub vertical: bool,
}

/// The Earth model (docs/environment.md). (The field-less kinds are empty structs so that
/// `deny_unknown_fields` refuses a stray field, which a unit variant would ignore.)
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum EarthConfig {
    /// Flat, non-rotating ground: positions in the release point's tangent plane, gravity from
    /// `environment.gravity`; latitude and longitude mapped from the plane (first order).
    Flat {},
    /// Rotating WGS-84 ellipsoid with point-mass + J2 gravity (the NESC check cases'):
    /// Coriolis and centrifugal effects, altitudes above the ellipsoid.
    Wgs84 {},
    /// A rotating sphere with point-mass gravity (`rotation_rps` 0: a round, still Earth).
    Spherical {
        #[serde(default = "default_earth_radius")]
        radius_m: f64,
        #[serde(default = "default_mu")]
        mu_m3_s2: f64,
        #[serde(default = "default_earth_rotation")]
        rotation_rps: f64,
    },
}

impl Default for EarthConfig {
    fn default() -> Self {
        EarthConfig::Flat {}
    }
}

serde_defaults! {
    default_true: bool = true;
    default_earth_rotation: f64 = 7.292_115e-5;
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GravityConfig {
    Constant {
        #[serde(default = "default_g0")]
        g_mps2: f64,
    },
    InverseSquare {
        #[serde(default = "default_mu")]
        mu_m3_s2: f64,
        #[serde(default = "default_earth_radius")]
        radius_m: f64,
    },
}

impl Default for GravityConfig {
    fn default() -> Self {
        GravityConfig::Constant {
            g_mps2: default_g0(),
        }
    }
}

serde_defaults! {
    default_g0: f64 = crate::constants::G0_MPS2;
    default_mu: f64 = 3.986004418e14;
    default_earth_radius: f64 = 6_371_007.180_9;
}

#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Patch)]
#[serde(deny_unknown_fields)]
pub struct WindConfig {
    pub alt_m: Vec<f64>,
    pub north_mps: Vec<f64>,
    pub east_mps: Vec<f64>,
    /// Multiplies both components (a dispersion handle for wind speed).
    #[serde(default = "one")]
    pub speed_scale: f64,
    /// Turns the whole profile about the vertical, degrees clockwise seen from above.
    #[serde(default)]
    pub direction_offset_deg: f64,
}

/// A horizontal wind of the same speed and direction at every altitude, added to the profile.
#[derive(Clone, Debug, Serialize, Deserialize, JsonSchema, PartialEq, Default, Patch)]
#[serde(deny_unknown_fields)]
pub struct WindPerturbationConfig {
    /// Speed of the added wind, m/s (>= 0; 0 adds nothing).
    #[serde(default)]
    pub speed_mps: f64,
    /// Direction the added wind blows TOWARD, degrees clockwise from north (90 = toward east),
    /// the convention of the profile's (north, east) components.
    #[serde(default)]
    pub toward_deg: f64,
}

//! The compiled environment: the air (atmosphere or sounding, wind, its perturbation, gusts),
//! gravity and the Earth the vehicle flies over, with the accessors the equations of motion call
//! on every evaluation, and the rules that check `[environment]` and `[earth]`.

use nalgebra::Vector3;

use crate::config::{
    AtmosphereConfig, EarthConfig, EnvironmentConfig, GravityConfig, ScenarioConfig,
    TurbulenceConfig, TurbulenceKind, TurbulenceSeverity,
};
use crate::error::{finite, non_negative, positive, within, CoreError, CoreResult};
use crate::physics::atmosphere::{Atmosphere, AtmosphereSample, Gravity};
use crate::physics::earth::{Earth, RotatingEarth, Site};
use crate::physics::lanes::{Models, Real};
use crate::physics::sounding::Sounding;
use crate::physics::tables::{check_grid, WindProfile};
use crate::physics::turbulence::{Severity, Spectrum, Turbulence};

/// The Earth the equations of motion fly over.
#[derive(Clone, Debug, PartialEq)]
pub enum EarthModel {
    /// Flat and still: the inertial frame is the ground's, altitude above ground = -z,
    /// gravity `Environment::gravity` along z.
    Flat,
    /// Rotating and round (WGS-84 or a sphere), integrated in the launch-centred inertial
    /// frame (`physics::earth::RotatingEarth`), with its own gravity. (Boxed: the flat
    /// Earth's `Environment` stays small.)
    Rotating(Box<RotatingEarth>),
}

/// Air, wind, gravity and the Earth, as the dynamics see them.
#[derive(Clone, Debug)]
pub struct Environment {
    /// US76 and the temperature offset (which a sounding's temperature gets too).
    pub atmosphere: Atmosphere,
    /// A sounding's temperature and pressure instead of US76's (blended into US76 above it).
    pub sounding: Option<Sounding>,
    pub gravity: Gravity,
    /// None is calm air (skips the lookup on the hot path). The wind table (or the sounding's
    /// wind), plus the uniform perturbation, plus the turbulence's gusts.
    pub wind: Option<WindProfile>,
    /// What the wind's profile came from, for messages: `environment.wind` or
    /// `environment.atmosphere` (a sounding's wind).
    pub wind_source: &'static str,
    /// Top of the wind table or sounding wind (before gusts are added), m above ground.
    pub wind_table_top_m: Option<f64>,
    /// The sounding has a wind that `environment.wind` overrides.
    pub sounding_wind_ignored: bool,
    pub ground_msl_m: f64,
    pub earth: EarthModel,
    /// The release point on the (WGS-84) Earth: latitude and longitude outputs.
    pub site: Site,
}

impl Environment {
    /// The rotating Earth, if the Earth is not flat.
    #[inline]
    pub fn rotating(&self) -> Option<&RotatingEarth> {
        match &self.earth {
            EarthModel::Flat => None,
            EarthModel::Rotating(e) => Some(e),
        }
    }
    /// Altitude above ground of the inertial position `r`.
    #[inline]
    pub fn alt_agl_m(&self, r: &Vector3<f64>) -> f64 {
        match &self.earth {
            EarthModel::Flat => -r.z,
            EarthModel::Rotating(e) => e.height_m(r) - self.ground_msl_m,
        }
    }
    /// Whether the air moves in the inertial frame (a wind, or a rotating Earth).
    #[inline]
    pub fn moving_air(&self) -> bool {
        self.wind.is_some() || matches!(self.earth, EarthModel::Rotating(_))
    }
    /// Velocity of the air at inertial position `r` (altitude `alt_agl_m` above ground),
    /// inertial axes: the wind, and on a rotating Earth the Earth's own motion there.
    #[inline]
    pub fn air_velocity(&self, r: &Vector3<f64>, alt_agl_m: f64) -> Vector3<f64> {
        match &self.earth {
            EarthModel::Flat => self.wind_ned(alt_agl_m),
            EarthModel::Rotating(e) => {
                let v = e.frame_velocity(r);
                if self.wind.is_some() {
                    v + e.local(r).c_in * self.wind_ned(alt_agl_m)
                } else {
                    v
                }
            }
        }
    }
    /// Wind relative to the Earth at `r`, inertial axes (on a rotating Earth, turned from the
    /// local NED axes there).
    #[inline]
    pub fn wind_inertial(&self, r: &Vector3<f64>, alt_agl_m: f64) -> Vector3<f64> {
        match (&self.earth, &self.wind) {
            (_, None) => Vector3::zeros(),
            (EarthModel::Flat, Some(_)) => self.wind_ned(alt_agl_m),
            (EarthModel::Rotating(e), Some(_)) => e.local(r).c_in * self.wind_ned(alt_agl_m),
        }
    }
    /// Gravity acceleration at inertial position `r` (altitude `alt_agl_m`), inertial axes.
    #[inline]
    pub fn gravity_vector(&self, r: &Vector3<f64>, alt_agl_m: f64) -> Vector3<f64> {
        match &self.earth {
            EarthModel::Flat => Vector3::new(0.0, 0.0, self.gravity_mps2(alt_agl_m)),
            EarthModel::Rotating(e) => e.gravitation(r),
        }
    }
    /// Potential energy per kg at `r` relative to the ground below the release point: on a
    /// rotating Earth the effective potential of gravity and the centrifugal force (the
    /// energy audit works in the Earth-fixed frame), J/kg.
    #[inline]
    pub fn potential_at(&self, r: &Vector3<f64>, alt_agl_m: f64) -> f64 {
        match &self.earth {
            EarthModel::Flat => self.potential_j_per_kg(alt_agl_m),
            EarthModel::Rotating(e) => e.effective_potential_j_per_kg(r),
        }
    }
    /// Air at an altitude above ground. US76's anchored sample is inlined into the caller
    /// (the right-hand sides read two of its four values); a sounding's is a call.
    #[inline(always)]
    pub fn air(&self, alt_agl_m: f64) -> AtmosphereSample {
        let z = alt_agl_m + self.ground_msl_m;
        match &self.sounding {
            None => self.atmosphere.sample(z),
            Some(s) => sounding_air(s, &self.atmosphere, z),
        }
    }
    /// Wind velocity (north, east, down: 0 but for turbulence's vertical gust) in the local
    /// NED axes (inertial on the flat Earth).
    #[inline]
    pub fn wind_ned(&self, alt_agl_m: f64) -> Vector3<f64> {
        match &self.wind {
            None => Vector3::zeros(),
            Some(w) => {
                let (n, e, d) = w.at3(alt_agl_m);
                Vector3::new(n, e, d)
            }
        }
    }
    #[inline]
    pub fn gravity_mps2(&self, alt_agl_m: f64) -> f64 {
        self.gravity.accel_mps2(alt_agl_m + self.ground_msl_m)
    }
    /// Gravitational potential energy per kg at an altitude above ground, relative to the
    /// ground, J/kg.
    #[inline]
    pub fn potential_j_per_kg(&self, alt_agl_m: f64) -> f64 {
        let g = self.gravity;
        g.potential_j_per_kg(alt_agl_m + self.ground_msl_m)
            - g.potential_j_per_kg(self.ground_msl_m)
    }
}

/// [`Environment::air`] of each lane at its altitude above ground (`physics::lanes`).
#[inline(always)]
pub fn air_lanes<'a, P: Models<'a, Environment>>(
    env: P,
    alt_agl_m: P::T,
) -> AtmosphereSample<P::T> {
    let [temperature_k, pressure_pa, density_kg_m3, speed_of_sound_mps] = env.per_lane(
        #[inline(always)]
        |e, i| {
            let a = e.air(alt_agl_m.lane(i));
            [
                a.temperature_k,
                a.pressure_pa,
                a.density_kg_m3,
                a.speed_of_sound_mps,
            ]
        },
    );
    AtmosphereSample {
        temperature_k,
        pressure_pa,
        density_kg_m3,
        speed_of_sound_mps,
    }
}

/// [`Environment::wind_ned`] of each lane at its altitude above ground.
#[inline(always)]
pub fn wind_ned_lanes<'a, P: Models<'a, Environment>>(env: P, alt_agl_m: P::T) -> Vector3<P::T> {
    let [n, e, d] = env.per_lane(
        #[inline(always)]
        |en, i| {
            let w = en.wind_ned(alt_agl_m.lane(i));
            [w.x, w.y, w.z]
        },
    );
    Vector3::new(n, e, d)
}

/// A sounding's sample at geometric altitude `z_m` (out of line: [`Environment::air`] is
/// inlined into every caller).
#[inline(never)]
fn sounding_air(s: &Sounding, atmosphere: &Atmosphere, z_m: f64) -> AtmosphereSample {
    s.sample(atmosphere, z_m)
}

pub(super) fn compile_environment(cfg: &ScenarioConfig) -> CoreResult<Environment> {
    let e = &cfg.environment;
    let offset = finite("environment.temperature_offset_k", e.temperature_offset_k)?;
    let atmosphere = Atmosphere::new(offset).map_err(|err| {
        CoreError::value("environment.temperature_offset_k", offset, err.to_string())
    })?;
    let gravity = match e.gravity {
        GravityConfig::Constant { g_mps2 } => {
            Gravity::constant("environment.gravity.g_mps2", g_mps2)?
        }
        GravityConfig::InverseSquare { mu_m3_s2, radius_m } => {
            Gravity::inverse_square("environment.gravity", mu_m3_s2, radius_m)?
        }
    };
    let ground_msl_m = finite("environment.ground_alt_msl_m", e.ground_alt_msl_m)?;
    let (sounding, sounding_wind) = compile_sounding(&e.atmosphere, ground_msl_m)?;
    let sounding_wind_ignored = e.wind.is_some() && sounding_wind.is_some();
    let wind_source = if e.wind.is_none() && sounding_wind.is_some() {
        "environment.atmosphere"
    } else {
        "environment.wind"
    };
    let wind = match &e.wind {
        None => sounding_wind,
        Some(w) => {
            let scale = non_negative("environment.wind.speed_scale", w.speed_scale)?;
            let turn = finite(
                "environment.wind.direction_offset_deg",
                w.direction_offset_deg,
            )?
            .to_radians();
            let (s, c) = turn.sin_cos();
            if w.north_mps.len() != w.alt_m.len() || w.east_mps.len() != w.alt_m.len() {
                return Err(CoreError::table(
                    "environment.wind",
                    format!(
                        "alt_m, north_mps and east_mps must have the same length (got {}, {}, {})",
                        w.alt_m.len(),
                        w.north_mps.len(),
                        w.east_mps.len()
                    ),
                ));
            }
            // Turning clockwise seen from above (north toward east).
            let north: Vec<f64> = (0..w.alt_m.len())
                .map(|i| scale * (c * w.north_mps[i] - s * w.east_mps[i]))
                .collect();
            let east: Vec<f64> = (0..w.alt_m.len())
                .map(|i| scale * (s * w.north_mps[i] + c * w.east_mps[i]))
                .collect();
            Some(WindProfile::new(
                "environment.wind",
                w.alt_m.clone(),
                north,
                east,
            )?)
        }
    };
    // The top of a wind table (a one-point profile is a uniform wind: no top to run past).
    let wind_table_top_m = wind
        .as_ref()
        .filter(|w| w.alt_m().len() > 1)
        .and_then(|w| w.alt_m().last().copied());
    let wind = perturb_wind(e, wind)?;
    let wind = match &e.turbulence {
        None => wind,
        Some(t) => Some(add_gusts(t, cfg.release.alt_m, wind)?),
    };
    let (site, earth) = compile_earth(cfg, ground_msl_m)?;
    Ok(Environment {
        atmosphere,
        sounding,
        gravity,
        wind,
        wind_source,
        wind_table_top_m,
        sounding_wind_ignored,
        ground_msl_m,
        earth,
        site,
    })
}

/// The sounding's profile and, if it has one, its wind as a profile vs altitude above ground.
fn compile_sounding(
    a: &AtmosphereConfig,
    ground_msl_m: f64,
) -> CoreResult<(Option<Sounding>, Option<WindProfile>)> {
    let field = "environment.atmosphere";
    match a {
        AtmosphereConfig::Us76 => Ok((None, None)),
        AtmosphereConfig::Sounding {
            alt_m,
            temperature_k,
            pressure_pa,
            virtual_temperature_k,
            wind_alt_m,
            wind_north_mps,
            wind_east_mps,
            blend_depth_m,
            source: _,
        } => {
            let s = Sounding::moist(
                field,
                alt_m.clone(),
                temperature_k.clone(),
                virtual_temperature_k.clone(),
                pressure_pa.clone(),
                *blend_depth_m,
            )?;
            // The wind on its own levels, or on the temperature's.
            let (grid, grid_name) = match wind_alt_m {
                Some(w) => (w, "wind_alt_m"),
                None => (alt_m, "alt_m"),
            };
            let wind = match (wind_north_mps, wind_east_mps) {
                (None, None) if wind_alt_m.is_some() => {
                    return Err(CoreError::table(
                        field,
                        "wind_alt_m is the grid of wind_north_mps and wind_east_mps: give them \
                         too, or leave it out",
                    ))
                }
                (None, None) => None,
                (Some(n), Some(e)) => {
                    check_grid(field, grid_name, grid)?;
                    if n.len() != grid.len() || e.len() != grid.len() {
                        return Err(CoreError::table(
                            field,
                            format!(
                                "{grid_name}, wind_north_mps and wind_east_mps must have the \
                                 same length (got {}, {}, {})",
                                grid.len(),
                                n.len(),
                                e.len()
                            ),
                        ));
                    }
                    let mut agl: Vec<f64> = grid.iter().map(|z| z - ground_msl_m).collect();
                    let (mut n, mut e) = (n.clone(), e.clone());
                    // Below the lowest level the wind is held (as the profile holds its ends);
                    // a node 50 m under the ground (or under the lowest level) says so, so the
                    // last steps to the ground are not reported as a clamped lookup. A ground
                    // far below the lowest level warns `sounding_short` instead.
                    if let (Some(&a0), Some(&n0), Some(&e0)) = (agl.first(), n.first(), e.first()) {
                        agl.insert(0, a0.min(0.0) + GUST_FLOOR_M);
                        n.insert(0, n0);
                        e.insert(0, e0);
                    }
                    Some(WindProfile::new(field, agl, n, e)?)
                }
                _ => {
                    return Err(CoreError::table(
                        field,
                        "give both wind_north_mps and wind_east_mps, or neither",
                    ))
                }
            };
            Ok((Some(s), wind))
        }
    }
}

/// Margin of the gust field below the ground, m (so the last steps before impact stay inside).
const GUST_FLOOR_M: f64 = -50.0;

/// Adds one realisation of the turbulence's gusts to the wind (calm when none): the sum on the
/// union of the altitude grids (the wind's, the horizontal field's and, unless
/// `vertical = false`, the vertical field's). The fields span from below the ground to 1.5
/// times the release altitude (at least 300 m above it); beyond, their end values are held.
fn add_gusts(
    t: &TurbulenceConfig,
    release_alt_m: f64,
    wind: Option<WindProfile>,
) -> CoreResult<WindProfile> {
    let field = "environment.turbulence";
    let spectrum = match t.kind {
        TurbulenceKind::Dryden => Spectrum::Dryden,
        TurbulenceKind::VonKarman => Spectrum::VonKarman,
    };
    let severity = match t.severity {
        TurbulenceSeverity::Light => Severity::Light,
        TurbulenceSeverity::Moderate => Severity::Moderate,
        TurbulenceSeverity::Severe => Severity::Severe,
    };
    let model = Turbulence::new(field, spectrum, severity, t.wind_speed_20ft_mps)?;
    let release = finite("release.alt_m", release_alt_m)?;
    let top = (1.5 * release).max(release + 300.0);
    let g = model.field(GUST_FLOOR_M, top, t.seed, t.realization);
    let gusts = WindProfile::new(field, g.alt_m, g.north_mps, g.east_mps)?;
    let vertical = if t.vertical {
        let v = model.vertical_field(GUST_FLOOR_M, top, t.seed, t.realization);
        let zeros = vec![0.0; v.alt_m.len()];
        Some(WindProfile::with_down(
            field,
            v.alt_m,
            zeros.clone(),
            zeros,
            v.down_mps,
        )?)
    } else {
        None
    };
    if wind.is_none() && vertical.is_none() {
        return Ok(gusts);
    }
    let parts: Vec<&WindProfile> = wind.iter().chain([&gusts]).chain(&vertical).collect();
    let mut alt: Vec<f64> = parts.iter().flat_map(|p| p.alt_m()).copied().collect();
    alt.sort_by(f64::total_cmp);
    alt.dedup();
    let n = alt.len();
    let (mut north, mut east, mut down) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for &h in &alt {
        let (mut wn, mut we, mut wd) = (0.0, 0.0, 0.0);
        for p in &parts {
            let (pn, pe, pd) = p.at3(h);
            wn += pn;
            we += pe;
            wd += pd;
        }
        north.push(wn);
        east.push(we);
        down.push(wd);
    }
    if vertical.is_some() {
        WindProfile::with_down(field, alt, north, east, down)
    } else {
        WindProfile::new(field, alt, north, east)
    }
}

/// The release site (latitude, longitude) and the Earth model.
fn compile_earth(cfg: &ScenarioConfig, ground_m: f64) -> CoreResult<(Site, EarthModel)> {
    let r = &cfg.release;
    let lat = within(
        "release.lat_deg",
        r.lat_deg,
        -90.0..=90.0,
        "must be within [-90, 90] deg",
    )?;
    let lon = finite("release.lon_deg", r.lon_deg)?;
    // The release's own fields are checked (with their names) in compile_release; a
    // non-finite value here only places a site that is never flown.
    let alt = if r.alt_m.is_finite() { r.alt_m } else { 0.0 };
    let north = if r.downrange_m.is_finite() {
        r.downrange_m
    } else {
        0.0
    };
    let east = if r.crossrange_m.is_finite() {
        r.crossrange_m
    } else {
        0.0
    };
    let earth = match cfg.environment.earth {
        EarthConfig::Flat {} => None,
        EarthConfig::Wgs84 {} => Some(Earth::wgs84()),
        EarthConfig::Spherical {
            radius_m,
            mu_m3_s2,
            rotation_rps,
        } => Some(Earth::sphere(
            positive("environment.earth.radius_m", radius_m)?,
            positive("environment.earth.mu_m3_s2", mu_m3_s2)?,
            finite("environment.earth.rotation_rps", rotation_rps)?,
        )),
    };
    if earth.is_some() && cfg.environment.gravity != GravityConfig::default() {
        return Err(CoreError::value(
            "environment.gravity",
            format!("{:?}", cfg.environment.gravity),
            "applies to the flat Earth only: a round Earth (environment.earth) has its own \
             gravity; leave environment.gravity unset",
        ));
    }
    let (lat, lon) = (lat.to_radians(), lon.to_radians());
    // Latitude and longitude refer to WGS-84; a spherical Earth is its own figure.
    let figure = earth.unwrap_or_else(Earth::wgs84);
    let site = Site::new(figure, lat, lon, ground_m, alt, north, east);
    let model = match earth {
        None => EarthModel::Flat,
        Some(e) => EarthModel::Rotating(Box::new(RotatingEarth::new(e, site))),
    };
    Ok((site, model))
}

/// Adds `environment.wind_perturbation` (a uniform wind) to the compiled profile, or makes it
/// the whole wind when the scenario has none. A zero speed leaves the profile untouched (so a
/// scenario without a perturbation flies bit-for-bit as before).
fn perturb_wind(
    e: &EnvironmentConfig,
    wind: Option<WindProfile>,
) -> CoreResult<Option<WindProfile>> {
    let p = &e.wind_perturbation;
    let speed = non_negative("environment.wind_perturbation.speed_mps", p.speed_mps)?;
    let toward = finite("environment.wind_perturbation.toward_deg", p.toward_deg)?;
    if speed == 0.0 {
        return Ok(wind);
    }
    let (s, c) = toward.to_radians().sin_cos();
    let (dn, de) = (speed * c, speed * s);
    let field = "environment.wind_perturbation";
    Ok(Some(match wind {
        None => WindProfile::new(field, vec![0.0], vec![dn], vec![de])?,
        Some(w) => {
            let north = w.north_mps().iter().map(|v| v + dn).collect();
            let east = w.east_mps().iter().map(|v| v + de).collect();
            WindProfile::new(field, w.alt_m().to_vec(), north, east)?
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::{compile_sounding, perturb_wind};
    use crate::config::{AtmosphereConfig, EnvironmentConfig, WindPerturbationConfig};
    use crate::error::CoreError;
    use crate::physics::tables::WindProfile;

    fn env(speed_mps: f64, toward_deg: f64) -> EnvironmentConfig {
        EnvironmentConfig {
            wind_perturbation: WindPerturbationConfig {
                speed_mps,
                toward_deg,
            },
            ..EnvironmentConfig::default()
        }
    }

    fn profile() -> WindProfile {
        WindProfile::new(
            "w",
            vec![0.0, 100.0, 1000.0],
            vec![1.0, 2.0, -3.0],
            vec![0.5, 4.0, 6.0],
        )
        .unwrap()
    }

    #[test]
    fn zero_wind_perturbation_leaves_the_wind_as_it_is() {
        assert_eq!(perturb_wind(&env(0.0, 0.0), None).unwrap(), None);
        // The direction of a zero perturbation does not matter either.
        assert_eq!(perturb_wind(&env(0.0, 123.0), None).unwrap(), None);
        let w = profile();
        assert_eq!(
            perturb_wind(&env(0.0, 45.0), Some(w.clone())).unwrap(),
            Some(w)
        );
    }

    #[test]
    fn wind_perturbation_is_added_at_every_altitude() {
        // On calm air it is the whole wind: 10 m/s toward east.
        let calm = perturb_wind(&env(10.0, 90.0), None).unwrap().unwrap();
        for alt in [-5.0, 0.0, 60.0, 5000.0] {
            let (n, e) = calm.at(alt);
            assert!(
                n.abs() < 1e-14 && (e - 10.0).abs() < 1e-14,
                "{alt}: {n}, {e}"
            );
        }
        // On a profile, added to it: 4 m/s toward south-west.
        let w = profile();
        let p = perturb_wind(&env(4.0, 225.0), Some(w.clone()))
            .unwrap()
            .unwrap();
        let d = 4.0 * std::f64::consts::FRAC_1_SQRT_2;
        for alt in [-5.0, 0.0, 50.0, 100.0, 640.0, 2000.0] {
            let (n0, e0) = w.at(alt);
            let (n, e) = p.at(alt);
            assert!((n - (n0 - d)).abs() < 1e-12, "{alt}: {n} vs {n0}");
            assert!((e - (e0 - d)).abs() < 1e-12, "{alt}: {e} vs {e0}");
        }
        assert_eq!(p.alt_m(), w.alt_m());
    }

    fn sounding(wind_alt_m: Option<Vec<f64>>, n: Vec<f64>) -> AtmosphereConfig {
        AtmosphereConfig::Sounding {
            alt_m: vec![100.0, 1100.0, 2100.0],
            temperature_k: vec![290.0, 283.0, 276.0],
            pressure_pa: vec![100_000.0, 89_000.0, 79_000.0],
            virtual_temperature_k: None,
            wind_alt_m,
            wind_east_mps: Some(vec![0.0; n.len()]),
            wind_north_mps: Some(n),
            blend_depth_m: 5000.0,
            source: None,
        }
    }

    #[test]
    fn a_sounding_wind_on_its_own_levels() {
        // Levels between and beyond the temperature's: the wind is linear on its own grid.
        let own = sounding(Some(vec![100.0, 600.0, 2600.0]), vec![2.0, 7.0, -3.0]);
        let (_, w) = compile_sounding(&own, 100.0).unwrap();
        let w = w.unwrap();
        for (alt_agl, want) in [(0.0, 2.0), (250.0, 4.5), (500.0, 7.0), (1500.0, 2.0)] {
            let (n, e) = w.at(alt_agl);
            assert!((n - want).abs() < 1e-12 && e == 0.0, "{alt_agl}: {n}");
        }
        assert_eq!(w.alt_m().last(), Some(&2500.0));
        // Without wind_alt_m the wind is on alt_m, as before.
        let (_, on_t) = compile_sounding(&sounding(None, vec![2.0, 7.0, -3.0]), 100.0).unwrap();
        assert_eq!(on_t.unwrap().alt_m(), &[-50.0, 0.0, 1000.0, 2000.0]);
        let msg = |a: AtmosphereConfig| compile_sounding(&a, 0.0).unwrap_err().to_string();
        let e = msg(sounding(Some(vec![0.0, 1.0]), vec![1.0, 2.0, 3.0]));
        assert!(
            e.contains("wind_alt_m, wind_north_mps and wind_east_mps"),
            "{e}"
        );
        let e = msg(sounding(Some(vec![0.0, 0.0, 1.0]), vec![1.0, 2.0, 3.0]));
        assert!(e.contains("wind_alt_m"), "{e}");
        let mut no_wind = sounding(Some(vec![0.0, 1.0, 2.0]), vec![1.0, 2.0, 3.0]);
        if let AtmosphereConfig::Sounding {
            wind_north_mps,
            wind_east_mps,
            ..
        } = &mut no_wind
        {
            *wind_north_mps = None;
            *wind_east_mps = None;
        }
        assert!(msg(no_wind).contains("give them too"));
    }

    #[test]
    fn bad_wind_perturbation_names_the_field() {
        let field = |e: CoreError| match e {
            CoreError::InvalidValue { field, .. } => field,
            other => panic!("{other:?}"),
        };
        let e = perturb_wind(&env(-1.0, 0.0), None).unwrap_err();
        assert_eq!(field(e), "environment.wind_perturbation.speed_mps");
        let e = perturb_wind(&env(f64::NAN, 0.0), None).unwrap_err();
        assert_eq!(field(e), "environment.wind_perturbation.speed_mps");
        let e = perturb_wind(&env(1.0, f64::INFINITY), None).unwrap_err();
        assert_eq!(field(e), "environment.wind_perturbation.toward_deg");
    }
}

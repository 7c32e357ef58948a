//! A measured (or forecast) atmosphere: temperature and pressure tabulated against geometric
//! altitude above mean sea level, as read from a radiosonde sounding or a model profile.
//!
//! Between levels the temperature is interpolated linearly in altitude, and the pressure
//! hydrostatically through that linear temperature: in the layer [z_i, z_j] with lapse
//! L = (T_j - T_i)/(z_j - z_i),
//!
//!   ln p(z) = ln p_i - (g0 / (R L)) ln(T(z)/T_i) + t c_i,   t = (z - z_i)/(z_j - z_i)
//!
//! (the isothermal limit -g0 (z - z_i)/(R T_i) when L = 0), where the residual
//! c_i = ln p_j - [ln p_i - (g0/(R L)) ln(T_j/T_i)] makes the profile pass through both
//! levels' measured pressures. Data that are hydrostatic (a sonde's heights are computed from
//! its p and T) have c_i ~ 0 and are reproduced exactly between levels; plain log-linear
//! interpolation would be off by 6e-4 relative for levels 1 km apart at the standard lapse
//! rate. Density and speed of sound follow from the gas law and sqrt(gamma R T) with the
//! constants of US76, after `temperature_offset_k` is added to the temperature (as for US76:
//! the pressure is kept).
//!
//! Moist air: a profile may carry the virtual temperature T_v of each level (the temperature
//! dry air would need to have moist air's density at the same pressure). Then T_v, linear
//! between levels like T, takes T's place in the hydrostatic layers, in the gas law
//! (rho = p / (R T_v)) and in the speed of sound (`Atmosphere::finish_virtual`); the
//! temperature reported stays T. Without it the air is dry: T_v = T, operation for operation.
//!
//! Two levels may have the same pressure (a listing rounds to 0.1 hPa, so levels a few metres
//! apart can): the layer's residual then brings the pressure back to the same value at its
//! top, and the altitudes, strictly increasing, keep every layer's depth positive.
//!
//! Outside the tabulated range:
//! - below the lowest level the air is isothermal at the lowest level's temperature and the
//!   pressure hydrostatic, p = p0 exp(-g0 (z - z0) / (R T0)) (T0 the virtual temperature of
//!   moist air);
//! - above the top level `z_top` the profile blends into US76 over `blend_depth_m` = D:
//!   T(z) = T76(z) + w(s) (T_top - T76(z_top)), ln p(z) = ln p76(z) + w(s) ln(p_top/p76(z_top)),
//!   s = (z - z_top)/D, w = 1 - s^2 (3 - 2 s) for s in [0, 1] (w = 0 above), and T_v like T
//!   (T_v(z) = T76(z) + w (T_v,top - T76(z_top)): dry US76 at the end). Continuous in T,
//!   p, density and speed of sound at `z_top` (w = 1) and continuously differentiable at
//!   `z_top + D` (w = w' = 0), where the air is US76 exactly.
//!
//! Altitudes are clamped to US76's range [-5 km, 86 km] first, as for US76 itself.

use crate::error::{positive, CoreError, CoreResult};
use crate::physics::atmosphere::{
    Atmosphere, AtmosphereSample, G0_MPS2, MAX_ALTITUDE_M, MIN_ALTITUDE_M, R_AIR_J_KG_K,
};
use crate::physics::tables::{check_grid, lerp, locate};

/// Default depth of the blend into US76 above a sounding's top, m.
pub const DEFAULT_BLEND_DEPTH_M: f64 = 5_000.0;

/// A temperature and pressure profile vs geometric altitude above MSL, with its extensions.
#[derive(Clone, Debug, PartialEq)]
pub struct Sounding {
    alt_m: Vec<f64>,
    temperature_k: Vec<f64>,
    /// The virtual temperature per level (a copy of `temperature_k` for dry air).
    virtual_k: Vec<f64>,
    ln_p: Vec<f64>,
    /// Per layer i (levels i, i + 1): -g0/(R L_i), or 0 for an isothermal layer.
    hydro_k: Vec<f64>,
    /// Per layer: the residual c_i that makes the hydrostatic layer reach ln p_{i+1}.
    residual: Vec<f64>,
    blend_depth_m: f64,
    /// T_top - T76(z_top), K.
    dt_top_k: f64,
    /// T_v,top - T76(z_top), K.
    dtv_top_k: f64,
    /// ln(p_top / p76(z_top)).
    dlnp_top: f64,
}

impl Sounding {
    /// Checked constructor of a dry profile: `alt_m` (m above MSL, strictly increasing, at
    /// least two levels), `temperature_k` (> 0) and `pressure_pa` (> 0, not increasing with
    /// altitude) one per level; `blend_depth_m` > 0. `field` names the profile in errors.
    pub fn new(
        field: &str,
        alt_m: Vec<f64>,
        temperature_k: Vec<f64>,
        pressure_pa: Vec<f64>,
        blend_depth_m: f64,
    ) -> CoreResult<Self> {
        Self::moist(
            field,
            alt_m,
            temperature_k,
            None,
            pressure_pa,
            blend_depth_m,
        )
    }

    /// [`Sounding::new`] with the virtual temperature of each level (`virtual_k`, K, one per
    /// level, at least the level's temperature); `None` is dry air.
    pub fn moist(
        field: &str,
        alt_m: Vec<f64>,
        temperature_k: Vec<f64>,
        virtual_k: Option<Vec<f64>>,
        pressure_pa: Vec<f64>,
        blend_depth_m: f64,
    ) -> CoreResult<Self> {
        check_grid(field, "alt_m", &alt_m)?;
        if alt_m.len() < 2 {
            return Err(CoreError::table(
                field,
                "a sounding needs at least two levels",
            ));
        }
        let virtual_k = virtual_k.unwrap_or_else(|| temperature_k.clone());
        for (name, v) in [
            ("temperature_k", &temperature_k),
            ("virtual_temperature_k", &virtual_k),
            ("pressure_pa", &pressure_pa),
        ] {
            if v.len() != alt_m.len() {
                return Err(CoreError::table(
                    field,
                    format!(
                        "{name} has {} values, expected {} (one per alt_m)",
                        v.len(),
                        alt_m.len()
                    ),
                ));
            }
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(CoreError::table(
                    field,
                    format!("{name}[{i}] = {} must be finite and > 0", v[i]),
                ));
            }
        }
        // Water vapour is lighter than dry air: moist air's T_v is never below its T.
        if let Some(i) = (0..alt_m.len()).find(|&i| virtual_k[i] < temperature_k[i]) {
            return Err(CoreError::table(
                field,
                format!(
                    "virtual_temperature_k[{i}] = {} is below temperature_k[{i}] = {} (moist \
                     air's virtual temperature is at least its temperature)",
                    virtual_k[i], temperature_k[i]
                ),
            ));
        }
        if let Some(i) = (1..pressure_pa.len()).find(|&i| pressure_pa[i] > pressure_pa[i - 1]) {
            return Err(CoreError::table(
                field,
                format!(
                    "pressure_pa must decrease with altitude (or stay equal): pressure_pa[{i}] \
                     = {} > pressure_pa[{}] = {}",
                    pressure_pa[i],
                    i - 1,
                    pressure_pa[i - 1]
                ),
            ));
        }
        let blend_depth_m = positive(&format!("{field}.blend_depth_m"), blend_depth_m)?;
        let n = alt_m.len();
        let std = Atmosphere::standard().sample_exact(alt_m[n - 1]);
        let dt_top_k = temperature_k[n - 1] - std.temperature_k;
        let dtv_top_k = virtual_k[n - 1] - std.temperature_k;
        let dlnp_top = (pressure_pa[n - 1] / std.pressure_pa).ln();
        let ln_p: Vec<f64> = pressure_pa.iter().map(|p| p.ln()).collect();
        let mut hydro_k = Vec::with_capacity(n - 1);
        let mut residual = Vec::with_capacity(n - 1);
        for i in 0..n - 1 {
            let dz = alt_m[i + 1] - alt_m[i];
            let (t0, t1) = (virtual_k[i], virtual_k[i + 1]);
            let k = if t1 == t0 {
                0.0
            } else {
                -G0_MPS2 * dz / (R_AIR_J_KG_K * (t1 - t0))
            };
            hydro_k.push(k);
            let reach = layer_ln_ratio(k, t0, t1 - t0, dz, 1.0);
            residual.push(ln_p[i + 1] - ln_p[i] - reach);
        }
        Ok(Sounding {
            ln_p,
            hydro_k,
            residual,
            alt_m,
            temperature_k,
            virtual_k,
            blend_depth_m,
            dt_top_k,
            dtv_top_k,
            dlnp_top,
        })
    }

    /// Lowest and highest tabulated altitudes, m above MSL.
    pub fn range_m(&self) -> (f64, f64) {
        (self.alt_m[0], self.alt_m[self.alt_m.len() - 1])
    }

    /// Depth of the blend into US76 above the top, m.
    pub fn blend_depth_m(&self) -> f64 {
        self.blend_depth_m
    }

    /// Base temperature (K, before any offset) and pressure (Pa) at geometric altitude `z_m`
    /// above MSL.
    #[inline]
    pub fn t_p(&self, z_m: f64) -> (f64, f64) {
        let (t, _, p) = self.t_tv_p(z_m);
        (t, p)
    }

    /// Base temperature, virtual temperature (both K, before any offset) and pressure (Pa) at
    /// geometric altitude `z_m` above MSL.
    #[inline]
    pub fn t_tv_p(&self, z_m: f64) -> (f64, f64, f64) {
        let z = z_m.clamp(MIN_ALTITUDE_M, MAX_ALTITUDE_M);
        let n = self.alt_m.len();
        let (z0, z_top) = (self.alt_m[0], self.alt_m[n - 1]);
        if z < z0 {
            let tv0 = self.virtual_k[0];
            let p = (self.ln_p[0] - G0_MPS2 * (z - z0) / (R_AIR_J_KG_K * tv0)).exp();
            return (self.temperature_k[0], tv0, p);
        }
        if z <= z_top {
            let (i, j, t) = locate(&self.alt_m, z);
            let temp = lerp(self.temperature_k[i], self.temperature_k[j], t);
            let (tv0, tv1) = (self.virtual_k[i], self.virtual_k[j]);
            let dz = self.alt_m[j] - self.alt_m[i];
            let ln_p = self.ln_p[i]
                + layer_ln_ratio(self.hydro_k[i], tv0, tv1 - tv0, dz, t)
                + t * self.residual[i];
            return (temp, lerp(tv0, tv1, t), ln_p.exp());
        }
        let std = Atmosphere::standard().sample(z);
        let s = ((z - z_top) / self.blend_depth_m).min(1.0);
        let w = 1.0 - s * s * (3.0 - 2.0 * s);
        (
            std.temperature_k + w * self.dt_top_k,
            std.temperature_k + w * self.dtv_top_k,
            std.pressure_pa * (w * self.dlnp_top).exp(),
        )
    }

    /// The full sample at `z_m` (m above MSL), `atm`'s temperature offset added.
    #[inline]
    pub fn sample(&self, atm: &Atmosphere, z_m: f64) -> AtmosphereSample {
        let (t, tv, p) = self.t_tv_p(z_m);
        atm.finish_virtual(t, tv, p)
    }
}

/// ln(p(z)/p_i) of a hydrostatic layer whose temperature goes linearly from `t0` by `dt` over
/// `dz`, at the fraction `t` of it: `k` ln(1 + t dt/t0) with k = -g0 dz/(R dt) (`ln_1p`
/// keeps it accurate as dt -> 0), or the isothermal -g0 t dz/(R t0) when k = 0 (dt = 0).
#[inline]
fn layer_ln_ratio(k: f64, t0: f64, dt: f64, dz: f64, t: f64) -> f64 {
    if k == 0.0 {
        -G0_MPS2 * t * dz / (R_AIR_J_KG_K * t0)
    } else {
        k * (t * dt / t0).ln_1p()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn standard_levels(z: &[f64]) -> Sounding {
        let atm = Atmosphere::standard();
        let t = z
            .iter()
            .map(|&z| atm.sample_exact(z).temperature_k)
            .collect();
        let p = z.iter().map(|&z| atm.sample_exact(z).pressure_pa).collect();
        Sounding::new("s", z.to_vec(), t, p, DEFAULT_BLEND_DEPTH_M).unwrap()
    }

    #[test]
    fn a_sounding_of_the_standard_day_is_the_standard_day() {
        // Levels every 500 m: linear T is the troposphere's linear layer; the
        // hydrostatic interpolation of p within 3e-6 of the layer formula (which is in
        // geopotential altitude: the residual absorbs the difference at the levels).
        let z: Vec<f64> = (0..=40).map(|i| i as f64 * 500.0).collect();
        let s = standard_levels(&z);
        let atm = Atmosphere::standard();
        let mut zz = 0.0;
        while zz < 20_000.0 {
            let (t, p) = s.t_p(zz);
            let std = atm.sample_exact(zz);
            // (The tropopause's kink at 11 019 m lies inside the levels' 11-11.5 km layer.)
            let kink = (11_000.0..11_500.0).contains(&zz);
            assert!(
                kink || (p / std.pressure_pa - 1.0).abs() < 3e-6,
                "p at {zz}"
            );
            if zz < 10_900.0 {
                // US76 is linear in geopotential altitude, the levels in geometric: 6e-5 K.
                assert!((t - std.temperature_k).abs() < 1e-4, "T at {zz}");
            }
            zz += 37.3;
        }
        // Above top + blend depth: US76 itself.
        assert_eq!(s.t_p(26_000.0), {
            let a = atm.sample(26_000.0);
            (a.temperature_k, a.pressure_pa)
        });
    }

    #[test]
    fn levels_are_reproduced_and_pressure_is_log_linear() {
        let s = Sounding::new(
            "s",
            vec![100.0, 1100.0, 3100.0],
            vec![290.0, 280.0, 270.0],
            vec![100_000.0, 90_000.0, 70_000.0],
            2_000.0,
        )
        .unwrap();
        let (t, p) = s.t_p(1100.0);
        assert_eq!(t, 280.0);
        assert!((p / 90_000.0 - 1.0).abs() < 1e-15);
        let (t, p) = s.t_p(600.0);
        assert!((t - 285.0).abs() < 1e-12);
        // Hydrostatic through the linear temperature, plus half the layer's residual.
        let k = -G0_MPS2 * 1000.0 / (R_AIR_J_KG_K * -10.0);
        let c = (0.9_f64).ln() - k * (280.0_f64 / 290.0).ln();
        let want = 100_000.0 * (k * (285.0_f64 / 290.0).ln() + 0.5 * c).exp();
        assert!((p / want - 1.0).abs() < 1e-14, "{p} vs {want}");
        // An isothermal layer: exactly exponential.
        let iso = Sounding::new(
            "s",
            vec![0.0, 1000.0],
            vec![250.0, 250.0],
            vec![
                100_000.0,
                100_000.0 * (-G0_MPS2 * 1000.0 / (R_AIR_J_KG_K * 250.0)).exp(),
            ],
            1000.0,
        )
        .unwrap();
        let want = 100_000.0 * (-G0_MPS2 * 300.0 / (R_AIR_J_KG_K * 250.0)).exp();
        assert!((iso.t_p(300.0).1 / want - 1.0).abs() < 1e-14);
        // Below the lowest level: isothermal hydrostatic.
        let (t, p) = s.t_p(0.0);
        assert_eq!(t, 290.0);
        let want = 100_000.0 * (G0_MPS2 * 100.0 / (R_AIR_J_KG_K * 290.0)).exp();
        assert!((p / want - 1.0).abs() < 1e-14);
    }

    #[test]
    fn blend_above_the_top_is_continuous_and_reaches_us76() {
        let s = Sounding::new(
            "s",
            vec![0.0, 5000.0],
            vec![300.0, 260.0],
            vec![101_000.0, 55_000.0],
            3_000.0,
        )
        .unwrap();
        let atm = Atmosphere::standard();
        let below = s.t_p(5000.0);
        let above = s.t_p(5000.0 + 1e-7);
        assert!((below.0 - above.0).abs() < 1e-6);
        assert!((below.1 / above.1 - 1.0).abs() < 1e-9);
        let top = s.t_p(8000.0);
        let std = atm.sample(8000.0);
        assert!((top.0 - std.temperature_k).abs() < 1e-12);
        assert!((top.1 / std.pressure_pa - 1.0).abs() < 1e-14);
        // Monotone approach between: the temperature difference shrinks.
        let mut last = f64::INFINITY;
        for k in 0..=30 {
            let z = 5000.0 + 100.0 * k as f64;
            let d = (s.t_p(z).0 - atm.sample(z).temperature_k).abs();
            assert!(d <= last + 1e-12, "z {z}");
            last = d;
        }
    }

    #[test]
    fn bad_profiles_name_the_field() {
        let bad = |a: Vec<f64>, t: Vec<f64>, p: Vec<f64>| {
            Sounding::new("environment.atmosphere", a, t, p, 1000.0)
                .unwrap_err()
                .to_string()
        };
        let e = bad(vec![0.0], vec![280.0], vec![1e5]);
        assert!(e.contains("at least two"), "{e}");
        let e = bad(vec![0.0, 1.0], vec![280.0, -1.0], vec![1e5, 9e4]);
        assert!(e.contains("temperature_k[1]"), "{e}");
        let e = bad(vec![0.0, 1.0], vec![280.0, 270.0], vec![1e5, 1.000_001e5]);
        assert!(e.contains("decrease"), "{e}");
        let e = bad(vec![1.0, 0.0], vec![280.0, 270.0], vec![1e5, 9e4]);
        assert!(e.contains("environment.atmosphere"), "{e}");
        assert!(Sounding::new("s", vec![0.0, 1.0], vec![1.0, 1.0], vec![2.0, 1.0], 0.0).is_err());
        let moist = |tv: Vec<f64>| {
            Sounding::moist(
                "environment.atmosphere",
                vec![0.0, 1.0],
                vec![280.0, 270.0],
                Some(tv),
                vec![1e5, 9e4],
                1000.0,
            )
            .unwrap_err()
            .to_string()
        };
        let e = moist(vec![281.0, 269.9]);
        assert!(
            e.contains("virtual_temperature_k[1] = 269.9 is below"),
            "{e}"
        );
        let e = moist(vec![281.0]);
        assert!(e.contains("virtual_temperature_k has 1 values"), "{e}");
        let e = moist(vec![281.0, f64::NAN]);
        assert!(e.contains("virtual_temperature_k[1]"), "{e}");
    }

    #[test]
    fn equal_pressures_at_rising_heights_hold_the_pressure() {
        // Two levels 3 m apart with one rounded pressure (BOI 2010-12-09 12Z: 115.0 hPa at
        // 15 237 and 15 240 gpm): finite, positive, the levels' pressure at both ends, and no
        // more than the layer's hydrostatic drop below it in between.
        let s = Sounding::new(
            "s",
            vec![15_000.0, 15_273.0, 15_276.0, 16_000.0],
            vec![217.0, 215.25, 215.25, 214.0],
            vec![12_200.0, 11_500.0, 11_500.0, 10_400.0],
            1000.0,
        )
        .unwrap();
        let atm = Atmosphere::standard();
        for k in 0..=30 {
            let z = 15_273.0 + 0.1 * f64::from(k);
            let a = s.sample(&atm, z);
            assert!(
                a.pressure_pa.is_finite() && a.density_kg_m3.is_finite(),
                "{z}"
            );
            let drop = G0_MPS2 * 3.0 / (R_AIR_J_KG_K * 215.25);
            assert!(
                (a.pressure_pa / 11_500.0 - 1.0).abs() <= drop,
                "{z}: {}",
                a.pressure_pa
            );
        }
        assert!((s.t_p(15_273.0).1 / 11_500.0 - 1.0).abs() < 1e-15);
        assert!((s.t_p(15_276.0).1 / 11_500.0 - 1.0).abs() < 1e-15);
    }

    #[test]
    fn moist_air_takes_the_virtual_temperature_for_density_and_the_layers() {
        let (z, t, p) = (
            vec![0.0, 1000.0, 3000.0],
            vec![300.0, 293.0, 280.0],
            vec![100_000.0, 89_000.0, 70_000.0],
        );
        let tv = vec![303.0, 295.0, 280.5];
        let dry = Sounding::new("s", z.clone(), t.clone(), p.clone(), 2000.0).unwrap();
        let wet = Sounding::moist("s", z.clone(), t.clone(), Some(tv), p.clone(), 2000.0).unwrap();
        // A virtual temperature equal to the temperature is dry air, bit for bit.
        let same = Sounding::moist("s", z, t.clone(), Some(t), p, 2000.0).unwrap();
        assert_eq!(same, dry);
        let atm = Atmosphere::new(2.0).unwrap();
        for zz in [
            -300.0, 0.0, 500.0, 1000.0, 2200.0, 3000.0, 4000.0, 5000.0, 6000.0,
        ] {
            let (a, b) = (dry.sample(&atm, zz), wet.sample(&atm, zz));
            assert_eq!(
                a.temperature_k, b.temperature_k,
                "T is the temperature at {zz}"
            );
            let (_, tv_z, p_z) = wet.t_tv_p(zz);
            assert_eq!(b.pressure_pa, p_z);
            let rho = p_z / (R_AIR_J_KG_K * (tv_z + 2.0));
            assert!((b.density_kg_m3 / rho - 1.0).abs() < 1e-15, "{zz}");
            if zz >= 5000.0 {
                assert_eq!(b.density_kg_m3, a.density_kg_m3, "US76 above the blend");
            } else {
                assert!(
                    b.density_kg_m3 < a.density_kg_m3,
                    "moist air is lighter at {zz}"
                );
            }
        }
        // Levels keep their pressures; between them the layer is hydrostatic in T_v: at mid
        // layer, the isothermal-equivalent check of the layer formula with T_v.
        assert!((wet.t_p(1000.0).1 / 89_000.0 - 1.0).abs() < 1e-15);
        let k = -G0_MPS2 * 1000.0 / (R_AIR_J_KG_K * (295.0 - 303.0));
        let c = (0.89_f64).ln() - k * (295.0_f64 / 303.0).ln();
        let want = 100_000.0 * (k * (299.0_f64 / 303.0).ln() + 0.5 * c).exp();
        assert!((wet.t_p(500.0).1 / want - 1.0).abs() < 1e-14);
        // Below the lowest level: isothermal in T_v.
        let want = 100_000.0 * (G0_MPS2 * 300.0 / (R_AIR_J_KG_K * 303.0)).exp();
        assert!((wet.t_p(-300.0).1 / want - 1.0).abs() < 1e-14);
    }
}

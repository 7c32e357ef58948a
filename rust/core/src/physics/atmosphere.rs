//! U.S. Standard Atmosphere 1976 (lower atmosphere, the seven layers up to 84.852 km
//! geopotential = 86 km geometric) and simple gravity models.
//!
//! Inputs are geometric altitudes Z above mean sea level; the layer formulas are evaluated in
//! geopotential altitude H = r0·Z/(r0 + Z), r0 = 6 356 766 m, as the standard prescribes.
//! Constants are those of the 1976 document: R* = 8314.32 J/(kmol·K), M0 = 28.9644 kg/kmol,
//! g0 = 9.80665 m/s², γ = 1.4.
//!
//! Validity range and clamping: the model covers Z ∈ [−5 km, 86 km]. Altitudes outside are
//! clamped to the nearest end (above 86 km the sample of 86 km is returned, below −5 km that of
//! −5 km), so an integrator that overshoots never sees a discontinuity or a NaN. A NaN altitude
//! gives a NaN sample, so that the caller's own checks see it.
//!
//! Temperature: the reported temperature is the standard's molecular-scale temperature T_M. It
//! equals the kinetic temperature up to 80 km; between 80 and 86 km the standard's kinetic
//! temperature is lower by at most 0.04 % (M/M0 = 0.999579 at 86 km). Density and speed of sound
//! are defined from T_M by the standard, so they are exact there.

use crate::error::{finite, CoreError, CoreResult};

/// The 1976 document's constants (declared in [`crate::constants`]).
pub use crate::constants::{G0_MPS2, GAMMA_AIR, M0_KG_KMOL, R0_M, R_AIR_J_KG_K, R_STAR_J_KMOL_K};

/// Lowest geometric altitude of the model, m; lower altitudes are clamped to it.
pub const MIN_ALTITUDE_M: f64 = -5_000.0;
/// Highest geometric altitude of the model, m (top of the 7th layer); higher altitudes are
/// clamped to it.
pub const MAX_ALTITUDE_M: f64 = 86_000.0;

/// g0·M0/R*, K/m: the hydrostatic constant of the layer formulas.
const GMR_K_PER_M: f64 = G0_MPS2 * M0_KG_KMOL / R_STAR_J_KMOL_K;
const GAMMA_R: f64 = GAMMA_AIR * R_AIR_J_KG_K;

/// One layer of constant lapse rate, with everything the hot path needs precomputed.
#[derive(Clone, Copy, Debug)]
struct Layer {
    /// Geopotential altitude of the base, m.
    h_base_m: f64,
    /// Molecular-scale temperature at the base, K.
    t_base_k: f64,
    /// Pressure at the base, Pa.
    p_base_pa: f64,
    /// Lapse rate dT/dH, K/m.
    lapse_k_per_m: f64,
    /// Gradient layers: exponent of p/pb = (Tb/T)^(g0·M0/(R*·L)).
    /// Isothermal layers: −g0·M0/(R*·Tb), the factor of dH in p/pb = exp(...).
    k: f64,
}

/// Builds a gradient layer. A macro, not a `const fn`, because float arithmetic in `const fn`
/// needs Rust 1.82 and the workspace's MSRV is 1.80 (const items are fine).
macro_rules! gradient {
    ($h:expr, $t:expr, $p:expr, $l:expr) => {
        Layer {
            h_base_m: $h,
            t_base_k: $t,
            p_base_pa: $p,
            lapse_k_per_m: $l,
            k: GMR_K_PER_M / $l,
        }
    };
}
macro_rules! isothermal {
    ($h:expr, $t:expr, $p:expr) => {
        Layer {
            h_base_m: $h,
            t_base_k: $t,
            p_base_pa: $p,
            lapse_k_per_m: 0.0,
            k: -GMR_K_PER_M / $t,
        }
    };
}

/// The seven layers. Base pressures are the hydrostatic integration of the layer formulas from
/// 101 325 Pa (computed at 40 digits; they match the standard's table of P_b, e.g. 22 632.06 Pa
/// at 11 km; `tests::base_pressures_are_hydrostatic` recomputes them).
const LAYERS: [Layer; 7] = [
    gradient!(0.0, 288.15, 101_325.0, -0.0065),
    isothermal!(11_000.0, 216.65, 22_632.063_973_462_93),
    gradient!(20_000.0, 216.65, 5_474.888_669_677_78, 0.001),
    gradient!(32_000.0, 228.65, 868.018_684_755_227_3, 0.0028),
    isothermal!(47_000.0, 270.65, 110.906_305_554_965_9),
    gradient!(51_000.0, 270.65, 66.938_873_118_687_27, -0.0028),
    gradient!(71_000.0, 214.65, 3.956_420_428_040_729, -0.002),
];

/// Atmospheric state at one altitude (of each lane: `physics::lanes`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtmosphereSample<T: crate::physics::lanes::Real = f64> {
    /// Temperature, K (molecular-scale temperature, see the module docs; includes the offset).
    pub temperature_k: T,
    /// Static pressure, Pa.
    pub pressure_pa: T,
    /// Density, kg/m³.
    pub density_kg_m3: T,
    /// Speed of sound, m/s.
    pub speed_of_sound_mps: T,
}

/// U.S. Standard Atmosphere 1976 with an optional uniform temperature offset ("hot/cold day").
///
/// The offset is added to the standard temperature at every altitude. The pressure is kept that
/// of the standard day at the same geometric altitude (it is not re-integrated hydrostatically
/// with the offset temperature); density follows from the gas law with the offset temperature,
/// ρ = p/(R·(T + ΔT)), and the speed of sound from √(γ·R·(T + ΔT)). This is the usual
/// "ISA + ΔT at fixed pressure altitude" convention: it changes ρ and a by a few percent and
/// leaves p untouched, so a dispersion on ΔT is a pure density/Mach dispersion.
#[derive(Clone, Debug, PartialEq)]
pub struct Atmosphere {
    /// Uniform temperature offset added to the standard temperature, K. Must be finite and
    /// greater than −186.946 K (the standard's coldest temperature) for the sample to be
    /// physical; [`Atmosphere::new`] enforces this.
    pub temperature_offset_k: f64,
    /// The process's anchors, held so that a sample reads them without the `OnceLock`'s check.
    anchors: Anchors,
}

/// A reference to the anchor table: not part of an atmosphere's value (there is one table).
#[derive(Clone, Copy)]
struct Anchors(&'static [Anchor; ANCHOR_COUNT]);

impl Anchors {
    fn get() -> Self {
        Anchors(&anchor_table().anchors)
    }
}

impl std::fmt::Debug for Anchors {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("US76 anchors")
    }
}

impl PartialEq for Anchors {
    fn eq(&self, _: &Anchors) -> bool {
        true
    }
}

impl Default for Atmosphere {
    fn default() -> Self {
        Self::standard()
    }
}

impl Atmosphere {
    /// The standard day (no offset).
    pub fn standard() -> Self {
        Atmosphere {
            temperature_offset_k: 0.0,
            anchors: Anchors::get(),
        }
    }

    /// A standard atmosphere with a uniform temperature offset, K. Rejects non-finite offsets
    /// and offsets that would bring the temperature to or below 0 K somewhere in the model.
    pub fn new(temperature_offset_k: f64) -> CoreResult<Self> {
        let dt = finite("atmosphere.temperature_offset_k", temperature_offset_k)?;
        // Coldest point of the model: the top of the 7th layer.
        let t_min = LAYERS[6].t_base_k
            + LAYERS[6].lapse_k_per_m
                * (geopotential_altitude_m(MAX_ALTITUDE_M) - LAYERS[6].h_base_m);
        if t_min + dt <= 0.0 {
            return Err(CoreError::value(
                "atmosphere.temperature_offset_k",
                dt,
                format!("temperature would be <= 0 K (the standard's minimum is {t_min:.3} K)"),
            ));
        }
        Ok(Atmosphere {
            temperature_offset_k: dt,
            anchors: Anchors::get(),
        })
    }

    /// Temperature, pressure, density and speed of sound at a geometric altitude, m.
    ///
    /// Altitudes outside [−5 km, 86 km] are clamped (see the module docs); NaN gives NaN.
    /// The hot path of every right-hand side: instead of the layer formula's `ln` and `exp`
    /// it expands about the tabulated anchor just below (every 20 m of geopotential altitude,
    /// computed once per process with the exact formula), where p/p_a = (1 + u)^(−k) (or
    /// exp(k·dh) in an isothermal layer) is a degree-6 polynomial of a tiny u, evaluated by
    /// Estrin's scheme. Agrees with [`Atmosphere::sample_exact`] to its own rounding
    /// (`tests::anchored_sample_matches_exact_formula`).
    #[inline(always)]
    pub fn sample(&self, alt_geometric_m: f64) -> AtmosphereSample {
        let z = alt_geometric_m.clamp(MIN_ALTITUDE_M, MAX_ALTITUDE_M);
        let h = geopotential_altitude_m(z);
        // NaN gives index 0 and then NaN everywhere below. A multiply, not a division (this is
        // on the RHS's critical path). fl(1/20) > 1/20, so an exact anchor
        // altitude always picks its own anchor; an altitude an ulp or so below an anchor may
        // pick that anchor (dh of about -1e-12 m, across a layer base the upper layer's
        // expansion), which agrees with the exact formula to rounding
        // (`tests::every_anchor_and_its_neighbours`).
        let a = &self.anchors.0[anchor_index((h - ANCHOR_H_MIN_M) * (1.0 / ANCHOR_SPACING_M))];
        let c = &a.coeffs;
        let dh = h - a.h_m;
        let u = a.u_per_m * dh;
        let u2 = u * u;
        let u4 = u2 * u2;
        let ratio =
            (c[0] + c[1] * u) + u2 * (c[2] + c[3] * u) + u4 * ((c[4] + c[5] * u) + u2 * c[6]);
        self.finish(a.t_k + a.lapse_k_per_m * dh, a.p_pa * ratio)
    }

    /// The same sample from the layer formula itself (one `ln` and one `exp`): the reference
    /// the anchored [`Atmosphere::sample`] is checked against.
    pub fn sample_exact(&self, alt_geometric_m: f64) -> AtmosphereSample {
        let z = alt_geometric_m.clamp(MIN_ALTITUDE_M, MAX_ALTITUDE_M);
        let (t_std, p) = standard_t_p(geopotential_altitude_m(z));
        self.finish(t_std, p)
    }

    /// The sample of a base temperature (K, before the offset) and a pressure (Pa): the offset
    /// added to the temperature, density from the gas law, speed of sound from the temperature.
    /// What [`Atmosphere::sample`] finishes with, and what a sounding's profile goes through
    /// (`crate::physics::sounding`), so both treat `temperature_offset_k` alike.
    #[inline]
    pub fn finish(&self, t_std_k: f64, p_pa: f64) -> AtmosphereSample {
        self.finish_virtual(t_std_k, t_std_k, p_pa)
    }

    /// [`Atmosphere::finish`] of moist air: the temperature reported is `t_k`, density and
    /// speed of sound come from the virtual temperature `tv_k` (K, before the offset; the
    /// offset is added to both), rho = p / (R_d T_v) and a = sqrt(gamma R_d T_v). The latter
    /// keeps dry air's gamma: moist air's own gamma R is within 0.1 % of it up to a mixing
    /// ratio of 20 g/kg. With `tv_k == t_k` this is dry air, operation for operation.
    #[inline]
    pub fn finish_virtual(&self, t_k: f64, tv_k: f64, p_pa: f64) -> AtmosphereSample {
        let t = t_k + self.temperature_offset_k;
        let tv = tv_k + self.temperature_offset_k;
        // 1/(R T) does not wait for the pressure polynomial: it runs beside it.
        let inv_rt = 1.0 / (R_AIR_J_KG_K * tv);
        AtmosphereSample {
            temperature_k: t,
            pressure_pa: p_pa,
            density_kg_m3: p_pa * inv_rt,
            speed_of_sound_mps: (GAMMA_R * tv).sqrt(),
        }
    }
}

/// Standard-day molecular-scale temperature (K) and pressure (Pa) at geopotential altitude
/// `h` (m), from the layer formulas.
fn standard_t_p(h: f64) -> (f64, f64) {
    let layer = &LAYERS[layer_index(h)];
    let dh = h - layer.h_base_m;
    // p/pb = exp(arg) in both kinds of layer. Gradient layers: (Tb/T)^k written as
    // exp(k·ln(Tb/T)) (|k·ln(Tb/T)| < 3 in every layer, so the rounding of ln is not amplified).
    let (t_std, arg) = if layer.lapse_k_per_m == 0.0 {
        (layer.t_base_k, layer.k * dh)
    } else {
        let t = layer.t_base_k + layer.lapse_k_per_m * dh;
        (t, layer.k * (layer.t_base_k / t).ln())
    };
    (t_std, layer.p_base_pa * arg.exp())
}

/// Spacing of the anchors in geopotential altitude, m. Every layer base is a multiple of it
/// above [`ANCHOR_H_MIN_M`], so an anchor and every altitude it serves share one layer.
const ANCHOR_SPACING_M: f64 = 20.0;
/// First anchor, m geopotential: just below the model's floor (−5 km geometric = −5003.9 m).
const ANCHOR_H_MIN_M: f64 = -5_020.0;
/// Terms of the pressure-ratio polynomial. Over 20 m the largest term left out is below
/// 2e-21 relative in every layer (u <= 4.6e-4 with |k| <= 5.3 in the troposphere, u <= 9.2e-5
/// with k = 34.2 in the 20-32 km layer, |k·dh| <= 3.2e-3 isothermal).
const RATIO_TERMS: usize = 7;

/// Number of anchors: from [`ANCHOR_H_MIN_M`] to the first at or above the model's top
/// (84 852.05 m geopotential), 20 m apart (`tests::anchor_count`). A constant, so that the
/// anchor read by [`Atmosphere::sample`] needs no bounds check.
const ANCHOR_COUNT: usize = 4495;

/// A point of the standard day every 20 m: what [`Atmosphere::sample`] expands about.
#[derive(Clone, Copy, Debug)]
struct Anchor {
    h_m: f64,
    t_k: f64,
    p_pa: f64,
    lapse_k_per_m: f64,
    /// The expansion variable per metre: L/T_a (gradient layers, T/T_a = 1 + u) or 1
    /// (isothermal layers, u = dh).
    u_per_m: f64,
    /// Its layer's p/p_a as a polynomial in u: binomial coefficients of (1 + u)^(−k)
    /// (gradient) or k^n/n! of exp(k·u) (isothermal). Held by every anchor of the layer, so
    /// the sample reads them beside the anchor (a flight spans a few anchors, not the table).
    coeffs: [f64; RATIO_TERMS],
}

struct AnchorTable {
    anchors: Box<[Anchor; ANCHOR_COUNT]>,
}

/// The anchor for `f` = (h − [`ANCHOR_H_MIN_M`]) / [`ANCHOR_SPACING_M`]: `f` truncated, at
/// most the last (a negative `f` gives the last too). In the model's range (`f` in
/// 0.8..4493.7) the truncation is that of `f as usize`; the conversion goes through `i64`,
/// whose saturating form costs half the instructions of the unsigned one (no second
/// conversion for the upper half of `u64`). NaN gives index 0.
#[inline(always)]
fn anchor_index(f: f64) -> usize {
    (f as i64 as usize).min(ANCHOR_COUNT - 1)
}

fn anchor_table() -> &'static AnchorTable {
    static TABLE: std::sync::OnceLock<AnchorTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut coeffs = [[0.0; RATIO_TERMS]; 7];
        for (c, layer) in coeffs.iter_mut().zip(&LAYERS) {
            c[0] = 1.0;
            for n in 1..RATIO_TERMS {
                let nf = n as f64;
                c[n] = if layer.lapse_k_per_m == 0.0 {
                    c[n - 1] * layer.k / nf
                } else {
                    c[n - 1] * (-layer.k - (nf - 1.0)) / nf
                };
            }
        }
        let anchors: Vec<Anchor> = (0..ANCHOR_COUNT)
            .map(|i| {
                let h = ANCHOR_H_MIN_M + i as f64 * ANCHOR_SPACING_M;
                let li = layer_index(h);
                let l = &LAYERS[li];
                let (t, p) = standard_t_p(h);
                Anchor {
                    h_m: h,
                    t_k: t,
                    p_pa: p,
                    lapse_k_per_m: l.lapse_k_per_m,
                    u_per_m: if l.lapse_k_per_m == 0.0 {
                        1.0
                    } else {
                        l.lapse_k_per_m / t
                    },
                    coeffs: coeffs[li],
                }
            })
            .collect();
        let anchors = anchors
            .into_boxed_slice()
            .try_into()
            .unwrap_or_else(|_| unreachable!("ANCHOR_COUNT anchors"));
        AnchorTable { anchors }
    })
}

/// Index of the layer containing geopotential altitude `h` (m). Linear scan from the ground up:
/// descent trajectories spend most of their time in the first layer or two, so this usually
/// exits after one or two comparisons. Below 0 m (and for NaN) it returns the first layer.
#[inline]
fn layer_index(h: f64) -> usize {
    let mut i = 0;
    while i + 1 < LAYERS.len() && h >= LAYERS[i + 1].h_base_m {
        i += 1;
    }
    i
}

/// Geopotential altitude H (m) of a geometric altitude Z (m): H = r0·Z/(r0 + Z), r0 = 6 356 766 m.
#[inline]
pub fn geopotential_altitude_m(z_m: f64) -> f64 {
    R0_M * z_m / (R0_M + z_m)
}

/// Geometric altitude Z (m) of a geopotential altitude H (m): Z = r0·H/(r0 − H), the inverse of
/// [`geopotential_altitude_m`].
#[inline]
pub fn geometric_altitude_m(h_m: f64) -> f64 {
    R0_M * h_m / (R0_M - h_m)
}

/// Gravitational acceleration magnitude as a function of altitude above the reference surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gravity {
    /// Uniform gravity, m/s².
    Constant { g_mps2: f64 },
    /// Point-mass gravity μ/(R + h)², with μ in m³/s² and reference radius R in m.
    InverseSquare { mu_m3_s2: f64, radius_m: f64 },
}

impl Default for Gravity {
    fn default() -> Self {
        Self::standard()
    }
}

impl Gravity {
    /// Earth's gravitational parameter (WGS-84 / EGM96), m³/s².
    pub const EARTH_MU_M3_S2: f64 = 3.986_004_418e14;
    /// Mean Earth radius used with [`Gravity::inverse_square_default`], m.
    pub const EARTH_RADIUS_M: f64 = 6_371_007.180_9;

    /// Constant standard gravity g0 = 9.80665 m/s².
    pub fn standard() -> Self {
        Gravity::Constant { g_mps2: G0_MPS2 }
    }

    /// Inverse-square gravity with μ = 3.986004418e14 m³/s² and R = 6 371 007.1809 m (the
    /// round, non-rotating Earth of the NESC check cases).
    pub fn inverse_square_default() -> Self {
        Gravity::InverseSquare {
            mu_m3_s2: Self::EARTH_MU_M3_S2,
            radius_m: Self::EARTH_RADIUS_M,
        }
    }

    /// The gravity of the 1976 standard itself: g0·(r0/(r0 + Z))², r0 = 6 356 766 m.
    pub fn us76() -> Self {
        Gravity::InverseSquare {
            mu_m3_s2: G0_MPS2 * R0_M * R0_M,
            radius_m: R0_M,
        }
    }

    /// Checked constant gravity; `field` names the scenario entry in errors.
    pub fn constant(field: &str, g_mps2: f64) -> CoreResult<Self> {
        // Zero is allowed: gravity-free check cases (conservation, drag-only flight).
        Ok(Gravity::Constant {
            g_mps2: crate::error::non_negative(field, g_mps2)?,
        })
    }

    /// Checked inverse-square gravity; `field` names the scenario entry in errors.
    pub fn inverse_square(field: &str, mu_m3_s2: f64, radius_m: f64) -> CoreResult<Self> {
        Ok(Gravity::InverseSquare {
            mu_m3_s2: crate::error::positive(&format!("{field}.mu_m3_s2"), mu_m3_s2)?,
            radius_m: crate::error::positive(&format!("{field}.radius_m"), radius_m)?,
        })
    }

    /// Gravitational potential per unit mass at altitude `alt_m`, relative to altitude 0,
    /// J/kg (g h, or mu/R - mu/(R + h)).
    pub fn potential_j_per_kg(&self, alt_m: f64) -> f64 {
        match *self {
            Gravity::Constant { g_mps2 } => g_mps2 * alt_m,
            Gravity::InverseSquare { mu_m3_s2, radius_m } => {
                mu_m3_s2 * alt_m / (radius_m * (radius_m + alt_m))
            }
        }
    }

    /// Magnitude of the gravitational acceleration at altitude `alt_m` (m), m/s².
    #[inline]
    pub fn accel_mps2(&self, alt_m: f64) -> f64 {
        match *self {
            Gravity::Constant { g_mps2 } => g_mps2,
            Gravity::InverseSquare { mu_m3_s2, radius_m } => {
                let r = radius_m + alt_m;
                mu_m3_s2 / (r * r)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base_pressures_are_hydrostatic() {
        // Integrate layer by layer from 101325 Pa with the runtime formulas; the hard-coded
        // base pressures and temperatures must agree to rounding.
        let mut p = 101_325.0_f64;
        let mut t = 288.15_f64;
        for (i, l) in LAYERS.iter().enumerate() {
            assert!(
                (l.p_base_pa / p - 1.0).abs() < 1e-13,
                "layer {i}: {} vs {p}",
                l.p_base_pa
            );
            assert!(
                (l.t_base_k - t).abs() < 1e-9,
                "layer {i}: {} vs {t}",
                l.t_base_k
            );
            let h_top = LAYERS.get(i + 1).map_or(84_852.0, |n| n.h_base_m);
            let dh = h_top - l.h_base_m;
            if l.lapse_k_per_m == 0.0 {
                p *= (-GMR_K_PER_M * dh / t).exp();
            } else {
                let t_top = t + l.lapse_k_per_m * dh;
                p *= (t / t_top).powf(GMR_K_PER_M / l.lapse_k_per_m);
                t = t_top;
            }
        }
        // Standard's tabulated top: 0.3733836 Pa, 186.946 K at 84.852 km.
        assert!((p / 0.373_383_6 - 1.0).abs() < 1e-6);
        assert!((t - 186.946).abs() < 1e-9);
    }

    #[test]
    fn matches_40_digit_evaluation_of_the_standard() {
        // (Z m, T K, p Pa) from the 1976 formulas evaluated with mpmath at 40 digits, one or
        // more points per layer: checks the implementation (exp/ln form, constants, layer
        // search) far below the rounding of the published tables.
        let reference = [
            (-5000.0, 320.67558343616565, 177761.50048145937),
            (-500.0, 291.40025565324044, 107478.00229517762),
            (5000.0, 255.6755432218035, 54048.2861457614),
            (12500.0, 216.65, 17934.0911004936),
            (25000.0, 221.55206472628424, 2549.2229923759237),
            (40000.0, 250.34964610242113, 287.143955463439),
            (49000.0, 270.65, 90.33679305105943),
            (60000.0, 247.02088477279676, 21.958666139698348),
            (80000.0, 198.63857625086885, 1.0524735450545397),
            (86000.0, 186.9459083101885, 0.3733804618310579),
        ];
        let atm = Atmosphere::standard();
        for (z, t, p) in reference {
            let s = atm.sample(z);
            assert!(
                (s.temperature_k / t - 1.0).abs() < 1e-14,
                "T at {z}: {}",
                s.temperature_k
            );
            assert!(
                (s.pressure_pa / p - 1.0).abs() < 1e-13,
                "p at {z}: {}",
                s.pressure_pa
            );
            let rho = p * M0_KG_KMOL / (R_STAR_J_KMOL_K * t);
            assert!((s.density_kg_m3 / rho - 1.0).abs() < 1e-13, "rho at {z}");
        }
    }

    #[test]
    fn anchored_sample_matches_exact_formula() {
        // Every layer, with and without an offset, on a sweep that is not commensurate with
        // the 50 m anchors (so anchor points, mid-cells and cell ends are all visited).
        for dt in [0.0, -30.0, 25.0] {
            let atm = Atmosphere::new(dt).unwrap();
            let mut worst = [0.0_f64; 4];
            let mut z = MIN_ALTITUDE_M;
            while z <= MAX_ALTITUDE_M {
                let (a, b) = (atm.sample(z), atm.sample_exact(z));
                for (w, (x, y)) in worst.iter_mut().zip([
                    (a.temperature_k, b.temperature_k),
                    (a.pressure_pa, b.pressure_pa),
                    (a.density_kg_m3, b.density_kg_m3),
                    (a.speed_of_sound_mps, b.speed_of_sound_mps),
                ]) {
                    *w = w.max((x / y - 1.0).abs());
                }
                z += 0.731;
            }
            // T and a to an ulp or two; p and rho to the rounding of the exact formula itself,
            // whose exp(k·ln(Tb/T)) amplifies the ulp of ln by |k·ln| <= 3 (both stay within
            // 1e-13 of the 40-digit values below).
            assert!(worst[0] < 1e-15 && worst[3] < 1e-15, "dT {dt}: {worst:?}");
            assert!(worst[1] < 2e-14 && worst[2] < 2e-14, "dT {dt}: {worst:?}");
        }
        // Exactly at a layer base the anchor is the base itself.
        let atm = Atmosphere::standard();
        let z = geometric_altitude_m(11_000.0);
        assert!((atm.sample(z).pressure_pa / 22_632.063_973_462_93 - 1.0).abs() < 1e-14);
    }

    #[test]
    fn anchor_count() {
        // The first anchor at or above the model's top is the last one.
        let h_top = geopotential_altitude_m(MAX_ALTITUDE_M);
        let n = ((h_top - ANCHOR_H_MIN_M) / ANCHOR_SPACING_M).ceil() as usize + 1;
        assert_eq!(n, ANCHOR_COUNT);
        let last = &anchor_table().anchors[ANCHOR_COUNT - 1];
        assert!(last.h_m >= h_top && last.h_m - ANCHOR_SPACING_M < h_top);
    }

    #[test]
    fn anchor_index_truncates_as_the_cast() {
        // In the model's range and at its ends, the index is `f as usize`; beyond, the last.
        let (lo, hi) = (
            (geopotential_altitude_m(MIN_ALTITUDE_M) - ANCHOR_H_MIN_M) / ANCHOR_SPACING_M,
            (geopotential_altitude_m(MAX_ALTITUDE_M) - ANCHOR_H_MIN_M) / ANCHOR_SPACING_M,
        );
        let mut f = 0.0;
        while f < ANCHOR_COUNT as f64 + 3.0 {
            for g in [f, f64::from_bits(f.to_bits() + 1), f + 0.999_999_999] {
                let want = (g as usize).min(ANCHOR_COUNT - 1);
                assert_eq!(anchor_index(g), want, "f = {g}");
            }
            f += 0.25;
        }
        for g in [lo, hi, 1e300, f64::INFINITY] {
            assert_eq!(
                anchor_index(g),
                (g as usize).min(ANCHOR_COUNT - 1),
                "f = {g}"
            );
        }
        assert_eq!(anchor_index(f64::NAN), 0);
        assert_eq!(anchor_index(-1.0), ANCHOR_COUNT - 1);
    }

    /// The sample as it was written before round 5 (the layer's coefficients read from a table
    /// of their own, the index from a saturating cast): the reference for bit for bit.
    fn sample_first_form(atm: &Atmosphere, alt_geometric_m: f64) -> AtmosphereSample {
        let z = alt_geometric_m.clamp(MIN_ALTITUDE_M, MAX_ALTITUDE_M);
        let h = geopotential_altitude_m(z);
        let anchors = &anchor_table().anchors;
        let i = (((h - ANCHOR_H_MIN_M) * (1.0 / ANCHOR_SPACING_M)) as usize).min(anchors.len() - 1);
        let a = &anchors[i];
        let c = &a.coeffs;
        let dh = h - a.h_m;
        let u = a.u_per_m * dh;
        let u2 = u * u;
        let u4 = u2 * u2;
        let ratio =
            (c[0] + c[1] * u) + u2 * (c[2] + c[3] * u) + u4 * ((c[4] + c[5] * u) + u2 * c[6]);
        atm.finish(a.t_k + a.lapse_k_per_m * dh, a.p_pa * ratio)
    }

    fn same_sample_bits(atm: &Atmosphere, z: f64) {
        let (a, b) = (atm.sample(z), sample_first_form(atm, z));
        let bits = |s: AtmosphereSample| {
            [
                s.temperature_k,
                s.pressure_pa,
                s.density_kg_m3,
                s.speed_of_sound_mps,
            ]
            .map(f64::to_bits)
        };
        if z.is_nan() {
            assert!(bits(a) == bits(b), "z = NaN: {a:?} vs {b:?}");
        } else {
            assert_eq!(bits(a), bits(b), "z = {z}");
        }
    }

    #[test]
    fn the_same_bits_as_the_first_form() {
        // Every anchor and an ulp either side, the clamp limits and beyond, NaN, infinities,
        // and a sweep; with and without an offset.
        for dt in [0.0, -30.0, 25.0] {
            let atm = Atmosphere::new(dt).unwrap();
            for a in anchor_table().anchors.iter() {
                let z = geometric_altitude_m(a.h_m);
                for zz in [z, z.next_up(), z.next_down()] {
                    same_sample_bits(&atm, zz);
                }
            }
            for z in [
                MIN_ALTITUDE_M,
                MAX_ALTITUDE_M,
                -1e9,
                1e9,
                0.0,
                -0.0,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
            ] {
                same_sample_bits(&atm, z);
            }
            let mut z = -6_000.0;
            while z < 90_000.0 {
                same_sample_bits(&atm, z);
                z += 0.377;
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn the_same_bits_for_random_altitudes(z in -6.0e3f64..9.0e4, bits in proptest::num::u64::ANY) {
            let atm = Atmosphere::standard();
            same_sample_bits(&atm, z);
            same_sample_bits(&atm, f64::from_bits(bits));
        }
    }

    #[test]
    fn every_anchor_and_its_neighbours() {
        // The anchor index where it changes: at each anchor and a few ulps either side of it
        // (the altitude is geometric, so step z; H follows monotonically), and at the clamp
        // limits. Every sample must agree with the exact formula.
        fn step(x: f64, up: bool) -> f64 {
            if x == 0.0 {
                let tiny = f64::from_bits(1);
                return if up { tiny } else { -tiny };
            }
            let b = x.to_bits();
            f64::from_bits(if (x > 0.0) == up { b + 1 } else { b - 1 })
        }
        let atm = Atmosphere::standard();
        let table = anchor_table();
        let check = |z: f64| {
            let (a, b) = (atm.sample(z), atm.sample_exact(z));
            assert!(
                (a.temperature_k / b.temperature_k - 1.0).abs() < 1e-15,
                "T at z = {z}"
            );
            assert!(
                (a.pressure_pa / b.pressure_pa - 1.0).abs() < 2e-14,
                "p at z = {z}"
            );
        };
        let (h_lo, h_hi) = (
            geopotential_altitude_m(MIN_ALTITUDE_M),
            geopotential_altitude_m(MAX_ALTITUDE_M),
        );
        for a in table.anchors.iter() {
            // Exactly at an anchor the index is that anchor's own (fl(1/20) > 1/20).
            let i = ((a.h_m - ANCHOR_H_MIN_M) * (1.0 / ANCHOR_SPACING_M)) as usize;
            assert_eq!(table.anchors[i].h_m, a.h_m);
            if a.h_m < h_lo || a.h_m > h_hi {
                continue;
            }
            let z0 = geometric_altitude_m(a.h_m);
            for up in [false, true] {
                let mut z = z0;
                for _ in 0..6 {
                    check(z);
                    z = step(z, up);
                }
            }
        }
        for z in [MIN_ALTITUDE_M, MAX_ALTITUDE_M] {
            let h = geopotential_altitude_m(z);
            let i = ((h - ANCHOR_H_MIN_M) * (1.0 / ANCHOR_SPACING_M)) as usize;
            assert!(
                i < table.anchors.len() && table.anchors[i].h_m <= h,
                "z = {z}"
            );
            check(z);
        }
    }

    #[test]
    fn sea_level() {
        let s = Atmosphere::standard().sample(0.0);
        assert_eq!(s.temperature_k, 288.15);
        assert_eq!(s.pressure_pa, 101_325.0);
        assert!((s.density_kg_m3 - 1.225).abs() < 1e-5);
        assert!((s.speed_of_sound_mps - 340.294).abs() < 1e-3);
    }

    #[test]
    fn continuous_at_layer_bases() {
        let atm = Atmosphere::standard();
        for l in &LAYERS[1..] {
            let z = geometric_altitude_m(l.h_base_m);
            let below = atm.sample(z - 1e-6);
            let above = atm.sample(z + 1e-6);
            assert!((below.pressure_pa / above.pressure_pa - 1.0).abs() < 1e-9);
            assert!((below.temperature_k - above.temperature_k).abs() < 1e-6);
        }
    }

    #[test]
    fn clamps_outside_range_and_propagates_nan() {
        let atm = Atmosphere::standard();
        assert_eq!(atm.sample(1.0e6), atm.sample(MAX_ALTITUDE_M));
        assert_eq!(atm.sample(f64::INFINITY), atm.sample(MAX_ALTITUDE_M));
        assert_eq!(atm.sample(-1.0e7), atm.sample(MIN_ALTITUDE_M));
        assert_eq!(atm.sample(f64::NEG_INFINITY), atm.sample(MIN_ALTITUDE_M));
        let top = atm.sample(MAX_ALTITUDE_M);
        assert!((top.temperature_k - 186.946).abs() < 1e-3);
        assert!((top.pressure_pa / 0.373_38 - 1.0).abs() < 1e-4);
        let n = atm.sample(f64::NAN);
        assert!(n.temperature_k.is_nan() && n.pressure_pa.is_nan() && n.density_kg_m3.is_nan());
    }

    #[test]
    fn geopotential_round_trip() {
        for z in [-5000.0, 0.0, 11_019.0, 50_000.0, 86_000.0] {
            let h = geopotential_altitude_m(z);
            assert!((geometric_altitude_m(h) - z).abs() < 1e-8);
        }
        assert!((geopotential_altitude_m(86_000.0) - 84_852.0).abs() < 0.05);
    }

    #[test]
    fn offset_validation() {
        assert!(Atmosphere::new(f64::NAN).is_err());
        assert!(Atmosphere::new(f64::INFINITY).is_err());
        assert!(Atmosphere::new(-200.0).is_err());
        let e = Atmosphere::new(f64::NAN).unwrap_err().to_string();
        assert!(e.contains("atmosphere.temperature_offset_k"), "{e}");
        assert_eq!(Atmosphere::new(-15.0).unwrap().temperature_offset_k, -15.0);
    }

    #[test]
    fn gravity_models() {
        assert_eq!(Gravity::standard().accel_mps2(1.0e4), 9.80665);
        let g = Gravity::inverse_square_default();
        assert!((g.accel_mps2(0.0) - 9.8200).abs() < 1e-3);
        let us = Gravity::us76();
        assert!((us.accel_mps2(0.0) - G0_MPS2).abs() < 1e-12);
        assert!(Gravity::constant("g", -1.0).is_err());
        let e = Gravity::inverse_square("env.gravity", 1.0, f64::NAN).unwrap_err();
        assert!(e.to_string().contains("env.gravity.radius_m"));
    }
}

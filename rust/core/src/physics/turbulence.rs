//! Atmospheric turbulence: a frozen field of horizontal gusts vs altitude, drawn from the
//! Dryden or von Kármán spectra of MIL-HDBK-1797 (MIL-F-8785C's model).
//!
//! Intensities and scale lengths (h above ground in ft, floored at 10 ft):
//! - low altitude, h <= 1000 ft: L_u = 2 L_v = h / (0.177 + 0.000823 h)^1.2 ft,
//!   sigma_u = sigma_v = 0.1 W20 / (0.177 + 0.000823 h)^0.4, W20 the wind speed at 20 ft
//!   (light 15 kt, moderate 30 kt, severe 45 kt);
//! - medium and high altitude, h >= 2000 ft: L_u = 2 L_v = 1750 ft (Dryden) or 2500 ft
//!   (von Kármán); sigma from the probability-of-exceedance curves (MIL-F-8785C figure 7 =
//!   MIL-HDBK-1797 figure 266: light 1e-2, moderate 1e-3, severe 1e-5);
//! - between 1000 and 2000 ft: both L_u and sigma interpolated linearly in h between the two.
//!
//! The field. A descending parachute crosses the air mass mostly vertically, and the
//! horizontal gust components are then transverse to its path: their spectrum along the
//! altitude is the lateral (v) form, in terms of kappa = Omega L_u (one-sided, unit variance):
//! - Dryden: S(kappa) = (1/pi) (1 + 3 kappa^2) / (1 + kappa^2)^2 (= MIL-HDBK-1797's
//!   sigma_v^2 (2 L_v/pi)(1 + 12 (L_v Omega)^2)/(1 + 4 (L_v Omega)^2)^2 with 2 L_v = L_u);
//! - von Kármán: S(kappa) = (1/pi) (1 + (8/3)(a kappa)^2) / (1 + (a kappa)^2)^(11/6),
//!   a = 1.339.
//!
//! The scale length changes with altitude, so each component is a unit-variance stationary
//! field g(xi) of the stretched coordinate xi(h) = integral of dh / L_u(h), times sigma(h):
//! near any altitude the field has the local scale length and intensity. g is a sum of
//! random-phase cosines, `MODES_PER_DECADE` per decade of kappa in [1e-3, 1e2], each with the
//! exact spectral power of its bin, at a random wavenumber inside the bin (so the field is
//! not periodic); the band holds 99.0 % (Dryden) / 96.5 % (von Kármán) of the variance, the rest
//! being eddies shorter than about L_u/16. It is tabulated every 0.01 in xi (at least 6 points
//! per wavelength of the shortest mode) and interpolated linearly, like the wind tables.
//!
//! Deterministic: one realisation per (seed, realization), from its own ChaCha8 stream
//! (key derived from `seed`, stream `realization`), independent of every other draw.
//! Limitations: no vertical gust component, and the field is a function of altitude only
//! (frozen along the horizontal), so a level run at constant altitude sees a constant gust.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{non_negative, CoreResult};

const FT_M: f64 = 0.3048;
const KT_MPS: f64 = 1852.0 / 3600.0;
/// Lowest altitude of the scale-length formulas, ft.
const H_FLOOR_FT: f64 = 10.0;

/// Wavenumber band of the field, kappa = Omega L_u.
pub const KAPPA_MIN: f64 = 1e-3;
pub const KAPPA_MAX: f64 = 1e2;
pub const MODES_PER_DECADE: usize = 24;
/// Spacing of the tabulated field in the stretched coordinate xi = integral dh / L_u.
pub const XI_STEP: f64 = 0.01;
/// Von Kármán's constant of the lateral spectrum (MIL-HDBK-1797).
const VK_A: f64 = 1.339;
/// Key mixed into the seed so the turbulence stream is unrelated to the dispersions' streams
/// of the same seed.
const TURBULENCE_KEY: u64 = 0x5455_5242_554C_454E; // "TURBULEN"
/// Most tabulated points of one field (a release at 86 km needs about 16 000).
const MAX_POINTS: usize = 200_000;

/// Altitudes of the probability-of-exceedance table, ft (MIL-F-8785C fig. 7).
const POE_ALT_FT: [f64; 12] = [
    500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0, 75000.0,
    80000.0,
];
/// RMS turbulence intensity, ft/s, for the probabilities of exceedance 2e-1, 1e-1, 1e-2,
/// 1e-3, 1e-4, 1e-5, 1e-6 (rows) at `POE_ALT_FT` (MIL-F-8785C fig. 7, MIL-HDBK-1797 fig. 266).
const POE_SIGMA_FPS: [[f64; 12]; 7] = [
    [3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0],
    [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0],
    [
        11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1,
    ],
    [
        15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1,
    ],
    [
        18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2,
    ],
];

/// The spectral form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spectrum {
    Dryden,
    VonKarman,
}

/// The MIL-HDBK-1797 severities: (row of the exceedance table, W20 in knots).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    Light,
    Moderate,
    Severe,
}

impl Severity {
    fn poe_row(self) -> usize {
        match self {
            Severity::Light => 2,
            Severity::Moderate => 3,
            Severity::Severe => 5,
        }
    }
    /// The wind speed at 20 ft of the low-altitude model, m/s.
    pub fn w20_mps(self) -> f64 {
        KT_MPS
            * match self {
                Severity::Light => 15.0,
                Severity::Moderate => 30.0,
                Severity::Severe => 45.0,
            }
    }
}

/// A turbulence model: spectrum, intensity at low altitude (W20) and above (exceedance row).
#[derive(Clone, Debug, PartialEq)]
pub struct Turbulence {
    pub spectrum: Spectrum,
    pub w20_mps: f64,
    poe_row: usize,
}

/// A tabulated gust field: (north, east) gust velocities at altitudes above ground.
#[derive(Clone, Debug, PartialEq)]
pub struct GustField {
    pub alt_m: Vec<f64>,
    pub north_mps: Vec<f64>,
    pub east_mps: Vec<f64>,
}

impl Turbulence {
    /// `w20_mps` (>= 0) overrides the severity's wind speed at 20 ft; `field` names the
    /// scenario entry in errors.
    pub fn new(
        field: &str,
        spectrum: Spectrum,
        severity: Severity,
        w20_mps: Option<f64>,
    ) -> CoreResult<Self> {
        let w20 = match w20_mps {
            Some(w) => non_negative(&format!("{field}.wind_speed_20ft_mps"), w)?,
            None => severity.w20_mps(),
        };
        Ok(Turbulence {
            spectrum,
            w20_mps: w20,
            poe_row: severity.poe_row(),
        })
    }

    fn high_scale_ft(&self) -> f64 {
        match self.spectrum {
            Spectrum::Dryden => 1750.0,
            Spectrum::VonKarman => 2500.0,
        }
    }

    fn poe_sigma_mps(&self, h_ft: f64) -> f64 {
        let row = &POE_SIGMA_FPS[self.poe_row];
        let (i, j, t) = crate::physics::tables::locate(&POE_ALT_FT, h_ft);
        let t = t.clamp(0.0, 1.0);
        FT_M * ((1.0 - t) * row[i] + t * row[j])
    }

    /// The scale length L_u (= 2 L_v, m) and the horizontal intensity sigma_u = sigma_v (m/s)
    /// at `h_agl_m` above ground.
    pub fn scale_and_sigma(&self, h_agl_m: f64) -> (f64, f64) {
        let h = (h_agl_m / FT_M).max(H_FLOOR_FT);
        let low = |h: f64| {
            let f = 0.177 + 0.000823 * h;
            (h / f.powf(1.2), 0.1 * self.w20_mps / f.powf(0.4))
        };
        let (l_ft, sigma) = if h <= 1000.0 {
            low(h)
        } else if h >= 2000.0 {
            (self.high_scale_ft(), self.poe_sigma_mps(h))
        } else {
            let (l0, s0) = low(1000.0);
            let (l1, s1) = (self.high_scale_ft(), self.poe_sigma_mps(2000.0));
            let t = (h - 1000.0) / 1000.0;
            (l0 + t * (l1 - l0), s0 + t * (s1 - s0))
        };
        (l_ft * FT_M, sigma)
    }

    /// The unit-variance one-sided spectrum of a horizontal component along the altitude, at
    /// kappa = Omega L_u.
    pub fn unit_spectrum(&self, kappa: f64) -> f64 {
        let k2 = kappa * kappa;
        match self.spectrum {
            Spectrum::Dryden => (1.0 + 3.0 * k2) / (std::f64::consts::PI * (1.0 + k2).powi(2)),
            Spectrum::VonKarman => {
                let x2 = VK_A * VK_A * k2;
                (1.0 + 8.0 / 3.0 * x2) / (std::f64::consts::PI * (1.0 + x2).powf(11.0 / 6.0))
            }
        }
    }

    /// The spectrum's power between `a` and `b` (kappa), by Simpson's rule in ln kappa.
    pub fn band_power(&self, a: f64, b: f64) -> f64 {
        let n = 64;
        let (la, lb) = (a.ln(), b.ln());
        let h = (lb - la) / n as f64;
        let f = |l: f64| {
            let k = l.exp();
            self.unit_spectrum(k) * k
        };
        let mut s = f(la) + f(lb);
        for i in 1..n {
            s += f(la + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }

    /// The modes' bin edges in kappa.
    fn bin_edges() -> Vec<f64> {
        let decades = (KAPPA_MAX / KAPPA_MIN).log10().round() as usize;
        let m = decades * MODES_PER_DECADE;
        (0..=m)
            .map(|i| KAPPA_MIN * 10f64.powf(i as f64 / MODES_PER_DECADE as f64))
            .collect()
    }

    /// The fraction of the variance the field's band carries.
    pub fn band_fraction(&self) -> f64 {
        self.band_power(KAPPA_MIN, KAPPA_MAX)
    }

    /// The altitudes of the tabulated field from `h_lo_m` to at least `h_hi_m` (above
    /// ground), and their stretched coordinate xi (uniform steps of `XI_STEP`): dh/dxi = L_u(h)
    /// marched with the midpoint rule.
    pub fn grid(&self, h_lo_m: f64, h_hi_m: f64) -> Vec<f64> {
        let mut out = vec![h_lo_m];
        let mut h = h_lo_m;
        while h < h_hi_m && out.len() < MAX_POINTS {
            let l0 = self.scale_and_sigma(h).0;
            let l_mid = self.scale_and_sigma(h + 0.5 * XI_STEP * l0).0;
            h += XI_STEP * l_mid;
            out.push(h);
        }
        out
    }

    /// One realisation of the unit-variance field g at xi = i XI_STEP, i < n, for both
    /// components: (north, east).
    pub fn unit_field(&self, n: usize, seed: u64, realization: u64) -> (Vec<f64>, Vec<f64>) {
        let edges = Self::bin_edges();
        let power: Vec<f64> = edges
            .windows(2)
            .map(|w| self.band_power(w[0], w[1]))
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ TURBULENCE_KEY);
        rng.set_stream(realization);
        let mut comps = [vec![0.0; n], vec![0.0; n]];
        for comp in comps.iter_mut() {
            for (w, p) in edges.windows(2).zip(&power) {
                let u: f64 = rng.random();
                let phase: f64 = std::f64::consts::TAU * rng.random::<f64>();
                let kappa = (w[0].ln() + u * (w[1].ln() - w[0].ln())).exp();
                let amp = (2.0 * p).sqrt();
                // cos(kappa xi_i + phase) by rotation, re-anchored every 64 points.
                let (s1, c1) = (kappa * XI_STEP).sin_cos();
                let (mut s, mut c) = (0.0, 0.0);
                for (i, g) in comp.iter_mut().enumerate() {
                    if i % 64 == 0 {
                        (s, c) = (kappa * XI_STEP * i as f64 + phase).sin_cos();
                    } else {
                        (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
                    }
                    *g += amp * c;
                }
            }
        }
        let [north, east] = comps;
        (north, east)
    }

    /// One realisation of the gust field from `h_lo_m` to at least `h_hi_m` above ground.
    pub fn field(&self, h_lo_m: f64, h_hi_m: f64, seed: u64, realization: u64) -> GustField {
        let alt_m = self.grid(h_lo_m, h_hi_m);
        let (mut north, mut east) = self.unit_field(alt_m.len(), seed, realization);
        for (i, &h) in alt_m.iter().enumerate() {
            let sigma = self.scale_and_sigma(h).1;
            north[i] *= sigma;
            east[i] *= sigma;
        }
        GustField {
            alt_m,
            north_mps: north,
            east_mps: east,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(spectrum: Spectrum, severity: Severity) -> Turbulence {
        Turbulence::new("t", spectrum, severity, None).unwrap()
    }

    #[test]
    fn unit_spectra_integrate_to_one() {
        for s in [Spectrum::Dryden, Spectrum::VonKarman] {
            let t = model(s, Severity::Light);
            // [1e-6, 1e6] in pieces, plus the tails: S ~ S(0) below, ~ c kappa^-p above.
            let mut total = 0.0;
            let mut a = 1e-6;
            while a < 1e6 {
                total += t.band_power(a, a * 10.0);
                a *= 10.0;
            }
            total += 1e-6 * t.unit_spectrum(0.0);
            let tail = match s {
                Spectrum::Dryden => 3.0 / (std::f64::consts::PI * 1e6),
                Spectrum::VonKarman => {
                    1.5 * 8.0 / 3.0 * VK_A.powf(-5.0 / 3.0) / std::f64::consts::PI
                        * 1e6f64.powf(-2.0 / 3.0)
                }
            };
            total += tail;
            // Dryden is normalised exactly; von Karman's a = 1.339 to its 4 digits.
            let tol = if s == Spectrum::Dryden { 1e-9 } else { 2e-4 };
            assert!((total - 1.0).abs() < tol, "{s:?}: {total}");
        }
        let d = model(Spectrum::Dryden, Severity::Light).band_fraction();
        assert!((d - 0.990).abs() < 1e-3, "{d}");
    }

    #[test]
    fn low_altitude_scale_and_intensity() {
        let t = model(Spectrum::Dryden, Severity::Moderate);
        // At 1000 ft: L_u = 1000 ft, sigma = 0.1 W20 (f = 1).
        let (l, s) = t.scale_and_sigma(1000.0 * FT_M);
        assert!((l - 1000.0 * FT_M).abs() < 1e-9);
        assert!((s - 0.1 * 30.0 * KT_MPS).abs() < 1e-12);
        // Floor at 10 ft.
        assert_eq!(t.scale_and_sigma(0.0), t.scale_and_sigma(10.0 * FT_M));
        // Above 2000 ft: 1750 ft and the moderate curve (10.6 ft/s at 3750 ft).
        let (l, s) = t.scale_and_sigma(3750.0 * FT_M);
        assert!((l - 1750.0 * FT_M).abs() < 1e-9);
        assert!((s - 10.6 * FT_M).abs() < 1e-12);
        // Continuous through the 1000-2000 ft transition.
        for h_ft in [1000.0, 2000.0] {
            let a = t.scale_and_sigma(h_ft * FT_M - 1e-6);
            let b = t.scale_and_sigma(h_ft * FT_M + 1e-6);
            assert!(
                (a.0 - b.0).abs() < 1e-3 && (a.1 - b.1).abs() < 1e-6,
                "{h_ft}"
            );
        }
    }

    #[test]
    fn realisations_are_deterministic_and_distinct() {
        let t = model(Spectrum::Dryden, Severity::Light);
        let a = t.field(0.0, 500.0, 7, 3);
        assert_eq!(a, t.field(0.0, 500.0, 7, 3));
        assert_ne!(a.north_mps, t.field(0.0, 500.0, 7, 4).north_mps);
        assert_ne!(a.north_mps, t.field(0.0, 500.0, 8, 3).north_mps);
        assert_ne!(a.north_mps, a.east_mps);
        assert!(*a.alt_m.last().unwrap() >= 500.0);
    }

    /// The field's variance and its periodogram against the model, over many realisations
    /// of a long stretch: the variance is the band's (`band_fraction`), and the averaged
    /// periodogram's power in half-decade bands of kappa is the spectrum's (each band holds
    /// 12 of the modes' bins, so the random placing of a mode inside its bin averages out).
    #[test]
    fn field_variance_and_spectrum_match_the_model() {
        for spectrum in [Spectrum::Dryden, Spectrum::VonKarman] {
            let t = model(spectrum, Severity::Moderate);
            let n = 2048; // xi span 20.5: 20 scale lengths
            let reals = 200;
            let dk = std::f64::consts::TAU / (n as f64 * XI_STEP);
            let kappa_of = |k: usize| dk * k as f64;
            let k_max = (10f64.powf(1.5) / dk) as usize + 1;
            let mut psd = vec![0.0; k_max + 1];
            let window: Vec<f64> = (0..n)
                .map(|i| {
                    (std::f64::consts::PI * i as f64 / (n - 1) as f64)
                        .sin()
                        .powi(2)
                })
                .collect();
            let w2: f64 = window.iter().map(|w| w * w).sum::<f64>() / n as f64;
            let mut var = 0.0;
            for r in 0..reals {
                let (a, b) = t.unit_field(n, 42, r);
                for g in [&a, &b] {
                    var += g.iter().map(|x| x * x).sum::<f64>() / n as f64;
                    for (k, p) in psd.iter_mut().enumerate().skip(1) {
                        let (sk, ck) = (kappa_of(k) * XI_STEP).sin_cos();
                        let (mut s, mut c) = (0.0_f64, 1.0_f64);
                        let (mut re, mut im) = (0.0, 0.0);
                        for (x, w) in g.iter().zip(&window) {
                            re += w * x * c;
                            im -= w * x * s;
                            (s, c) = (s * ck + c * sk, c * ck - s * sk);
                        }
                        // One-sided density in kappa: |X|^2 dxi / (pi n w2).
                        *p +=
                            (re * re + im * im) * XI_STEP / (std::f64::consts::PI * n as f64 * w2);
                    }
                }
            }
            let m = (2 * reals) as f64;
            var /= m;
            let band = t.band_fraction();
            // 400 fields of 20 scale lengths: the variance estimate is good to ~3 %.
            assert!(
                (var / band - 1.0).abs() < 0.08,
                "{spectrum:?}: var {var} band {band}"
            );
            for (lo, hi) in [
                (1.0, 10f64.sqrt()),
                (10f64.sqrt(), 10.0),
                (10.0, 10f64.powf(1.5)),
            ] {
                let (mut got, mut want) = (0.0, 0.0);
                for (k, p) in psd.iter().enumerate().skip(1) {
                    let kappa = kappa_of(k);
                    if kappa >= lo && kappa < hi {
                        got += p / m * dk;
                        want += t.unit_spectrum(kappa) * dk;
                    }
                }
                assert!(
                    (got / want - 1.0).abs() < 0.08,
                    "{spectrum:?} kappa {lo:.2}..{hi:.2}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn rotation_matches_direct_cosines() {
        // The recurrence against a direct sum, for one realisation.
        let t = model(Spectrum::VonKarman, Severity::Light);
        let n = 700;
        let (north, _) = t.unit_field(n, 1, 2);
        let edges = Turbulence::bin_edges();
        let mut rng = ChaCha8Rng::seed_from_u64(1 ^ TURBULENCE_KEY);
        rng.set_stream(2);
        let mut direct = vec![0.0; n];
        for w in edges.windows(2) {
            let u: f64 = rng.random();
            let phase: f64 = std::f64::consts::TAU * rng.random::<f64>();
            let kappa = (w[0].ln() + u * (w[1].ln() - w[0].ln())).exp();
            let amp = (2.0 * t.band_power(w[0], w[1])).sqrt();
            for (i, d) in direct.iter_mut().enumerate() {
                *d += amp * (kappa * XI_STEP * i as f64 + phase).cos();
            }
        }
        for i in 0..n {
            assert!((north[i] - direct[i]).abs() < 1e-12, "{i}");
        }
    }
}

//! Inverse tangent for the right-hand side, and a sine/cosine pair that skips libm at zero.
//!
//! glibc's `atan2` is the IBM Accurate Mathematical Library's, about 110 instructions a call
//! behind a PLT jump and an errno wrapper; the RHS calls it three or four times per
//! evaluation, which made it 11 % of a trajectory's instructions. This is Cephes' `atan`
//! (S. L. Moshier, 1984-2000): reduction to |t| <= tan(pi/8) by the identities
//! atan(t) = pi/2 - atan(1/t) and pi/4 + atan((t-1)/(t+1)), then a (4, 5) rational
//! approximation with a peak relative error of 1.8e-16 over the reduced range. Here the
//! reduction is done on |y| and |x| directly, so atan2 costs one division for the reduced
//! argument and one for the rational. The tests compare it with `f64::atan2` over every
//! octant and at the special values.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use wide::f64x4;

/// tan(3 pi / 8) = 1 + sqrt(2): above it the argument is reflected about pi/2.
const TAN_3PI_8: f64 = 2.414_213_562_373_095;
/// Below 0.66 |x| the argument is used as it is (Cephes' split; tan(pi/8) = 0.414 would be the
/// symmetric one, 0.66 balances the two reduced ranges' errors).
const SPLIT_LOW: f64 = 0.66;
/// The low part of pi/2 (pi/2 - FRAC_PI_2 in exact arithmetic), added back after a reflection.
const PIO2_LO: f64 = 6.123_233_995_736_766e-17;

/// Numerator coefficients of atan(t) = t + t^3 P(t^2) / Q(t^2), highest power first.
const P: [f64; 5] = [
    -8.750_608_600_031_904e-1,
    -1.615_753_718_733_365e1,
    -7.500_855_792_314_705e1,
    -1.228_866_684_490_136e2,
    -6.485_021_904_942_025e1,
];
/// Denominator coefficients (monic: the leading 1 is implied), highest power first.
const Q: [f64; 5] = [
    2.485_846_490_142_306e1,
    1.650_270_098_316_988e2,
    4.328_810_604_912_903e2,
    4.853_903_996_359_137e2,
    1.945_506_571_482_614e2,
];

/// atan(t) for |t| <= 0.66 (the reduced argument), with `lo` added before the final sum.
#[inline(always)]
fn atan_reduced(t: f64, hi: f64, lo: f64) -> f64 {
    hi + ((odd_term(t) + lo) + t)
}

/// t^3 P(t^2) / Q(t^2), the rational part of the reduced atan (atan(t) = t + odd_term(t)),
/// evaluated as ((t z) p) / q.
#[inline(always)]
fn odd_term(t: f64) -> f64 {
    let z = t * t;
    // Estrin-style pairs keep the dependency chain short; the value is the same polynomial.
    let z2 = z * z;
    let p = (P[0] * z + P[1]) * z2 * z + (P[2] * z2 + P[3] * z + P[4]);
    let q = (z + Q[0]) * z2 * z2 + (Q[1] * z2 * z + Q[2] * z2) + (Q[3] * z + Q[4]);
    t * z * p / q
}

/// The angle of the point (x, y) from the positive x axis, in [-pi, pi] (-pi for y = -0,
/// x < 0, as libm): `y.atan2(x)` to within 2 ulp of the result (a relative error of at most
/// 1.05 `f64::EPSILON`); NaN in gives NaN out. Outside the RHS's range the reduction is not
/// guarded: both arguments infinite give NaN where libm gives an odd multiple of pi/4,
/// |x| + |y| overflowing (|y/x| in 0.66..2.41) gives pi/4, and both
/// arguments within a few subnormal units of zero can take the wrong branch (an error up to
/// ~1e-10). A non-finite stage state makes the derivative non-finite and the trial is
/// rejected either way.
///
/// The small angles (|y| <= 0.66 |x|, the aerodynamic angles near trim) are tested first: the
/// three ranges do not overlap (|y| > 2.41 |x| and |y| <= 0.66 |x| cannot both hold), so the
/// order of the tests does not change which one a point takes. In that range the reduced atan
/// is `odd_term(t) + t` without the `0 + (.. + 0)` of the shifted ranges: with t > 0 the sum
/// is positive, where adding +0 changes no bit (`tests::the_same_bits_as_the_first_form`).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ay, ax) = (y.abs(), x.abs());
    // atan(ay / ax) in [0, pi/2].
    let first_quadrant = if ay <= SPLIT_LOW * ax {
        if ay == 0.0 {
            // Also (0, 0): the angle of the origin is 0 (or pi), as libm's.
            0.0
        } else {
            let t = ay / ax;
            odd_term(t) + t
        }
    } else if ay > TAN_3PI_8 * ax {
        atan_reduced(-ax / ay, FRAC_PI_2, PIO2_LO)
    } else {
        atan_reduced((ay - ax) / (ay + ax), FRAC_PI_4, 0.5 * PIO2_LO)
    };
    let r = if x.is_sign_negative() {
        PI - first_quadrant
    } else {
        first_quadrant
    };
    r.copysign(y)
}

/// [`atan2`] of four lanes at once, bit for bit lane by lane (`physics::lanes`): every range's
/// reduced argument is formed (three packed divisions) and each lane takes its own range's,
/// with its offsets; then one rational, as [`atan2`]'s. The small angles' `odd_term(t) + t`
/// is the shifted ranges' form with zero offsets, `0 + ((odd_term(t) + 0) + t)`, the same
/// bits (`tests::the_same_bits_as_the_first_form`).
#[inline(always)]
pub fn atan2_lanes(y: f64x4, x: f64x4) -> f64x4 {
    let (ay, ax) = (y.abs(), x.abs());
    let small = ay.simd_le(f64x4::splat(SPLIT_LOW) * ax);
    let large = ay.simd_gt(f64x4::splat(TAN_3PI_8) * ax);
    let t = small.bitselect(ay / ax, large.bitselect(-ax / ay, (ay - ax) / (ay + ax)));
    let hi = small.bitselect(
        f64x4::ZERO,
        large.bitselect(f64x4::splat(FRAC_PI_2), f64x4::splat(FRAC_PI_4)),
    );
    let lo = small.bitselect(
        f64x4::ZERO,
        large.bitselect(f64x4::splat(PIO2_LO), f64x4::splat(0.5 * PIO2_LO)),
    );
    let reduced = hi + ((odd_term_lanes(t) + lo) + t);
    // Also (0, 0): the angle of the origin is 0 (or pi), as libm's.
    let first_quadrant = (small & ay.simd_eq(f64x4::ZERO)).bitselect(f64x4::ZERO, reduced);
    let r = x
        .is_sign_negative()
        .bitselect(f64x4::splat(PI) - first_quadrant, first_quadrant);
    // r.copysign(y)
    let sign = f64x4::splat(-0.0);
    r.abs() | (y & sign)
}

/// [`odd_term`] of four lanes.
#[inline(always)]
fn odd_term_lanes(t: f64x4) -> f64x4 {
    let c = f64x4::splat;
    let z = t * t;
    let z2 = z * z;
    let p = (c(P[0]) * z + c(P[1])) * z2 * z + (c(P[2]) * z2 + c(P[3]) * z + c(P[4]));
    let q = (z + c(Q[0])) * z2 * z2 + (c(Q[1]) * z2 * z + c(Q[2]) * z2) + (c(Q[3]) * z + c(Q[4]));
    t * z * p / q
}

/// `x.sin_cos()`, with (x, 1) for x = ±0 without the call: what libm returns there
/// (sin(±0) = ±0, cos(±0) = 1), so the same bits. For the rotations of `physics::frames`:
/// the 12-DOF's canopy yaw stays exactly 0 in a flight in the pitch plane (the default
/// case), where this skips glibc's `sincos` (~46 instructions); elsewhere it costs a compare.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x == 0.0 {
        (x, 1.0)
    } else {
        x.sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// Every lane of [`atan2_lanes`] is [`atan2`] of that lane, bit for bit, over every
        /// octant, magnitudes from subnormal to huge, and the special values.
        #[test]
        fn the_lanes_are_the_scalar_atan2(
            ys in proptest::array::uniform4(special_or_any()),
            xs in proptest::array::uniform4(special_or_any()),
        ) {
            let got = atan2_lanes(f64x4::new(ys), f64x4::new(xs)).to_array();
            for i in 0..4 {
                let want = atan2(ys[i], xs[i]);
                proptest::prop_assert!(
                    got[i].to_bits() == want.to_bits() || (got[i].is_nan() && want.is_nan()),
                    "atan2({}, {}): {} vs {}", ys[i], xs[i], got[i], want
                );
            }
        }
    }

    fn special_or_any() -> impl proptest::strategy::Strategy<Value = f64> {
        use proptest::prelude::*;
        prop_oneof![
            -10.0..10.0f64,
            -1e-3..1e-3f64,
            -1e300..1e300f64,
            any::<f64>(),
            Just(0.0),
            Just(-0.0),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(f64::NAN),
            Just(5e-324),
            Just(1.0),
            Just(-1.0),
        ]
    }

    /// Distance in units in the last place of the reference (the spacing of doubles at
    /// |want|, not EPSILON |want|, which is up to twice that and would halve the count).
    fn ulps(got: f64, want: f64) -> f64 {
        if got == want {
            return 0.0;
        }
        let a = want.abs();
        let ulp = if a == 0.0 {
            f64::from_bits(1)
        } else {
            f64::from_bits(a.to_bits() + 1) - a
        };
        (got - want).abs() / ulp
    }

    /// |got - want| in units of EPSILON |want| (the relative error the docs quote).
    fn rel_eps(got: f64, want: f64) -> f64 {
        if got == want {
            return 0.0;
        }
        (got - want).abs() / (f64::EPSILON * want.abs())
    }

    #[test]
    fn matches_libm_over_every_octant() {
        // Angles swept densely around the circle, at radii over many decades, plus the
        // neighbourhoods of the reduction boundaries where a wrong branch would show.
        let mut worst = (0.0, 0.0, 0.0);
        let mut worst_rel = 0.0_f64;
        let mut check = |y: f64, x: f64| {
            let (got, want) = (atan2(y, x), y.atan2(x));
            let e = ulps(got, want);
            assert!(
                e <= 2.0,
                "atan2({y:e}, {x:e}) = {got:e}, libm {want:e}: {e} ulp"
            );
            worst_rel = worst_rel.max(rel_eps(got, want));
            if e > worst.0 {
                worst = (e, y, x);
            }
        };
        let n = 200_000;
        for i in 0..n {
            let a = -PI + 2.0 * PI * (i as f64 + 0.5) / n as f64;
            for r in [1e-300, 1e-8, 1.0, 37.5, 1e12, 1e300] {
                check(r * a.sin(), r * a.cos());
            }
        }
        for t in [TAN_3PI_8, SPLIT_LOW, 1.0, 0.414_213_562_373_095] {
            for k in -64i32..=64 {
                let ratio = t * (1.0 + k as f64 * f64::EPSILON);
                for (sy, sx) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                    check(sy * ratio, sx * 1.0);
                    check(sy * 1.0, sx / ratio);
                }
            }
        }
        // Small angles (the aerodynamic angles near trim) relative to 1 ulp of the angle.
        for k in 0..2000 {
            let t = 1e-10 * 1.01f64.powi(k);
            check(t, 1.0);
            check(-t, 3.0);
        }
        assert!(worst.0 <= 2.0, "worst {worst:?}");
        assert!(worst_rel <= 1.1, "worst relative error {worst_rel} eps");
    }

    /// The first form of `atan2` (round 5 reordered its tests and dropped the `0 + (.. + 0)`
    /// of the small-angle range): the reference the current one must equal bit for bit.
    fn atan2_first_form(y: f64, x: f64) -> f64 {
        let reduced = |t: f64, hi: f64, lo: f64| hi + ((odd_term(t) + lo) + t);
        let (ay, ax) = (y.abs(), x.abs());
        let first_quadrant = if ay > TAN_3PI_8 * ax {
            reduced(-ax / ay, FRAC_PI_2, PIO2_LO)
        } else if ay <= SPLIT_LOW * ax {
            if ay == 0.0 {
                0.0
            } else {
                reduced(ay / ax, 0.0, 0.0)
            }
        } else {
            reduced((ay - ax) / (ay + ax), FRAC_PI_4, 0.5 * PIO2_LO)
        };
        let r = if x.is_sign_negative() {
            PI - first_quadrant
        } else {
            first_quadrant
        };
        r.copysign(y)
    }

    fn same_bits(y: f64, x: f64) {
        let (got, want) = (atan2(y, x), atan2_first_form(y, x));
        assert!(
            got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
            "atan2({y:e}, {x:e}) = {got:e}, first form {want:e}"
        );
    }

    #[test]
    fn the_same_bits_as_the_first_form() {
        // The branch boundaries to an ulp either side, zeros of both signs, subnormals,
        // infinities and NaN, in every quadrant; then a dense sweep of angles and radii.
        let mut specials = vec![
            0.0,
            f64::MIN_POSITIVE,
            f64::from_bits(1),
            1e-300,
            1e-8,
            1.0,
            3.0,
            1e12,
            1e300,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
        ];
        for t in [TAN_3PI_8, SPLIT_LOW, 1.0] {
            for k in -4i32..=4 {
                specials.push(t * (1.0 + k as f64 * f64::EPSILON));
            }
        }
        for &a in &specials {
            for &b in &specials {
                for (sy, sx) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                    same_bits(sy * a, sx * b);
                }
            }
        }
        let n = 100_000;
        for i in 0..n {
            let a = -PI + 2.0 * PI * (i as f64 + 0.5) / n as f64;
            for r in [1e-300, 1e-3, 1.0, 37.5, 1e12] {
                same_bits(r * a.sin(), r * a.cos());
            }
        }
    }

    #[test]
    fn sin_cos_is_libm_bit_for_bit() {
        let check = |x: f64| {
            let ((s, c), (ws, wc)) = (sin_cos(x), x.sin_cos());
            assert!(
                (s.to_bits() == ws.to_bits() || (s.is_nan() && ws.is_nan()))
                    && (c.to_bits() == wc.to_bits() || (c.is_nan() && wc.is_nan())),
                "sin_cos({x:e}) = ({s:e}, {c:e}), libm ({ws:e}, {wc:e})"
            );
        };
        for x in [
            0.0,
            -0.0,
            f64::from_bits(1),
            -f64::from_bits(1),
            1e-300,
            0.5,
            -3.0,
            1e6,
        ] {
            check(x);
        }
        for x in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            check(x);
        }
        assert!(sin_cos(-0.0).0.is_sign_negative());
    }

    proptest::proptest! {
        #[test]
        fn sin_cos_is_libm_for_random_doubles(b in proptest::num::u64::ANY) {
            let x = f64::from_bits(b);
            let ((s, c), (ws, wc)) = (sin_cos(x), x.sin_cos());
            proptest::prop_assert!(s.to_bits() == ws.to_bits() || (s.is_nan() && ws.is_nan()));
            proptest::prop_assert!(c.to_bits() == wc.to_bits() || (c.is_nan() && wc.is_nan()));
        }

        #[test]
        fn the_same_bits_for_random_doubles(yb in proptest::num::u64::ANY, xb in proptest::num::u64::ANY) {
            same_bits(f64::from_bits(yb), f64::from_bits(xb));
        }

        #[test]
        fn the_same_bits_for_random_angles(y in -1e3f64..1e3, x in -1e3f64..1e3) {
            same_bits(y, x);
        }
    }

    #[test]
    fn special_values_as_libm() {
        let cases = [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, -0.0),
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (2.0, 2.0),
            (-2.0, -2.0),
        ];
        for (y, x) in cases {
            let (got, want) = (atan2(y, x), f64::atan2(y, x));
            assert!(
                ulps(got, want) <= 1.0 && got.is_sign_negative() == want.is_sign_negative(),
                "atan2({y}, {x}) = {got}, libm {want}"
            );
        }
        assert!(atan2(f64::NAN, 1.0).is_nan());
        assert!(atan2(1.0, f64::NAN).is_nan());
        assert!(atan2(f64::NAN, f64::NAN).is_nan());
        // One argument infinite: as libm (both infinite is the documented exception).
        for (y, x) in [
            (f64::INFINITY, 1.0),
            (f64::NEG_INFINITY, -1.0),
            (1.0, f64::INFINITY),
            (-1.0, f64::NEG_INFINITY),
            (0.0, f64::NEG_INFINITY),
        ] {
            let (got, want) = (atan2(y, x), f64::atan2(y, x));
            assert!(
                ulps(got, want) <= 1.0 && got.is_sign_negative() == want.is_sign_negative(),
                "atan2({y}, {x}) = {got}, libm {want}"
            );
        }
    }
}

//! Lanes of samples: the scalar type the right-hand side is written over, so that one source
//! flies one sample (`f64`) or four at once in AVX2 lanes ([`F4`]).
//!
//! Every operation of [`F4`] is the IEEE operation of `f64` lane by lane (add, subtract,
//! multiply, divide and square root are correctly rounded in a vector register as in a scalar
//! one, and Rust never contracts them into an FMA), and what is not an IEEE operation (the
//! inverse tangent, sine and cosine, the table lookups) is either the scalar function called
//! per lane or a lane version tested to give the same bits. So a lane of a four-sample
//! evaluation is, bit for bit, the one-sample evaluation of its sample: results do not depend
//! on which samples share an evaluation (`mc::lanes`), and the lane width is not an input of
//! a Monte Carlo study.
//!
//! Branches on data become masks: [`branch`] takes both arms lazily, runs one arm when every
//! lane agrees (always, for `f64`, which is the scalar code it replaced) and blends the two
//! where the lanes disagree.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use nalgebra::{SMatrix, SVector, Vector3};
use num_traits::{One, Zero};

/// The scalar of a right-hand side: `f64` (one sample) or [`F4`] (four).
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + Zero
    + One
{
    /// A per-lane truth value (`bool` for `f64`).
    type Mask: Copy + Debug;
    const LANES: usize;
    fn splat(x: f64) -> Self;
    /// Lane `i` from `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    fn lane(self, i: usize) -> f64;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `f64::max` per lane (NaN loses to a number).
    fn max(self, other: Self) -> Self;
    /// `f64::min` per lane.
    fn min(self, other: Self) -> Self;
    fn lt(self, other: Self) -> Self::Mask;
    fn le(self, other: Self) -> Self::Mask;
    fn gt(self, other: Self) -> Self::Mask;
    fn ge(self, other: Self) -> Self::Mask;
    fn eq_mask(self, other: Self) -> Self::Mask;
    /// Lane by lane, `yes` where `m`, else `no`.
    fn select(m: Self::Mask, yes: Self, no: Self) -> Self;
    fn all(m: Self::Mask) -> bool;
    fn any(m: Self::Mask) -> bool;
    /// `fastmath::atan2(self, x)` per lane.
    fn atan2(self, x: Self) -> Self;
    /// `f64::sin_cos` per lane.
    fn sin_cos(self) -> (Self, Self);
    /// `f` applied to each lane.
    fn map(self, f: impl FnMut(f64) -> f64) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> f64 {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _i: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, other: f64) -> f64 {
        f64::max(self, other)
    }
    #[inline(always)]
    fn min(self, other: f64) -> f64 {
        f64::min(self, other)
    }
    #[inline(always)]
    fn lt(self, other: f64) -> bool {
        self < other
    }
    #[inline(always)]
    fn le(self, other: f64) -> bool {
        self <= other
    }
    #[inline(always)]
    fn gt(self, other: f64) -> bool {
        self > other
    }
    #[inline(always)]
    fn ge(self, other: f64) -> bool {
        self >= other
    }
    #[inline(always)]
    fn eq_mask(self, other: f64) -> bool {
        self == other
    }
    #[inline(always)]
    fn select(m: bool, yes: f64, no: f64) -> f64 {
        if m {
            yes
        } else {
            no
        }
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn atan2(self, x: f64) -> f64 {
        crate::physics::fastmath::atan2(self, x)
    }
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn map(self, mut f: impl FnMut(f64) -> f64) -> f64 {
        f(self)
    }
}

/// Four f64 lanes, one sample each; 32-byte aligned so that it lives in one AVX2 register.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F4(pub [f64; 4]);

/// A truth value per lane of an [`F4`].
pub type M4 = [bool; 4];

macro_rules! lanewise {
    ($($tr:ident $f:ident $tra:ident $fa:ident $op:tt),*) => {$(
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4([self.0[0] $op o.0[0], self.0[1] $op o.0[1], self.0[2] $op o.0[2],
                    self.0[3] $op o.0[3]])
            }
        }
        impl $tr<f64> for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: f64) -> F4 {
                F4([self.0[0] $op o, self.0[1] $op o, self.0[2] $op o, self.0[3] $op o])
            }
        }
        impl $tra for F4 {
            #[inline(always)]
            fn $fa(&mut self, o: F4) {
                *self = *self $op o;
            }
        }
    )*};
}
lanewise!(
    Add add AddAssign add_assign +,
    Sub sub SubAssign sub_assign -,
    Mul mul MulAssign mul_assign *,
    Div div DivAssign div_assign /
);

// f64 on the left, for `2.0 * x` written as in the scalar code.
macro_rules! scalar_left {
    ($($tr:ident $f:ident $op:tt),*) => {$(
        impl $tr<F4> for f64 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4([self $op o.0[0], self $op o.0[1], self $op o.0[2], self $op o.0[3]])
            }
        }
    )*};
}
scalar_left!(Add add +, Sub sub -, Mul mul *, Div div /);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        F4([-self.0[0], -self.0[1], -self.0[2], -self.0[3]])
    }
}

impl Zero for F4 {
    #[inline(always)]
    fn zero() -> F4 {
        F4([0.0; 4])
    }
    #[inline(always)]
    fn is_zero(&self) -> bool {
        self.0.iter().all(|v| *v == 0.0)
    }
}

impl One for F4 {
    #[inline(always)]
    fn one() -> F4 {
        F4([1.0; 4])
    }
}

impl F4 {
    #[inline(always)]
    fn zip(self, o: F4, f: impl Fn(f64, f64) -> f64) -> F4 {
        F4([
            f(self.0[0], o.0[0]),
            f(self.0[1], o.0[1]),
            f(self.0[2], o.0[2]),
            f(self.0[3], o.0[3]),
        ])
    }
    #[inline(always)]
    fn test(self, o: F4, f: impl Fn(f64, f64) -> bool) -> M4 {
        [
            f(self.0[0], o.0[0]),
            f(self.0[1], o.0[1]),
            f(self.0[2], o.0[2]),
            f(self.0[3], o.0[3]),
        ]
    }
}

impl Real for F4 {
    type Mask = M4;
    const LANES: usize = 4;
    #[inline(always)]
    fn splat(x: f64) -> F4 {
        F4([x; 4])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> F4 {
        F4(std::array::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn sqrt(self) -> F4 {
        F4(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> F4 {
        F4(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn max(self, other: F4) -> F4 {
        self.zip(other, f64::max)
    }
    #[inline(always)]
    fn min(self, other: F4) -> F4 {
        self.zip(other, f64::min)
    }
    #[inline(always)]
    fn lt(self, other: F4) -> M4 {
        self.test(other, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, other: F4) -> M4 {
        self.test(other, |a, b| a <= b)
    }
    #[inline(always)]
    fn gt(self, other: F4) -> M4 {
        self.test(other, |a, b| a > b)
    }
    #[inline(always)]
    fn ge(self, other: F4) -> M4 {
        self.test(other, |a, b| a >= b)
    }
    #[inline(always)]
    fn eq_mask(self, other: F4) -> M4 {
        self.test(other, |a, b| a == b)
    }
    #[inline(always)]
    fn select(m: M4, yes: F4, no: F4) -> F4 {
        F4(std::array::from_fn(|i| if m[i] { yes.0[i] } else { no.0[i] }))
    }
    #[inline(always)]
    fn all(m: M4) -> bool {
        m[0] & m[1] & m[2] & m[3]
    }
    #[inline(always)]
    fn any(m: M4) -> bool {
        m[0] | m[1] | m[2] | m[3]
    }
    #[inline(always)]
    fn atan2(self, x: F4) -> F4 {
        self.zip(x, crate::physics::fastmath::atan2)
    }
    #[inline(always)]
    fn sin_cos(self) -> (F4, F4) {
        let sc = self.0.map(f64::sin_cos);
        (
            F4([sc[0].0, sc[1].0, sc[2].0, sc[3].0]),
            F4([sc[0].1, sc[1].1, sc[2].1, sc[3].1]),
        )
    }
    #[inline(always)]
    fn map(self, f: impl FnMut(f64) -> f64) -> F4 {
        F4(self.0.map(f))
    }
}

/// A value whose lanes can be blended by a mask: the result of a [`branch`].
pub trait Blend<T: Real>: Sized {
    fn blend(m: T::Mask, yes: Self, no: Self) -> Self;
}

impl<T: Real> Blend<T> for T {
    #[inline(always)]
    fn blend(m: T::Mask, yes: T, no: T) -> T {
        T::select(m, yes, no)
    }
}

impl<T: Real, const R: usize, const C: usize> Blend<T> for SMatrix<T, R, C> {
    #[inline(always)]
    fn blend(m: T::Mask, yes: Self, no: Self) -> Self {
        yes.zip_map(&no, |a, b| T::select(m, a, b))
    }
}

impl<T: Real, A: Blend<T>, B: Blend<T>> Blend<T> for (A, B) {
    #[inline(always)]
    fn blend(m: T::Mask, yes: Self, no: Self) -> Self {
        (A::blend(m, yes.0, no.0), B::blend(m, yes.1, no.1))
    }
}

impl<T: Real, A: Blend<T>, B: Blend<T>, C: Blend<T>> Blend<T> for (A, B, C) {
    #[inline(always)]
    fn blend(m: T::Mask, yes: Self, no: Self) -> Self {
        (
            A::blend(m, yes.0, no.0),
            B::blend(m, yes.1, no.1),
            C::blend(m, yes.2, no.2),
        )
    }
}

/// `if m { yes() } else { no() }` lane by lane: for `f64` exactly that branch; for lanes, one
/// arm when all lanes agree, else both, blended. Both arms must be pure: a lane that did not
/// take an arm may evaluate it (on its own values, which may make it NaN or infinite; the
/// blend drops them).
#[inline(always)]
pub fn branch<T: Real, R: Blend<T>>(m: T::Mask, yes: impl FnOnce() -> R, no: impl FnOnce() -> R) -> R {
    if T::all(m) {
        yes()
    } else if !T::any(m) {
        no()
    } else {
        R::blend(m, yes(), no())
    }
}

/// `v.norm_squared()` as nalgebra computes it for f64 (`0 + (x x + y y + z z)`), for any
/// [`Real`] (nalgebra's own needs a complex field).
#[inline(always)]
pub fn norm_squared<T: Real>(v: &Vector3<T>) -> T {
    T::zero() + (v.x * v.x + v.y * v.y + v.z * v.z)
}

/// `v.norm()` as nalgebra computes it for f64.
#[inline(always)]
pub fn norm<T: Real>(v: &Vector3<T>) -> T {
    norm_squared(v).sqrt()
}

/// Lane `i` of a lane vector.
#[inline(always)]
pub fn lane_of<T: Real, const N: usize>(v: &SVector<T, N>, i: usize) -> SVector<f64, N> {
    v.map(|x| x.lane(i))
}

/// The lane vector whose lane `i` is `vs[i]`.
#[inline(always)]
pub fn gather_vec<T: Real, const N: usize>(vs: impl Fn(usize) -> SVector<f64, N>) -> SVector<T, N> {
    let cols: Vec<SVector<f64, N>> = (0..T::LANES).map(&vs).collect();
    SVector::<T, N>::from_fn(|r, _| T::from_fn(|i| cols[i][r]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;
    use proptest::prelude::*;

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e6..1e6f64,
            -1.0..1.0f64,
            Just(0.0),
            Just(-0.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(5e-324),
        ]
    }

    fn lanes() -> impl Strategy<Value = [f64; 4]> {
        [any_f64(), any_f64(), any_f64(), any_f64()]
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    proptest! {
        /// Each lane of each operation is the f64 operation on that lane, bit for bit.
        #[test]
        fn every_lane_is_the_scalar_operation(a in lanes(), b in lanes(), s in any_f64()) {
            let (x, y) = (F4(a), F4(b));
            let unary: [(F4, fn(f64) -> f64); 3] = [
                (x.sqrt(), f64::sqrt),
                (x.abs(), f64::abs),
                (-x, |v| -v),
            ];
            for (got, f) in unary {
                for i in 0..4 {
                    prop_assert!(same(got.0[i], f(a[i])));
                }
            }
            let binary: [(F4, fn(f64, f64) -> f64); 7] = [
                (x + y, |p, q| p + q),
                (x - y, |p, q| p - q),
                (x * y, |p, q| p * q),
                (x / y, |p, q| p / q),
                (Real::max(x, y), f64::max),
                (Real::min(x, y), f64::min),
                (x.atan2(y), crate::physics::fastmath::atan2),
            ];
            for (got, f) in binary {
                for i in 0..4 {
                    prop_assert!(same(got.0[i], f(a[i], b[i])));
                }
            }
            let (sn, cs) = x.sin_cos();
            for i in 0..4 {
                prop_assert!(same(sn.0[i], a[i].sin()) && same(cs.0[i], a[i].cos()));
                prop_assert!(same((x * s).0[i], a[i] * s));
                prop_assert!(same((s * x).0[i], s * a[i]));
                prop_assert!(same((x / s).0[i], a[i] / s));
                prop_assert!(same((s - x).0[i], s - a[i]));
                prop_assert_eq!(x.lt(y)[i], a[i] < b[i]);
                prop_assert_eq!(x.ge(y)[i], a[i] >= b[i]);
            }
        }

        /// A branch is the lane-by-lane choice, whichever lanes agree.
        #[test]
        fn a_branch_is_the_choice_of_each_lane(a in lanes(), b in lanes()) {
            let (x, y) = (F4(a), F4(b));
            let got: F4 = branch::<F4, F4>(x.lt(y), || x * 2.0, || y + 1.0);
            for i in 0..4 {
                let want = if a[i] < b[i] { a[i] * 2.0 } else { b[i] + 1.0 };
                prop_assert!(same(got.0[i], want));
            }
        }
    }

    /// nalgebra's generic arithmetic over lanes is its f64 arithmetic, lane by lane (the same
    /// generic code: no specialisation for f64).
    #[test]
    fn nalgebra_over_lanes_is_nalgebra_per_lane() {
        let v = |k: f64| Vector3::new(0.3 * k - 1.1, 2.7 / k, -k * k + 0.2);
        let m = |k: f64| Matrix3::from_fn(|r, c| ((r * 3 + c) as f64 + k).sin());
        let ks = [0.7, 1.3, -2.9, 11.0];
        let vl = Vector3::<F4>::from_fn(|r, _| F4(ks.map(|k| v(k)[r])));
        let wl = Vector3::<F4>::from_fn(|r, _| F4(ks.map(|k| v(k + 0.5)[r])));
        let ml = Matrix3::<F4>::from_fn(|r, c| F4(ks.map(|k| m(k)[(r, c)])));
        let cross = vl.cross(&wl);
        let dot = vl.dot(&wl);
        let mv = ml * vl;
        let mtv = ml.transpose() * wl;
        let mm = ml * ml.transpose();
        let n2 = norm_squared(&vl);
        for (i, k) in ks.iter().enumerate() {
            let (vs, ws, ms) = (v(*k), v(k + 0.5), m(*k));
            assert_eq!(cross.map(|x| x.0[i]), vs.cross(&ws));
            assert_eq!(dot.0[i].to_bits(), vs.dot(&ws).to_bits());
            assert_eq!(mv.map(|x| x.0[i]), ms * vs);
            assert_eq!(mtv.map(|x| x.0[i]), ms.transpose() * ws);
            assert_eq!(mm.map(|x| x.0[i]), ms * ms.transpose());
            assert_eq!(n2.0[i].to_bits(), vs.norm_squared().to_bits());
            assert_eq!(norm(&vl).0[i].to_bits(), vs.norm().to_bits());
            assert_eq!(norm_squared(&vs).to_bits(), vs.norm_squared().to_bits());
        }
    }
}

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
use wide::f64x4;

/// The scalar of a right-hand side: `f64` (one sample) or [`F4`] (four).
pub trait Real:
    Copy
    + Debug
    + Default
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
    /// The mask of `f(i)` for each lane `i`.
    fn mask_from(f: impl FnMut(usize) -> bool) -> Self::Mask;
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
    fn mask_from(mut f: impl FnMut(usize) -> bool) -> bool {
        f(0)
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

/// Four f64 lanes, one sample each, in one AVX2 register (`wide::f64x4`, whose add,
/// subtract, multiply, divide, square root, negation and absolute value are the packed IEEE
/// instructions; the minimum and maximum are `f64`'s lane by lane, whose treatment of zeros
/// of both signs the packed instructions need not share).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct F4(pub f64x4);

/// A truth value per lane of an [`F4`]: all bits set or clear.
pub type M4 = f64x4;

impl F4 {
    #[inline(always)]
    pub fn new(lanes: [f64; 4]) -> F4 {
        F4(f64x4::new(lanes))
    }
    #[inline(always)]
    pub fn to_array(self) -> [f64; 4] {
        self.0.to_array()
    }
    #[inline(always)]
    fn zip(self, o: F4, f: impl Fn(f64, f64) -> f64) -> F4 {
        let (a, b) = (self.to_array(), o.to_array());
        F4::new([f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])])
    }
}

macro_rules! lanewise {
    ($($tr:ident $f:ident $tra:ident $fa:ident $op:tt),*) => {$(
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4(self.0 $op o.0)
            }
        }
        impl $tr<f64> for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: f64) -> F4 {
                F4(self.0 $op f64x4::splat(o))
            }
        }
        impl $tr<F4> for f64 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4(f64x4::splat(self) $op o.0)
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

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        // wide flips the sign bit (an xor), as f64's negation does.
        F4(-self.0)
    }
}

impl Zero for F4 {
    #[inline(always)]
    fn zero() -> F4 {
        F4(f64x4::ZERO)
    }
    #[inline(always)]
    fn is_zero(&self) -> bool {
        self.0.simd_eq(f64x4::ZERO).all()
    }
}

impl One for F4 {
    #[inline(always)]
    fn one() -> F4 {
        F4(f64x4::ONE)
    }
}

impl Real for F4 {
    type Mask = M4;
    const LANES: usize = 4;
    #[inline(always)]
    fn splat(x: f64) -> F4 {
        F4(f64x4::splat(x))
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> F4 {
        F4::new([f(0), f(1), f(2), f(3)])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0.as_array()[i]
    }

    #[inline(always)]
    fn sqrt(self) -> F4 {
        F4(self.0.sqrt())
    }
    #[inline(always)]
    fn abs(self) -> F4 {
        F4(self.0.abs())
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
        self.0.simd_lt(other.0)
    }
    #[inline(always)]
    fn le(self, other: F4) -> M4 {
        self.0.simd_le(other.0)
    }
    #[inline(always)]
    fn gt(self, other: F4) -> M4 {
        self.0.simd_gt(other.0)
    }
    #[inline(always)]
    fn ge(self, other: F4) -> M4 {
        self.0.simd_ge(other.0)
    }
    #[inline(always)]
    fn eq_mask(self, other: F4) -> M4 {
        self.0.simd_eq(other.0)
    }
    #[inline(always)]
    fn mask_from(mut f: impl FnMut(usize) -> bool) -> M4 {
        let b = |v: bool| if v { 1.0 } else { 0.0 };
        f64x4::new([b(f(0)), b(f(1)), b(f(2)), b(f(3))]).simd_ne(f64x4::ZERO)
    }
    #[inline(always)]
    fn select(m: M4, yes: F4, no: F4) -> F4 {
        F4(m.bitselect(yes.0, no.0))
    }
    #[inline(always)]
    fn all(m: M4) -> bool {
        m.all()
    }
    #[inline(always)]
    fn any(m: M4) -> bool {
        m.any()
    }
    #[inline(always)]
    fn atan2(self, x: F4) -> F4 {
        F4(crate::physics::fastmath::atan2_lanes(self.0, x.0))
    }
    #[inline(always)]
    fn sin_cos(self) -> (F4, F4) {
        let a = self.to_array();
        let sc = [
            a[0].sin_cos(),
            a[1].sin_cos(),
            a[2].sin_cos(),
            a[3].sin_cos(),
        ];
        (
            F4::new([sc[0].0, sc[1].0, sc[2].0, sc[3].0]),
            F4::new([sc[0].1, sc[1].1, sc[2].1, sc[3].1]),
        )
    }
    #[inline(always)]
    fn map(self, mut f: impl FnMut(f64) -> f64) -> F4 {
        let a = self.to_array();
        F4::new([f(a[0]), f(a[1]), f(a[2]), f(a[3])])
    }
}

/// The model data of each lane: `&M` for one sample (`f64`), `[&M; 4]` for four ([`F4`]).
/// Lanes evaluated together share the model's structure (which tables, which force model,
/// what is attached: `mc::lanes` groups them so), so [`Models::lead`] answers for all of them;
/// their numbers are each lane's own.
pub trait Models<'a, M: 'a>: Copy {
    type T: Real;
    /// The sub-model `N` of the same lanes.
    type Sub<N: 'a>: Models<'a, N, T = Self::T>;
    /// The first lane's model: the structure every lane shares.
    fn lead(self) -> &'a M;
    /// Lane `i`'s model.
    fn lane_model(self, i: usize) -> &'a M;
    /// A number of each lane's model.
    fn each(self, f: impl Fn(&'a M) -> f64) -> Self::T;
    /// `K` numbers computed per lane from its model and its lane index.
    fn per_lane<const K: usize>(self, f: impl FnMut(&'a M, usize) -> [f64; K]) -> [Self::T; K];
    fn part<N: 'a>(self, f: impl Fn(&'a M) -> &'a N) -> Self::Sub<N>;
    /// Each lane's own sub-model, chosen by `f` from its model and its lane index.
    fn part_by<N: 'a>(self, f: impl Fn(&'a M, usize) -> &'a N) -> Self::Sub<N>;
}

impl<'a, M: 'a> Models<'a, M> for &'a M {
    type T = f64;
    type Sub<N: 'a> = &'a N;
    #[inline(always)]
    fn lead(self) -> &'a M {
        self
    }
    #[inline(always)]
    fn lane_model(self, _i: usize) -> &'a M {
        self
    }
    #[inline(always)]
    fn each(self, f: impl Fn(&'a M) -> f64) -> f64 {
        f(self)
    }
    #[inline(always)]
    fn per_lane<const K: usize>(self, mut f: impl FnMut(&'a M, usize) -> [f64; K]) -> [f64; K] {
        f(self, 0)
    }
    #[inline(always)]
    fn part<N: 'a>(self, f: impl Fn(&'a M) -> &'a N) -> &'a N {
        f(self)
    }
    #[inline(always)]
    fn part_by<N: 'a>(self, f: impl Fn(&'a M, usize) -> &'a N) -> &'a N {
        f(self, 0)
    }
}

impl<'a, M: 'a> Models<'a, M> for [&'a M; 4] {
    type T = F4;
    type Sub<N: 'a> = [&'a N; 4];
    #[inline(always)]
    fn lead(self) -> &'a M {
        self[0]
    }
    #[inline(always)]
    fn lane_model(self, i: usize) -> &'a M {
        self[i]
    }
    #[inline(always)]
    fn each(self, f: impl Fn(&'a M) -> f64) -> F4 {
        F4::new(self.map(f))
    }
    #[inline(always)]
    fn per_lane<const K: usize>(self, mut f: impl FnMut(&'a M, usize) -> [f64; K]) -> [F4; K] {
        let v = [f(self[0], 0), f(self[1], 1), f(self[2], 2), f(self[3], 3)];
        let mut out = [F4::default(); K];
        for (k, o) in out.iter_mut().enumerate() {
            *o = F4::new([v[0][k], v[1][k], v[2][k], v[3][k]]);
        }
        out
    }
    #[inline(always)]
    fn part<N: 'a>(self, f: impl Fn(&'a M) -> &'a N) -> [&'a N; 4] {
        self.map(f)
    }
    #[inline(always)]
    fn part_by<N: 'a>(self, f: impl Fn(&'a M, usize) -> &'a N) -> [&'a N; 4] {
        [f(self[0], 0), f(self[1], 1), f(self[2], 2), f(self[3], 3)]
    }
}

/// A vector of each lane's model (`f`: lane model to its vector).
#[inline(always)]
pub fn vec_of<'a, M: 'a, P: Models<'a, M>>(
    m: P,
    f: impl Fn(&'a M) -> Vector3<f64>,
) -> Vector3<P::T> {
    let [x, y, z] = m.per_lane(
        #[inline(always)]
        |mi, _| {
            let v = f(mi);
            [v.x, v.y, v.z]
        },
    );
    Vector3::new(x, y, z)
}

/// Lane `i` of a lane 3-vector.
#[inline(always)]
pub fn vec_lane<T: Real>(v: &Vector3<T>, i: usize) -> Vector3<f64> {
    Vector3::new(v.x.lane(i), v.y.lane(i), v.z.lane(i))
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

impl<T: Real, const K: usize> Blend<T> for [T; K] {
    #[inline(always)]
    fn blend(m: T::Mask, yes: Self, no: Self) -> Self {
        let mut out = yes;
        for (o, n) in out.iter_mut().zip(no) {
            *o = T::select(m, *o, n);
        }
        out
    }
}

/// `Blend` for a struct of blendable fields: `blend_fields!(Name { a, b, c })`.
#[macro_export]
macro_rules! blend_fields {
    ($name:ident { $($f:ident),* $(,)? }) => {
        impl<T: $crate::physics::lanes::Real> $crate::physics::lanes::Blend<T> for $name<T> {
            #[inline(always)]
            fn blend(m: T::Mask, yes: Self, no: Self) -> Self {
                $name { $($f: $crate::physics::lanes::Blend::<T>::blend(m, yes.$f, no.$f)),* }
            }
        }
    };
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
pub fn branch<T: Real, R: Blend<T>>(
    m: T::Mask,
    yes: impl FnOnce() -> R,
    no: impl FnOnce() -> R,
) -> R {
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

/// The lane vector whose lane `i` is `vs[i]` (four rows at a time through a 4 x 4 transpose).
#[inline(always)]
pub fn gather4<const N: usize>(vs: [&SVector<f64, N>; 4]) -> SVector<F4, N> {
    let mut out = SVector::<F4, N>::zeros();
    let mut r = 0;
    while r + 4 <= N {
        let row = |v: &SVector<f64, N>| f64x4::new([v[r], v[r + 1], v[r + 2], v[r + 3]]);
        let t = f64x4::transpose([row(vs[0]), row(vs[1]), row(vs[2]), row(vs[3])]);
        for (k, tk) in t.into_iter().enumerate() {
            out[r + k] = F4(tk);
        }
        r += 4;
    }
    for rr in r..N {
        out[rr] = F4::new([vs[0][rr], vs[1][rr], vs[2][rr], vs[3][rr]]);
    }
    out
}

/// The four lanes of a lane vector (the inverse of [`gather4`]).
#[inline(always)]
pub fn scatter4<const N: usize>(v: &SVector<F4, N>) -> [SVector<f64, N>; 4] {
    let mut out = [SVector::<f64, N>::zeros(); 4];
    let mut r = 0;
    while r + 4 <= N {
        let t = f64x4::transpose([v[r].0, v[r + 1].0, v[r + 2].0, v[r + 3].0]);
        for (o, tk) in out.iter_mut().zip(t) {
            let a = tk.to_array();
            o[r] = a[0];
            o[r + 1] = a[1];
            o[r + 2] = a[2];
            o[r + 3] = a[3];
        }
        r += 4;
    }
    for rr in r..N {
        let a = v[rr].to_array();
        for (o, x) in out.iter_mut().zip(a) {
            o[rr] = x;
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    type Unary = (F4, fn(f64) -> f64);
    type Binary = (F4, fn(f64, f64) -> f64);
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
            let (x, y) = (F4::new(a), F4::new(b));
            let unary: [Unary; 3] = [
                (x.sqrt(), f64::sqrt),
                (x.abs(), f64::abs),
                (-x, |v| -v),
            ];
            for (got, f) in unary {
                for i in 0..4 {
                    prop_assert!(same(got.lane(i), f(a[i])));
                }
            }
            let binary: [Binary; 7] = [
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
                    prop_assert!(same(got.lane(i), f(a[i], b[i])));
                }
            }
            let (sn, cs) = x.sin_cos();
            for i in 0..4 {
                prop_assert!(same(sn.lane(i), a[i].sin()) && same(cs.lane(i), a[i].cos()));
                prop_assert!(same((x * s).lane(i), a[i] * s));
                prop_assert!(same((s * x).lane(i), s * a[i]));
                prop_assert!(same((x / s).lane(i), a[i] / s));
                prop_assert!(same((s - x).lane(i), s - a[i]));
                prop_assert_eq!(x.lt(y).to_bitmask() >> i & 1 == 1, a[i] < b[i]);
                prop_assert_eq!(x.ge(y).to_bitmask() >> i & 1 == 1, a[i] >= b[i]);
            }
        }

        /// A branch is the lane-by-lane choice, whichever lanes agree.
        #[test]
        fn a_branch_is_the_choice_of_each_lane(a in lanes(), b in lanes()) {
            let (x, y) = (F4::new(a), F4::new(b));
            let got: F4 = branch::<F4, F4>(x.lt(y), || x * 2.0, || y + 1.0);
            for i in 0..4 {
                let want = if a[i] < b[i] { a[i] * 2.0 } else { b[i] + 1.0 };
                prop_assert!(same(got.lane(i), want));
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
        let vl = Vector3::<F4>::from_fn(|r, _| F4::new(ks.map(|k| v(k)[r])));
        let wl = Vector3::<F4>::from_fn(|r, _| F4::new(ks.map(|k| v(k + 0.5)[r])));
        let ml = Matrix3::<F4>::from_fn(|r, c| F4::new(ks.map(|k| m(k)[(r, c)])));
        let cross = vl.cross(&wl);
        let dot = vl.dot(&wl);
        let mv = ml * vl;
        let mtv = ml.transpose() * wl;
        let mm = ml * ml.transpose();
        let n2 = norm_squared(&vl);
        for (i, k) in ks.iter().enumerate() {
            let (vs, ws, ms) = (v(*k), v(k + 0.5), m(*k));
            assert_eq!(cross.map(|x| x.lane(i)), vs.cross(&ws));
            assert_eq!(dot.lane(i).to_bits(), vs.dot(&ws).to_bits());
            assert_eq!(mv.map(|x| x.lane(i)), ms * vs);
            assert_eq!(mtv.map(|x| x.lane(i)), ms.transpose() * ws);
            assert_eq!(mm.map(|x| x.lane(i)), ms * ms.transpose());
            assert_eq!(n2.lane(i).to_bits(), vs.norm_squared().to_bits());
            assert_eq!(norm(&vl).lane(i).to_bits(), vs.norm().to_bits());
            assert_eq!(norm_squared(&vs).to_bits(), vs.norm_squared().to_bits());
        }
    }
}

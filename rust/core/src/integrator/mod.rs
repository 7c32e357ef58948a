//! Allocation-free one-step ODE integrator on fixed-size states (`SVector<f64, N>`).
//!
//! The simulation loop drives a [`Stepper`] one accepted step at a time:
//!
//! * [`Stepper::step`] never passes `t_limit`; when the limit is reached the new time is
//!   *exactly* `t_limit`, so time-triggered events are hit by clipping.
//! * [`Stepper::dense`] evaluates the continuous extension anywhere inside the last accepted
//!   step `[t_prev, t]` (output sampling, state-event root finding with [`find_root`], peak
//!   location with [`find_max`]).
//! * [`Stepper::reset`] restarts after a discontinuity (an event action changed the state or the
//!   right-hand side): FSAL and dense data are dropped, the step-size hint is kept.
//!
//! Methods:
//!
//! * [`Method::Dopri5`]: Dormand–Prince 5(4) with FSAL, Hairer's RMS error norm, Hairer/Lund PI
//!   step-size control (beta = 0.04, safety 0.9, step ratio in [0.2, 10]), Hairer's `hinit` initial
//!   step and Shampine's 4th-order continuous extension (Hairer's `contd5`). Cost: exactly 6 RHS
//!   evaluations per trial step once the FSAL derivative is available (7 for the first step after
//!   construction or [`Stepper::reset`], plus 1 when the initial step is automatic).
//! * [`Method::Rk4`]: classical RK4 with fixed step (the last step before a limit is shortened),
//!   cubic Hermite dense output. Cost: 4 RHS evaluations per step (5 for the first step after
//!   construction or reset), because the end-point derivative needed by the Hermite interpolant
//!   is reused as the next step's first stage.
//!
//! Integration is forward in time only. Nothing in `step`/`dense` allocates on the heap (the
//! only allocations are the `String`s of an error being returned).
//!
//! Files, one concern each: `dopri5` (the DOPRI5 step), `rk4` (the RK4 step), `control`
//! (step-size control: the PI controller, `hinit`, clipping to a limit), `roots` (the root and
//! maximum searches on the dense output); this file holds the public types, the stepper's
//! state and its dense output.
//!
//! References: E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential Equations I*,
//! 2nd ed., Springer 1993, §II.4–II.6 and the DOPRI5 Fortran code; R. P. Brent, *Algorithms for
//! Minimization without Derivatives*, 1973, ch. 4 (zeroin) and ch. 5 (localmin).

mod control;
mod dopri5;
mod options;
mod rk4;
mod roots;
#[cfg(test)]
mod tests;

pub use options::{SolverMethod, SolverOptions};
pub use roots::{find_max, find_root};

use nalgebra::SVector;

use crate::error::{finite, positive, CoreError, CoreResult};
use crate::state::TurnPairs;

/// Right-hand side `y' = f(t, y)`. Implemented for every `FnMut(f64, &SVector) -> SVector`.
pub trait Rhs<const N: usize> {
    fn eval(&mut self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N>;

    /// The evaluation at a trial step's end point (DOPRI5's FSAL stage k7, RK4's end
    /// derivative): the same value as `eval` (the default). A successful
    /// [`Stepper::step`]'s last evaluation is always one of these, at the accepted point,
    /// so an implementation may keep by-products of this one only.
    #[inline]
    fn eval_end(&mut self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self.eval(t, y)
    }
}

impl<const N: usize, F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>> Rhs<N> for F {
    #[inline]
    fn eval(&mut self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self(t, y)
    }
}

/// Integration method and its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Dormand–Prince 5(4), error per component scaled by atol_i + rtol*max(|y_old|,|y_new|)
    /// (RMS norm like Hairer's DOPRI5), PI step-size control (Hairer's beta = 0.04 style,
    /// safety 0.9, fac in [0.2, 10]), FSAL.
    ///
    /// `atol_i = atol` for every component, or, with `scale_atol`, `atol * scale_i` where
    /// `scale_i` is the characteristic size of component i given to
    /// [`Stepper::with_atol_scale`] (so that one tolerance means "this fraction of a
    /// quantity's typical size" for metres, m/s and rad/s alike, also where the quantity
    /// passes through zero).
    ///
    /// `h_init <= 0` means automatic initial step (Hairer's `hinit`); a positive `h_init` is
    /// clamped to `h_max`. With huge `rtol`/`atol` and `h_init == h_max == h` the method runs at
    /// the fixed step `h`.
    Dopri5 {
        rtol: f64,
        atol: f64,
        h_max: f64,
        h_init: f64,
        scale_atol: bool,
    },
    /// Classical fixed-step RK4 (the last step of an interval is shortened to hit the limit).
    Rk4 { h: f64 },
}

impl Method {
    /// DOPRI5 at `rtol` with the API's other defaults ([`SolverOptions::default`]): atol =
    /// rtol on every component, or with `scale_atol` rtol times each component's size.
    pub fn dopri5(rtol: f64, scale_atol: bool) -> Method {
        SolverOptions {
            method: SolverMethod::Dopri5,
            rtol,
            atol: (!scale_atol).then_some(rtol),
            ..SolverOptions::default()
        }
        .method()
    }
}

/// Work counters (cumulative over the stepper's life, not cleared by `reset`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Counters {
    /// Right-hand-side evaluations (including the one of `hinit`).
    pub n_rhs: u64,
    /// Accepted steps.
    pub n_accepted: u64,
    /// Rejected DOPRI5 trial steps (error test failed or a non-finite stage derivative).
    pub n_rejected: u64,
}

/// Whether every component is finite. No early exit, and over the contiguous slice (not
/// nalgebra's strided iterator): the compares vectorise (this runs on every stage of every
/// step).
#[inline]
pub(crate) fn all_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.as_slice().iter().fold(true, |ok, x| ok & x.is_finite())
}

/// Evaluates the RHS at a trial step's end point ([`Rhs::eval_end`]) and counts it (the
/// caller checks that the derivative is finite).
#[inline(always)]
fn eval_end_counted<const N: usize, R: Rhs<N>>(
    rhs: &mut R,
    n_rhs: &mut u64,
    t: f64,
    y: &SVector<f64, N>,
) -> SVector<f64, N> {
    *n_rhs += 1;
    rhs.eval_end(t, y)
}

/// Evaluates the RHS and counts it (the caller checks that the derivative is finite).
#[inline(always)]
fn eval_counted<const N: usize, R: Rhs<N>>(
    rhs: &mut R,
    n_rhs: &mut u64,
    t: f64,
    y: &SVector<f64, N>,
) -> SVector<f64, N> {
    *n_rhs += 1;
    rhs.eval(t, y)
}

/// Evaluates the RHS, counts it, and returns `None` if the derivative is not finite.
#[inline(always)]
fn eval_checked<const N: usize, R: Rhs<N>>(
    rhs: &mut R,
    n_rhs: &mut u64,
    t: f64,
    y: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    let f = eval_counted(rhs, n_rhs, t, y);
    if all_finite(&f) {
        Some(f)
    } else {
        None
    }
}

/// An integration error (a bad limit, a step size underflow).
fn integration_error(t_s: f64, reason: impl Into<String>) -> CoreError {
    integration_failure(t_s, reason.into(), false)
}

/// An integration error caused by a non-finite state or derivative.
fn non_finite_error(t_s: f64, reason: impl Into<String>) -> CoreError {
    integration_failure(t_s, reason.into(), true)
}

fn integration_failure(t_s: f64, reason: String, non_finite: bool) -> CoreError {
    CoreError::Integration {
        t_s,
        reason,
        non_finite,
    }
}

/// One-step integrator holding the current and previous accepted points and the dense-output
/// data of the last accepted step.
#[derive(Clone, Debug)]
pub struct Stepper<const N: usize> {
    method: Method,
    t: f64,
    y: SVector<f64, N>,
    t_prev: f64,
    y_prev: SVector<f64, N>,
    /// f(t, y) (FSAL stage) when `f_valid`.
    f: SVector<f64, N>,
    f_valid: bool,
    /// f(t_prev, y_prev) of the last accepted step (first stage), for dense output.
    f_prev: SVector<f64, N>,
    /// Stages k3..k6 of the last DOPRI5 trial step (after an accepted step: its own), from
    /// which the dense output forms its coefficients (`dopri5_dcont`); unused by RK4.
    k3_6: [SVector<f64, N>; 4],
    dense_valid: bool,
    /// Step size to try next (DOPRI5: controller proposal, <= 0 means "automatic, not yet
    /// computed"; RK4: the fixed step).
    h: f64,
    /// Size of the last accepted step (0 before the first).
    last_h: f64,
    /// `facold^BETA` of the PI controller (facold = the error of the last accepted step that was
    /// not shortened to hit a limit, at least 1e-4; 1e-4 after a reset), kept raised to the
    /// power: computed when a step is accepted, off the critical path that runs from one
    /// step's error through the next step size into the next step's stages.
    facold_beta: f64,
    /// Absolute tolerance per component (DOPRI5).
    atol: SVector<f64, N>,
    /// Pairs of components whose relative tolerance is measured against the pair's length
    /// (`with_turn_pairs`).
    turn_pairs: TurnPairs,
    /// The number of components the RMS error norm averages over (`set_norm_len`; N).
    norm_len: usize,
    counters: Counters,
}

impl<const N: usize> Stepper<N> {
    /// Creates a stepper at `(t0, y0)`. Validates the method parameters (finite and > 0;
    /// `h_init` only finite) and that `t0`, `y0` are finite.
    pub fn new(method: Method, t0: f64, y0: SVector<f64, N>) -> CoreResult<Self> {
        let h = match method {
            Method::Dopri5 {
                rtol,
                atol,
                h_max,
                h_init,
                ..
            } => {
                positive("rtol", rtol)?;
                positive("atol", atol)?;
                positive("h_max", h_max)?;
                finite("h_init", h_init)?;
                if h_init > 0.0 {
                    h_init.min(h_max)
                } else {
                    0.0
                }
            }
            Method::Rk4 { h } => positive("h", h)?,
        };
        finite("t0", t0)?;
        if let Some(bad) = y0.iter().find(|v| !v.is_finite()) {
            return Err(CoreError::value("y0", bad, "state must be finite"));
        }
        Ok(Self {
            method,
            t: t0,
            y: y0,
            t_prev: t0,
            y_prev: y0,
            f: SVector::zeros(),
            f_valid: false,
            f_prev: SVector::zeros(),
            k3_6: [SVector::zeros(); 4],
            dense_valid: false,
            h,
            last_h: 0.0,
            facold_beta: control::facold_beta_reset(),
            atol: SVector::repeat(match method {
                Method::Dopri5 { atol, .. } => atol,
                Method::Rk4 { .. } => 0.0,
            }),
            turn_pairs: &[],
            norm_len: N,
            counters: Counters::default(),
        })
    }

    /// Measures the relative part of each pair's tolerance against the pair's length,
    /// sqrt(y_a^2 + y_b^2), instead of each component's own size: with pairs that rotate into
    /// each other under a symmetry of the problem (a turn about the vertical,
    /// `state::forebody::TURN_PAIRS`), the error norm and the step sequence are then the same
    /// for the turned flight. A pair with one component zero keeps the other's own size
    /// exactly (sqrt(x^2) = |x| in IEEE arithmetic), so a flight along the north axis steps
    /// as without pairs, bit for bit. Both components of a pair must share one absolute
    /// tolerance; indices must be distinct and below N.
    pub fn with_turn_pairs(mut self, pairs: TurnPairs) -> CoreResult<Self> {
        let mut used = [false; N];
        for &(a, b) in pairs {
            if a >= N || b >= N || a == b || used[a] || used[b] {
                return Err(CoreError::value(
                    "turn_pairs",
                    (a.max(b)) as f64,
                    "pair indices must be distinct, below the state size, in one pair each",
                ));
            }
            used[a] = true;
            used[b] = true;
            if self.atol[a] != self.atol[b] {
                return Err(CoreError::value(
                    "turn_pairs",
                    a as f64,
                    "both components of a pair need the same absolute tolerance",
                ));
            }
        }
        self.turn_pairs = pairs;
        Ok(self)
    }

    /// The RMS error norm's sum of squares over the N components is divided by `n` (clamped
    /// into 1..=N; N by default) instead of N: a model whose state has blocks that lie dormant
    /// in a mode (exactly zero, with a zero derivative, so adding exactly 0 to the sum:
    /// `dynamics::independent`'s unused canopies) names its live length, so that the dormant
    /// blocks change neither the norm nor the step sequence.
    pub fn set_norm_len(&mut self, n: usize) {
        self.norm_len = n.clamp(1, N.max(1));
    }

    /// The size each component's relative tolerance is measured against over a step from `y`
    /// to `y_new`: max(|y_i|, |y_new_i|), or for a turn pair the larger of the pair's two
    /// lengths.
    #[inline(always)]
    pub(super) fn step_sizes(
        &self,
        y: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        // max(|y_i|, |y_new_i|) as nalgebra's `y.abs().sup(&y_new.abs())` computes it, in a
        // loop over the slices that vectorises.
        let mut m = SVector::<f64, N>::zeros();
        let (ys, ns) = (y.as_slice(), y_new.as_slice());
        for (mi, (a, b)) in m.as_mut_slice().iter_mut().zip(ys.iter().zip(ns)) {
            let (a, b) = (a.abs(), b.abs());
            *mi = if a >= b { a } else { b };
        }
        for &(a, b) in self.turn_pairs {
            let len = |v: &SVector<f64, N>| (v[a] * v[a] + v[b] * v[b]).sqrt();
            let r = len(y).max(len(y_new));
            m[a] = r;
            m[b] = r;
        }
        m
    }

    /// Gives each component its characteristic size for DOPRI5's `scale_atol`: the absolute
    /// tolerance of component i becomes `atol * scale[i]` (without `scale_atol`, or for RK4,
    /// the scale is ignored). Every scale must be finite and > 0.
    pub fn with_atol_scale(mut self, scale: &SVector<f64, N>) -> CoreResult<Self> {
        if let Some(bad) = scale.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(CoreError::value(
                "atol_scale",
                bad,
                "every component's scale must be finite and > 0",
            ));
        }
        if let Method::Dopri5 {
            atol,
            scale_atol: true,
            ..
        } = self.method
        {
            self.atol = scale * atol;
        }
        Ok(self)
    }

    /// Absolute tolerance of each component (DOPRI5; zeros for RK4).
    pub fn atol(&self) -> &SVector<f64, N> {
        &self.atol
    }

    /// Current time (end of the last accepted step).
    #[inline]
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    #[inline]
    pub fn y(&self) -> &SVector<f64, N> {
        &self.y
    }

    /// Start time of the last accepted step (== `t()` before the first step and after `reset`).
    #[inline]
    pub fn t_prev(&self) -> f64 {
        self.t_prev
    }

    /// State at `t_prev()`.
    #[inline]
    pub fn y_prev(&self) -> &SVector<f64, N> {
        &self.y_prev
    }

    /// The method this stepper was built with.
    #[inline]
    pub fn method(&self) -> Method {
        self.method
    }

    /// Work counters.
    #[inline]
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Size of the last accepted step (`t - t_prev` of that step; 0 before the first step).
    /// Kept across `reset`.
    #[inline]
    pub fn last_h(&self) -> f64 {
        self.last_h
    }

    /// Step size that the next `step` will try before clipping (DOPRI5 controller proposal; 0
    /// while the automatic initial step has not been computed; RK4: the fixed step).
    #[inline]
    pub fn next_h(&self) -> f64 {
        self.h
    }

    /// Whether `dense` currently interpolates a step (false before the first step and after
    /// `reset`, when it returns `y()`).
    #[inline]
    pub fn has_dense(&self) -> bool {
        self.dense_valid
    }

    /// Makes the step from the current point to `(t_new, y_new)` the last accepted one, with
    /// `f_new = f(t_new, y_new)` and size `h` (DOPRI5's stages k3..k6 are left in `k3_6` by
    /// the caller).
    #[inline(always)]
    fn accept(&mut self, t_new: f64, y_new: SVector<f64, N>, f_new: SVector<f64, N>, h: f64) {
        self.t_prev = self.t;
        self.y_prev = self.y;
        self.f_prev = self.f;
        self.t = t_new;
        self.y = y_new;
        self.f = f_new;
        self.f_valid = true;
        self.dense_valid = true;
        self.last_h = h;
        self.counters.n_accepted += 1;
    }

    /// Replace the state after a discontinuity: drops FSAL and dense data; keeps the last
    /// accepted h (the controller's proposal) as the hint for the next step.
    pub fn reset(&mut self, t: f64, y: SVector<f64, N>) {
        self.t = t;
        self.y = y;
        self.t_prev = t;
        self.y_prev = y;
        self.f_valid = false;
        self.dense_valid = false;
        self.facold_beta = control::facold_beta_reset();
    }

    /// Take one accepted step, never beyond `t_limit` (clipped so that `t == t_limit` exactly
    /// when reached). Rejected DOPRI5 trials are retried internally. After a successful step
    /// the last RHS evaluation made was f(t(), y()) (DOPRI5's FSAL stage, RK4's end
    /// derivative), made through [`Rhs::eval_end`], so a caller may keep by-products of that
    /// evaluation (of the `eval_end` ones only).
    ///
    /// Errors (`CoreError::Integration`, the stepper is left at its last accepted point):
    /// `t_limit` not ahead of `t` (or NaN); non-finite state; non-finite derivative at the
    /// current point (or, for RK4, anywhere in the step); step size below
    /// `1e-14 * max(1, |t|)` (for DOPRI5 this also ends a run of trials whose stages kept
    /// producing non-finite derivatives: such a trial is rejected and retried with h/5).
    pub fn step<R: Rhs<N>>(&mut self, rhs: &mut R, t_limit: f64) -> CoreResult<()> {
        if t_limit.is_nan() || t_limit <= self.t {
            return Err(integration_error(
                self.t,
                format!("t_limit = {t_limit} is not ahead of t = {}", self.t),
            ));
        }
        if !all_finite(&self.y) {
            return Err(non_finite_error(self.t, "non-finite state"));
        }
        if !self.f_valid {
            match eval_checked(rhs, &mut self.counters.n_rhs, self.t, &self.y) {
                Some(f) => {
                    self.f = f;
                    self.f_valid = true;
                }
                None => {
                    return Err(non_finite_error(
                        self.t,
                        "non-finite derivative at the current state",
                    ))
                }
            }
        }
        match self.method {
            Method::Dopri5 { rtol, h_max, .. } => self.step_dopri5(rhs, t_limit, rtol, h_max),
            Method::Rk4 { h } => self.step_rk4(rhs, t_limit, h),
        }
    }

    /// Dense output inside the last accepted step `[t_prev, t]` (DOPRI5: Hairer's 4th-order
    /// continuous extension `contd5`, coefficients d1..d7; RK4: cubic Hermite on
    /// `(y_prev, f_prev, y, f)`). Exact at the end points (`dense(t_prev) == y_prev`,
    /// `dense(t) == y`). Outside the step the polynomial is extrapolated (not meaningful);
    /// without a step (before the first, after `reset`) returns `y()`.
    pub fn dense(&self, t: f64) -> SVector<f64, N> {
        if !self.dense_valid || t == self.t {
            return self.y;
        }
        if t == self.t_prev {
            return self.y_prev;
        }
        let h = self.t - self.t_prev;
        let theta = (t - self.t_prev) / h;
        let theta1 = 1.0 - theta;
        let ydiff = self.y - self.y_prev;
        let bspl = self.f_prev * h - ydiff;
        let c4 = ydiff - self.f * h - bspl;
        // y(θ) = y0 + θ(Δ + θ1 Q) = y1 - θ1(Δ - θ Q),  Q = bspl + θ(c4 + θ1 dcont).
        let dcont = match self.method {
            Method::Dopri5 { .. } => self.dopri5_dcont(),
            Method::Rk4 { .. } => SVector::zeros(),
        };
        let q = bspl + (c4 + dcont * theta1) * theta;
        if theta <= 0.5 {
            self.y_prev + (ydiff + q * theta1) * theta
        } else {
            self.y - (ydiff - q * theta) * theta1
        }
    }
}

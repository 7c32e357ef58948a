//! The Dormand–Prince 5(4) step (Hairer's DOPRI5): its coefficients, the fused stage loops,
//! the embedded error estimate and the data of Shampine's continuous extension. The step size
//! it tries and the next one it proposes come from `control`.

// Dormand–Prince 5(4) coefficients (Hairer's DOPRI5): the nodes c_i, and each stage's row
// a_i of the tableau, its weights on k_1, k_2, ... in order.
const C2: f64 = 0.2;
const C3: f64 = 0.3;
const C4: f64 = 0.8;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 0.2;
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
const A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
// The last row, the 5th-order weights, on k1, k3, k4, k5, k6 (k2's is 0).
const A7: [f64; 5] = [
    35.0 / 384.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
// On k1, k3, k4, k5, k6, k7 (k2 has no weight in either). The error estimate's weights: the
// difference between the 5th- and 4th-order weights.
const E: [f64; 6] = [
    71.0 / 57600.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
// The dense output's weights, Shampine's (1986) as in Hairer's DOPRI5.
const D: [f64; 6] = [
    -12715105075.0 / 11282082432.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

use nalgebra::SVector;

use super::control::{
    accepted_next_h, error_factor, min_step, rejected_retry_h, BETA, DOPRI5_CLIP_MARGIN,
    FACOLD_RESET,
};
use super::{
    all_finite, eval_checked, eval_counted, eval_end_counted, integration_error, non_finite_error,
    Rhs, Stepper,
};
use crate::error::{CoreError, CoreResult};

/// `y + (k_1 a_1 + k_2 a_2 + ...) h`, component by component, summing the terms left to right
/// as the equivalent nalgebra expression does (so the result is identical to it).
#[inline(always)]
fn combine<const N: usize, const M: usize>(
    y: &SVector<f64, N>,
    h: f64,
    ks: [&SVector<f64, N>; M],
    a: &[f64; M],
) -> SVector<f64, N> {
    let mut out = *y;
    for i in 0..N {
        out[i] = y[i] + weighted(&ks, i, a) * h;
    }
    out
}

/// `y + k * hw` (the second stage's state, `hw` = h a21), component by component as the
/// nalgebra expression `y + k * hw` computes it.
#[inline(always)]
fn first_stage<const N: usize>(
    y: &SVector<f64, N>,
    k: &SVector<f64, N>,
    hw: f64,
) -> SVector<f64, N> {
    let mut out = *y;
    for (o, ki) in out.as_mut_slice().iter_mut().zip(k.as_slice()) {
        *o += ki * hw;
    }
    out
}

/// `k_1[i] w_1 + k_2[i] w_2 + ...`, summed left to right (as the written-out sum).
#[inline(always)]
fn weighted<const N: usize, const M: usize>(
    ks: &[&SVector<f64, N>; M],
    i: usize,
    w: &[f64; M],
) -> f64 {
    let mut acc = ks[0][i] * w[0];
    for (k, wj) in ks.iter().zip(w).skip(1) {
        acc += k[i] * wj;
    }
    acc
}

/// The error of a trial step size that fell below the smallest step at t (while retrying
/// trials with non-finite derivatives if `nonfinite`).
#[cold]
fn underflow_error(t: f64, h_try: f64, nonfinite: bool) -> CoreError {
    if nonfinite {
        non_finite_error(
            t,
            format!(
                "step size underflow while retrying trial steps with non-finite derivatives \
                 (h = {h_try:e})"
            ),
        )
    } else {
        integration_error(t, format!("step size underflow (h = {h_try:e})"))
    }
}

impl<const N: usize> Stepper<N> {
    /// The trial step's error estimate from its stages `ks` (k1, k3..k7), RMS over the
    /// components (Hairer), in one pass.
    #[inline(always)]
    fn error_norm(
        &self,
        ks: &[&SVector<f64, N>; 6],
        y: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
        h: f64,
        rtol: f64,
    ) -> f64 {
        let size = self.step_sizes(y, y_new);
        // Each component's squared error ratio first, element by element (this loop
        // vectorises), then their sum in component order (the same sum, bit for bit).
        let mut ratio2 = [0.0; N];
        for (i, r) in ratio2.iter_mut().enumerate() {
            let e_i = weighted(ks, i, &E) * h;
            let sk = self.atol[i] + rtol * size[i];
            *r = (e_i / sk).powi(2);
        }
        let mut sum = 0.0;
        for r in ratio2 {
            sum += r;
        }
        if N == 0 {
            0.0
        } else {
            (sum / self.norm_len as f64).sqrt()
        }
    }

    /// The last accepted step's dense-output coefficients h (d1 k1 + d3 k3 + ... + d7 k7),
    /// from its stages as the step left them (k1 = f_prev, k7 = f, h = last_h): formed
    /// here, where the dense output needs them, instead of at every step.
    #[inline]
    pub(super) fn dopri5_dcont(&self) -> SVector<f64, N> {
        let [k3, k4, k5, k6] = &self.k3_6;
        let ks = [&self.f_prev, k3, k4, k5, k6, &self.f];
        let mut dcont = SVector::<f64, N>::zeros();
        for i in 0..N {
            dcont[i] = weighted(&ks, i, &D) * self.last_h;
        }
        dcont
    }

    /// One accepted DOPRI5 step towards `t_limit` (see [`Stepper::step`]); rejected trials
    /// are retried here.
    pub(super) fn step_dopri5<R: Rhs<N>>(
        &mut self,
        rhs: &mut R,
        t_limit: f64,
        rtol: f64,
        h_max: f64,
    ) -> CoreResult<()> {
        if self.h <= 0.0 {
            self.h = self.hinit(rhs, rtol, h_max);
        }
        // The start point and its derivative by reference (no copies): the stages below
        // borrow the stepper's other fields only.
        let t = self.t;
        let (y, k1) = (&self.y, &self.f);
        let h_min = min_step(t);
        let mut h_try = self.h.min(h_max);
        let mut rejected = false;
        let mut nonfinite = false;
        loop {
            if h_try.is_nan() || h_try < h_min {
                return Err(underflow_error(t, h_try, nonfinite));
            }
            let clipped = t + DOPRI5_CLIP_MARGIN * h_try >= t_limit;
            let (h, t_new) = if clipped {
                (t_limit - t, t_limit)
            } else {
                (h_try, t + h_try)
            };
            // Stages as fused per-component loops (one pass, no vector temporaries); each
            // component is computed in the same operation order as the vector expression
            // y + (k1 a1 + k2 a2 + ...) h, so results are unchanged bit for bit. A stage with a
            // non-finite derivative (or a non-finite new state) rejects the trial at once.
            macro_rules! reject_non_finite {
                () => {{
                    self.counters.n_rejected += 1;
                    rejected = true;
                    nonfinite = true;
                    h_try = h * 0.2;
                    continue;
                }};
            }
            macro_rules! stage {
                ($t:expr, $y:expr) => {{
                    match eval_checked(rhs, &mut self.counters.n_rhs, $t, &$y) {
                        Some(f) => f,
                        None => reject_non_finite!(),
                    }
                }};
            }
            let y2 = first_stage(y, k1, h * A21);
            let k2 = stage!(t + C2 * h, y2);
            // k3..k6 go straight into the stepper, where the dense output reads them (they
            // are overwritten by each trial: an accepted step leaves its own).
            let y3 = combine(y, h, [k1, &k2], &A3);
            self.k3_6[0] = stage!(t + C3 * h, y3);
            let k3 = &self.k3_6[0];
            let y4 = combine(y, h, [k1, &k2, k3], &A4);
            self.k3_6[1] = stage!(t + C4 * h, y4);
            let [k3, k4, ..] = &self.k3_6;
            let y5 = combine(y, h, [k1, &k2, k3, k4], &A5);
            self.k3_6[2] = stage!(t + C5 * h, y5);
            let [k3, k4, k5, _] = &self.k3_6;
            let y6 = combine(y, h, [k1, &k2, k3, k4, k5], &A6);
            // k6 and k7 are not checked one by one: a non-finite k6 makes y_new non-finite
            // and a non-finite k7 the error norm (see `unchecked_stages_show_in_y_new_and_err`),
            // so the checks of y_new and of a non-finite norm reject exactly the trials the
            // stage checks did, through the same path.
            self.k3_6[3] = eval_counted(rhs, &mut self.counters.n_rhs, t_new, &y6);
            let [k3, k4, k5, k6] = &self.k3_6;
            let y_new = combine(y, h, [k1, k3, k4, k5, k6], &A7);
            if !all_finite(&y_new) {
                reject_non_finite!();
            }
            let k7 = eval_end_counted(rhs, &mut self.counters.n_rhs, t_new, &y_new);

            let ks = [k1, k3, k4, k5, k6, &k7];
            let err = self.error_norm(&ks, y, &y_new, h, rtol);
            if !err.is_finite() && !all_finite(&k7) {
                reject_non_finite!();
            }
            let fac11 = error_factor(err);

            if err <= 1.0 {
                // Accepted. Lund stabilisation (PI control).
                let mut h_new = accepted_next_h(h, fac11, self.facold_beta);
                if rejected {
                    h_new = h_new.min(h);
                }
                if clipped {
                    // A step shortened to hit the limit must not shrink the next one.
                    h_new = h_new.max(h_try);
                } else {
                    self.facold_beta = err.max(FACOLD_RESET).powf(BETA);
                }
                // The dense output's coefficients are formed when it is asked for
                // (`dopri5_dcont`), from k1 (then f_prev), k3..k6 and k7 (then f).
                self.accept(t_new, y_new, k7, h);
                self.h = h_new.min(h_max);
                return Ok(());
            }
            // Rejected: shrink (at most by 0.2) and retry.
            self.counters.n_rejected += 1;
            rejected = true;
            h_try = rejected_retry_h(h, fac11);
        }
    }
}

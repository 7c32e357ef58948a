//! The Dormand–Prince 5(4) step (Hairer's DOPRI5): its coefficients, the fused stage loops,
//! the embedded error estimate and the data of Shampine's continuous extension. The step size
//! it tries and the next one it proposes come from `control`.

// Dormand–Prince 5(4) coefficients (Hairer's DOPRI5).
const C2: f64 = 0.2;
const C3: f64 = 0.3;
const C4: f64 = 0.8;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 0.2;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error estimate: difference between the 5th- and 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output of Shampine (1986), as in Hairer's DOPRI5.
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

use nalgebra::SVector;

use super::control::{
    accepted_next_h, error_factor, min_step, rejected_retry_h, BETA, DOPRI5_CLIP_MARGIN,
    FACOLD_RESET,
};
use super::{all_finite, eval_checked, integration_error, non_finite_error, Rhs, Stepper};
use crate::error::CoreResult;

/// `y + (k_1 a_1 + k_2 a_2 + ...) h`, component by component, summing the terms left to right
/// as the equivalent nalgebra expression does (so the result is identical to it).
#[inline(always)]
fn combine<const N: usize>(
    y: &SVector<f64, N>,
    h: f64,
    terms: &[(&SVector<f64, N>, f64)],
) -> SVector<f64, N> {
    let mut out = *y;
    for i in 0..N {
        let mut acc = terms[0].0[i] * terms[0].1;
        for (k, a) in &terms[1..] {
            acc += k[i] * a;
        }
        out[i] = y[i] + acc * h;
    }
    out
}

impl<const N: usize> Stepper<N> {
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
        let atol = self.atol;
        let t = self.t;
        let y = self.y;
        let k1 = self.f;
        let h_min = min_step(t);
        let mut h_try = self.h.min(h_max);
        let mut rejected = false;
        let mut nonfinite = false;
        loop {
            if h_try.is_nan() || h_try < h_min {
                return Err(if nonfinite {
                    non_finite_error(
                        t,
                        format!(
                            "step size underflow while retrying trial steps with non-finite \
                             derivatives (h = {h_try:e})"
                        ),
                    )
                } else {
                    integration_error(t, format!("step size underflow (h = {h_try:e})"))
                });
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
            let y2 = y + k1 * (h * A21);
            let k2 = stage!(t + C2 * h, y2);
            let y3 = combine(&y, h, &[(&k1, A31), (&k2, A32)]);
            let k3 = stage!(t + C3 * h, y3);
            let y4 = combine(&y, h, &[(&k1, A41), (&k2, A42), (&k3, A43)]);
            let k4 = stage!(t + C4 * h, y4);
            let y5 = combine(&y, h, &[(&k1, A51), (&k2, A52), (&k3, A53), (&k4, A54)]);
            let k5 = stage!(t + C5 * h, y5);
            let y6 = combine(
                &y,
                h,
                &[(&k1, A61), (&k2, A62), (&k3, A63), (&k4, A64), (&k5, A65)],
            );
            let k6 = stage!(t_new, y6);
            let y_new = combine(
                &y,
                h,
                &[(&k1, A71), (&k3, A73), (&k4, A74), (&k5, A75), (&k6, A76)],
            );
            if !all_finite(&y_new) {
                reject_non_finite!();
            }
            let k7 = stage!(t_new, y_new);

            // Error estimate, RMS over components (Hairer), in one pass.
            let mut sum = 0.0;
            for i in 0..N {
                let e_i =
                    (k1[i] * E1 + k3[i] * E3 + k4[i] * E4 + k5[i] * E5 + k6[i] * E6 + k7[i] * E7)
                        * h;
                let sk = atol[i] + rtol * y[i].abs().max(y_new[i].abs());
                sum += (e_i / sk).powi(2);
            }
            let err = if N == 0 { 0.0 } else { (sum / N as f64).sqrt() };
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
                for i in 0..N {
                    self.dcont[i] = (k1[i] * D1
                        + k3[i] * D3
                        + k4[i] * D4
                        + k5[i] * D5
                        + k6[i] * D6
                        + k7[i] * D7)
                        * h;
                }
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

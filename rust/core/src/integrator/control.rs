//! Step-size control: Hairer's PI controller for DOPRI5 (with Lund stabilisation), its
//! automatic initial step (`hinit`), the rules that clip a step to a limit, and the smallest
//! step allowed. The steppers (`dopri5`, `rk4`) call these; nothing here evaluates a stage.

use super::{eval_checked, Rhs, Stepper};

// Hairer's defaults.
const SAFE: f64 = 0.9;
pub(super) const BETA: f64 = 0.04;
/// Hairer's starting (and post-reset) facold: no memory of a previous error.
pub(super) const FACOLD_RESET: f64 = 1e-4;
const EXPO1: f64 = 0.2 - BETA * 0.75;
/// 1/fac1: the step shrinks at most by 0.2 ...
const FACC1: f64 = 1.0 / 0.2;
/// 1/fac2: ... and grows at most by 10.
const FACC2: f64 = 1.0 / 10.0;
/// A DOPRI5 step that would end within 1 % of the limit is stretched to it (Hairer's 1.01 rule),
/// avoiding a sliver step afterwards.
pub(super) const DOPRI5_CLIP_MARGIN: f64 = 1.01;
/// RK4 only absorbs round-off slivers (e.g. after many steps of 0.1).
pub(super) const RK4_CLIP_MARGIN: f64 = 1.0 + 1e-6;
/// Smallest allowed step relative to max(1, |t|).
const H_MIN_REL: f64 = 1e-14;

/// The controller's memory `facold^BETA` with no previous error (at the start and after a
/// reset).
#[inline]
pub(super) fn facold_beta_reset() -> f64 {
    FACOLD_RESET.powf(BETA)
}

/// The smallest step allowed at time `t`.
#[inline(always)]
pub(super) fn min_step(t: f64) -> f64 {
    H_MIN_REL * t.abs().max(1.0)
}

/// `err^EXPO1`, the error's part of both the accept and the reject proposals.
#[inline(always)]
pub(super) fn error_factor(err: f64) -> f64 {
    err.powf(EXPO1)
}

/// The step after an accepted step of size `h`: PI control with Lund stabilisation,
/// `h / fac` with `fac = fac11 / facold^BETA / SAFE` kept in [1/10, 5].
#[inline(always)]
pub(super) fn accepted_next_h(h: f64, fac11: f64, facold_beta: f64) -> f64 {
    h / (fac11 / facold_beta / SAFE).clamp(FACC2, FACC1)
}

/// The retry after a rejected trial step of size `h`: shrink, at most by 0.2.
#[inline(always)]
pub(super) fn rejected_retry_h(h: f64, fac11: f64) -> f64 {
    h / FACC1.min(fac11 / SAFE)
}

impl<const N: usize> Stepper<N> {
    /// Hairer's `hinit`: initial step guess from f(t0, y0) and one explicit Euler probe.
    pub(super) fn hinit<R: Rhs<N>>(&mut self, rhs: &mut R, rtol: f64, h_max: f64) -> f64 {
        let (mut dnf, mut dny) = (0.0, 0.0);
        let size = self.step_sizes(&self.y, &self.y);
        for i in 0..N {
            let sk = self.atol[i] + rtol * size[i];
            dnf += (self.f[i] / sk).powi(2);
            dny += (self.y[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(h_max);
        let y1 = self.y + self.f * h;
        let Some(f1) = eval_checked(rhs, &mut self.counters.n_rhs, self.t + h, &y1) else {
            // The probe left the domain of f: let the step controller shrink from here.
            return h;
        };
        let mut der2 = 0.0;
        for i in 0..N {
            let sk = self.atol[i] + rtol * size[i];
            der2 += ((f1[i] - self.f[i]) / sk).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.abs().max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(1.0 / 5.0)
        };
        (100.0 * h).min(h1).min(h_max)
    }
}

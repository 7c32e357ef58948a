//! The classical fixed-step RK4 step (the last step before a limit is shortened to hit it);
//! its dense output is the cubic Hermite interpolant of `Stepper::dense`.

use super::control::{min_step, RK4_CLIP_MARGIN};
use super::{
    all_finite, eval_checked, eval_end_counted, integration_error, non_finite_error, Rhs, Stepper,
};
use crate::error::CoreResult;

impl<const N: usize> Stepper<N> {
    /// One RK4 step of `h_fixed` (or less, to end on `t_limit`); see [`Stepper::step`].
    pub(super) fn step_rk4<R: Rhs<N>>(
        &mut self,
        rhs: &mut R,
        t_limit: f64,
        h_fixed: f64,
    ) -> CoreResult<()> {
        let t = self.t;
        let y = self.y;
        let k1 = self.f;
        let (h, t_new) = if t + RK4_CLIP_MARGIN * h_fixed >= t_limit {
            (t_limit - t, t_limit)
        } else {
            (h_fixed, t + h_fixed)
        };
        let h_min = min_step(t);
        if h < h_min && h < t_limit - t {
            return Err(integration_error(
                t,
                format!("step size underflow (h = {h:e})"),
            ));
        }
        let n = &mut self.counters.n_rhs;
        let t_half = t + 0.5 * h;
        let trial = (|| {
            let k2 = eval_checked(rhs, n, t_half, &(y + k1 * (0.5 * h)))?;
            let k3 = eval_checked(rhs, n, t_half, &(y + k2 * (0.5 * h)))?;
            let k4 = eval_checked(rhs, n, t_new, &(y + k3 * h))?;
            let y_new = y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
            if !all_finite(&y_new) {
                return None;
            }
            let f_new = eval_end_counted(rhs, n, t_new, &y_new);
            all_finite(&f_new).then_some((y_new, f_new))
        })();
        let Some((y_new, f_new)) = trial else {
            return Err(non_finite_error(
                t,
                format!("non-finite derivative or state in RK4 step (h = {h:e})"),
            ));
        };
        self.accept(t_new, y_new, f_new, h);
        Ok(())
    }
}

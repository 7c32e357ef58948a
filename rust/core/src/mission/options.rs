//! What a caller asks of one trajectory: the integration method, the output and the guards.

use crate::integrator::Method;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OutputMode {
    /// Summary only (Monte Carlo).
    None,
    /// Every accepted integrator step, plus events.
    Steps,
    /// A uniform grid of this spacing (s), plus events and the end point.
    Interval(f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    pub method: Method,
    pub output: OutputMode,
    /// Upper bound on accepted steps, a guard against a stalled integration.
    pub max_steps: u64,
    /// Locate the summary's peak loads (axial g, q; per stage riser force and its time,
    /// canopy q, axial g) on the continuous solution (the default), so that they do not
    /// depend on where the steps fall; false keeps the maxima over the accepted step ends and
    /// the events (for comparison).
    ///
    /// When a step end raised a peak (at t0) and the next step end (t1) is lower, the maximum
    /// lies in (t0 - h_prev, t1); it is located there by Brent's method
    /// ([`find_max`](crate::integrator::find_max)) on the loads of `derivative_with_loads` at
    /// the dense-output state (the previous step's, from a copy of the stepper taken only
    /// when a step end raises a peak, for t < t0). At an inflation breakpoint t0 (a corner in
    /// time) each side is searched on its own, only if it rises from t0. The refined value is
    /// never below the sampled one, and the trajectory is unchanged. Nothing is searched
    /// across an event: a peak set by an event's sample, or by the last sample before an
    /// event, keeps its sampled value (a hump inside the first or last step of a stretch,
    /// above both its ends, is not searched). Cost: the RHS evaluations in
    /// [`Summary::n_rhs_peaks`](super::Summary::n_rhs_peaks).
    pub refine_peaks: bool,
    /// Stop with `CoreError::Cancelled` at the next step once `mc::batch::request_cancel` is
    /// called (batches set it; single flights do not watch).
    pub watch_cancel: bool,
}

impl SimOptions {
    pub fn new(method: Method, output: OutputMode) -> Self {
        SimOptions {
            method,
            output,
            max_steps: 2_000_000,
            refine_peaks: true,
            watch_cancel: false,
        }
    }
}

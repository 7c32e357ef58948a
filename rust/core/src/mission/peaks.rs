//! The summary's running peaks and apex: raised at every sample, and located on the
//! continuous solution between samples (see [`SimOptions::refine_peaks`]).

use nalgebra::SVector;

use crate::dynamics::{EventValues, Loads, Observation};
use crate::integrator::{find_max, find_root, Stepper};
use crate::mission::runner::{FlightModel, Runner};
#[cfg(doc)]
use crate::mission::SimOptions;
use crate::mission::G0;

/// Raises a running maximum (NaN = nothing seen yet); true if `v` is the new peak.
pub(super) fn raise_peak(peak: &mut f64, v: f64) -> bool {
    if peak.is_nan() || v > *peak {
        *peak = v;
        true
    } else {
        false
    }
}

/// Bits of a running-peak set (which summary peaks a sample raised).
const PK_AXIAL_G: u8 = 1;
const PK_Q: u8 = 2;
const PK_STAGE_RISER: u8 = 4;
const PK_STAGE_CANOPY_Q: u8 = 8;
const PK_STAGE_AXIAL_G: u8 = 16;
/// The flown snatch force (`peak_snatch_force_n`, inside the window after a deployed line
/// stretch, `events::deploy`).
const PK_STAGE_SNATCH: u8 = 32;
const PK_ALL: u8 =
    PK_AXIAL_G | PK_Q | PK_STAGE_RISER | PK_STAGE_CANOPY_Q | PK_STAGE_AXIAL_G | PK_STAGE_SNATCH;

/// A load quantity whose running peak(s) the summary tracks and refines (see
/// [`SimOptions::refine_peaks`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum PeakLoad {
    AxialG,
    Q,
    RiserForce,
    CanopyQ,
}

impl PeakLoad {
    const ALL: [PeakLoad; 4] = [
        PeakLoad::AxialG,
        PeakLoad::Q,
        PeakLoad::RiserForce,
        PeakLoad::CanopyQ,
    ];

    fn of(self, l: &Loads) -> f64 {
        match self {
            PeakLoad::AxialG => l.axial_accel_mps2.abs() / G0,
            PeakLoad::Q => l.q_pa,
            PeakLoad::RiserForce => l.riser_force_n,
            PeakLoad::CanopyQ => l.canopy_q_pa,
        }
    }

    /// The summary peaks (`PK_*`) of this quantity.
    fn peaks(self) -> u8 {
        match self {
            PeakLoad::AxialG => PK_AXIAL_G | PK_STAGE_AXIAL_G,
            PeakLoad::Q => PK_Q,
            PeakLoad::RiserForce => PK_STAGE_RISER | PK_STAGE_SNATCH,
            PeakLoad::CanopyQ => PK_STAGE_CANOPY_Q,
        }
    }
}

/// Time tolerance of the peak search near time t: 1e-8 relative, about where a smooth
/// maximum's value stops changing in double precision (a time error dt costs
/// |v''| dt^2 / 2 of the value).
fn peak_tol_s(t: f64) -> f64 {
    1e-8 * t.abs().max(1.0)
}

/// The peaks raised by the last step-end sample, with no event since: the bracket that the
/// next sample may close.
pub(super) struct RaisedPeaks<const N: usize> {
    /// The peaks (`PK_*`) raised, at `t` with `loads` (0: none).
    which: u8,
    t: f64,
    loads: Loads,
    /// Whether `t` is an inflation breakpoint (the step was landed on it).
    on_kink: bool,
    /// The stepper right after the step that ended at `t` (its dense output), when
    /// `which != 0`.
    stepper: Option<Stepper<N>>,
}

impl<const N: usize> RaisedPeaks<N> {
    pub(super) fn none() -> Self {
        RaisedPeaks {
            which: 0,
            t: f64::NAN,
            loads: Loads::default(),
            on_kink: false,
            stepper: None,
        }
    }
}

impl<const N: usize, D: FlightModel<N>> Runner<'_, N, D> {
    /// Tracks an event's (or the end's) sample; it starts or ends a stretch, so nothing is
    /// refined across it.
    pub(super) fn observe_and_track(&mut self, t: f64, y: &SVector<f64, N>) -> Observation {
        let obs = self.dynamics.observe(&self.mode, t, y);
        self.track(t, &Loads::from_observation(&obs));
        self.raised.which = 0;
        obs
    }

    /// Updates the running peaks and apex with the loads at time t; returns the peaks
    /// (`PK_*`) raised.
    fn track(&mut self, t: f64, loads: &Loads) -> u8 {
        if raise_peak(&mut self.summary.apex_alt_m, loads.alt_m) {
            self.summary.apex_time_s = t;
        }
        self.raise_peaks(
            PK_ALL,
            t,
            |q| q.of(loads),
            Some(&loads.canopy_riser_force_n),
        )
    }

    /// Raises the summary peaks in `which` (`PK_*`; the per-stage ones only while a canopy
    /// is attached) to `value` of their quantity found at time t, an independent cluster's
    /// canopies' to their own riser forces `own` (none at a refined peak); returns those
    /// raised.
    fn raise_peaks(
        &mut self,
        which: u8,
        t: f64,
        value: impl Fn(PeakLoad) -> f64,
        own: Option<&[f64; crate::dynamics::cluster::MAX_CANOPIES]>,
    ) -> u8 {
        // (false when no window is open: NaN)
        let in_snatch = t <= self.snatch_end_s;
        let s = &mut self.summary;
        let mut raised = 0;
        let mut raise = |bit: u8, peak: &mut f64, q: PeakLoad| {
            if which & bit != 0 && raise_peak(peak, value(q)) {
                raised |= bit;
            }
        };
        raise(PK_AXIAL_G, &mut s.peak_axial_g, PeakLoad::AxialG);
        raise(PK_Q, &mut s.peak_q_pa, PeakLoad::Q);
        if let Some(cm) = self.mode.canopy {
            let st = &mut s.stages[cm.stage];
            raise(
                PK_STAGE_RISER,
                &mut st.peak_riser_force_n,
                PeakLoad::RiserForce,
            );
            raise(
                PK_STAGE_CANOPY_Q,
                &mut st.peak_canopy_q_pa,
                PeakLoad::CanopyQ,
            );
            raise(PK_STAGE_AXIAL_G, &mut st.peak_axial_g, PeakLoad::AxialG);
            if in_snatch {
                raise(
                    PK_STAGE_SNATCH,
                    &mut st.peak_snatch_force_n,
                    PeakLoad::RiserForce,
                );
            }
            if raised & PK_STAGE_RISER != 0 {
                st.peak_riser_force_time_s = t;
            }
            if which & PK_STAGE_RISER != 0 {
                let stage = &self.model.stages[cm.stage];
                let force = value(PeakLoad::RiserForce);
                crate::dynamics::cluster::raise_canopy_peaks(stage, &cm, st, t, force, own);
            }
        }
        raised
    }

    /// Notes a negative riser force at an accepted step's end t1 (a rigid riser pushing;
    /// an elastic one is never below 0) in the attached stage's summary.
    fn note_pushing_riser(&mut self, t1: f64, loads: &Loads) {
        let Some(cm) = self.mode.canopy else {
            return;
        };
        if loads.riser_force_n >= 0.0 || loads.riser_force_n.is_nan() {
            return;
        }
        let st = &mut self.summary.stages[cm.stage];
        if st.first_push_time_s.is_nan() {
            st.first_push_time_s = t1;
        }
        raise_peak(&mut st.peak_push_n, -loads.riser_force_n);
    }

    /// Apex: where the vertical velocity turns from up (`ev`, the step's start) to down
    /// (`ev1`, its end) inside the stepper's last step, root-found on the dense output.
    pub(super) fn locate_apex(
        &mut self,
        stepper: &Stepper<N>,
        ev: &EventValues,
        ev1: &EventValues,
    ) {
        if !(ev.vd_mps < 0.0 && ev1.vd_mps >= 0.0) {
            return;
        }
        let (dynamics, mode) = (self.dynamics, self.mode);
        let (t0, t1) = (stepper.t_prev(), stepper.t());
        let f = |tt: f64| dynamics.event_values(&mode, &stepper.dense(tt)).vd_mps;
        if let Some(ta) = find_root(f, t0, ev.vd_mps, t1, ev1.vd_mps, 1e-12) {
            let alt = dynamics.event_values(&mode, &stepper.dense(ta)).alt_m;
            if raise_peak(&mut self.summary.apex_alt_m, alt) {
                self.summary.apex_time_s = ta;
            }
        }
    }

    /// A sample at time t1 inside the stepper's last accepted step `[t0, t1']` (t1 <= t1',
    /// the mode unchanged since t0): refines the peaks raised at t0 that this sample no
    /// longer raises (see [`SimOptions::refine_peaks`]), then tracks it. Returns the RHS
    /// evaluations spent.
    pub(super) fn track_step_end(&mut self, stepper: &Stepper<N>, t1: f64, loads: &Loads) -> u64 {
        let t0 = stepper.t_prev();
        self.note_pushing_riser(t1, loads);
        if !self.opts.refine_peaks {
            self.track(t1, loads);
            return 0;
        }
        let mut n_rhs = 0;
        if self.raised.which != 0 && self.raised.t == t0 && stepper.has_dense() {
            n_rhs = self.refine_raised(stepper, t1, loads);
        }
        self.raised.which = self.track(t1, loads);
        if self.raised.which != 0 {
            self.raised.t = t1;
            self.raised.loads = *loads;
            self.raised.on_kink = self.next_inflation_kink(t0) == Some(t1);
            self.raised.stepper = Some(stepper.clone());
        }
        n_rhs
    }

    /// Locates the maxima of the peaks raised at t0 (`self.raised`) that the sample at t1
    /// (`loads`) no longer raises, in (t0 - h_prev, t1), and raises them; returns the RHS
    /// evaluations spent.
    fn refine_raised(&mut self, stepper: &Stepper<N>, t1: f64, loads: &Loads) -> u64 {
        let t0 = stepper.t_prev();
        let mut n_rhs = 0;
        let Some(raised_stepper) = self.raised.stepper.as_ref() else {
            return 0;
        };
        let (dynamics, mode) = (self.dynamics, self.mode);
        let mut found = [(0u8, 0.0, 0.0, None); PeakLoad::ALL.len()];
        let independent = mode.canopy.is_some_and(|cm| {
            let c = self.model.stages[cm.stage].cluster.as_ref();
            c.is_some_and(|c| c.independent)
        });
        for (k, q) in PeakLoad::ALL.into_iter().enumerate() {
            let which = self.raised.which & q.peaks();
            let v0 = q.of(&self.raised.loads);
            // Only a peak that this sample no longer raises (NaN: nothing to do).
            let falling = q.of(loads) < v0;
            if which == 0 || !falling {
                continue;
            }
            let mut f = |t: f64| {
                let y = if t < t0 {
                    raised_stepper.dense(t)
                } else {
                    stepper.dense(t)
                };
                n_rhs += 1;
                q.of(&dynamics.derivative_with_loads(&mode, t, &y).1)
            };
            let (ta, tol) = (raised_stepper.t_prev(), peak_tol_s(t0));
            let (tm, vm) = if self.raised.on_kink {
                // t0 is an inflation breakpoint, a corner of the loads in time (often the
                // peak itself, where a search across it would crawl to t0 by golden
                // sections): probe just beside t0 and search only a side that rises from it.
                let d = 1e-6 * (t0 - ta).min(t1 - t0);
                let mut best = (t0, v0);
                for (lo, hi, tp) in [(ta, t0, t0 - d), (t0, t1, t0 + d)] {
                    let vp = f(tp);
                    if vp > v0 {
                        let r = find_max(&mut f, lo, hi, tp, vp, tol);
                        if r.1 > best.1 {
                            best = r;
                        }
                    }
                }
                best
            } else {
                find_max(f, ta, t1, t0, v0, tol)
            };
            // An independent cluster's canopies' own forces at the stage force's peak.
            let own = (q == PeakLoad::RiserForce && independent).then(|| {
                n_rhs += 1;
                let y = if tm < t0 {
                    raised_stepper.dense(tm)
                } else {
                    stepper.dense(tm)
                };
                dynamics
                    .derivative_with_loads(&mode, tm, &y)
                    .1
                    .canopy_riser_force_n
            });
            found[k] = (which, tm, vm, own);
        }
        for (which, tm, vm, own) in found {
            if which != 0 {
                self.raise_peaks(which, tm, |_| vm, own.as_ref());
            }
        }
        n_rhs
    }
}

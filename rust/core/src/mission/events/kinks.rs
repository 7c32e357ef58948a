//! The memory of the inflation kinks: the next breakpoint of the attached canopy's drag-area
//! history after t (`Runner::next_inflation_kink`) is asked for at every step, with t rising
//! and the canopy's phase fixed between events, and is the same answer for many steps.
//! [`KinkMemory`] keeps the last answer with the phase it was found for and gives it again
//! while it is still the answer (bit for bit the same as searching anew); another phase, or
//! an earlier t, searches again.

use std::cell::Cell;

use crate::dynamics::CanopyMode;

/// The margin ahead of `t` that a breakpoint must lie beyond (so that a step never has to
/// be of zero length).
#[inline]
pub(in crate::mission) fn kink_margin(t: f64) -> f64 {
    t * (1.0 + 1e-12) + 1e-12
}

/// What a single canopy's breakpoints depend on in its mode: its stage, its inflation
/// phase, when that began, the fraction it began from and its fill time (a cluster's
/// canopies have phases of their own: not remembered).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::mission) struct PhaseKey {
    stage: usize,
    phase: usize,
    t_phase_s: f64,
    f_start: f64,
    t_fill_s: f64,
}

impl PhaseKey {
    pub(in crate::mission) fn of(cm: &CanopyMode) -> Self {
        PhaseKey {
            stage: cm.stage,
            phase: cm.phase,
            t_phase_s: cm.t_phase_s,
            f_start: cm.f_start,
            t_fill_s: cm.t_fill_s,
        }
    }
}

/// The last answer: for the phase `key`, asked at `t`, the breakpoint `kink`.
#[derive(Clone, Copy, Debug)]
struct Remembered {
    key: PhaseKey,
    t: f64,
    kink: Option<f64>,
}

/// The last answer of a search for the first breakpoint beyond `kink_margin(t)` of a set of
/// breakpoints fixed by the canopy phase.
#[derive(Debug, Default)]
pub(in crate::mission) struct KinkMemory {
    last: Cell<Option<Remembered>>,
}

impl KinkMemory {
    /// The first breakpoint of phase `key`'s set beyond `kink_margin(t)`: the remembered one
    /// if it was found for the same phase at a time `<= t` and still lies beyond the margin
    /// (then no breakpoint lies between: they were all at or before the earlier margin; and
    /// none stays none), else `search()`, remembered.
    pub(in crate::mission) fn get(
        &self,
        key: PhaseKey,
        t: f64,
        search: impl FnOnce() -> Option<f64>,
    ) -> Option<f64> {
        if let Some(r) = self.last.get() {
            if t >= r.t && r.kink.is_none_or(|k| k > kink_margin(t)) && r.key == key {
                return r.kink;
            }
        }
        let kink = search();
        self.last.set(Some(Remembered { key, t, kink }));
        kink
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::cluster::CanopyPhase;

    fn phase(phase: usize, t_phase_s: f64) -> CanopyMode {
        CanopyMode {
            stage: 0,
            t_line_stretch_s: 1.0,
            phase,
            t_phase_s,
            f_start: 0.0,
            t_fill_s: 1.0,
            canopies: [CanopyPhase::default(); crate::dynamics::cluster::MAX_CANOPIES],
        }
    }

    /// The first of `grid` (times) beyond the margin of t: the search the memory stands in for.
    fn first_after(grid: &[f64], t: f64) -> Option<f64> {
        grid.iter().copied().find(|&k| k > kink_margin(t))
    }

    #[test]
    fn the_memory_gives_what_a_new_search_would() {
        let memory = KinkMemory::default();
        let searches = Cell::new(0);
        let grids: [(CanopyMode, &[f64]); 3] = [
            (phase(0, 1.0), &[1.0, 1.5, 2.0, 4.0]),
            // A disreef: the next phase's breakpoints (a stale memory would give 4.0).
            (phase(1, 2.5), &[2.5, 2.75, 3.5]),
            // The same phase index, restarted at another time.
            (phase(1, 3.0), &[3.0, 3.25, 4.0]),
        ];
        let ask = |(cm, grid): &(CanopyMode, &[f64]), t: f64| {
            memory.get(PhaseKey::of(cm), t, || {
                searches.set(searches.get() + 1);
                first_after(grid, t)
            })
        };
        // A phase change between two questions (a disreef at 2.2 s): the first phase's next
        // breakpoint (4.0) is not the new phase's (2.5).
        assert_eq!(ask(&grids[0], 2.1), Some(4.0));
        assert_eq!(ask(&grids[1], 2.2), Some(2.5));
        assert_eq!(ask(&grids[2], 2.9), Some(3.0));
        for g in &grids {
            // t rising through the phase: one search per breakpoint passed (and the first).
            let before = searches.get();
            let mut t = g.1[0] - 0.2;
            while t < 5.0 {
                assert_eq!(ask(g, t), first_after(g.1, t), "t = {t}");
                t += 0.05;
            }
            let n = searches.get() - before;
            assert!(
                n <= g.1.len() + 1,
                "{n} searches for {} breakpoints",
                g.1.len()
            );
            // Exactly at each breakpoint: the next one; then asked earlier: a new search.
            for &k in g.1 {
                assert_eq!(ask(g, k), first_after(g.1, k), "at the breakpoint {k}");
            }
            let t = g.1[0] - 0.1;
            assert_eq!(ask(g, t), Some(g.1[0]));
        }
    }
}

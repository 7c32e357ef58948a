//! The record of table lookups outside their grids (`table_clamped` warnings).

use super::{Warning, WarningCode};
use crate::compile::forebody::AeroTables;
use crate::dynamics::Loads;
use crate::model::Model;
use crate::physics::atmosphere::{MAX_ALTITUDE_M, MIN_ALTITUDE_M};

/// Which lookup coordinate an axis reads from the step-end loads.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Coordinate {
    AlphaDeg,
    /// One of the body-axis tables' two incidence angles.
    Incidence(usize),
    Mach,
    CanopyMach(usize),
    /// The canopy's trailing distance over the forebody diameter, for stage i's wake.
    CanopyXOverD(usize),
    AltAgl,
    AltMsl,
}

/// One side (below or above) of one table axis, and what was seen beyond it.
#[derive(Clone, Debug)]
struct Edge {
    table: String,
    axis: &'static str,
    coordinate: Coordinate,
    above: bool,
    limit: f64,
    /// The limit with a hair of slack outside it (the impact is root-found to ~1e-12 below
    /// the ground): a value beyond it is outside the grid.
    bound: f64,
    /// The furthest value reached beyond the limit (NaN: never).
    extreme: f64,
    time_s: f64,
}

/// Records every table lookup outside its grid at the accepted step ends: which table and
/// axis, the furthest value reached and the time spent outside (the steps that ended
/// outside, so it is resolved to the step size).
#[derive(Clone, Debug)]
pub struct ClampRecord {
    edges: Vec<Edge>,
}

impl ClampRecord {
    pub fn new(model: &Model) -> Self {
        let mut edges = Vec::new();
        let mut axis = |table: String, axis: &'static str, c: Coordinate, grid: &[f64]| {
            if let (Some(&lo), Some(&hi)) = (grid.first(), grid.last()) {
                // Each axis's two edges, below then above, side by side (`observe` reads
                // the coordinate once for the pair).
                for (above, limit) in [(false, lo), (true, hi)] {
                    let slack = 1e-9 * limit.abs().max(1.0);
                    let bound = if above { limit + slack } else { limit - slack };
                    edges.push(Edge {
                        table: table.clone(),
                        axis,
                        coordinate: c,
                        above,
                        limit,
                        bound,
                        extreme: f64::NAN,
                        time_s: 0.0,
                    });
                }
            }
        };
        let (names, grids, mach) = model.forebody.aero.grids();
        match model.forebody.aero {
            AeroTables::TotalAlpha { .. } => {
                axis(
                    "forebody.aero".into(),
                    names[0],
                    Coordinate::AlphaDeg,
                    grids[0],
                );
            }
            AeroTables::BodyAxis(_) => {
                for i in 0..2 {
                    axis(
                        "forebody.aero".into(),
                        names[i],
                        Coordinate::Incidence(i),
                        grids[i],
                    );
                }
            }
        }
        axis("forebody.aero".into(), "mach", Coordinate::Mach, mach);
        for (i, st) in model.stages.iter().enumerate() {
            if st.ct.x().len() > 1 {
                axis(
                    format!("stages[{i}].ct"),
                    "mach",
                    Coordinate::CanopyMach(i),
                    st.ct.x(),
                );
            }
        }
        for (i, st) in model.stages.iter().enumerate() {
            if let Some(w) = st.wake.as_ref().filter(|w| w.table.x().len() > 1) {
                axis(
                    format!("stages[{i}].wake"),
                    "x_over_d",
                    Coordinate::CanopyXOverD(i),
                    w.table.x(),
                );
            }
        }
        if let Some(w) = &model.env.wind {
            if w.alt_m().len() > 1 {
                axis(
                    model.env.wind_source.into(),
                    "alt_m",
                    Coordinate::AltAgl,
                    w.alt_m(),
                );
            }
        }
        axis(
            "environment.atmosphere (US76)".into(),
            "alt_msl_m",
            Coordinate::AltMsl,
            &[MIN_ALTITUDE_M, MAX_ALTITUDE_M],
        );
        // `observe` reads the edges in pairs.
        debug_assert!(edges.len().is_multiple_of(2));
        ClampRecord { edges }
    }

    /// Notes the step (t0, t1] whose end has these loads (`stage`: the attached canopy).
    pub fn observe(&mut self, model: &Model, stage: Option<usize>, dt_s: f64, loads: &Loads) {
        for pair in self.edges.chunks_exact_mut(2) {
            let v = match pair[0].coordinate {
                Coordinate::AlphaDeg => loads.alpha_total_rad.to_degrees(),
                Coordinate::Incidence(i) => loads.incidence_deg[i],
                Coordinate::Mach => loads.mach,
                Coordinate::CanopyMach(i) if stage == Some(i) => loads.canopy_mach,
                Coordinate::CanopyMach(_) => continue,
                Coordinate::CanopyXOverD(i) if stage == Some(i) => model.stages[i]
                    .wake
                    .as_ref()
                    .map_or(f64::NAN, |w| w.x_over_d(loads.canopy_trail_m)),
                Coordinate::CanopyXOverD(_) => continue,
                Coordinate::AltAgl => loads.alt_m,
                Coordinate::AltMsl => loads.alt_m + model.env.ground_msl_m,
            };
            for e in pair {
                e.note(v, dt_s);
            }
        }
    }

    /// One `table_clamped` warning per table side that was left.
    pub fn warnings(&self) -> Vec<Warning> {
        self.edges
            .iter()
            .filter(|e| !e.extreme.is_nan())
            .map(|e| {
                Warning::new(
                    WarningCode::TableClamped,
                    format!(
                        "{} {} reached {} {} {} for {:.3} s",
                        e.table,
                        e.axis,
                        fmt_value(e.extreme),
                        if e.above { ">" } else { "<" },
                        fmt_value(e.limit),
                        e.time_s
                    ),
                )
            })
            .collect()
    }
}

impl Edge {
    /// Notes the value `v` at the end of a step of `dt_s`.
    #[inline]
    fn note(&mut self, v: f64, dt_s: f64) {
        let outside = if self.above {
            v > self.bound
        } else {
            v < self.bound
        };
        if outside {
            let further = if self.above {
                v > self.extreme
            } else {
                v < self.extreme
            };
            if self.extreme.is_nan() || further {
                self.extreme = v;
            }
            self.time_s += dt_s;
        }
    }
}

fn fmt_value(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

//! The energy audit (`energy_gain` status): the mechanical energy may rise only by what the
//! modelled sources and the moving reference air supply.

use nalgebra::{Matrix3, Vector3};

use crate::dynamics::{AirExchange, EnergyTerms};
use crate::physics::tables::WindProfile;

/// The energy audit. With no thrust source, the mechanical energy relative to the air
/// ([`EnergyTerms::mechanical_j`]) can rise only by what the modelled sources supply
/// ([`EnergyTerms::source_w`], the added mass's growth) and by the work of the moving
/// reference air. Between two events (a stretch), the audit follows E - (energy the sources
/// could have supplied since the stretch began) at the accepted step ends, integrating the
/// source power by the trapezoidal rule; that net energy must never rise above its lowest
/// value so far by more than `tolerance` times the largest energy of the stretch. Events
/// (line stretch, cut-away) change the system, so each one starts a new stretch.
///
/// The reference air is the wind W(h) at the forebody's altitude h(t), so E (relative to it)
/// changes by -p . dW/dt with p the bodies' momentum relative to that air (the air mass
/// accelerating under the bodies, as in dynamic soaring). W is piecewise linear in h with
/// a kink at every node of the profile (a gust field has a node every 1 % of its scale
/// length), far finer than a step near the ground, so that term is not sampled at the step
/// ends: it is integrated exactly in W, as the Stieltjes integral -integral p . dW over the
/// step cut at every node the altitude crosses (and where it turns), W taken at the nodes
/// and p = q - M W from the bodies' momentum q and mass M on the integrator's dense output
/// (both smooth: a continuous force drives them), with the trapezoidal rule for q and
/// Simpson's for M W on each piece. Its error is then the dense output's and the
/// quadrature's on the smooth q and M over one cell, not the field's.
#[derive(Clone, Debug)]
pub struct EnergyAudit {
    tolerance: f64,
    t_s: f64,
    prev: Previous,
    supplied_j: f64,
    lowest_net_j: f64,
    lowest_t_s: f64,
    scale_j: f64,
    /// The largest rise seen, over the stretch's scale (all stretches).
    pub worst_rise: f64,
    /// The breakpoints of one step's air-work integral: (s in [0, 1], altitude).
    cuts: Vec<(f64, f64)>,
}

/// What the audit keeps of the last step end's [`EnergyTerms`] for the next step: the
/// sources' power, the added mass and speed, and the air exchange (kept only with a wind
/// profile, the one case the air work reads it; a stretch's start always keeps it).
#[derive(Clone, Copy, Debug, Default)]
struct Previous {
    source_w: f64,
    added_mass_kg: f64,
    canopy_speed2: f64,
    air: AirExchange,
}

impl Previous {
    fn of(terms: &EnergyTerms) -> Self {
        Previous {
            source_w: terms.source_w,
            added_mass_kg: terms.added_mass_kg,
            canopy_speed2: terms.canopy_speed2,
            air: terms.air,
        }
    }
}

impl EnergyAudit {
    /// The audit with its tolerance (0: off, and `terms` is never called: the energy is not
    /// even computed), starting a stretch at t_s.
    pub fn new(tolerance: f64, t_s: f64, terms: impl FnOnce() -> EnergyTerms) -> Self {
        let mut a = EnergyAudit {
            tolerance,
            t_s,
            prev: Previous::default(),
            supplied_j: 0.0,
            lowest_net_j: 0.0,
            lowest_t_s: t_s,
            scale_j: 0.0,
            worst_rise: 0.0,
            cuts: Vec::new(),
        };
        if a.is_on() {
            a.restart(t_s, terms());
        }
        a
    }

    /// Whether the audit runs (a tolerance > 0).
    pub fn is_on(&self) -> bool {
        self.tolerance > 0.0
    }

    /// Starts a new stretch at (t, terms): after an event.
    pub fn restart(&mut self, t_s: f64, terms: EnergyTerms) {
        self.t_s = t_s;
        self.prev = Previous::of(&terms);
        self.supplied_j = 0.0;
        self.lowest_net_j = terms.mechanical_j;
        self.lowest_t_s = t_s;
        self.scale_j = terms.mechanical_j.abs().max(1.0);
    }

    /// Advances the stretch to (t, terms) in calm air; a message when the energy rose beyond
    /// tolerance.
    pub fn advance(&mut self, t_s: f64, terms: EnergyTerms) -> Result<(), String> {
        self.advance_through(t_s, terms, None, |_| unreachable!("no wind, no air work"))
    }

    /// Advances the stretch to (t, terms) through the wind `wind` (None: calm);
    /// `interior(t)` gives the bodies' [`AirExchange`] inside the step (from the dense
    /// output), where the altitude crosses the profile's nodes.
    pub fn advance_through(
        &mut self,
        t_s: f64,
        terms: EnergyTerms,
        wind: Option<&WindProfile>,
        interior: impl FnMut(f64) -> AirExchange,
    ) -> Result<(), String> {
        let h = t_s - self.t_s;
        let p = &self.prev;
        self.supplied_j += 0.5 * (p.source_w + terms.source_w) * h;
        let dm = terms.added_mass_kg - p.added_mass_kg;
        if dm > 0.0 {
            self.supplied_j += 0.25 * dm * (p.canopy_speed2 + terms.canopy_speed2);
        }
        if let Some(w) = wind {
            let (a, b) = (p.air, terms.air);
            self.supplied_j += air_work(w, self.t_s, &a, t_s, &b, interior, &mut self.cuts);
            self.prev.air = terms.air;
        }
        self.t_s = t_s;
        self.prev.source_w = terms.source_w;
        self.prev.added_mass_kg = terms.added_mass_kg;
        self.prev.canopy_speed2 = terms.canopy_speed2;
        let e = terms.mechanical_j;
        self.scale_j = self.scale_j.max(e.abs());
        let net = e - self.supplied_j;
        if net < self.lowest_net_j {
            self.lowest_net_j = net;
            self.lowest_t_s = t_s;
        }
        let rise = (net - self.lowest_net_j) / self.scale_j;
        self.worst_rise = self.worst_rise.max(rise);
        if rise > self.tolerance {
            return Err(format!(
                "the mechanical energy relative to the air rose by {:.4e} J ({:.3}% of {:.4e} \
                 J, beyond end.energy_tolerance = {}) between t = {:.4} s and t = {t_s:.4} s, \
                 more than the modelled sources can supply: a load acts as an engine (check \
                 the aerodynamic tables and coefficients)",
                net - self.lowest_net_j,
                100.0 * rise,
                self.scale_j,
                self.tolerance,
                self.lowest_t_s,
            ));
        }
        Ok(())
    }
}

/// The altitude over a step, s in [0, 1]: the cubic Hermite of the end altitudes and climb
/// rates (`a`, `b`, step `dt`), as coefficients c0 + c1 s + c2 s^2 + c3 s^3.
fn altitude_cubic(a: &AirExchange, b: &AirExchange, dt: f64) -> [f64; 4] {
    let (p0, p1) = (a.alt_m, b.alt_m);
    let (m0, m1) = (dt * a.climb_mps, dt * b.climb_mps);
    [
        p0,
        m0,
        -3.0 * p0 + 3.0 * p1 - 2.0 * m0 - m1,
        2.0 * p0 - 2.0 * p1 + m0 + m1,
    ]
}

fn cubic_at(c: &[f64; 4], s: f64) -> f64 {
    c[0] + s * (c[1] + s * (c[2] + s * c[3]))
}

/// The work of the moving reference air over the step (t0, a) -> (t1, b):
/// -integral p . dW(h(t)), p = q - M W (see [`EnergyAudit`]). The step is cut where the
/// altitude (its Hermite cubic) crosses a node of `wind` or turns; `interior(t)` gives q and
/// M at the cuts.
fn air_work(
    wind: &WindProfile,
    t0: f64,
    a: &AirExchange,
    t1: f64,
    b: &AirExchange,
    mut interior: impl FnMut(f64) -> AirExchange,
    cuts: &mut Vec<(f64, f64)>,
) -> f64 {
    let dt = t1 - t0;
    let nodes = wind.alt_m();
    if dt <= 0.0 || nodes.len() < 2 {
        return 0.0;
    }
    let c = altitude_cubic(a, b, dt);
    // Where the cubic turns inside the step: c1 + 2 c2 s + 3 c3 s^2 = 0.
    let mut pieces = [0.0, 1.0, 1.0, 1.0];
    let mut n_pieces = 1;
    let (qa, qb, qc) = (3.0 * c[3], 2.0 * c[2], c[1]);
    let mut turns = [f64::NAN; 2];
    if qa.abs() > 1e-300 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc > 0.0 {
            let r = disc.sqrt();
            turns = [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)];
        }
    } else if qb.abs() > 1e-300 {
        turns[0] = -qc / qb;
    }
    turns.sort_by(|x, y| x.total_cmp(y));
    for s in turns {
        if s > 0.0 && s < 1.0 {
            pieces[n_pieces] = s;
            n_pieces += 1;
        }
    }
    pieces[n_pieces] = 1.0;
    let h_at = |s: f64| {
        if s == 0.0 {
            a.alt_m
        } else if s == 1.0 {
            b.alt_m
        } else {
            cubic_at(&c, s)
        }
    };
    // The cuts: each piece is monotone, so it crosses each node between its end altitudes
    // once (found by bisection on the cubic).
    cuts.clear();
    for k in 0..n_pieces {
        let (s0, s1) = (pieces[k], pieces[k + 1]);
        let (h0, h1) = (h_at(s0), h_at(s1));
        let (lo, hi) = (h0.min(h1), h0.max(h1));
        let first = nodes.partition_point(|&x| x <= lo);
        let last = nodes.partition_point(|&x| x < hi);
        let crossed = &nodes[first..last.max(first)];
        let rising = h1 > h0;
        let mut push_node = |node: f64| {
            let (mut sa, mut sb) = (s0, s1);
            for _ in 0..60 {
                let sm = 0.5 * (sa + sb);
                if (cubic_at(&c, sm) < node) == rising {
                    sa = sm;
                } else {
                    sb = sm;
                }
                if sb - sa < 1e-13 {
                    break;
                }
            }
            cuts.push((0.5 * (sa + sb), node));
        };
        if rising {
            crossed.iter().for_each(|&x| push_node(x));
        } else {
            crossed.iter().rev().for_each(|&x| push_node(x));
        }
        cuts.push((s1, h1));
    }
    let wind_at = |h: f64| {
        let (n, e, d) = wind.at3(h);
        Vector3::new(n, e, d)
    };
    // On each piece W is linear in h, q and M nearly so: -integral q . dW by the trapezoid,
    // integral M W . dW by Simpson's rule with the mid-piece values (exact for M and W
    // linear in h; a trapezoid on p = q - M W would miss (dM/dh) |dW/dh|^2 dh^3 / 12 a cell,
    // large where the field is rough and the added mass grows).
    let mut prev = (wind_at(a.alt_m), a.momentum_ned, a.mass_kg, a.apparent_ned);
    let mut work = 0.0;
    for &(s, h) in cuts.iter() {
        let x = if s >= 1.0 { *b } else { interior(t0 + s * dt) };
        let (w0, q0, m0, a0) = prev;
        let (w, q, m, am) = (wind_at(h), x.momentum_ned, x.mass_kg, x.apparent_ned);
        let mut mw = (w0 * m0 + (w0 + w) * (m0 + m) + w * m) / 6.0;
        // The canopy's apparent-mass tensor (`stages[k].apparent_mass`), the same rule.
        if a0 != Matrix3::zeros() || am != Matrix3::zeros() {
            mw += (a0 * w0 + (a0 + am) * (w0 + w) + am * w) / 6.0;
        }
        work += (mw - (q0 + q) * 0.5).dot(&(w - w0));
        prev = (w, q, m, am);
    }
    work
}

#[cfg(test)]
mod tests {
    use super::*;

    fn terms(e: f64, p: f64) -> EnergyTerms {
        EnergyTerms {
            mechanical_j: e,
            source_w: p,
            ..Default::default()
        }
    }

    #[test]
    fn a_falling_energy_passes_and_a_rise_beyond_tolerance_fails() {
        let mut a = EnergyAudit::new(1e-3, 0.0, || terms(1000.0, 0.0));
        assert!(a.advance(1.0, terms(900.0, 0.0)).is_ok());
        // A rise of 0.09% of the 1000 J scale is inside the tolerance...
        assert!(a.advance(2.0, terms(900.9, 0.0)).is_ok());
        // ...0.2% is not, even though the energy is still below its start.
        let msg = a.advance(3.0, terms(902.0, 0.0)).unwrap_err();
        assert!(msg.contains("rose by 2.0000e0 J"), "{msg}");
        assert!((a.worst_rise - 2e-3).abs() < 1e-12);
    }

    #[test]
    fn a_rise_the_sources_supply_passes() {
        let mut a = EnergyAudit::new(1e-3, 0.0, || terms(1000.0, 100.0));
        // 100 W for 1 s supplies 100 J.
        assert!(a.advance(1.0, terms(1099.0, 100.0)).is_ok());
        assert!(a.advance(2.0, terms(1210.0, 0.0)).is_err());
    }

    #[test]
    fn growing_added_mass_supplies_half_dm_v2() {
        let mut a = EnergyAudit::new(1e-6, 0.0, || terms(1000.0, 0.0));
        let grown = EnergyTerms {
            mechanical_j: 1000.0 + 0.5 * 2.0 * 100.0,
            added_mass_kg: 2.0,
            canopy_speed2: 100.0,
            ..Default::default()
        };
        let mut start = terms(1000.0, 0.0);
        start.canopy_speed2 = 100.0;
        a.restart(0.0, start);
        assert!(a.advance(1.0, grown).is_ok());
    }

    #[test]
    fn a_restart_forgets_the_previous_stretch() {
        let mut a = EnergyAudit::new(1e-3, 0.0, || terms(1000.0, 0.0));
        assert!(a.advance(1.0, terms(10.0, 0.0)).is_ok());
        a.restart(1.0, terms(500.0, 0.0));
        assert!(a.advance(2.0, terms(500.4, 0.0)).is_ok());
        assert!(a.advance(3.0, terms(501.0, 0.0)).is_err());
    }

    /// A rough profile (a node every 5 cm, as a gust field near the ground), a descent whose
    /// altitude is a quadratic in t (exact for the Hermite cubic) and smooth momentum and
    /// mass: the step's air work against a fine quadrature of -p . dW/dt.
    fn rough_step() -> (WindProfile, impl Fn(f64) -> AirExchange) {
        let alt: Vec<f64> = (0..=400).map(|i| 0.05 * i as f64).collect();
        let f = |h: f64, k: f64| (k * h).sin() + 0.5 * (3.7 * k * h).cos();
        let w = WindProfile::with_down(
            "w",
            alt.clone(),
            alt.iter().map(|&h| 2.0 * f(h, 7.0)).collect(),
            alt.iter().map(|&h| -1.5 * f(h, 11.0)).collect(),
            alt.iter().map(|&h| 0.7 * f(h, 5.0)).collect(),
        )
        .unwrap();
        let state = |t: f64| AirExchange {
            alt_m: 15.0 - 6.0 * t - 1.5 * t * t,
            climb_mps: -6.0 - 3.0 * t,
            momentum_ned: Vector3::new(30.0 * t.sin(), 20.0 * t.cos(), 400.0 + 50.0 * t),
            mass_kg: 60.0 + 4.0 * t,
            ..Default::default()
        };
        (w, state)
    }

    #[test]
    fn the_air_work_is_exact_across_the_nodes() {
        let (w, state) = rough_step();
        let (a, b) = (state(0.0), state(1.0));
        let mut cuts = Vec::new();
        let got = air_work(&w, 0.0, &a, 1.0, &b, &state, &mut cuts);
        // From 15 m to 7.5 m: the 149 nodes strictly between are cuts, plus the end.
        assert_eq!(cuts.len(), 150);
        // Reference: midpoint rule on -(q - M W) . W'(h) h' with 2e5 sub-steps.
        let n = 200_000;
        let wv = |h: f64| {
            let (x, y, z) = w.at3(h);
            Vector3::new(x, y, z)
        };
        let mut want = 0.0;
        for i in 0..n {
            let (t0, t1) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
            let x = state(0.5 * (t0 + t1));
            let p = x.momentum_ned - wv(x.alt_m) * x.mass_kg;
            want -= p.dot(&(wv(state(t1).alt_m) - wv(state(t0).alt_m)));
        }
        assert!(want.abs() > 100.0, "{want}");
        assert!((got - want).abs() < 1e-5 * want.abs(), "{got} vs {want}");
        // Sampling dW/dt at the step's ends only (the audit before) misses it by far.
        let ends: f64 = [0.0, 1.0]
            .iter()
            .map(|&t| {
                let x = state(t);
                let dh = 0.5e-3;
                let grad = (wv(x.alt_m + dh) - wv(x.alt_m - dh)) / (2.0 * dh);
                -(x.momentum_ned - wv(x.alt_m) * x.mass_kg).dot(&(grad * x.climb_mps)) * 0.5
            })
            .sum();
        assert!((ends - want).abs() > 0.1 * want.abs(), "{ends} vs {want}");
    }

    #[test]
    fn the_air_work_follows_a_turning_altitude_and_telescopes() {
        // Up then down inside the step (an apex): the cubic's turning point is a cut, and a
        // step and its two halves give the same work (to the trapezoid's error).
        let (w, _) = rough_step();
        let state = |t: f64| AirExchange {
            alt_m: 10.0 + 4.0 * t - 4.0 * t * t,
            climb_mps: 4.0 - 8.0 * t,
            momentum_ned: Vector3::new(5.0, -3.0, 40.0 * (t - 0.5)),
            mass_kg: 30.0,
            ..Default::default()
        };
        let mut cuts = Vec::new();
        let whole = air_work(&w, 0.0, &state(0.0), 1.0, &state(1.0), state, &mut cuts);
        assert!(cuts
            .iter()
            .any(|&(s, h)| (s - 0.5).abs() < 1e-12 && (h - 11.0).abs() < 1e-12));
        let first = air_work(&w, 0.0, &state(0.0), 0.5, &state(0.5), state, &mut cuts);
        let second = air_work(&w, 0.5, &state(0.5), 1.0, &state(1.0), state, &mut cuts);
        assert!((whole - first - second).abs() < 1e-6 * first.abs().max(1.0));
        // The altitude comes back to where it started, but the momentum changed: work done.
        assert!(whole.abs() > 1.0, "{whole}");
    }

    #[test]
    fn zero_tolerance_switches_the_audit_off() {
        let a = EnergyAudit::new(0.0, 0.0, || unreachable!("no energy computed when off"));
        assert!(!a.is_on());
    }
}

//! The values the runner watches at every step (`Dynamics::watched_values`): without a
//! crossing trigger on the forebody's speed or dynamic pressure it leaves those two out (an
//! atmosphere sample a step); with one it keeps them, and such a trigger fires where its
//! quantity reaches the threshold.

use crate::common;

use chutesim_core::dynamics::nine::NineDof;
use chutesim_core::dynamics::twelve::TwelveDof;
use chutesim_core::dynamics::{Dynamics, EventValues, Mode};
use chutesim_core::integrator::Method;
use chutesim_core::mission::run::fly;
use chutesim_core::mission::{OutputMode, SimOptions};
use chutesim_core::model::Model;
use common::{notional_json, scenario, with};
use serde_json::json;

fn fields(ev: &EventValues) -> [f64; 8] {
    [
        ev.alt_m,
        ev.impact_alt_m,
        ev.speed_mps,
        ev.q_pa,
        ev.vd_mps,
        ev.swing_sin2,
        ev.canopy_cos_alpha,
        ev.pack_slack_m,
    ]
}

/// With the air data, every value is `event_values`' bit for bit; without, all but the
/// speed and the dynamic pressure (NaN).
fn check<const N: usize>(dy: &impl Dynamics<N>, mode: &Mode, y: &nalgebra::SVector<f64, N>) {
    let all = fields(&dy.event_values(mode, y));
    let with_air = fields(&dy.watched_values(mode, y, true));
    let without = fields(&dy.watched_values(mode, y, false));
    assert_eq!(all.map(f64::to_bits), with_air.map(f64::to_bits));
    for (i, (a, w)) in all.iter().zip(&without).enumerate() {
        if i == 2 || i == 3 {
            assert!(w.is_nan() && a.is_finite() && *a > 0.0, "{i}: {a} {w}");
        } else {
            assert_eq!(a.to_bits(), w.to_bits(), "{i}: {a} {w}");
        }
    }
}

#[test]
fn watched_values_leave_out_only_the_air_data() {
    let model = Model::compile(&scenario(&notional_json())).unwrap();
    let nine = NineDof::new(model.clone());
    let y = nine.initial_state();
    check(&nine, &Mode::at_release(&nine.model), &y);
    let twelve = TwelveDof::new(model);
    let y = twelve.initial_state();
    check(&twelve, &Mode::at_release(&twelve.model), &y);
}

/// The notional case with the first stage's cut-away at a crossing of `trigger` instead of
/// at 5.1 s; the cut-away's time and its observed (speed, dynamic pressure).
fn cut_away_at(trigger: serde_json::Value) -> (f64, f64, f64) {
    let v = with(notional_json(), "/events/1/trigger", trigger);
    let opts = SimOptions::new(Method::dopri5(1e-6, true), OutputMode::None);
    let r = fly(&scenario(&v), &opts).unwrap();
    let e = r.events.iter().find(|e| e.name == "stage1_cut_away");
    let e = e.unwrap_or_else(|| panic!("no cut-away: {:?}", r.status));
    (e.t_s, e.obs.airspeed_mps, e.obs.q_pa)
}

#[test]
fn speed_and_dynamic_pressure_triggers_still_fire_at_their_thresholds() {
    // The forebody decelerates behind the first canopy (stretched at 0.7 s) from ~320 m/s
    // and ~63 kPa through ~79 m/s and ~3.8 kPa at 5.1 s: both thresholds are crossed once.
    let (t, _, q) = cut_away_at(json!({"kind": "dynamic_pressure_below", "q_pa": 5000.0}));
    assert!(t > 0.7 && t < 5.1, "{t}");
    assert!((q / 5000.0 - 1.0).abs() < 1e-6, "{q}");
    let (t, speed, _) = cut_away_at(json!({"kind": "speed_below", "speed_mps": 90.0}));
    assert!(t > 0.7 && t < 5.1, "{t}");
    assert!((speed / 90.0 - 1.0).abs() < 1e-6, "{speed}");
}

//! The Earth models end to end: the flat default unchanged by the new fields, latitude and
//! longitude outputs, the release relative to the rotating Earth, the rotating frame's energy
//! (Jacobi) integral, the 9-DOF and 12-DOF on the rotating Earth, and the energy audit there.

use crate::common;

use chutesim_core::config::ScenarioConfig;
use chutesim_core::dynamics::nine::NineDof;
use chutesim_core::dynamics::{Dynamics, EnergyBudget, Mode};
use chutesim_core::mission::output::{channel_values, CHANNELS, SUMMARY_FIELDS};
use chutesim_core::mission::{SimResult, Status, Summary};
use chutesim_core::model::Model;
use chutesim_core::physics::earth::{Earth, WGS84_OMEGA_RPS};
use chutesim_core::state::forebody;
use common::figures;
use common::nesc::{brick, sphere};
use common::*;
use nalgebra::{SVector, Vector3};
use serde_json::{json, Value};

fn with_earth(mut v: Value, earth: Value, lat_deg: f64, lon_deg: f64) -> Value {
    v["environment"]["earth"] = earth;
    v["release"]["lat_deg"] = json!(lat_deg);
    v["release"]["lon_deg"] = json!(lon_deg);
    v
}

fn fly_summary(v: &Value) -> SimResult {
    let res = fly_interval(&scenario(v), dopri(1e-8), 0.5);
    assert_eq!(res.status, Status::Impact, "{}", res.message);
    res
}

#[test]
fn explicit_flat_earth_and_a_site_change_nothing_but_latitude_and_longitude() {
    let base = fly_interval(&notional(), dopri(1e-6), 0.25);
    let placed = with_earth(notional_json(), json!({"kind": "flat"}), 47.5, -122.3);
    let moved = fly_interval(&scenario(&placed), dopri(1e-6), 0.25);
    let (a, b) = (base.recording.unwrap(), moved.recording.unwrap());
    assert_eq!(a.t_s.len(), b.t_s.len());
    assert_eq!(a.states, b.states, "the state histories, bit for bit");
    for (oa, ob) in a.obs.iter().zip(&b.obs) {
        for ((c, va), vb) in CHANNELS
            .iter()
            .zip(channel_values(oa))
            .zip(channel_values(ob))
        {
            if c.name != "lat_deg" && c.name != "lon_deg" {
                assert_eq!(va.to_bits(), vb.to_bits(), "channel {}", c.name);
            }
        }
    }
    for f in SUMMARY_FIELDS {
        let (va, vb) = ((f.get)(&base.summary), (f.get)(&moved.summary));
        if !f.name.starts_with("impact_l") {
            assert!(
                va.to_bits() == vb.to_bits(),
                "summary {}: {va} vs {vb}",
                f.name
            );
        }
    }
    // The default site is (0, 0): the impact 1 km downrange is that far along the meridian.
    let s = &base.summary;
    let (m0, _) = Earth::wgs84().radii_m(0.0);
    assert!((s.impact_lat_deg.to_radians() * m0 - s.impact_downrange_m).abs() < 1e-9);
    assert!((s.impact_lon_deg.to_radians() * 6_378_137.0 - s.impact_crossrange_m).abs() < 1e-9);
    let s = &moved.summary;
    assert!(
        s.impact_lat_deg > 47.5 && s.impact_lat_deg < 47.52,
        "{}",
        s.impact_lat_deg
    );
    assert!(
        (s.impact_lon_deg + 122.3).abs() < 1e-4,
        "{}",
        s.impact_lon_deg
    );
}

/// Flies a forebody-only state (no canopy) recorded every second.
fn states(res: &SimResult) -> Vec<(f64, SVector<f64, 19>)> {
    let rec = res.recording.as_ref().unwrap();
    rec.t_s
        .iter()
        .enumerate()
        .map(|(i, &t)| (t, SVector::from_column_slice(state(res, i))))
        .collect()
}

/// A tumbling, drag-free brick thrown across the rotating Earth at 45 deg N.
fn drag_free_throw(earth: Value) -> Value {
    let mut s = brick().scenario_json(3000.0, 250.0, [40.0, -25.0, 60.0], 30.0);
    s["release"]["heading_deg"] = json!(30.0);
    s["release"]["flight_path_deg"] = json!(20.0);
    s["environment"] = json!({"earth": earth});
    s["release"]["lat_deg"] = json!(45.0);
    s["release"]["lon_deg"] = json!(10.0);
    s
}

/// The energy terms of the audit along a trajectory: the largest change of the mechanical
/// energy over its largest magnitude, and the sources' largest power.
fn energy_drift(v: &Value) -> (f64, f64) {
    let cfg: ScenarioConfig = scenario(v);
    let res = fly_interval(&cfg, dopri(1e-12), 1.0);
    assert_eq!(res.status, Status::TimeLimit, "{}", res.message);
    let dynamics = NineDof::new(Model::compile(&cfg).unwrap());
    let mode = Mode::at_release(dynamics.model());
    let e: Vec<_> = states(&res)
        .iter()
        .map(|(t, y)| dynamics.energy(&mode, *t, y))
        .collect();
    let e0 = e[0].mechanical_j;
    let scale = e.iter().fold(0.0_f64, |m, x| m.max(x.mechanical_j.abs()));
    let drift = e
        .iter()
        .fold(0.0_f64, |m, x| m.max((x.mechanical_j - e0).abs()));
    let source = e.iter().fold(0.0_f64, |m, x| m.max(x.source_w));
    (drift / scale, source)
}

#[test]
fn jacobi_integral_is_conserved_in_the_rotating_frame() {
    let (drift, source) = energy_drift(&drag_free_throw(json!({"kind": "wgs84"})));
    eprintln!("drag-free throw on the rotating WGS-84 Earth: Jacobi integral drift {drift:.2e}");
    let drift_wgs = drift;
    assert!(drift < 1e-9, "Jacobi integral drifts by {drift:e}");
    assert_eq!(source, 0.0, "no wind, no aerodynamics: no source");
    // The same throw over a faster-turning sphere: still conserved (the centrifugal potential
    // and the rotation's Jacobi form carry it); the integral is not the inertial energy.
    let fast = json!({"kind": "spherical", "rotation_rps": 10.0 * WGS84_OMEGA_RPS});
    let (drift, _) = energy_drift(&drag_free_throw(fast));
    eprintln!("... on a sphere turning 10 times faster: drift {drift:.2e}");
    figures::record(
        "earth.jacobi_integral",
        &[
            figures::at_most("Jacobi integral drift, WGS-84", drift_wgs, 1e-9, ""),
            figures::at_most(
                "Jacobi integral drift, sphere turning 10x faster",
                drift,
                1e-9,
                "",
            ),
        ],
        &json!({"source_w": source}),
    );
    assert!(drift < 1e-9, "Jacobi integral drifts by {drift:e}");
}

#[test]
fn release_is_relative_to_the_turning_earth() {
    // At rest relative to the Earth on the equator: inertially moving east at omega (a + h).
    let mut v = sphere().scenario_json(1000.0, 0.0, [0.0; 3], 1.0);
    v["environment"] = json!({"earth": {"kind": "wgs84"}});
    let cfg = scenario(&v);
    let res = fly_interval(&cfg, dopri(1e-10), 0.5);
    let o = &res.recording.as_ref().unwrap().obs[0];
    assert!(o.velocity_ned_mps.iter().all(|x| x.abs() < 1e-12), "{o:?}");
    assert!((o.alt_m - 1000.0).abs() < 1e-6 && o.lat_rad.abs() < 1e-15);
    let y = state(&res, 0);
    let v_inertial = c_if(y) * Vector3::new(y[forebody::U], y[forebody::V], y[forebody::W]);
    let want = WGS84_OMEGA_RPS * (6_378_137.0 + 1000.0);
    assert!(
        (v_inertial - Vector3::new(0.0, want, 0.0)).norm() < 1e-9,
        "{v_inertial}"
    );
    // Body rates: the Earth's, about north (body x).
    let w = rates(y);
    assert!(
        (w - Vector3::new(WGS84_OMEGA_RPS, 0.0, 0.0)).norm() < 1e-18,
        "{w}"
    );
    // Half a second later the ball has started to fall, still (almost) straight down.
    let o = &res.recording.as_ref().unwrap().obs[1];
    assert!(
        o.velocity_ned_mps[2] > 4.8 && o.velocity_ned_mps[1].abs() < 1e-3,
        "{o:?}"
    );
}

#[test]
fn a_round_earth_brings_its_own_gravity() {
    let mut v = with_earth(notional_json(), json!({"kind": "wgs84"}), 10.0, 0.0);
    v["environment"]["gravity"] = json!({"kind": "inverse_square"});
    let e = ScenarioConfig::from_json(&v.to_string())
        .map(|c| Model::compile(&c))
        .unwrap()
        .unwrap_err();
    assert!(e.to_string().contains("environment.gravity"), "{e}");
    for bad in [90.5, -91.0] {
        let mut v = notional_json();
        v["release"]["lat_deg"] = json!(bad);
        let e = Model::compile(&scenario(&v)).unwrap_err();
        assert!(e.to_string().contains("release.lat_deg"), "{e}");
    }
    let mut v = notional_json();
    v["environment"]["earth"] = json!({"kind": "spherical", "radius_m": -1.0});
    let e = Model::compile(&scenario(&v)).unwrap_err();
    assert!(e.to_string().contains("environment.earth.radius_m"), "{e}");
    let mut v = notional_json();
    v["environment"]["earth"] = json!({"kind": "flat", "radius_m": 1.0});
    assert!(
        ScenarioConfig::from_json(&v.to_string()).is_err(),
        "flat takes no fields"
    );
}

/// The summary differences (downrange, crossrange, time, speed) of `a` less `b`.
fn delta(a: &Summary, b: &Summary) -> [f64; 4] {
    [
        a.impact_downrange_m - b.impact_downrange_m,
        a.impact_crossrange_m - b.impact_crossrange_m,
        a.impact_time_s - b.impact_time_s,
        a.impact_speed_mps - b.impact_speed_mps,
    ]
}

#[test]
fn nine_and_twelve_dof_see_the_same_rotating_earth() {
    let site = |model: &str, earth: Value| {
        let mut v = with_earth(notional_json(), earth, 60.0, 25.0);
        v["model"] = json!(model);
        fly_summary(&v).summary
    };
    let wgs = json!({"kind": "wgs84"});
    let flat = json!({"kind": "flat"});
    let (n_flat, n_wgs) = (site("9dof", flat.clone()), site("9dof", wgs.clone()));
    let (t_flat, t_wgs) = (site("12dof", flat), site("12dof", wgs));
    let d9 = delta(&n_wgs, &n_flat);
    let d12 = delta(&t_wgs, &t_flat);
    eprintln!("rotating WGS-84 Earth at 60 N less the flat Earth (downrange m, crossrange m, time s, speed m/s): 9-DOF {d9:.4?}, 12-DOF {d12:.4?}");
    let mut checks = vec![figures::at_least(
        "Coriolis deflection east, 9-DOF",
        d9[1],
        0.3,
        "m",
    )];
    for (k, what) in ["downrange", "crossrange", "impact time", "impact speed"]
        .iter()
        .enumerate()
    {
        let tol = 0.1 * d9[k].abs().max(0.01);
        checks.push(figures::abs_at_most(
            &format!("{what}: (12-DOF - 9-DOF) of the Earth's effect"),
            d12[k] - d9[k],
            tol,
            ["m", "m", "s", "m/s"][k],
        ));
    }
    figures::record(
        "earth.nine_vs_twelve",
        &checks,
        &json!({"site_lat_deg": 60.0, "delta_9dof": d9, "delta_12dof": d12,
                "components": ["downrange_m", "crossrange_m", "impact_time_s", "impact_speed_mps"]}),
    );
    // The Earth's rotation deflects the northward fall to the right (east) ...
    assert!(d9[1] > 0.3, "Coriolis deflection {} m", d9[1]);
    // ... and both models see the same Earth: its effects agree far closer than the models.
    for k in 0..4 {
        assert!(
            (d12[k] - d9[k]).abs() < 0.1 * d9[k].abs().max(0.01),
            "component {k}: 9-DOF {} vs 12-DOF {}",
            d9[k],
            d12[k]
        );
    }
    // The geodetic impact points of the two models are within their downrange difference.
    let (m60, _) = Earth::wgs84().radii_m(60f64.to_radians());
    let dist = (n_wgs.impact_lat_deg - t_wgs.impact_lat_deg).to_radians() * m60;
    let dd = n_wgs.impact_downrange_m - t_wgs.impact_downrange_m;
    assert!(
        (dist - dd).abs() < 0.01 * dd.abs().max(1.0),
        "{dist} vs {dd}"
    );
    assert!(n_wgs.energy_rise < 1e-4 && t_wgs.energy_rise < 1e-4);
}

#[test]
fn energy_audit_stays_meaningful_on_the_rotating_earth() {
    for model in ["9dof", "12dof"] {
        // The nominal flight, calm and in a sheared wind, passes with margin ...
        let mut v = with_earth(notional_json(), json!({"kind": "wgs84"}), 30.0, 0.0);
        v["model"] = json!(model);
        let calm = fly_summary(&v).summary;
        v["environment"]["wind"] = json!({"alt_m": [0.0, 30.0, 60.0],
            "north_mps": [2.0, -6.0, 8.0], "east_mps": [-3.0, 9.0, 12.0]});
        let windy = fly_summary(&v).summary;
        eprintln!(
            "{model} on WGS-84 at 30 N: energy rise {:.2e} calm, {:.2e} in wind",
            calm.energy_rise, windy.energy_rise
        );
        assert!(calm.energy_rise < 1e-6, "{model}: {}", calm.energy_rise);
        assert!(windy.energy_rise < 1e-4, "{model}: {}", windy.energy_rise);
        // ... an axial table that pushes forward (an engine) does not.
        negate_axial_table(&mut v);
        let res = fly_interval(&scenario(&v), dopri(1e-8), 0.5);
        assert_eq!(res.status, Status::EnergyGain, "{model}: {}", res.message);
    }
}

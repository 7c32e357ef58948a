//! NASA NESC 6-DOF check cases (NASA/TM-2015-218675) against the study's tool 05 reference
//! time histories (tests/data/nesc/README.md): the forebody alone, no stages.
//!
//! English units in the references, converted with 1 ft = 0.3048 m, 1 slug = 14.5939029 kg,
//! 1 slug ft^2 = 1.35581795 kg m^2. The study reports 3-2-1 (yaw, pitch, roll) Euler angles;
//! chutesim reports the paper's pitch-yaw-roll, so attitudes are compared through 3-2-1 angles
//! computed from the state quaternion q_IF.
//!
//! chutesim rejects a release at exactly zero speed (`release.speed_mps` must be > 0), so "at
//! rest" is a release at 1e-9 m/s along the body axis: 3e-8 m of travel in 30 s, and no
//! aerodynamic load (below the core's 1e-6 m/s air-speed floor the loads are dropped).

mod common;

use std::collections::HashMap;

use chutesim_core::mission::{SimResult, Status};
use chutesim_core::state::fb;
use common::*;
use serde_json::{json, Value};

/// Reference time history of one tool: column name -> values (first occurrence of a name).
struct Reference {
    cols: HashMap<String, Vec<f64>>,
}

impl Reference {
    fn load(name: &str) -> Reference {
        let path = data_path(&format!("nesc/{name}"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        // Index of the first occurrence of each name (tool 05 repeats feVelocity_ft_s_Z last).
        let mut first: Vec<(String, usize)> = Vec::new();
        for (i, h) in header.iter().enumerate() {
            let h = h.trim();
            if !first.iter().any(|(n, _)| n == h) {
                first.push((h.to_string(), i));
            }
        }
        let mut cols: HashMap<String, Vec<f64>> =
            first.iter().map(|(n, _)| (n.clone(), Vec::new())).collect();
        for (k, line) in lines.enumerate() {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(
                fields.len(),
                header.len(),
                "{name}: row {k} has the wrong width"
            );
            for (n, i) in &first {
                let v: f64 = fields[*i]
                    .trim()
                    .parse()
                    .unwrap_or_else(|e| panic!("{name}: row {k} column {n}: {e}"));
                cols.get_mut(n).unwrap().push(v);
            }
        }
        Reference { cols }
    }

    fn col(&self, name: &str) -> &[f64] {
        self.cols
            .get(name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    /// Row whose time is within 1e-3 s of t.
    fn row_at(&self, t: f64) -> usize {
        self.col("time")
            .iter()
            .position(|&tk| (tk - t).abs() < 1e-3)
            .unwrap_or_else(|| panic!("no reference row at t = {t}"))
    }

    fn at(&self, name: &str, t: f64) -> f64 {
        self.col(name)[self.row_at(t)]
    }
}

const ALT0_FT: f64 = 30_000.0;
const RATES0_DPS: [f64; 3] = [10.0, 20.0, 30.0];
const CHECK_TIMES: [f64; 7] = [0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0];

/// The NESC brick: 0.155404754 slug, S 0.22222 ft^2, span 0.33333 ft (the reference length).
fn brick() -> Body {
    Body::inert(
        0.155_404_754 * SLUG,
        [
            0.001_894_22 * SLUG_FT2,
            0.006_211_019 * SLUG_FT2,
            0.007_194_665 * SLUG_FT2,
        ],
        0.22222 * FT * FT,
        0.33333 * FT,
    )
}

fn nesc_scenario(body: &Body, gravity: Value) -> Value {
    let mut s = body.scenario_json(ALT0_FT * FT, 1e-9, RATES0_DPS, 30.0);
    s["environment"] = json!({ "gravity": gravity });
    s
}

fn fly_nesc(s: &Value) -> SimResult {
    let res = fly_interval(&scenario(s), dopri(1e-12), 5.0);
    assert_eq!(res.status, Status::TimeLimit, "{}", res.message);
    res
}

#[derive(Default, Debug)]
struct MaxErr {
    rate_dps: f64,
    euler_deg: f64,
    alt_ft: f64,
    vd_ft_s: f64,
}

/// Compares rates, 3-2-1 Euler angles, altitude and vertical speed at every 5 s.
fn compare(res: &SimResult, r: &Reference) -> MaxErr {
    let mut e = MaxErr::default();
    for &t in &CHECK_TIMES {
        let i = sample_at(res, t);
        let y = state(res, i);
        let w = rates(y);
        for (k, name) in [
            "bodyAngularRateWrtEi_deg_s_Roll",
            "bodyAngularRateWrtEi_deg_s_Pitch",
            "bodyAngularRateWrtEi_deg_s_Yaw",
        ]
        .iter()
        .enumerate()
        {
            e.rate_dps = e.rate_dps.max((w[k].to_degrees() - r.at(name, t)).abs());
        }
        let (yaw, pitch, roll) = euler_321(y);
        for (a, name) in [
            (yaw, "eulerAngle_deg_Yaw"),
            (pitch, "eulerAngle_deg_Pitch"),
            (roll, "eulerAngle_deg_Roll"),
        ] {
            e.euler_deg = e
                .euler_deg
                .max(angle_diff_deg(a.to_degrees(), r.at(name, t)).abs());
        }
        let obs = &res.recording.as_ref().unwrap().obs[i];
        e.alt_ft = e
            .alt_ft
            .max((-y[fb::Z] / FT - r.at("altitudeMsl_ft", t)).abs());
        e.vd_ft_s = e
            .vd_ft_s
            .max((obs.velocity_ned_mps[2] / FT - r.at("feVelocity_ft_s_Z", t)).abs());
    }
    e
}

#[test]
fn case02_tumbling_brick_no_damping() {
    let r = Reference::load("Atmos_02_sim_05.csv");
    let res = fly_nesc(&nesc_scenario(&brick(), json!({"kind": "constant"})));
    let e = compare(&res, &r);
    eprintln!(
        "NESC case 2 (torque-free brick): max |rate error| {:.3e} deg/s (req 1e-3), \
         max |3-2-1 Euler error| {:.4} deg (req 0.2)",
        e.rate_dps, e.euler_deg
    );
    assert!(e.rate_dps < 1e-3, "rates: {e:?}");
    assert!(e.euler_deg < 0.2, "Euler angles: {e:?}");
}

/// Case 3: the study's damping is L = Clp (p b / 2V) q S b, M = Cmq (q c / 2V) q S c,
/// N = Cnr (r b / 2V) q S b. chutesim has one reference length d, used twice in each damping
/// moment: C * (w d / 2V) * q S d. With d = b the roll and yaw terms match with Clp = Cnr = -1;
/// the pitch term needs Cmq_chutesim * b^2 = Cmq * c^2, i.e. Cmq_chutesim = -1 * (c/b)^2.
fn damped_brick() -> Body {
    let (b, c) = (0.33333 * FT, 0.66667 * FT);
    let cmq_study = -1.0;
    Body {
        clp_per_rad: -1.0,
        cmq_per_rad: cmq_study * (c / b) * (c / b),
        cnr_per_rad: Some(-1.0),
        ..brick()
    }
}

#[test]
fn case03_tumbling_brick_damping() {
    let r = Reference::load("Atmos_03_sim_05.csv");
    // The damping depends on V(t). The study's fall runs on a rotating WGS-84 Earth with J2;
    // its effective vertical acceleration, vd(30 s)/30 s from the reference itself, stands in
    // for it (constant g0 is printed for comparison).
    let g_eff = r.at("feVelocity_ft_s_Z", 30.0) / 30.0 * FT;
    let res = fly_nesc(&nesc_scenario(
        &damped_brick(),
        json!({"kind": "constant", "g_mps2": g_eff}),
    ));
    let e = compare(&res, &r);
    let res0 = fly_nesc(&nesc_scenario(&damped_brick(), json!({"kind": "constant"})));
    let e0 = compare(&res0, &r);
    eprintln!(
        "NESC case 3 (damped brick): g_eff = {g_eff:.5} m/s^2: max |rate error| {:.3e} deg/s \
         (req 0.1), Euler {:.4} deg, vd {:.3} ft/s; with g0 = 9.80665: rates {:.3e} deg/s, \
         vd {:.3} ft/s",
        e.rate_dps, e.euler_deg, e.vd_ft_s, e0.rate_dps, e0.vd_ft_s
    );
    assert!(e.rate_dps < 0.1, "rates: {e:?}");
    // The damping must actually act: the rates have fallen far from their initial values.
    let last = state(&res, sample_at(&res, 30.0));
    assert!(rates(last).norm().to_degrees() < 10.0);
}

/// The sphere's drag acts against the relative wind whatever the attitude: in body axes
/// CA = CD cos(alpha_t), CN = CD sin(alpha_t) (CN in the plane of total angle of attack).
/// Tabulated every 0.25 deg; the linear interpolation of cos/sin is then exact to 2.4e-6
/// relative. (A constant CA = CD with CN = 0 would push along the tumbling body axis instead.)
fn sphere_json() -> Value {
    let cd = 0.1;
    let alpha: Vec<f64> = (0..=720).map(|k| k as f64 * 0.25).collect();
    let ca: Vec<Vec<f64>> = alpha
        .iter()
        .map(|a| vec![cd * a.to_radians().cos()])
        .collect();
    let cn: Vec<Vec<f64>> = alpha
        .iter()
        .map(|a| vec![cd * a.to_radians().sin()])
        .collect();
    let cm: Vec<Vec<f64>> = alpha.iter().map(|_| vec![0.0]).collect();
    let body = Body::inert(SLUG, [3.6 * SLUG_FT2; 3], 0.196_349_5 * FT * FT, 0.5 * FT);
    let mut s = nesc_scenario(&body, json!({"kind": "inverse_square"}));
    s["forebody"]["aero"]["alpha_deg"] = json!(alpha);
    s["forebody"]["aero"]["ca"] = json!(ca);
    s["forebody"]["aero"]["cn"] = json!(cn);
    s["forebody"]["aero"]["cm"] = json!(cm);
    s
}

#[test]
fn case04_dropped_sphere() {
    let r = Reference::load("Atmos_04_sim_05.csv");
    let res = fly_nesc(&sphere_json());
    let e = compare(&res, &r);
    let y = state(&res, sample_at(&res, 30.0));
    let obs = &res.recording.as_ref().unwrap().obs[sample_at(&res, 30.0)];
    let d_alt = -y[fb::Z] / FT - r.at("altitudeMsl_ft", 30.0);
    let d_vd = obs.velocity_ned_mps[2] / FT - r.at("feVelocity_ft_s_Z", 30.0);
    let (yaw, pitch, roll) = euler_321(y);
    let exact = [37.4532, 17.7466, 17.9253];
    let d_euler = [
        angle_diff_deg(yaw.to_degrees(), exact[0]),
        angle_diff_deg(pitch.to_degrees(), exact[1]),
        angle_diff_deg(roll.to_degrees(), exact[2]),
    ];
    let d_euler_max = d_euler.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    let horiz = (y[fb::X].powi(2) + y[fb::Y].powi(2)).sqrt();
    eprintln!(
        "NESC case 4 (sphere): at 30 s alt error {d_alt:+.4} ft (req 0.5), vd error \
         {d_vd:+.5} ft/s (req 0.05), Euler error vs exact {:.2e} deg (req 1e-3; max over 5 s \
         checks vs tool 05 {:.2e} deg), max rate error {:.2e} deg/s, horizontal drift {horiz:.2e} m",
        d_euler_max, e.euler_deg, e.rate_dps
    );
    assert!(d_alt.abs() < 0.5, "altitude: {d_alt} ft");
    assert!(d_vd.abs() < 0.05, "vertical speed: {d_vd} ft/s");
    assert!(d_euler_max < 1e-3, "Euler angles: {d_euler:?}");
    assert!(e.euler_deg < 1e-3, "Euler angles vs tool 05: {e:?}");
    // A sphere falls straight down.
    assert!(horiz < 1e-6, "horizontal drift {horiz} m");
}

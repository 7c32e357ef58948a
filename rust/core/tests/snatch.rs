//! Deployment and snatch (`dynamics::deployment`, docs/model.md §5.3) through the whole
//! mission loop: a pack deployed from a forebody that keeps its velocity (aerodynamics and
//! gravity off), the canopy's own loads off after line stretch, against closed forms written
//! out here (bisection on the separation, the spring-mass peak): the 12-DOF flies it, the
//! 9-DOF reports the estimate. The Python side (`tests/test_snatch.py`) covers the damped
//! peak, the margins and the studies.

use chutesim_core::config::ScenarioConfig;
use chutesim_core::integrator::Method;
use chutesim_core::mission::run::fly;
use chutesim_core::mission::{OutputMode, SimOptions, StageSummary};
use chutesim_core::physics::atmosphere::Atmosphere;
use proptest::prelude::*;
use serde_json::{json, Value};

const T_DEPLOY_S: f64 = 0.5;
const ALT_M: f64 = 3000.0;

fn notional() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/notional_laydown.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect("notional")).expect("JSON")
}

/// The closed-form pack: (time from deploy to line stretch, closing speed there).
fn closed_form(v0: f64, m: f64, rho: f64, cds: f64, l: f64) -> (f64, f64) {
    let lb = 2.0 * m / (rho * cds);
    let a = l / lb;
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while hi - hi.ln_1p() < a {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid - mid.ln_1p() < a {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let tau = 0.5 * (lo + hi);
    (tau * lb / v0, v0 * tau / (1.0 + tau))
}

struct Case {
    speed: f64,
    cds: f64,
    ea: f64,
    forebody_kg: f64,
}

/// The descent stage alone, deployed at T_DEPLOY_S; returns its summary and the closed forms
/// (t_ls after deploy, undamped snatch).
fn fly_case(c: &Case, model: &str) -> (StageSummary, f64, f64) {
    let mut v = notional();
    v["model"] = json!(model);
    let descent = v["stages"][1].clone();
    let (m, l) = (
        descent["mass_kg"].as_f64().unwrap(),
        descent["riser_length_m"].as_f64().unwrap(),
    );
    let mut st = descent;
    st["deployment"] =
        json!({"pack_cds_m2": c.cds, "lines_ea_n": c.ea, "lines_damping_ratio": 0.0});
    st["ct_scale"] = json!(0.0);
    st["added_mass_coeff"] = json!(0.0);
    st["wake"] = Value::Null;
    st["normal_force"]["cn_alpha_per_rad"] = json!(0.0);
    v["stages"] = json!([st]);
    v["events"] = json!([{"name": "deploy", "trigger": {"kind": "time", "t_s": T_DEPLOY_S},
                          "action": {"kind": "deploy", "stage": "descent"}}]);
    v["environment"]["gravity"] = json!({"kind": "constant", "g_mps2": 0.0});
    let fb = &mut v["forebody"];
    fb["structure_mass_kg"] = json!(c.forebody_kg);
    for k in ["ca_scale", "cn_scale", "cm_scale"] {
        fb["aero"][k] = json!(0.0);
    }
    let rel = &mut v["release"];
    rel["mach"] = Value::Null;
    rel["speed_mps"] = json!(c.speed);
    rel["flight_path_deg"] = json!(0.0);
    rel["alt_m"] = json!(ALT_M);
    let ground = v["environment"]["ground_alt_msl_m"].as_f64().unwrap_or(0.0);
    let rho = Atmosphere::standard()
        .sample_exact(ALT_M + ground)
        .density_kg_m3;
    let (t_ls, dv) = closed_form(c.speed, m, rho, c.cds, l);
    v["end"]["t_max_s"] = json!(T_DEPLOY_S + t_ls + 0.5);
    let cfg = ScenarioConfig::from_json(&v.to_string()).expect("scenario");
    let method = Method::Dopri5 {
        rtol: 1e-10,
        atol: 1e-10,
        h_max: 0.01,
        h_init: 0.0,
        scale_atol: true,
    };
    let res = fly(&cfg, &SimOptions::new(method, OutputMode::None)).expect("fly");
    let m_red = c.forebody_kg * m / (c.forebody_kg + m);
    let snatch = dv * (c.ea / l * m_red).sqrt();
    (res.summary.stages[0], t_ls, snatch)
}

const NOMINAL: Case = Case {
    speed: 60.0,
    cds: 0.5,
    ea: 1.0e6,
    forebody_kg: 1.0e6,
};

#[test]
fn twelve_dof_flies_the_pack_to_the_closed_forms() {
    let (s, t_ls, snatch) = fly_case(&NOMINAL, "12dof");
    let t = s.line_stretch_time_s - s.deploy_time_s;
    assert!((t / t_ls - 1.0).abs() < 1e-6, "t_ls {t} vs {t_ls}");
    let f = s.peak_snatch_force_n;
    assert!((f / snatch - 1.0).abs() < 1e-2, "snatch {f} vs {snatch}");
    assert_eq!(s.snatch_is_estimate, 0.0);
}

#[test]
fn nine_dof_reports_the_estimate() {
    let (s, t_ls, snatch) = fly_case(&NOMINAL, "9dof");
    let t = s.line_stretch_time_s - s.deploy_time_s;
    assert!((t / t_ls - 1.0).abs() < 1e-9, "t_ls {t} vs {t_ls}");
    assert!((s.peak_snatch_force_n / snatch - 1.0).abs() < 1e-9);
    assert_eq!(s.snatch_is_estimate, 1.0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]
    #[test]
    fn flown_snatch_is_the_spring_mass_peak(
        speed in 20.0..200.0_f64,
        cds in 0.1..3.0_f64,
        ea in 1e5..1e7_f64,
        forebody_kg in 50.0..1e6_f64,
    ) {
        let c = Case { speed, cds, ea, forebody_kg };
        let (s, t_ls, snatch) = fly_case(&c, "12dof");
        let t = s.line_stretch_time_s - s.deploy_time_s;
        prop_assert!((t / t_ls - 1.0).abs() < 1e-6, "t_ls {} vs {}", t, t_ls);
        prop_assert!((s.peak_snatch_force_n / snatch - 1.0).abs() < 1e-2);
    }
}

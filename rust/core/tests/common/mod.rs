//! Helpers shared by the integration tests: scenarios built in code (`serde_json::json!` →
//! `ScenarioConfig::from_json`, so every test scenario goes through the same parser and
//! validation as a user's), the notional case loader, and `fly` wrappers.
//!
//! Each test crate uses a different subset of these helpers.
#![allow(dead_code)]

pub mod figures;
pub mod nesc;

use std::path::PathBuf;

use chutesim_core::config::ScenarioConfig;
use chutesim_core::dynamics::{CanopyMode, Mode};
use chutesim_core::integrator::Method;
use chutesim_core::mission::run::fly;
use chutesim_core::mission::{OutputMode, SimOptions, SimResult};
use chutesim_core::model::Model;
use chutesim_core::state::forebody;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde_json::{json, Value};

/// 1 ft in m (exact).
pub const FT: f64 = 0.3048;
/// 1 slug in kg.
pub const SLUG: f64 = 14.593_902_9;
/// 1 slug ft^2 in kg m^2.
pub const SLUG_FT2: f64 = 1.355_817_95;

pub fn data_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A file of the published reference data shared with the Python tests and the validation
/// report: the repository's `tests/reference/` (its README names the sources).
pub fn reference_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/reference")
        .join(name)
}

/// Parses a JSON value as a scenario (panics with the error: test scenarios must be valid).
pub fn scenario(v: &Value) -> ScenarioConfig {
    ScenarioConfig::from_json(&v.to_string()).unwrap_or_else(|e| panic!("bad test scenario: {e}"))
}

/// `v` with the value at the JSON pointer `path` replaced by `value`.
pub fn with(mut v: Value, path: &str, value: Value) -> Value {
    *v.pointer_mut(path).expect("path") = value;
    v
}

/// The field an invalid scenario's compile error names ("compiled" when it compiles, "other
/// error: ..." for another kind of error).
pub fn compile_error(v: &Value) -> String {
    match chutesim_core::model::Model::compile(&scenario(v)) {
        Err(chutesim_core::error::CoreError::InvalidValue { field, .. }) => field,
        Err(e) => format!("other error: {e}"),
        Ok(_) => "compiled".into(),
    }
}

/// The notional laydown case as JSON (to be modified before parsing).
pub fn notional_json() -> Value {
    let path = data_path("notional_laydown.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"))
}

pub fn notional() -> ScenarioConfig {
    scenario(&notional_json())
}

/// A deterministic proptest configuration: `cases` cases from the fixed `seed`, no failure
/// persistence (a counterexample is to be pinned as an ordinary `#[test]`).
pub fn proptest_config(cases: u32, seed: u64) -> proptest::test_runner::Config {
    proptest::test_runner::Config {
        cases,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        ..proptest::test_runner::Config::default()
    }
}

/// Turns the scenario's forebody axial-force table into its negative: a CA that pushes the
/// forebody forward, an engine the scenario does not declare (for the energy audit's tests).
pub fn negate_axial_table(v: &mut Value) {
    let neg: Vec<Vec<f64>> = v["forebody"]["aero"]["ca"]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| {
            row.as_array()
                .unwrap()
                .iter()
                .map(|x| -x.as_f64().unwrap())
                .collect()
        })
        .collect();
    v["forebody"]["aero"]["ca"] = json!(neg);
}

/// Scenario `v`'s forebody aerodynamics off: its tables scaled to zero, no pitch or roll
/// damping (the yaw damping, `cnr_per_rad`, defaults to the pitch's).
pub fn forebody_aero_off(v: &mut Value) {
    let aero = &mut v["forebody"]["aero"];
    for k in [
        "ca_scale",
        "cn_scale",
        "cm_scale",
        "cmq_per_rad",
        "clp_per_rad",
    ] {
        aero[k] = json!(0.0);
    }
}

/// The compiled model's forebody aerodynamics off: its tables scaled to zero and every rate
/// damping derivative zero (yaw's included).
pub fn compiled_forebody_aero_off(m: &mut Model) {
    m.forebody.aero = m.forebody.aero.scaled(0.0);
    m.forebody.cmq_per_rad = 0.0;
    m.forebody.clp_per_rad = 0.0;
    m.forebody.cnr_per_rad = 0.0;
}

/// Every stage's canopy force and torsion off in scenario `v`: CT scaled to zero, an
/// axisymmetric canopy of no normal force, no torsion stiffness or damping.
pub fn canopy_loads_off(v: &mut Value) {
    for st in v["stages"].as_array_mut().unwrap() {
        st["ct_scale"] = json!(0.0);
        st["normal_force"] = json!({"kind": "axisymmetric", "cn_alpha_per_rad": 0.0});
        st["torsion_stiffness_nm_per_rad"] = json!(0.0);
        st["torsion_damping_nms_per_rad"] = json!(0.0);
    }
}

/// The flight mode with stage `stage`'s canopy attached from t = 0 (no roll control, the
/// first stage and this one shed from the forebody's mass), its fraction filling from
/// `f_start` over `t_fill_s` (1 and 1: fully inflated).
pub fn attached(m: &Model, stage: usize, f_start: f64, t_fill_s: f64) -> Mode {
    let mut mode = Mode::at_release(m);
    mode.roll_control = false;
    mode.forebody_mass_kg -= m.stages[0].mass_kg + m.stages[stage].mass_kg;
    mode.canopy = Some(CanopyMode {
        stage,
        t_line_stretch_s: 0.0,
        phase: m.stages[stage].reefing.len(),
        t_phase_s: 0.0,
        f_start,
        t_fill_s,
        canopies: Default::default(),
    });
    mode
}

/// A constant (single-point) aerodynamic coefficient table.
pub fn constant_table(v: f64) -> Value {
    json!([[v]])
}

/// A rigid forebody with constant coefficients (single-point tables) and rate damping.
#[derive(Clone, Debug)]
pub struct Body {
    pub mass_kg: f64,
    pub inertia_kgm2: [f64; 3],
    pub ref_area_m2: f64,
    pub ref_length_m: f64,
    pub ca: f64,
    pub cn: f64,
    pub cm: f64,
    pub clp_per_rad: f64,
    pub cmq_per_rad: f64,
    pub cnr_per_rad: Option<f64>,
}

impl Body {
    /// A body with no aerodynamics at all (zero tables, zero damping).
    pub fn inert(
        mass_kg: f64,
        inertia_kgm2: [f64; 3],
        ref_area_m2: f64,
        ref_length_m: f64,
    ) -> Body {
        Body {
            mass_kg,
            inertia_kgm2,
            ref_area_m2,
            ref_length_m,
            ca: 0.0,
            cn: 0.0,
            cm: 0.0,
            clp_per_rad: 0.0,
            cmq_per_rad: 0.0,
            cnr_per_rad: None,
        }
    }

    /// The `forebody` block of a scenario.
    pub fn forebody_json(&self) -> Value {
        let mut aero = json!({
            "alpha_deg": [0.0],
            "mach": [0.0],
            "ca": constant_table(self.ca),
            "cn": constant_table(self.cn),
            "cm": constant_table(self.cm),
            "clp_per_rad": self.clp_per_rad,
            "cmq_per_rad": self.cmq_per_rad,
        });
        if let Some(cnr) = self.cnr_per_rad {
            aero["cnr_per_rad"] = json!(cnr);
        }
        json!({
            "structure_mass_kg": self.mass_kg,
            "ixx_kgm2": self.inertia_kgm2[0],
            "iyy_kgm2": self.inertia_kgm2[1],
            "izz_kgm2": self.inertia_kgm2[2],
            "length_m": 2.0 * self.ref_length_m,
            "diameter_m": self.ref_length_m,
            "ref_area_m2": self.ref_area_m2,
            "ref_length_m": self.ref_length_m,
            "cm_to_base_m": 0.5 * self.ref_length_m,
            "aero": aero,
        })
    }

    /// A forebody-only scenario (no stages, no events) released at `alt_m` with air speed
    /// `speed_mps` along the body axis, level, heading north, body rates `rates_dps`.
    pub fn scenario_json(
        &self,
        alt_m: f64,
        speed_mps: f64,
        rates_dps: [f64; 3],
        t_max_s: f64,
    ) -> Value {
        json!({
            "name": "forebody_only",
            "forebody": self.forebody_json(),
            "release": {
                "alt_m": alt_m,
                "speed_mps": speed_mps,
                "p_dps": rates_dps[0],
                "q_dps": rates_dps[1],
                "r_dps": rates_dps[2],
            },
            "end": {"t_max_s": t_max_s},
        })
    }
}

/// DOPRI5 with relative tolerance `rtol`, a tight absolute floor, automatic first step.
pub fn dopri(rtol: f64) -> Method {
    Method::Dopri5 {
        rtol,
        atol: rtol * 1e-3,
        h_max: 0.5,
        h_init: 0.0,
        scale_atol: false,
    }
}

pub fn fly_with(cfg: &ScenarioConfig, method: Method, output: OutputMode) -> SimResult {
    fly(cfg, &SimOptions::new(method, output)).unwrap_or_else(|e| panic!("fly failed: {e}"))
}

/// Flies with output on a uniform grid of `dt` s (plus events and the end point).
pub fn fly_interval(cfg: &ScenarioConfig, method: Method, dt: f64) -> SimResult {
    fly_with(cfg, method, OutputMode::Interval(dt))
}

/// Flies recording every accepted step (plus events).
pub fn fly_steps(cfg: &ScenarioConfig, method: Method) -> SimResult {
    fly_with(cfg, method, OutputMode::Steps)
}

/// The raw state of sample `i` of a recording.
pub fn state(res: &SimResult, i: usize) -> &[f64] {
    let rec = res.recording.as_ref().expect("a recording");
    &rec.states[i * rec.n_state..(i + 1) * rec.n_state]
}

/// Index of the recorded sample at time `t` (the first one within 1e-9 s).
pub fn sample_at(res: &SimResult, t: f64) -> usize {
    let rec = res.recording.as_ref().expect("a recording");
    rec.t_s
        .iter()
        .position(|&tk| (tk - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no sample at t = {t}"))
}

/// The forebody attitude q_IF (normalised) of a raw state.
pub fn attitude(y: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(
        y[forebody::QW],
        y[forebody::QX],
        y[forebody::QY],
        y[forebody::QZ],
    ))
}

/// C_IF (body to inertial) of a raw state.
pub fn c_if(y: &[f64]) -> Matrix3<f64> {
    attitude(y).to_rotation_matrix().into_inner()
}

pub fn rates(y: &[f64]) -> Vector3<f64> {
    Vector3::new(y[forebody::P], y[forebody::Q], y[forebody::R])
}

/// Aerospace 3-2-1 Euler angles (yaw, pitch, roll), radians, of the attitude in a raw state:
/// C_IF = R3(yaw)^T R2(pitch)^T R1(roll)^T, i.e. yaw about down, then pitch, then roll.
pub fn euler_321(y: &[f64]) -> (f64, f64, f64) {
    euler_321_of(&c_if(y))
}

/// Aerospace 3-2-1 Euler angles (yaw, pitch, roll), radians, of a body-to-reference DCM.
pub fn euler_321_of(c: &Matrix3<f64>) -> (f64, f64, f64) {
    let yaw = c[(1, 0)].atan2(c[(0, 0)]);
    let pitch = (-c[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = c[(2, 1)].atan2(c[(2, 2)]);
    (yaw, pitch, roll)
}

/// Difference of two angles in degrees, wrapped into [-180, 180).
pub fn angle_diff_deg(a: f64, b: f64) -> f64 {
    (a - b + 180.0).rem_euclid(360.0) - 180.0
}

/// Relative difference |a - b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

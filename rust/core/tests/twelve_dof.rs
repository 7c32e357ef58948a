//! The 12-DOF reference model (two rigid bodies and an elastic, tension-only riser): invariants
//! of the free two-body system, the slack riser, and the notional laydown case against the
//! 9-DOF (nominal and very stiff riser).

use crate::common;

use chutesim_core::config::ScenarioConfig;
use chutesim_core::dynamics::twelve::{canopy_inertia, TwelveDof};
use chutesim_core::dynamics::{CanopyMode, Dynamics, Mode, Staging};
use chutesim_core::integrator::{Method, Stepper};
use chutesim_core::mission::run::fly;
use chutesim_core::mission::{OutputMode, SimOptions, SimResult, Status, Summary};
use chutesim_core::model::Model;
use chutesim_core::physics::atmosphere::Gravity;
use chutesim_core::physics::frames::quat_from_slice;
use chutesim_core::state::{forebody, twelve};
use common::figures;
use nalgebra::{SVector, Vector3};
use serde_json::{json, Value};

fn notional() -> Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/notional_laydown.json"
    );
    let text = std::fs::read_to_string(path).expect("notional_laydown.json");
    serde_json::from_str(&text).expect("notional JSON")
}

fn config(v: &Value) -> ScenarioConfig {
    ScenarioConfig::from_json(&v.to_string()).unwrap_or_else(|e| panic!("scenario: {e}"))
}

fn dopri(rtol: f64, atol: f64, h_max: f64) -> Method {
    Method::Dopri5 {
        rtol,
        atol,
        h_max,
        h_init: 0.0,
        scale_atol: false,
    }
}

fn fly_summary(v: &Value, method: Method) -> SimResult {
    fly(&config(v), &SimOptions::new(method, OutputMode::None)).expect("fly")
}

// ---------------------------------------------------------------------------------------------
// (1) Invariants of the free system.

/// The notional scenario with every external load off: no aerodynamics (all tables scaled to
/// zero, no damping derivatives, no canopy force), an undamped riser without torsion, line
/// stretch of the first stage at t = 0, a slow release with large body rates. Gravity is set
/// to zero on the compiled model (the schema requires g > 0).
fn free_system() -> Model {
    let mut v = notional();
    v["model"] = json!("12dof");
    common::forebody_aero_off(&mut v);
    common::canopy_loads_off(&mut v);
    for st in v["stages"].as_array_mut().unwrap() {
        st["riser"] = json!({"ea_n": 2.0e6, "damping_ratio": 0.0});
    }
    v["release"] = json!({
        "alt_m": 500.0, "speed_mps": 10.0, "flight_path_deg": 0.0,
        "p_dps": 30.0, "q_dps": 20.0, "r_dps": -15.0,
    });
    v["events"] = json!([{
        "name": "ls", "trigger": {"kind": "time", "t_s": 0.0},
        "action": {"kind": "line_stretch", "stage": "lifting"},
    }]);
    v["end"] = json!({"t_max_s": 3.0, "max_canopy_swing_deg": 89.9});
    let mut model = Model::compile(&config(&v)).expect("compile");
    model.env.gravity = Gravity::Constant { g_mps2: 0.0 };
    model
}

/// Linear momentum, angular momentum about the inertial origin and energy (kinetic + strain)
/// of both bodies, and the barycentric part of the energy.
struct Invariants {
    p: Vector3<f64>,
    h: Vector3<f64>,
    energy: f64,
    energy_internal: f64,
    strain: f64,
}

fn invariants(dy: &TwelveDof, y: &SVector<f64, { twelve::N }>) -> Invariants {
    let m = &dy.model;
    let stage = &m.stages[0];
    let mf = m.release_mass_kg() - stage.mass_kg;
    let mp = stage.mass_kg;
    let riser = dy.riser(stage, mf);
    let q_if = quat_from_slice(
        y[forebody::QW],
        y[forebody::QX],
        y[forebody::QY],
        y[forebody::QZ],
    );
    let q_ic = quat_from_slice(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ]);
    let r_f = Vector3::new(y[forebody::X], y[forebody::Y], y[forebody::Z]);
    let v_f = q_if * Vector3::new(y[forebody::U], y[forebody::V], y[forebody::W]);
    let w_f = Vector3::new(y[forebody::P], y[forebody::Q], y[forebody::R]);
    let r_c = Vector3::new(y[twelve::X], y[twelve::Y], y[twelve::Z]);
    let v_c = Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]);
    let w_c = Vector3::new(y[twelve::P], y[twelve::Q], y[twelve::R]);
    let i_f = m.forebody.inertia_kgm2;
    let i_c = canopy_inertia(stage);
    let h_f = i_f.component_mul(&w_f);
    let h_c = i_c.component_mul(&w_c);
    let p = v_f * mf + v_c * mp;
    let h = r_f.cross(&(v_f * mf)) + q_if * h_f + r_c.cross(&(v_c * mp)) + q_ic * h_c;
    let r_b = r_f + q_if * m.forebody.base_m;
    let r_k = r_c + q_ic * Vector3::new(riser.confluence_m, 0.0, 0.0);
    let strain = riser.strain_energy((r_k - r_b).norm());
    let rot = 0.5 * (w_f.dot(&h_f) + w_c.dot(&h_c));
    let v_cm = p / (mf + mp);
    let ke_rel = 0.5 * mf * (v_f - v_cm).norm_squared() + 0.5 * mp * (v_c - v_cm).norm_squared();
    Invariants {
        p,
        h,
        energy: 0.5 * mf * v_f.norm_squared() + 0.5 * mp * v_c.norm_squared() + rot + strain,
        energy_internal: ke_rel + rot + strain,
        strain,
    }
}

#[test]
fn twelve_free_system_conserves_momentum_and_energy() {
    let model = free_system();
    let mf = model.release_mass_kg() - model.stages[0].mass_kg;
    let dy = TwelveDof::new(model);
    // Line stretch at t = 0 behind a tumbling forebody, then the canopy is thrown sideways
    // (12 m/s: the pair whirls, centripetal tension keeps the riser taut) and outward
    // (0.5 m/s: an axial oscillation large enough to slacken the riser now and then).
    let y_ls = dy
        .line_stretch(&Mode::at_release(&dy.model), &dy.initial_state(), 0)
        .expect("line stretch");
    let mut y0 = y_ls;
    let r_b = {
        let q = quat_from_slice(
            y0[forebody::QW],
            y0[forebody::QX],
            y0[forebody::QY],
            y0[forebody::QZ],
        );
        Vector3::new(y0[forebody::X], y0[forebody::Y], y0[forebody::Z])
            + q * dy.model.forebody.base_m
    };
    let r_c = Vector3::new(y0[twelve::X], y0[twelve::Y], y0[twelve::Z]);
    let u = (r_c - r_b).normalize();
    let side = u.cross(&Vector3::z()).normalize();
    let dv = side * 12.0 + u * 0.5;
    y0[twelve::VX] += dv.x;
    y0[twelve::VY] += dv.y;
    y0[twelve::VZ] += dv.z;
    let mode = Mode {
        forebody_mass_kg: mf,
        canopy: Some(CanopyMode {
            stage: 0,
            t_line_stretch_s: 0.0,
            phase: 0,
            t_phase_s: 0.0,
            f_start: 0.0,
            t_fill_s: 1.0,
            canopies: Default::default(),
        }),
        roll_control: false,
        deploying: None,
        slack_risers: 0,
    };
    let mut stepper = Stepper::new(dopri(1e-12, 1e-12, 0.01), 0.0, y0).expect("stepper");
    let mut rhs = |t: f64, y: &SVector<f64, { twelve::N }>| dy.derivative(&mode, t, y);
    let first = invariants(&dy, &y0);
    let (mut dp, mut dh, mut de, mut de_int) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    let (mut t_max, mut strain_max, mut n_taut, mut n_slack, mut n_steps) =
        (0.0_f64, 0.0_f64, 0, 0, 0);
    let t_end = 3.0;
    while stepper.t() < t_end {
        stepper.step(&mut rhs, t_end).expect("step");
        n_steps += 1;
        let y = *stepper.y();
        let now = invariants(&dy, &y);
        let obs = dy.observe(&mode, stepper.t(), &y);
        dp = dp.max((now.p - first.p).norm() / first.p.norm());
        dh = dh.max((now.h - first.h).norm() / first.h.norm());
        de = de.max((now.energy - first.energy).abs() / first.energy);
        de_int = de_int.max((now.energy_internal - first.energy_internal).abs());
        t_max = t_max.max(obs.riser_force_n);
        strain_max = strain_max.max(now.strain);
        if obs.riser_force_n > 0.0 {
            n_taut += 1;
        } else {
            n_slack += 1;
        }
    }
    let e_int0 = first.energy_internal;
    println!(
        "12-DOF free system, {n_steps} steps ({} rhs) over {t_end} s: {n_taut} taut / \
         {n_slack} slack steps, peak tension {t_max:.1} N, peak strain energy {strain_max:.3} J",
        stepper.counters().n_rhs,
    );
    println!(
        "  max relative drift: linear momentum {dp:.2e}, angular momentum {dh:.2e}, total \
         energy {de:.2e} (of {:.1} J); barycentric energy {de_int:.3e} J of {e_int0:.3} J \
         ({:.2e} relative)",
        first.energy,
        de_int / e_int0
    );
    figures::record(
        "twelve.free_system",
        &[
            figures::at_most("max relative linear-momentum drift", dp, 1e-8, ""),
            figures::at_most("max relative angular-momentum drift", dh, 1e-8, ""),
            figures::at_most("max relative total-energy drift", de, 1e-8, ""),
            figures::at_most(
                "max relative barycentric-energy drift",
                de_int / e_int0,
                1e-8,
                "",
            ),
            figures::at_least("taut steps", n_taut as f64, 101.0, ""),
            figures::at_least("slack steps", n_slack as f64, 1.0, ""),
            figures::at_least("peak tension", t_max, 100.0, "N"),
        ],
        &json!({"t_s": t_end, "steps": n_steps, "rhs": stepper.counters().n_rhs,
                "peak_strain": strain_max, "energy_j": first.energy}),
    );
    assert!(
        n_taut > 100 && t_max > 100.0,
        "the riser must be taut and loaded"
    );
    assert!(n_slack > 0, "the riser goes slack between pulls");
    assert!(dp < 1e-8, "linear momentum drift {dp:e}");
    assert!(dh < 1e-8, "angular momentum drift {dh:e}");
    assert!(de < 1e-8, "energy drift {de:e}");
    assert!(
        de_int / e_int0 < 1e-8,
        "barycentric energy drift {de_int:e} J"
    );
}

// ---------------------------------------------------------------------------------------------
// (2) Slack riser.

#[test]
fn twelve_slack_riser_carries_no_force() {
    // A canopy without aerodynamic force behind a forebody that its drag decelerates: after
    // line stretch the canopy keeps its speed and closes on the base, the riser slack.
    let mut v = notional();
    v["model"] = json!("12dof");
    for st in v["stages"].as_array_mut().unwrap() {
        st["ct_scale"] = json!(0.0);
        st["normal_force"] = json!({"kind": "axisymmetric", "cn_alpha_per_rad": 0.0});
    }
    v["end"] = json!({"t_max_s": 1.5});
    let res = fly(
        &config(&v),
        &SimOptions::new(dopri(1e-9, 1e-9, 0.01), OutputMode::Steps),
    )
    .expect("fly");
    assert_eq!(res.status, Status::TimeLimit, "{}", res.message);
    let rec = res.recording.unwrap();
    let (l0, l) = {
        let dy = TwelveDof::new(Model::compile(&config(&v)).unwrap());
        let r = dy.riser(&dy.model.stages[0], 1078.0);
        (r.l0_m, r.length_m)
    };
    let (mut n_slack, mut n_closing, mut min_strain) = (0, 0, 0.0_f64);
    let mut prev: Option<f64> = None;
    let mut max_force = 0.0_f64;
    for (i, o) in rec.obs.iter().enumerate() {
        if o.stage != 0.0 {
            continue;
        }
        max_force = max_force.max(o.riser_force_n);
        if o.riser_strain < 0.0 {
            assert_eq!(
                o.riser_force_n, 0.0,
                "slack riser (strain {}) at t = {} carries {} N",
                o.riser_strain, rec.t_s[i], o.riser_force_n
            );
            n_slack += 1;
            min_strain = min_strain.min(o.riser_strain);
            if prev.is_some_and(|p| p > o.riser_strain) {
                n_closing += 1;
            }
        }
        prev = Some(o.riser_strain);
    }
    println!(
        "slack riser: {n_slack} samples ({n_closing} closing), canopy {:.3} m inside L0 = {l0} m \
         at the end; riser force exactly 0 N on every slack sample (largest force of the \
         stage {max_force:.3} N)",
        -min_strain * l
    );
    figures::record(
        "twelve.slack_riser",
        &[
            figures::at_least("slack samples", n_slack as f64, 11.0, ""),
            figures::at_least("closing slack samples", n_closing as f64, 11.0, ""),
            figures::at_least("canopy inside L0 at the end", -min_strain * l, 0.1, "m"),
        ],
        &json!({"riser_length_m": l0, "max_force_n": max_force}),
    );
    assert!(
        n_slack > 10 && n_closing > 10,
        "the riser is slack and closing"
    );
    assert!(-min_strain * l > 0.1, "the canopy closes on the base");
}

// ---------------------------------------------------------------------------------------------
// (3), (4) Notional laydown: 12-DOF vs 9-DOF.

fn rel(a: f64, b: f64) -> f64 {
    (a - b) / b
}

struct Diff {
    apex: f64,
    downrange: f64,
    impact_speed: f64,
    impact_time: f64,
    riser: [f64; 2],
    axial_g: [f64; 2],
}

/// Prints `s12`'s summary and returns its differences relative to the 9-DOF's `s9`.
fn compare(label: &str, s12: &Summary, s9: &Summary) -> Diff {
    let st = |s: &Summary, i: usize| (s.stages[i].peak_riser_force_n, s.stages[i].peak_axial_g);
    println!(
        "{label:>14}  apex {:.2} m at {:.3} s, impact t {:.3} s, downrange {:.2} m, crossrange \
         {:.3} m, speed {:.2} m/s, path {:.1} deg; peak riser {:.0} / {:.0} N, peak axial g \
         {:.2} / {:.2}; {} steps, {} rhs",
        s12.apex_alt_m,
        s12.apex_time_s,
        s12.impact_time_s,
        s12.impact_downrange_m,
        s12.impact_crossrange_m,
        s12.impact_speed_mps,
        s12.impact_path_angle_deg,
        st(s12, 0).0,
        st(s12, 1).0,
        st(s12, 0).1,
        st(s12, 1).1,
        s12.n_steps,
        s12.n_rhs,
    );
    Diff {
        apex: rel(s12.apex_alt_m, s9.apex_alt_m),
        downrange: rel(s12.impact_downrange_m, s9.impact_downrange_m),
        impact_speed: rel(s12.impact_speed_mps, s9.impact_speed_mps),
        impact_time: rel(s12.impact_time_s, s9.impact_time_s),
        riser: [
            rel(st(s12, 0).0, st(s9, 0).0),
            rel(st(s12, 1).0, st(s9, 1).0),
        ],
        axial_g: [
            rel(st(s12, 0).1, st(s9, 0).1),
            rel(st(s12, 1).1, st(s9, 1).1),
        ],
    }
}

fn print_diff(label: &str, d: &Diff) {
    println!(
        "{label:>14}  vs 9-DOF: apex {:+.2}%, impact time {:+.2}%, downrange {:+.2}%, impact \
         speed {:+.2}%, peak riser {:+.1}% / {:+.1}%, peak axial g {:+.1}% / {:+.1}%",
        100.0 * d.apex,
        100.0 * d.impact_time,
        100.0 * d.downrange,
        100.0 * d.impact_speed,
        100.0 * d.riser[0],
        100.0 * d.riser[1],
        100.0 * d.axial_g[0],
        100.0 * d.axial_g[1],
    );
}

fn with_ea(mut v: Value, scale: f64) -> Value {
    for st in v["stages"].as_array_mut().unwrap() {
        st["riser"] = json!({"ea_n": 2.0e6 * scale, "damping_ratio": 0.2});
    }
    v
}

#[test]
fn twelve_notional_laydown_tracks_nine_dof() {
    let method = dopri(1e-8, 1e-8, 0.05);
    let nine = notional();
    let r9 = fly_summary(&nine, method);
    assert_eq!(r9.status, Status::Impact, "{}", r9.message);
    let mut v12 = notional();
    v12["model"] = json!("12dof");
    let r12 = fly_summary(&v12, method);
    assert_eq!(r12.status, Status::Impact, "12-DOF: {}", r12.message);
    let kinds: Vec<&str> = r12.events.iter().map(|e| e.kind.as_str()).collect();
    println!("12-DOF events: {kinds:?}");
    for k in [
        "line_stretch:lifting",
        "release:lifting",
        "line_stretch:descent",
        "impact",
    ] {
        assert!(kinds.contains(&k), "missing event {k}");
    }
    let s9 = &r9.summary;
    compare("9-DOF", s9, s9);
    let d = compare("12-DOF", &r12.summary, s9);
    print_diff("12-DOF", &d);
    figures::record(
        "twelve.notional_vs_nine",
        &[
            figures::abs_at_most("apex, 12-DOF relative to 9-DOF", d.apex, 0.05, ""),
            figures::abs_at_most("impact downrange, relative", d.downrange, 0.03, ""),
            figures::abs_at_most("impact speed, relative", d.impact_speed, 0.03, ""),
            figures::abs_at_most("impact time, relative", d.impact_time, 0.03, ""),
        ],
        &json!({"peak_riser_force_rel": d.riser, "peak_axial_g_rel": d.axial_g,
                "events_12dof": kinds}),
    );
    // Sane bands (the model agrees far closer: see the printout); a CM-attached canopy, whose
    // attitude does not follow the riser, misses the apex by ~40%.
    for (what, rel, band) in [
        ("apex", d.apex, 0.05),
        ("downrange", d.downrange, 0.03),
        ("impact speed", d.impact_speed, 0.03),
        ("impact time", d.impact_time, 0.03),
    ] {
        assert!(rel.abs() < band, "{what} differs by {:.1}%", 100.0 * rel);
    }
}

#[test]
fn twelve_stiff_riser_approaches_nine_dof() {
    let method = dopri(1e-8, 1e-8, 0.05);
    let r9 = fly_summary(&notional(), method);
    let mut v12 = notional();
    v12["model"] = json!("12dof");
    let nominal = fly_summary(&with_ea(v12.clone(), 1.0), method);
    let stiff = fly_summary(&with_ea(v12, 100.0), method);
    assert_eq!(stiff.status, Status::Impact, "{}", stiff.message);
    let s9 = &r9.summary;
    compare("9-DOF", s9, s9);
    let dn = compare("12-DOF EA", &nominal.summary, s9);
    let ds = compare("12-DOF 100 EA", &stiff.summary, s9);
    print_diff("12-DOF EA", &dn);
    print_diff("12-DOF 100 EA", &ds);
    let norm = |d: &Diff| {
        (d.apex * d.apex
            + d.downrange * d.downrange
            + d.impact_speed * d.impact_speed
            + d.impact_time * d.impact_time)
            .sqrt()
    };
    println!(
        "trajectory difference norm: nominal {:.3e}, stiff {:.3e}",
        norm(&dn),
        norm(&ds)
    );
    figures::record(
        "twelve.stiff_riser",
        &[figures::at_most(
            "trajectory difference to the 9-DOF, 100 EA over nominal EA",
            norm(&ds) / norm(&dn),
            1.0,
            "",
        )],
        &json!({"norm_nominal": norm(&dn), "norm_stiff": norm(&ds)}),
    );
    assert!(
        norm(&ds) < norm(&dn),
        "a stiffer riser must come closer to the 9-DOF"
    );
}

//! The 12-DOF's independent cluster (`cluster_model = "independent"`, `dynamics::independent`):
//! the free system of a forebody and three different canopy bodies on their own risers
//! conserves momentum, angular momentum and the energy audit's mechanical energy; the flight
//! before the independent stage is the 12-DOF's bit for bit (the dormant blocks change no
//! step); the state is sized by the largest cluster; a slack riser snapping taut is located
//! between steps, so the flight converges under tolerance; bad input names its field.

use crate::common;

use chutesim_core::config::ScenarioConfig;
use chutesim_core::dynamics::cluster::{CanopyPhase, MAX_CANOPIES};
use chutesim_core::dynamics::independent::{block_kinematics, IndependentDof};
use chutesim_core::dynamics::twelve::canopy_inertia;
use chutesim_core::dynamics::{CanopyMode, Dynamics, EnergyBudget, Mode, Staging};
use chutesim_core::integrator::{Method, Stepper};
use chutesim_core::mission::run::{fly, independent_blocks};
use chutesim_core::mission::{OutputMode, SimOptions, Status};
use chutesim_core::model::Model;
use chutesim_core::physics::atmosphere::Gravity;
use chutesim_core::physics::frames::quat_from_slice;
use chutesim_core::state::{forebody, independent as layout, twelve};
use nalgebra::{SVector, Vector3};
use serde_json::{json, Value};

use common::{compile_error, with};

const N3: usize = layout::n(3);

/// The notional descent stage as an independent cluster of three canopies of differing mass,
/// size and riser.
fn three_canopies() -> Value {
    let mut v = common::notional_json();
    v["model"] = json!("12dof");
    let st = &mut v["stages"][1];
    st["cluster_model"] = json!("independent");
    st["canopies"] = json!([
        {},
        {"mass_kg": 9.0, "diameter_m": 6.0, "ref_area_m2": 28.0, "riser_length_m": 9.0},
        {"mass_kg": 14.0, "riser_ea_n": 1.2e6, "riser_damping_ratio": 0.3, "delay_s": 0.2},
    ]);
    v
}

/// `three_canopies` with every external load off (aerodynamics, gravity, added mass), undamped
/// risers without torsion, the descent stage's line stretch at t = 0 after a slow release
/// with body rates.
fn free_system() -> Model {
    let mut v = three_canopies();
    common::forebody_aero_off(&mut v);
    common::canopy_loads_off(&mut v);
    for st in v["stages"].as_array_mut().unwrap() {
        st["added_mass_coeff"] = json!(0.0);
        st["riser"] = json!({"ea_n": 2.0e6, "damping_ratio": 0.0});
    }
    v["stages"][1]["canopies"][2]["riser_damping_ratio"] = json!(0.0);
    v["release"] = json!({
        "alt_m": 500.0, "speed_mps": 10.0, "flight_path_deg": 0.0,
        "p_dps": 30.0, "q_dps": 20.0, "r_dps": -15.0,
    });
    v["events"] = json!([{
        "name": "ls", "trigger": {"kind": "time", "t_s": 0.0},
        "action": {"kind": "line_stretch", "stage": "descent"},
    }]);
    v["end"] = json!({"t_max_s": 3.0, "max_canopy_swing_deg": 89.9});
    let mut model = Model::compile(&common::scenario(&v)).expect("compile");
    model.env.gravity = Gravity::Constant { g_mps2: 0.0 };
    model
}

/// Linear momentum, angular momentum about the inertial origin of the bodies, and the
/// energy audit's mechanical energy.
fn invariants(dy: &IndependentDof<N3>, mode: &Mode, y: &SVector<f64, N3>) -> [f64; 7] {
    let m = &dy.twelve.model;
    let mf = mode.forebody_mass_kg;
    let q_if = quat_from_slice(
        y[forebody::QW],
        y[forebody::QX],
        y[forebody::QY],
        y[forebody::QZ],
    );
    let r_f = Vector3::new(y[forebody::X], y[forebody::Y], y[forebody::Z]);
    let v_f = q_if * Vector3::new(y[forebody::U], y[forebody::V], y[forebody::W]);
    let w_f = Vector3::new(y[forebody::P], y[forebody::Q], y[forebody::R]);
    let mut p = v_f * mf;
    let mut h = r_f.cross(&(v_f * mf)) + q_if * m.forebody.inertia_kgm2.component_mul(&w_f);
    for (k, canopy) in dy.canopies(1).iter().enumerate() {
        let can = block_kinematics(y, k);
        let mk = canopy.mass_kg;
        p += can.velocity * mk;
        h += can.position.cross(&(can.velocity * mk))
            + can.c_ic * canopy_inertia(canopy).component_mul(&can.omega);
    }
    let e = dy.energy(mode, 0.0, y).mechanical_j;
    [p.x, p.y, p.z, h.x, h.y, h.z, e]
}

/// The descent stage attached at t = 0 with each canopy in its first phase, the forebody at
/// `mf`, no riser held slack.
fn attached_mode(mf: f64) -> Mode {
    let phase = CanopyPhase {
        phase: 0,
        t_phase_s: 0.0,
        f_start: 0.0,
        t_fill_s: 1.0,
    };
    Mode {
        forebody_mass_kg: mf,
        canopy: Some(CanopyMode {
            stage: 1,
            t_line_stretch_s: 0.0,
            phase: 0,
            t_phase_s: 0.0,
            f_start: 0.0,
            t_fill_s: 1.0,
            canopies: [phase; MAX_CANOPIES],
        }),
        roll_control: false,
        deploying: None,
        slack_risers: 0,
    }
}

#[test]
fn free_cluster_conserves_momentum_and_energy() {
    let model = free_system();
    let mf = model.release_mass_kg() - model.stages[1].mass_kg;
    let dy = IndependentDof::<N3>::new(model);
    let y_ls = dy
        .line_stretch(&Mode::at_release(&dy.twelve.model), &dy.initial_state(), 1)
        .expect("line stretch");
    // Throw each canopy its own way: sideways (the bodies whirl, the risers stay taut) and
    // along its riser (axial oscillations that slacken it now and then).
    let mut y0 = y_ls;
    for (k, dv) in [
        Vector3::new(0.3, 11.0, -2.0),
        Vector3::new(-1.0, -6.0, 4.0),
        Vector3::new(0.8, 2.0, 9.0),
    ]
    .iter()
    .enumerate()
    {
        let o = layout::offset(k) + 3;
        for i in 0..3 {
            y0[o + i] += dv[i];
        }
    }
    let mode = attached_mode(mf);
    assert_eq!(dy.live_len(&mode), N3);
    assert_eq!(dy.live_len(&Mode::at_release(&dy.twelve.model)), twelve::N);
    let method = Method::Dopri5 {
        rtol: 1e-12,
        atol: 1e-12,
        h_max: 0.01,
        h_init: 0.0,
        scale_atol: false,
    };
    let mut stepper = Stepper::new(method, 0.0, y0).expect("stepper");
    let mut rhs = |t: f64, y: &SVector<f64, N3>| dy.derivative(&mode, t, y);
    let first = invariants(&dy, &mode, &y0);
    let p0 = Vector3::new(first[0], first[1], first[2]).norm();
    let h0 = Vector3::new(first[3], first[4], first[5]).norm();
    let (mut dp, mut dh, mut de) = (0.0_f64, 0.0_f64, 0.0_f64);
    let (mut t_max, mut n_slack) = ([0.0_f64; 3], [0_usize; 3]);
    while stepper.t() < 3.0 {
        stepper.step(&mut rhs, 3.0).expect("step");
        let y = *stepper.y();
        let now = invariants(&dy, &mode, &y);
        let d = |a: usize| {
            Vector3::new(
                now[a] - first[a],
                now[a + 1] - first[a + 1],
                now[a + 2] - first[a + 2],
            )
            .norm()
        };
        dp = dp.max(d(0) / p0);
        dh = dh.max(d(3) / h0);
        de = de.max((now[6] - first[6]).abs() / first[6]);
        let obs = dy.observe(&mode, stepper.t(), &y);
        for k in 0..3 {
            t_max[k] = t_max[k].max(obs.canopy_riser_force_n[k]);
            n_slack[k] += usize::from(obs.canopy_riser_force_n[k] == 0.0);
        }
    }
    eprintln!(
        "free independent cluster: momentum {dp:.2e}, angular momentum {dh:.2e}, energy \
         {de:.2e} (of {:.1} J); peak tensions {t_max:?} N, slack samples {n_slack:?}",
        first[6]
    );
    // Each riser worked (taut, and slack at times).
    assert!(t_max.iter().all(|&t| t > 1e3), "{t_max:?}");
    assert!(n_slack.iter().all(|&n| n > 0), "{n_slack:?}");
    assert!(dp < 1e-10, "momentum drift {dp:e}");
    assert!(dh < 1e-9, "angular momentum drift {dh:e}");
    assert!(de < 1e-8, "energy drift {de:e}");
}

/// The notional flight, its descent stage an independent cluster or the composite.
fn flight(independent: bool) -> Value {
    let mut v = common::notional_json();
    v["model"] = json!("12dof");
    v["stages"][1]["count"] = json!(3);
    if independent {
        v["stages"][1]["cluster_model"] = json!("independent");
    }
    v
}

#[test]
fn flight_before_the_independent_stage_is_the_twelve_dofs_bit_for_bit() {
    let opts = SimOptions::new(common::dopri(1e-6), OutputMode::Steps);
    let a = fly(&common::scenario(&flight(false)), &opts).expect("composite");
    let b = fly(&common::scenario(&flight(true)), &opts).expect("independent");
    assert_eq!(a.status, Status::Impact);
    assert_eq!(b.status, Status::Impact);
    let t_ls = a.summary.stages[1].line_stretch_time_s;
    assert_eq!(t_ls, b.summary.stages[1].line_stretch_time_s);
    let (ra, rb) = (a.recording.unwrap(), b.recording.unwrap());
    assert_eq!((ra.n_state, rb.n_state), (twelve::N, N3));
    let n = ra.t_s.iter().take_while(|&&t| t < t_ls).count();
    assert!(n > 50, "{n} steps before the descent line stretch");
    assert_eq!(ra.t_s[..n], rb.t_s[..n], "the step sequence");
    for i in 0..n {
        let (ya, yb) = (
            &ra.states[i * twelve::N..][..twelve::N],
            &rb.states[i * N3..][..N3],
        );
        assert_eq!(ya, &yb[..twelve::N], "state at t = {}", ra.t_s[i]);
        assert!(yb[twelve::N..].iter().all(|&v| v == 0.0));
    }
    // After it the three bodies fly: their blocks are live.
    let i = n + 5;
    let after = &rb.states[i * N3..][..N3];
    assert!(rb.t_s[i] > t_ls);
    for k in 0..3 {
        let o = layout::offset(k);
        let q = &after[o + 6..o + 10];
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!(after[o] != 0.0 && (norm - 1.0).abs() < 1e-6, "canopy {k}");
    }
}

#[test]
fn state_is_sized_by_the_largest_independent_cluster() {
    for (n, want) in [(2, 39), (3, 52), (4, 65)] {
        let mut v = flight(true);
        v["stages"][1]["count"] = json!(n);
        let model = Model::compile(&common::scenario(&v)).expect("compile");
        assert_eq!(layout::n(independent_blocks(&model)), want);
        let res = fly(
            &common::scenario(&v),
            &SimOptions::new(common::dopri(1e-6), OutputMode::Interval(1.0)),
        )
        .expect("fly");
        assert_eq!(res.status, Status::Impact, "{n} canopies: {}", res.message);
        assert_eq!(res.recording.unwrap().n_state, want);
        assert_eq!(res.summary.stages[1].canopies.len(), 4);
    }
    // A composite cluster keeps the 12-DOF's state.
    let model = Model::compile(&common::scenario(&flight(false))).expect("compile");
    assert_eq!(independent_blocks(&model), 0);
}

#[test]
fn bad_input_names_its_field() {
    let v = flight(true);
    for model in ["9dof", "3dof"] {
        let w = with(v.clone(), "/model", json!(model));
        assert_eq!(compile_error(&w), "stages[1].cluster_model", "{model}");
    }
    // Not a cluster.
    let mut w = flight(true);
    w["stages"][1].as_object_mut().unwrap().remove("count");
    assert_eq!(compile_error(&w), "stages[1].cluster_model");
    // A flown deployment.
    let mut w = flight(true);
    w["stages"][1]["deployment"] = json!({"pack_cds_m2": 0.5, "lines_ea_n": 1e6});
    assert_eq!(compile_error(&w), "stages[1].cluster_model");
    // The per-canopy riser only for the independent model.
    for field in ["riser_length_m", "riser_ea_n", "riser_damping_ratio"] {
        let mut w = flight(false);
        w["stages"][1]["canopies"] = json!([{}, {field: 0.5}, {}]);
        assert_eq!(compile_error(&w), format!("stages[1].canopies[1].{field}"));
        let mut w = flight(true);
        w["stages"][1]["canopies"] = json!([{}, {field: -1.0}, {}]);
        let got = compile_error(&w);
        assert!(got.starts_with("stages[1].canopies[1]."), "{field}: {got}");
    }
    let mut w = flight(true);
    w["stages"][1]["cluster_model"] = json!("separate");
    let e = ScenarioConfig::from_json(&w.to_string())
        .unwrap_err()
        .to_string();
    assert!(e.contains("stages[1].cluster_model"), "{e}");
}

/// Each riser's slack (`Dynamics::riser_slack_m`) is exactly 0 at line stretch (the rounding
/// of d, a difference of positions hundreds of metres from the origin, does not count), the
/// stretch where stretched; a riser held slack (`Mode::slack_risers`) pulls nothing, and only
/// its own canopy's tension changes.
#[test]
fn a_held_slack_riser_pulls_nothing() {
    let model = free_system();
    let mf = model.release_mass_kg() - model.stages[1].mass_kg;
    let dy = IndependentDof::<N3>::new(model);
    let mut y = dy
        .line_stretch(&Mode::at_release(&dy.twelve.model), &dy.initial_state(), 1)
        .expect("line stretch");
    let mode = attached_mode(mf);
    let mut slack = [f64::NAN; MAX_CANOPIES];
    assert_eq!(dy.riser_slack_m(&mode, &y, &mut slack), 3);
    assert_eq!(slack[..3], [0.0; 3], "at line stretch");
    // Canopy 1 moved 5 cm further away along its riser, canopy 2 2 cm closer.
    for (k, along) in [(1, 0.05), (2, -0.02)] {
        let can = block_kinematics(&y, k);
        let u = can.c_ic * -Vector3::x();
        for i in 0..3 {
            y[layout::offset(k) + i] += along * u[i];
        }
    }
    assert_eq!(dy.riser_slack_m(&mode, &y, &mut slack), 3);
    assert!(
        (slack[1] + 0.05).abs() < 1e-6 && (slack[2] - 0.02).abs() < 1e-6,
        "{slack:?}"
    );
    let free = dy.derivative_with_loads(&mode, 0.0, &y).1;
    assert!(
        free.canopy_riser_force_n[1] > 1e3,
        "{:?}",
        free.canopy_riser_force_n
    );
    let held = Mode {
        slack_risers: 0b010,
        ..mode
    };
    assert!(held.riser_held_slack(1) && !held.riser_held_slack(0));
    let loads = dy.derivative_with_loads(&held, 0.0, &y).1;
    assert_eq!(loads.canopy_riser_force_n[1], 0.0);
    for k in [0, 2] {
        assert_eq!(
            loads.canopy_riser_force_n[k], free.canopy_riser_force_n[k],
            "canopy {k}"
        );
    }
}

/// Canopy 2 lags 0.2 s on a slack riser and then snaps it taut, where its tension jumps to
/// c d_dot. Located between steps (`Crossing::RiserTaut`), the jump is never stepped across,
/// so the flight converges as the tolerance tightens; stepping across it, the step size
/// underflowed from rtol 1e-12 (with an absolute floor of 1e-3 of it).
#[test]
fn a_slack_riser_snapping_taut_converges_under_tolerance() {
    let cfg = common::scenario(&three_canopies());
    let speeds: Vec<f64> = [1e-9, 1e-10, 1e-11, 1e-12, 1e-13]
        .iter()
        .map(|&rtol| {
            let r = common::fly_with(&cfg, common::dopri(rtol), OutputMode::None);
            assert_eq!(r.status, Status::Impact, "rtol {rtol}: {}", r.message);
            r.summary.impact_speed_mps
        })
        .collect();
    let tightest = speeds[4];
    for (i, v) in speeds[..4].iter().enumerate() {
        assert!(common::rel(*v, tightest) < 1e-10, "{speeds:?} ({i})");
    }
    assert!(common::rel(speeds[3], tightest) < 1e-11, "{speeds:?}");
}

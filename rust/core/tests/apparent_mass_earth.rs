//! The apparent-mass tensor (`stages[k].apparent_mass`, docs/model.md §12.2) on a rotating
//! Earth, whose air turns with it, and in wind: an isotropic tensor is the scalar added mass
//! term for term; the rotating frame's (Jacobi) energy with the air's is conserved with every
//! aerodynamic load off, on a small fast-turning sphere where the frame's terms are large; the
//! notional 12-DOF with the tensor sees the same Earth as without it; and the energy audit with
//! the tensor in a sheared wind.

use crate::common;
use common::figures;

use chutesim_core::dynamics::apparent_mass::{apparent_terms, density_rate, fraction_rate};
use chutesim_core::dynamics::twelve::TwelveDof;
use chutesim_core::dynamics::{Dynamics, EnergyBudget, Mode, Staging};
use chutesim_core::mission::{Status, Summary};
use chutesim_core::model::{CanopyNormalForce, Model};
use chutesim_core::physics::frames::quat_from_slice;
use chutesim_core::physics::sounding::Sounding;
use chutesim_core::state::{twelve, State12};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde_json::{json, Value};

const STAGE: usize = 1;
/// The small sphere's rotation rate, rad/s.
const ROTATION_RPS: f64 = 0.05;

/// The notional 12-DOF on the given Earth at `lat_deg`, the descent canopy with `apparent`
/// (or the scalar added mass `scalar`).
fn scenario(earth: Value, lat_deg: f64, apparent: Option<[f64; 3]>, scalar: f64) -> Value {
    let mut v = common::notional_json();
    v["model"] = json!("12dof");
    v["environment"]["earth"] = earth;
    v["release"]["lat_deg"] = json!(lat_deg);
    v["release"]["lon_deg"] = json!(10.0);
    let s = &mut v["stages"][STAGE];
    s["added_mass_coeff"] = json!(scalar);
    if let Some([a, n, r]) = apparent {
        s["apparent_mass"] = json!({"axial_coeff": a, "normal_coeff": n, "rotational_coeff": r});
    }
    v
}

/// Air of constant density (a sounding of constant temperature and pressure: the tensor
/// does not change along the path).
fn constant_density(m: &mut Model) {
    let levels = vec![-1000.0, 20_000.0];
    m.env.sounding =
        Some(Sounding::new("s", levels, vec![288.15; 2], vec![9.0e4; 2], 5e3).unwrap());
}

/// The descent canopy stretched behind the released forebody, then swung, turned off the
/// riser and given rates.
fn swung(dy: &TwelveDof) -> State12 {
    let y = dy.initial_state();
    let mut y = dy
        .line_stretch(&Mode::at_release(&dy.model), &y, STAGE)
        .unwrap();
    y[twelve::X] += 0.3;
    y[twelve::Z] -= 0.2;
    y[twelve::VX] += 2.0;
    y[twelve::VY] -= 1.5;
    let q = quat_from_slice(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ])
        * UnitQuaternion::from_euler_angles(0.3, 0.2, -0.1);
    y[twelve::QW] = q.w;
    y[twelve::QX] = q.i;
    y[twelve::QY] = q.j;
    y[twelve::QZ] = q.k;
    y[twelve::P] = 0.8;
    y[twelve::Q] = -1.5;
    y[twelve::R] = 2.0;
    y
}

/// The compiled model's aerodynamic loads off (the forebody's, the descent canopy's forces)
/// with undamped riser and torsion: what is left is inertia, the tensor and the riser spring.
fn loads_off(m: &mut Model) {
    common::compiled_forebody_aero_off(m);
    let st = &mut m.stages[STAGE];
    st.ct = st.ct.scaled(0.0);
    st.normal_force = CanopyNormalForce::Axisymmetric {
        cn_alpha_per_rad: 0.0,
    };
    st.riser_damping_ratio = 0.0;
    st.torsion_damping = 0.0;
}

/// An isotropic tensor (k, k, 0) at a constant fraction in air of constant density is the
/// scalar added mass k: the rotating Earth's terms of the two agree (the air parcel's
/// acceleration on the added mass, the Coriolis of the air it carries), in wind, at every
/// component of the derivative.
#[test]
fn an_isotropic_tensor_is_the_scalar_added_mass_on_the_rotating_earth() {
    let k = 0.8;
    for (earth, lat) in [
        (json!({"kind": "flat"}), 0.0),
        (json!({"kind": "wgs84"}), 45.0),
        (
            json!({"kind": "spherical", "radius_m": 2.0e4, "rotation_rps": 0.02}),
            30.0,
        ),
    ] {
        let model = |apparent, scalar| {
            let mut v = scenario(earth.clone(), lat, apparent, scalar);
            v["environment"]["wind"] = json!({"alt_m": [0.0, 3000.0, 6000.0],
                "north_mps": [2.0, -6.0, 8.0], "east_mps": [-3.0, 9.0, 12.0]});
            let mut m = Model::compile(&common::scenario(&v)).unwrap();
            constant_density(&mut m);
            TwelveDof::new(m)
        };
        let tensor = model(Some([k, k, 0.0]), 0.0);
        let scalar = model(None, k);
        let mode = common::attached(&tensor.model, STAGE, 1.0, 1.0);
        let y = swung(&tensor);
        let (a, b) = (
            tensor.derivative(&mode, 2.0, &y),
            scalar.derivative(&mode, 2.0, &y),
        );
        let scale = b.abs().max();
        let err = (a - b).abs().max() / scale;
        // The audit's terms too: the energy, its sources (the Coriolis force on the air the
        // canopy carries, the reference wind's turn) and the air's momentum, p = q - (M + A) W
        // at a probe W.
        let (ea, eb) = (tensor.energy(&mode, 2.0, &y), scalar.energy(&mode, 2.0, &y));
        let e_err = (ea.mechanical_j - eb.mechanical_j).abs() / eb.mechanical_j.abs();
        let s_err = (ea.source_w - eb.source_w).abs() / eb.source_w.abs().max(1.0);
        let probe = Vector3::new(1.0, 2.0, 3.0);
        let p = |a: &chutesim_core::dynamics::AirExchange| {
            a.momentum_ned - (Matrix3::identity() * a.mass_kg + a.apparent_ned) * probe
        };
        let p_err = (p(&ea.air) - p(&eb.air)).norm() / p(&eb.air).norm();
        println!(
            "{earth}: isotropic tensor - scalar added mass, derivative {err:.2e} of {scale:.3e}, \
             energy {e_err:.2e}, sources {s_err:.2e} of {:.3e} W, air momentum {p_err:.2e}",
            eb.source_w
        );
        assert!(err < 1e-12, "{earth}: {err}");
        assert!(e_err < 1e-12 && s_err < 1e-9 && p_err < 1e-12, "{earth}");
    }
}

/// Every aerodynamic load off, undamped riser and torsion: the energy the audit counts
/// (the rotating frame's Jacobi integral, with the air's (w.A w + omega_r.A_r omega_r) / 2)
/// is constant while the tensor is, and falls by the growth's share while it grows, on a
/// 20 km sphere turning at 0.05 rad/s, at 80 deg N (centripetal 8.7 m/s^2: the frame's terms
/// large), released at 40 m/s.
#[test]
fn apparent_mass_energy_is_conserved_in_the_rotating_frame() {
    let earth = json!({"kind": "spherical", "radius_m": 2.0e4, "mu_m3_s2": 3.9e9,
        "rotation_rps": ROTATION_RPS});
    let mut v = scenario(earth, 80.0, Some([1.0, 0.5, 0.2]), 0.0);
    v["release"]["alt_m"] = json!(3000.0);
    v["release"]["mach"] = Value::Null;
    v["release"]["speed_mps"] = json!(40.0);
    let mut m = Model::compile(&common::scenario(&v)).unwrap();
    constant_density(&mut m);
    loads_off(&mut m);
    m.stages[STAGE].torsion_stiffness = 0.0;
    let dy = TwelveDof::new(m);
    let mut checks = Vec::new();
    // The constant tensor's residual is the integration's (1e-10; the rates relative to
    // the Earth's air taken as the inertial ones in the tensor's angular momentum would
    // make it 1.4e-8, the air parcel's acceleration left out 1.7e-2); the growing tensor's is
    // the trapezoid on the growth's power (1e-7, as on the flat Earth).
    for (f0, fill_s, tol) in [(1.0, 1.0, 2e-9), (0.3, 0.5, 1e-6)] {
        let mode = common::attached(&dy.model, STAGE, f0, fill_s);
        let mut y = swung(&dy);
        let (mut t, h) = (0.0, 2e-5);
        let e0 = dy.energy(&mode, t, &y).mechanical_j;
        let (mut lost, mut p_prev) = (0.0, -growth_power(&dy, &mode, t, &y));
        let mut scale: f64 = 0.0;
        while t < 0.4 {
            y = rk4(&dy, &mode, t, &y, h);
            t += h;
            let p = -growth_power(&dy, &mode, t, &y);
            lost += 0.5 * (p + p_prev) * h;
            p_prev = p;
            scale = scale.max(relative_kinetic(&dy, &mode, &y));
        }
        let e1 = dy.energy(&mode, t, &y).mechanical_j;
        let rel = (e1 - e0 + lost) / scale;
        println!(
            "f0 = {f0}: Jacobi energy {e0:.6} -> {e1:.6} J, growth took {lost:.6} J, residual \
             {rel:.2e} of the kinetic energy relative to the Earth {scale:.4e} J"
        );
        checks.push(figures::abs_at_most(
            &format!("energy residual, fraction from {f0}"),
            rel,
            tol,
            "",
        ));
        assert!(rel.abs() < tol, "f0 = {f0}: residual {rel}");
        if f0 < 1.0 {
            assert!(lost > 1e-3 * scale, "the fill takes energy out: {lost} J");
        }
    }
    figures::record(
        "apparent_mass_earth.jacobi",
        &checks,
        &json!({"rotation_rps": ROTATION_RPS}),
    );
}

fn rk4(dy: &TwelveDof, mode: &Mode, t: f64, y: &State12, h: f64) -> State12 {
    let k1 = dy.derivative(mode, t, y);
    let k2 = dy.derivative(mode, t + h / 2.0, &(y + k1 * (h / 2.0)));
    let k3 = dy.derivative(mode, t + h / 2.0, &(y + k2 * (h / 2.0)));
    let k4 = dy.derivative(mode, t + h, &(y + k3 * h));
    y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// The canopy's and the forebody's translational kinetic energy relative to the turning
/// Earth, J (the scale of the residual).
fn relative_kinetic(dy: &TwelveDof, mode: &Mode, y: &State12) -> f64 {
    use chutesim_core::state::forebody;
    let e = dy.model.env.rotating().unwrap();
    let speed2 = |r: Vector3<f64>, v: Vector3<f64>| (v - e.frame_velocity(&r)).norm_squared();
    let r_c = Vector3::new(y[twelve::X], y[twelve::Y], y[twelve::Z]);
    let v_c = Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]);
    let q_f = quat_from_slice(
        y[forebody::QW],
        y[forebody::QX],
        y[forebody::QY],
        y[forebody::QZ],
    );
    let r_f = Vector3::new(y[forebody::X], y[forebody::Y], y[forebody::Z]);
    let v_f = q_f * Vector3::new(y[forebody::U], y[forebody::V], y[forebody::W]);
    0.5 * dy.model.stages[STAGE].mass_kg * speed2(r_c, v_c)
        + 0.5 * mode.forebody_mass_kg * speed2(r_f, v_f)
}

/// -(w.A' w + omega_r.A_r' omega_r) / 2 at (t, y), relative to the turning air.
fn growth_power(dy: &TwelveDof, mode: &Mode, t: f64, y: &State12) -> f64 {
    use chutesim_core::dynamics::apparent_mass::growth_power;
    let m = &dy.model;
    let e = m.env.rotating().unwrap();
    let cm = mode.canopy.unwrap();
    let st = &m.stages[STAGE];
    let q = quat_from_slice(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ]);
    let r = Vector3::new(y[twelve::X], y[twelve::Y], y[twelve::Z]);
    let v = Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]) - e.frame_velocity(&r);
    let w = q.inverse() * v;
    let omega = Vector3::new(y[twelve::P], y[twelve::Q], y[twelve::R]) - q.inverse() * e.omega;
    let alt = m.env.alt_agl_m(&r);
    let climb = -e.local(&r).c_in.column(2).dot(&v);
    let rho = m.env.air(alt).density_kg_m3;
    let rho_rate = density_rate(|h| m.env.air(h), alt, climb);
    let am = st.apparent_mass.as_ref().unwrap();
    let f = cm.fraction(st, t);
    let ap = apparent_terms(st, am, rho, rho_rate, f, fraction_rate(&cm, st, t));
    growth_power(&ap, &w, &omega)
}

fn fly(v: &Value) -> Summary {
    let res = common::fly_interval(&common::scenario(v), common::dopri(1e-8), 0.5);
    assert_eq!(res.status, Status::Impact, "{}", res.message);
    res.summary
}

/// The notional 12-DOF with the descent canopy's tensor flown on a round Earth (WGS-84's
/// radius and gravity, a sphere) still and turning, at the equator and near the pole: the
/// rotation's (Coriolis and centrifugal) effect on the impact point, time and speed is the
/// one it has on the same flight without the tensor, and the audit passes.
#[test]
fn the_tensor_sees_the_same_rotating_earth() {
    let tensor = Some([1.0, 0.5, 0.1]);
    let mut checks = Vec::new();
    let mut data = Vec::new();
    for lat in [0.0, 89.0] {
        let effect = |apparent: Option<[f64; 3]>| {
            let sphere = |rps: f64| json!({"kind": "spherical", "rotation_rps": rps});
            let still = fly(&scenario(sphere(0.0), lat, apparent, 0.0));
            let turning = fly(&scenario(sphere(7.292_115e-5), lat, apparent, 0.0));
            assert!(
                turning.energy_rise < 1e-6,
                "lat {lat}: {}",
                turning.energy_rise
            );
            [
                turning.impact_downrange_m - still.impact_downrange_m,
                turning.impact_crossrange_m - still.impact_crossrange_m,
                turning.impact_time_s - still.impact_time_s,
                turning.impact_speed_mps - still.impact_speed_mps,
            ]
        };
        let (with, without) = (effect(tensor), effect(None));
        println!(
            "lat {lat}: the rotation's effect with the tensor {with:.4?}, without {without:.4?}"
        );
        for (k, what) in ["downrange", "crossrange", "impact time", "impact speed"]
            .iter()
            .enumerate()
        {
            let tol = 0.1 * without[k].abs() + [0.02, 0.02, 1e-3, 1e-3][k];
            let d = with[k] - without[k];
            checks.push(figures::abs_at_most(
                &format!("lat {lat}: {what}, (with - without the tensor) of the rotation's effect"),
                d,
                tol,
                ["m", "m", "s", "m/s"][k],
            ));
            assert!(d.abs() < tol, "lat {lat}: {what}: {with:?} vs {without:?}");
        }
        data.push(json!({"lat_deg": lat, "with_tensor": with, "without": without}));
    }
    figures::record(
        "apparent_mass_earth.frame",
        &checks,
        &json!({"cases": data}),
    );
}

/// The notional 12-DOF with every aerodynamic load off (the forebody's tables, both
/// canopies' tangential and normal forces scaled to zero) but the descent canopy's tensor,
/// released at 3 km into a strongly sheared wind.
fn loads_off_in_shear(earth: Value, apparent: Option<[f64; 3]>) -> Value {
    let mut v = scenario(earth, 30.0, apparent, 0.0);
    v["release"]["alt_m"] = json!(3000.0);
    v["release"]["mach"] = Value::Null;
    v["release"]["speed_mps"] = json!(60.0);
    common::forebody_aero_off(&mut v);
    v["forebody"]["aero"]["cnr_per_rad"] = json!(0.0);
    for s in v["stages"].as_array_mut().unwrap() {
        s["ct_scale"] = json!(0.0);
        s["torsion_damping_nms_per_rad"] = json!(0.0);
    }
    v["stages"][0]["normal_force"] = json!({"kind": "lifting", "cn_alpha_per_rad": 0.0,
        "trim_alpha_deg": 30.0, "cy_beta_per_rad": 0.0});
    v["stages"][STAGE]["normal_force"] = json!({"kind": "axisymmetric", "cn_alpha_per_rad": 0.0});
    v["environment"]["wind"] = json!({"alt_m": [0.0, 1000.0, 2000.0, 3000.0, 4000.0],
        "north_mps": [0.0, 15.0, -10.0, 25.0, 5.0], "east_mps": [0.0, -20.0, 10.0, 5.0, 30.0]});
    v
}

/// The energy audit of whole flights with the tensor in a sheared wind, every other
/// aerodynamic load off (the tensor then the only load that sees the local air, the canopy
/// free to swing to the swing limit), on the flat and the WGS-84 Earth: the rise the audit
/// finds is the trapezoid's on its sources, below 1e-8 of its scale (without the tensor it
/// has no source and finds none).
#[test]
fn the_audit_with_the_tensor_in_a_sheared_wind() {
    let mut checks = Vec::new();
    for earth in [json!({"kind": "flat"}), json!({"kind": "wgs84"})] {
        for apparent in [None, Some([1.0, 0.5, 0.1])] {
            let v = loads_off_in_shear(earth.clone(), apparent);
            let res = common::fly_interval(&common::scenario(&v), common::dopri(1e-10), 0.5);
            let rise = res.summary.energy_rise;
            println!(
                "{earth} tensor {apparent:?}: {:?}, energy rise {rise:.3e}",
                res.status
            );
            assert_ne!(res.status, Status::EnergyGain, "{}", res.message);
            assert!(rise < 1e-8, "{earth} {apparent:?}: {rise}");
            if apparent.is_some() {
                let name = format!(
                    "energy rise with the tensor, {}",
                    earth["kind"].as_str().unwrap()
                );
                checks.push(figures::at_most(&name, rise, 1e-8, ""));
            }
        }
    }
    figures::record("apparent_mass_earth.shear_flights", &checks, &json!({}));
}

/// The audit's budget with the tensor in a linear wind shear, exactly, with every other
/// load off (gravity, the aerodynamic forces and moments, the riser's and the torsion's
/// dampers) in air of constant density: the audit's energy (the tensor's kinetic energy
/// counted against the reference air, the wind at the forebody) changes by the moving
/// reference air's work -p . dW_ref/dt (what the audit integrates from `air_exchange`) and
/// the power the tensor's turn gains against the wind difference between the bodies
/// (`apparent_mass::wind_difference_power`, which the audit counts where positive); without
/// that term the budget misses by the measured `missing_j`.
#[test]
fn the_tensor_budget_closes_in_a_sheared_wind() {
    use chutesim_core::dynamics::apparent_mass::wind_difference_power;
    use chutesim_core::physics::atmosphere::Gravity;
    let shear = 0.1;
    let mut v = scenario(json!({"kind": "flat"}), 0.0, Some([1.0, 0.5, 0.2]), 0.0);
    v["environment"]["wind"] = json!({"alt_m": [2000.0, 4000.0],
        "north_mps": [-100.0, 100.0], "east_mps": [50.0, -50.0]});
    v["release"]["alt_m"] = json!(3000.0);
    v["release"]["mach"] = Value::Null;
    v["release"]["speed_mps"] = json!(60.0);
    let mut m = Model::compile(&common::scenario(&v)).unwrap();
    constant_density(&mut m);
    m.env.gravity = Gravity::Constant { g_mps2: 0.0 };
    loads_off(&mut m);
    let dy = TwelveDof::new(m);
    let mode = common::attached(&dy.model, STAGE, 1.0, 1.0);
    let mut y = swung(&dy);
    // The budget's two powers at (t, y).
    let powers = |t: f64, y: &State12| -> (f64, f64) {
        let m = &dy.model;
        let air = dy.air_exchange(&mode, t, y);
        let w_ref = m.env.wind_ned(air.alt_m);
        let p = air.momentum_ned
            - (nalgebra::Matrix3::identity() * air.mass_kg + air.apparent_ned) * w_ref;
        let w_dot = Vector3::new(shear, -0.5 * shear, 0.0) * air.climb_mps;
        let q = quat_from_slice(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ]);
        let r = Vector3::new(y[twelve::X], y[twelve::Y], y[twelve::Z]);
        let omega = Vector3::new(y[twelve::P], y[twelve::Q], y[twelve::R]);
        let st = &m.stages[STAGE];
        let rho = m.env.air(-r.z).density_kg_m3;
        let ap = apparent_terms(st, st.apparent_mass.as_ref().unwrap(), rho, 0.0, 1.0, 0.0);
        let dw = q.inverse() * (m.env.wind_ned(-r.z) - w_ref);
        (-p.dot(&w_dot), wind_difference_power(&ap, &dw, &omega))
    };
    let (mut t, h) = (0.0, 2e-5);
    let e0 = dy.energy(&mode, t, &y).mechanical_j;
    let (mut air_work, mut turn_work) = (0.0, 0.0);
    let mut prev = powers(t, &y);
    while t < 0.4 {
        y = rk4(&dy, &mode, t, &y, h);
        t += h;
        let now = powers(t, &y);
        air_work += 0.5 * (now.0 + prev.0) * h;
        turn_work += 0.5 * (now.1 + prev.1) * h;
        prev = now;
    }
    let e1 = dy.energy(&mode, t, &y).mechanical_j;
    let rel = (e1 - e0 - air_work - turn_work) / e0;
    println!(
        "E {e0:.6} -> {e1:.6} J, air work {air_work:.6} J, the tensor's turn {turn_work:.6} J, \
         residual {rel:.2e} (without the turn's term {:.2e})",
        (e1 - e0 - air_work) / e0
    );
    figures::record(
        "apparent_mass_earth.shear_budget",
        &[figures::abs_at_most(
            "energy budget residual",
            rel,
            1e-9,
            "",
        )],
        &json!({"e0_j": e0, "e1_j": e1, "air_work_j": air_work, "missing_j": turn_work}),
    );
    assert!(rel.abs() < 1e-9, "residual {rel}");
    assert!(
        turn_work.abs() > 1e-8 * e0,
        "the term matters: {turn_work} J"
    );
}

//! The 12-DOF canopy as an aerodynamic body (`stages[k].aero_moment`, `apparent_mass`;
//! docs/model.md §12.1-§12.3): its weathercock pendulum against the closed-form
//! linearisation of the same equations (docs/validation.md §8), and the energy of the
//! apparent-mass tensor with every external load off.

use crate::common;
use common::figures;

use chutesim_core::dynamics::twelve::{canopy_inertia, TwelveDof};
use chutesim_core::dynamics::{Dynamics, EnergyBudget, Mode, Staging};
use chutesim_core::model::Model;
use chutesim_core::physics::atmosphere::Gravity;
use chutesim_core::physics::frames::quat_from_slice;
use chutesim_core::state::{forebody, twelve, State12};
use nalgebra::{UnitQuaternion, Vector3};
use serde_json::{json, Value};

/// The descent stage (index 1) of the notional case.
const STAGE: usize = 1;
const SPEED_MPS: f64 = 40.0;
/// The moment table's slope at alpha = 0: -0.02 at 10 deg.
const CM: [f64; 4] = [0.0, -0.02, -0.05, 0.0];
const ALPHA_DEG: [f64; 4] = [0.0, 10.0, 30.0, 180.0];

/// The notional 12-DOF with the descent canopy's forces off (CT = CN = 0: nothing but its
/// moment acts on it) and the given moment and tensor.
fn scenario(cmq: f64, apparent: Option<[f64; 3]>) -> Value {
    let mut v = common::notional_json();
    v["model"] = json!("12dof");
    let s = &mut v["stages"][STAGE];
    let n = s["ct"].as_array().unwrap().len();
    s["ct"] = json!(vec![0.0; n]);
    s["normal_force"] = json!({"kind": "axisymmetric", "cn_alpha_per_rad": 0.0});
    s["aero_moment"] = json!({"alpha_deg": ALPHA_DEG, "cm": CM, "cmq_per_rad": cmq});
    if let Some([a, n, r]) = apparent {
        s["apparent_mass"] = json!({"axial_coeff": a, "normal_coeff": n, "rotational_coeff": r});
    }
    v
}

/// The compiled model with gravity and the forebody's aerodynamics off.
fn model(v: &Value) -> Model {
    let mut m = Model::compile(&common::scenario(v)).unwrap();
    common::compiled_forebody_aero_off(&mut m);
    m.env.gravity = Gravity::Constant { g_mps2: 0.0 };
    m
}

/// The forebody flying along x_F at SPEED_MPS, the canopy stretched behind it and pitched by
/// `alpha0` about y_C (the riser acts at the canopy CM: no moment of its own).
fn start(dy: &TwelveDof, alpha0: f64, rates: Vector3<f64>) -> State12 {
    let mut y = dy.initial_state();
    y[forebody::U] = SPEED_MPS;
    y[forebody::V] = 0.0;
    y[forebody::W] = 0.0;
    for i in [forebody::P, forebody::Q, forebody::R] {
        y[i] = 0.0;
    }
    let mut y = dy
        .line_stretch(&Mode::at_release(&dy.model), &y, STAGE)
        .unwrap();
    let q = quat_from_slice(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ])
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), alpha0);
    y[twelve::QW] = q.w;
    y[twelve::QX] = q.i;
    y[twelve::QY] = q.j;
    y[twelve::QZ] = q.k;
    y[twelve::P] = rates.x;
    y[twelve::Q] = rates.y;
    y[twelve::R] = rates.z;
    y
}

fn rk4(dy: &TwelveDof, mode: &Mode, t: f64, y: &State12, h: f64) -> State12 {
    let k1 = dy.derivative(mode, t, y);
    let k2 = dy.derivative(mode, t + h / 2.0, &(y + k1 * (h / 2.0)));
    let k3 = dy.derivative(mode, t + h / 2.0, &(y + k2 * (h / 2.0)));
    let k4 = dy.derivative(mode, t + h, &(y + k3 * h));
    y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// The canopy's angle of attack in its pitch plane, atan2(w, u) in C axes.
fn alpha(y: &State12) -> f64 {
    let q = quat_from_slice(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ]);
    let v = q.inverse() * Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]);
    v.z.atan2(v.x)
}

/// The closed form: alpha'' - (c / I) alpha' - kappa K / I alpha = 0 with
/// K = Cm_alpha q S0 D0 + (m33 - m11) u^2, c = Cmq q S0 D0^2 / (2u),
/// kappa = (m_P + m11) / (m_P + m33), I = I_t + A_55 (docs/validation.md §8).
fn closed_form(m: &Model, apparent: Option<[f64; 3]>, cmq: f64) -> (f64, f64) {
    let st = &m.stages[STAGE];
    let rho = m.env.air(-m.release.position_m.z).density_kg_m3;
    let q = 0.5 * rho * SPEED_MPS * SPEED_MPS;
    let qsd = q * st.ref_area_m2 * st.diameter_m;
    let cm_alpha = CM[1] / ALPHA_DEG[1].to_radians();
    let (mut k, c) = (
        cm_alpha * qsd,
        cmq * qsd * st.diameter_m / (2.0 * SPEED_MPS),
    );
    let mut inertia = canopy_inertia(st).y;
    let mut kappa = 1.0;
    if let Some([ka, kn, kr]) = apparent {
        let dp = 0.7 * st.diameter_m;
        let rho_v = rho * std::f64::consts::FRAC_PI_6 * dp.powi(3);
        let (m11, m33) = (ka * rho_v, kn * rho_v);
        k += (m33 - m11) * SPEED_MPS * SPEED_MPS;
        kappa = (st.mass_kg + m11) / (st.mass_kg + m33);
        inertia += kr * rho_v * dp * dp / 4.0;
    }
    let wn = (-kappa * k / inertia).sqrt();
    let zeta = -c / (2.0 * inertia * wn);
    (
        2.0 * std::f64::consts::PI / (wn * (1.0 - zeta * zeta).sqrt()),
        zeta,
    )
}

/// The damped period (mean of the up-crossings' spacing) and the damping ratio from the
/// logarithmic decrement of the peaks over the recorded cycles.
fn fit(t: &[f64], a: &[f64]) -> (f64, f64) {
    let mut ups = Vec::new();
    let mut peaks = Vec::new();
    for i in 1..a.len() - 1 {
        if a[i - 1] < 0.0 && a[i] >= 0.0 {
            ups.push(t[i - 1] + (t[i] - t[i - 1]) * -a[i - 1] / (a[i] - a[i - 1]));
        }
        if a[i] > a[i - 1] && a[i] >= a[i + 1] {
            // The parabola through the three samples.
            let (y0, y1, y2) = (a[i - 1], a[i], a[i + 1]);
            let s = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2);
            peaks.push(y1 - 0.25 * (y0 - y2) * s);
        }
    }
    let n = ups.len() - 1;
    let period = (ups[n] - ups[0]) / n as f64;
    let cycles = peaks.len() - 1;
    let delta = (peaks[0] / peaks[cycles]).ln() / cycles as f64;
    let zeta = delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt();
    (period, zeta)
}

/// Flies the pendulum for `cycles` closed-form periods and fits it.
fn pendulum(cmq: f64, apparent: Option<[f64; 3]>) -> ((f64, f64), (f64, f64)) {
    let m = model(&scenario(cmq, apparent));
    let want = closed_form(&m, apparent, cmq);
    let dy = TwelveDof::with_confluence_fraction(m, 0.0);
    let mode = common::attached(&dy.model, STAGE, 1.0, 1.0);
    let mut y = start(&dy, 0.5f64.to_radians(), Vector3::zeros());
    let h = want.0 / 2000.0;
    let (mut ts, mut a) = (vec![0.0], vec![alpha(&y)]);
    let mut t = 0.0;
    while t < 6.0 * want.0 {
        y = rk4(&dy, &mode, t, &y, h);
        t += h;
        ts.push(t);
        a.push(alpha(&y));
    }
    (fit(&ts, &a), want)
}

fn check(case: &str, label: &str, cmq: f64, apparent: Option<[f64; 3]>) {
    let ((period, zeta), (period_cf, zeta_cf)) = pendulum(cmq, apparent);
    let (e_t, e_z) = (period / period_cf - 1.0, zeta / zeta_cf - 1.0);
    figures::record(
        case,
        &[
            figures::abs_at_most("damped period error", e_t, 0.01, ""),
            figures::abs_at_most("damping ratio error", e_z, 0.01, ""),
        ],
        &json!({
            "label": label, "cmq_per_rad": cmq, "apparent": apparent,
            "period_s": period, "period_closed_form_s": period_cf,
            "zeta": zeta, "zeta_closed_form": zeta_cf,
        }),
    );
    println!(
        "{label}: period {period:.5} s (closed form {period_cf:.5} s, {:+.3} %), damping \
         ratio {zeta:.5} ({zeta_cf:.5}, {:+.3} %)",
        100.0 * e_t,
        100.0 * e_z
    );
    assert!(e_t.abs() < 0.01, "{label}: period {period} vs {period_cf}");
    assert!(
        e_z.abs() < 0.01,
        "{label}: damping ratio {zeta} vs {zeta_cf}"
    );
}

#[test]
fn weathercock_pendulum_matches_its_linearisation() {
    check("canopy_pendulum.moment", "moment only", -0.05, None);
}

#[test]
fn weathercock_pendulum_with_the_apparent_mass_tensor_matches_its_linearisation() {
    // Munk's moment (m11 > m33: restoring), the lateral coupling kappa and the apparent
    // inertia all enter.
    check(
        "canopy_pendulum.tensor",
        "moment and tensor",
        -0.05,
        Some([1.0, 0.5, 0.1]),
    );
}

/// The energy with every external load off (the canopy's moment table and damping zero):
/// constant with a constant tensor; with a growing one it falls by exactly the growth's
/// (w.A' w + omega.A_r' omega) / 2, which the audit's terms integrate.
#[test]
fn apparent_mass_energy_with_aerodynamics_off() {
    let mut v = scenario(0.0, Some([1.0, 0.5, 0.2]));
    v["stages"][STAGE]["aero_moment"] = Value::Null;
    let mut m = model(&v);
    // The riser's and the torsion's dampers off too: nothing but the tensor's growth may
    // take energy out.
    m.stages[STAGE].riser_damping_ratio = 0.0;
    m.stages[STAGE].torsion_damping = 0.0;
    let dy = TwelveDof::with_confluence_fraction(m, 0.5);
    for (f0, fill_s) in [(1.0, 1.0), (0.3, 0.5)] {
        let mode = common::attached(&dy.model, STAGE, f0, fill_s);
        let mut y = start(&dy, 0.2, Vector3::new(0.8, -1.5, 2.0));
        let (mut t, h) = (0.0, 2e-5);
        let e0 = dy.energy(&mode, t, &y).mechanical_j;
        let mut lost = 0.0;
        let mut p_prev = -growth_power(&dy, &mode, t, &y);
        while t < 0.4 {
            y = rk4(&dy, &mode, t, &y, h);
            t += h;
            let p = -growth_power(&dy, &mode, t, &y);
            lost += 0.5 * (p + p_prev) * h;
            p_prev = p;
        }
        let e1 = dy.energy(&mode, t, &y).mechanical_j;
        let rel = (e1 - e0 + lost) / e0;
        println!("f0 = {f0}: E {e0:.6} -> {e1:.6} J, growth took {lost:.6} J, residual {rel:.2e}");
        figures::record(
            &format!(
                "canopy_pendulum.energy_{}",
                if f0 < 1.0 { "filling" } else { "full" }
            ),
            &[figures::abs_at_most("energy residual", rel, 1e-6, "")],
            &json!({"f0": f0, "fill_s": fill_s, "e0_j": e0, "e1_j": e1, "growth_j": lost}),
        );
        assert!(rel.abs() < 1e-6, "f0 = {f0}: residual {rel}");
        if f0 < 1.0 {
            assert!(lost > 1e-3 * e0, "the fill takes energy out: {lost} J");
        } else {
            // Only the density changes along the canopy's small climb.
            assert!(lost.abs() < 1e-4 * e0, "{lost} J");
        }
    }
}

/// -(w.A' w + omega.A_r' omega) / 2 at (t, y): what the audit's `source_w` counts where it
/// is positive.
fn growth_power(dy: &TwelveDof, mode: &Mode, t: f64, y: &State12) -> f64 {
    use chutesim_core::dynamics::apparent_mass::{apparent_terms, fraction_rate, growth_power};
    let cm = mode.canopy.unwrap();
    let st = &dy.model.stages[STAGE];
    let q = quat_from_slice(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ]);
    let w = q.inverse() * Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]);
    let omega = Vector3::new(y[twelve::P], y[twelve::Q], y[twelve::R]);
    let alt = -y[twelve::Z];
    let rho = dy.model.env.air(alt).density_kg_m3;
    let rho_rate = chutesim_core::dynamics::apparent_mass::density_rate(
        |h| dy.model.env.air(h),
        alt,
        -y[twelve::VZ],
    );
    let ap = apparent_terms(
        st,
        st.apparent_mass.as_ref().unwrap(),
        rho,
        rho_rate,
        cm.fraction(st, t),
        fraction_rate(&cm, st, t),
    );
    growth_power(&ap, &w, &omega)
}

/// A statically unstable solid canopy (Cm > 0 from 0 to its trim, < 0 beyond) leaves axial
/// flow and settles at its trim angle, in whatever plane it was first turned: the moment's
/// sign convention and its axisymmetric form.
#[test]
fn an_unstable_solid_canopy_settles_at_its_trim_angle() {
    let mut v = scenario(-0.5, None);
    v["stages"][STAGE]["aero_moment"] = json!({
        "alpha_deg": [0.0, 10.0, 20.0, 40.0, 180.0],
        "cm": [0.0, 0.03, 0.0, -0.1, 0.0],
        "cmq_per_rad": -0.5,
    });
    let dy = TwelveDof::with_confluence_fraction(model(&v), 0.0);
    let mode = common::attached(&dy.model, STAGE, 1.0, 1.0);
    let mut checks = Vec::new();
    for roll in [0.0f64, 2.0] {
        let mut y = start(&dy, 2f64.to_radians(), Vector3::zeros());
        // Turn the pitch plane about the wind (x_C) by `roll`.
        let q = quat_from_slice(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ]);
        let axis = q * Vector3::x_axis();
        let q = UnitQuaternion::from_axis_angle(&axis, roll) * q;
        y[twelve::QW] = q.w;
        y[twelve::QX] = q.i;
        y[twelve::QY] = q.j;
        y[twelve::QZ] = q.k;
        let (mut t, h) = (0.0, 1e-3);
        while t < 8.0 {
            y = rk4(&dy, &mode, t, &y, h);
            t += h;
        }
        let q = quat_from_slice(y[twelve::QW], y[twelve::QX], y[twelve::QY], y[twelve::QZ]);
        let w = q.inverse() * Vector3::new(y[twelve::VX], y[twelve::VY], y[twelve::VZ]);
        let alpha_t = w.y.hypot(w.z).atan2(w.x).to_degrees();
        println!("roll {roll}: total alpha after 8 s {alpha_t:.4} deg");
        assert!((alpha_t - 20.0).abs() < 0.05, "roll {roll}: {alpha_t} deg");
        let name = format!("total angle of attack - trim after 8 s, plane turned {roll} rad");
        checks.push(figures::abs_at_most(&name, alpha_t - 20.0, 0.05, "deg"));
    }
    figures::record("canopy_pendulum.trim", &checks, &json!({"trim_deg": 20.0}));
}

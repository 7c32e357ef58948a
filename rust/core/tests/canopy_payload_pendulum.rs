//! The canopy–payload pendulum (issue 24 §1; docs/model.md §12.4, docs/validation.md §8): a
//! payload hanging under a canopy (a rigid body on the elastic riser, with its drag, normal
//! force, moment Cm(alpha), Cmq and optionally the apparent-mass tensor) in steady vertical
//! descent through still, constant-density air, its riser swung by 0.5 deg and flown on the
//! full 12-DOF equations. The flown angles' modes (a matrix-pencil fit of damped sines) are set
//! against the eigenvalues of the hand-written linearisation of the same model about the
//! steady descent: period and damping ratio of every oscillatory mode within 1 %.

use crate::common;
use common::figures;

use chutesim_core::dynamics::twelve::TwelveDof;
use chutesim_core::dynamics::{Dynamics, Mode};
use chutesim_core::model::{CanopyNormalForce, Model};
use chutesim_core::physics::atmosphere::Gravity;
use chutesim_core::physics::sounding::Sounding;
use chutesim_core::state::{forebody, twelve, State12};
use nalgebra::{Complex, DMatrix, Matrix4, SMatrix, UnitQuaternion, Vector3, Vector4};
use serde_json::{json, Value};

/// The canopy's stage (the notional case's descent stage, modified).
const STAGE: usize = 1;
const G_MPS2: f64 = 9.80665;
/// The payload's altitude at the start, m (inside the constant-density sounding).
const ALT0_M: f64 = 3000.0;
/// The initial swing of the riser, rad (the canopy and the payload's axes left vertical).
const SWING0_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;
/// The requirement on the period and the damping ratio, relative.
const TOL: f64 = 0.01;

/// One pendulum: the canopy and the payload.
#[derive(Clone, Copy, Debug)]
struct Case {
    name: &'static str,
    label: &'static str,
    diameter_m: f64,
    area_m2: f64,
    ct: f64,
    cn_alpha_per_rad: f64,
    /// Cm at 10 deg (linear from 0).
    cm10: f64,
    cmq_per_rad: f64,
    canopy_kg: f64,
    riser_m: f64,
    payload_kg: f64,
    payload_iyy_kgm2: f64,
    /// Air density, kg/m^3 (constant).
    rho_kg_m3: f64,
    apparent: Option<[f64; 3]>,
}

/// The notional descent canopy (D0 7.8 m, CT 0.84, CN_alpha 0.35) with a stable moment, under
/// the notional 1040 kg store on its 13 m riser, at sea-level density.
const NOTIONAL: Case = Case {
    name: "notional",
    label: "notional descent canopy, moment only",
    diameter_m: 7.8,
    area_m2: 47.78,
    ct: 0.84,
    cn_alpha_per_rad: 0.35,
    cm10: -0.02,
    cmq_per_rad: -0.5,
    canopy_kg: 38.0,
    riser_m: 13.0,
    payload_kg: 1040.0,
    payload_iyy_kgm2: 1150.0,
    rho_kg_m3: 1.225,
    apparent: None,
};

const NOTIONAL_TENSOR: Case = Case {
    name: "notional_tensor",
    label: "notional descent canopy, moment and tensor (1.0, 0.5, 0.1)",
    apparent: Some([1.0, 0.5, 0.1]),
    ..NOTIONAL
};

/// A stable ribbon drogue (D0 3 m, CT 0.55, a steep Cm) on a 6 m riser under a 300 kg
/// payload: another mass ratio (0.027 against 0.037), riser length and speed (36 m/s).
const RIBBON: Case = Case {
    name: "ribbon",
    label: "ribbon drogue, 6 m riser, 300 kg payload, moment only",
    diameter_m: 3.0,
    area_m2: 7.07,
    ct: 0.55,
    cn_alpha_per_rad: 0.1,
    cm10: -0.05,
    cmq_per_rad: -0.3,
    canopy_kg: 8.0,
    riser_m: 6.0,
    payload_kg: 300.0,
    payload_iyy_kgm2: 330.0,
    rho_kg_m3: 1.225,
    apparent: None,
};

const RIBBON_TENSOR: Case = Case {
    name: "ribbon_tensor",
    label: "ribbon drogue, moment and tensor (0.4, 0.25, 0.05), air at 0.6 kg/m^3",
    rho_kg_m3: 0.6,
    apparent: Some([0.4, 0.25, 0.05]),
    ..RIBBON
};

/// The case's scenario: the notional 12-DOF with the stage's canopy and the payload replaced.
fn scenario(c: &Case) -> Value {
    let mut v = common::notional_json();
    v["model"] = json!("12dof");
    v["forebody"]["iyy_kgm2"] = json!(c.payload_iyy_kgm2);
    v["forebody"]["izz_kgm2"] = json!(c.payload_iyy_kgm2);
    let s = &mut v["stages"][STAGE];
    s["diameter_m"] = json!(c.diameter_m);
    s["ref_area_m2"] = json!(c.area_m2);
    let n = s["ct"].as_array().unwrap().len();
    s["ct"] = json!(vec![c.ct; n]);
    s["normal_force"] = json!({"kind": "axisymmetric", "cn_alpha_per_rad": c.cn_alpha_per_rad});
    s["mass_kg"] = json!(c.canopy_kg);
    s["riser_length_m"] = json!(c.riser_m);
    s["torsion_stiffness_nm_per_rad"] = json!(0.0);
    s["aero_moment"] = json!({
        "alpha_deg": [0.0, 10.0, 30.0, 180.0],
        "cm": [0.0, c.cm10, 2.5 * c.cm10, 0.0],
        "cmq_per_rad": c.cmq_per_rad,
    });
    if let Some([a, n, r]) = c.apparent {
        s["apparent_mass"] = json!({"axial_coeff": a, "normal_coeff": n, "rotational_coeff": r});
    }
    v
}

/// The compiled model: the payload's aerodynamics off, constant gravity, and still air of
/// constant density (a sounding whose two levels 10 km apart have the same temperature and
/// pressure: its hydrostatic layer's residual brings the pressure back, so p and T, hence
/// the density and the speed of sound, are the same at every altitude between them).
fn model(c: &Case) -> Model {
    let mut m = Model::compile(&common::scenario(&scenario(c))).unwrap();
    common::compiled_forebody_aero_off(&mut m);
    m.env.gravity = Gravity::Constant { g_mps2: G_MPS2 };
    let t_k = 288.15;
    let p_pa = c.rho_kg_m3 * 287.053 * t_k;
    m.env.sounding = Some(
        Sounding::new(
            "s",
            vec![0.0, 10_000.0],
            vec![t_k; 2],
            vec![p_pa; 2],
            5000.0,
        )
        .unwrap(),
    );
    m
}

/// The linearisation's constants (docs/model.md §12.4), from the compiled model.
#[derive(Clone, Copy, Debug)]
struct Lin {
    m_f: f64,
    i_f: f64,
    /// Payload CM to the riser's attachment (its base), m.
    c: f64,
    m_c: f64,
    i_t: f64,
    /// Canopy CM to the confluence point, m.
    l_c: f64,
    /// Confluence point to the base, steady stretched length L0 + T0 / k, m.
    d: f64,
    speed: f64,
    t0: f64,
    n_alpha: f64,
    q_alpha: f64,
    q_q: f64,
    m11: f64,
    m33: f64,
    i_a: f64,
    /// The riser's unstretched L0 (for the wrong-term variant).
    l0: f64,
}

impl Lin {
    fn new(dy: &TwelveDof, c: &Case) -> Lin {
        let m = &dy.model;
        let st = &m.stages[STAGE];
        let air = m.env.air(ALT0_M);
        let rho = air.density_kg_m3;
        // The air's density and speed of sound the same along the whole descent.
        let low = m.env.air(ALT0_M - 2000.0);
        assert!(
            (low.density_kg_m3 / rho - 1.0).abs() < 1e-12,
            "density {rho}"
        );
        assert!((low.speed_of_sound_mps / air.speed_of_sound_mps - 1.0).abs() < 1e-12);
        assert!((rho / c.rho_kg_m3 - 1.0).abs() < 1e-6, "density {rho}");
        let (s, d0) = (st.ref_area_m2, st.diameter_m);
        let weight = (c.payload_kg + st.mass_kg) * G_MPS2;
        let speed = (2.0 * weight / (rho * c.ct * s)).sqrt();
        assert_eq!(st.ct.eval(speed / air.speed_of_sound_mps), c.ct);
        let q = 0.5 * rho * speed * speed;
        let riser = dy.riser(st, c.payload_kg);
        let t0 = c.payload_kg * G_MPS2;
        let cn = match st.normal_force {
            CanopyNormalForce::Axisymmetric { cn_alpha_per_rad } => cn_alpha_per_rad,
            _ => unreachable!(),
        };
        let (m11, m33, i_a) = match c.apparent {
            None => (0.0, 0.0, 0.0),
            Some([ka, kn, kr]) => {
                let dp = 0.7 * d0;
                let rho_v = rho * std::f64::consts::FRAC_PI_6 * dp.powi(3);
                (ka * rho_v, kn * rho_v, kr * rho_v * dp * dp / 4.0)
            }
        };
        Lin {
            m_f: c.payload_kg,
            i_f: m.forebody.inertia_kgm2.y,
            c: -m.forebody.base_m.x,
            m_c: st.mass_kg,
            i_t: st.transverse_inertia_kgm2,
            l_c: riser.confluence_m,
            d: riser.l0_m + t0 / riser.stiffness_n_per_m,
            speed,
            t0,
            n_alpha: cn * q * s,
            q_alpha: c.cm10 / 10f64.to_radians() * q * s * d0,
            q_q: c.cmq_per_rad * q * s * d0 * d0 / (2.0 * speed),
            m11,
            m33,
            i_a,
            l0: riser.l0_m,
        }
    }

    /// M, C, K of M x'' + C x' + K x = 0, x = (X_C, theta, phi, psi) (docs/model.md §12.4).
    fn matrices(&self) -> (Matrix4<f64>, Matrix4<f64>, Matrix4<f64>) {
        let Lin {
            m_f,
            i_f,
            c,
            m_c,
            i_t,
            l_c,
            d,
            speed: v,
            t0,
            ..
        } = *self;
        let munk = self.m33 - self.m11;
        let k_alpha = self.q_alpha + munk * v * v;
        #[rustfmt::skip]
        let mass = Matrix4::new(
            m_c + self.m33, 0.0, 0.0, 0.0,
            0.0, i_t + self.i_a, 0.0, 0.0,
            m_f, m_f * l_c, m_f * d, m_f * c,
            0.0, 0.0, 0.0, i_f,
        );
        #[rustfmt::skip]
        let damping = Matrix4::new(
            self.n_alpha / v, -munk * v, 0.0, 0.0,
            k_alpha / v, -self.q_q, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0,
        );
        #[rustfmt::skip]
        let stiffness = Matrix4::new(
            0.0, m_c * G_MPS2 + t0 - self.n_alpha, -t0, 0.0,
            0.0, l_c * t0 - k_alpha, -l_c * t0, 0.0,
            0.0, 0.0, t0, 0.0,
            0.0, 0.0, -c * t0, c * t0,
        );
        (mass, damping, stiffness)
    }

    /// The first-order system z' = A z, z = (x, x').
    fn system(&self) -> SMatrix<f64, 8, 8> {
        let (mass, damping, stiffness) = self.matrices();
        let inv = mass.try_inverse().unwrap();
        let mut a = SMatrix::<f64, 8, 8>::zeros();
        a.fixed_view_mut::<4, 4>(0, 4)
            .copy_from(&Matrix4::identity());
        a.fixed_view_mut::<4, 4>(4, 0)
            .copy_from(&(-inv * stiffness));
        a.fixed_view_mut::<4, 4>(4, 4).copy_from(&(-inv * damping));
        a
    }

    /// The non-zero eigenvalues (the lateral translation's zero dropped), Im >= 0 only.
    fn eigenvalues(&self) -> Vec<Complex<f64>> {
        let mut ev: Vec<_> = self
            .system()
            .complex_eigenvalues()
            .iter()
            .copied()
            .filter(|z| z.norm() > 1e-9 && z.im >= 0.0)
            .collect();
        ev.sort_by(|a, b| a.norm().partial_cmp(&b.norm()).unwrap());
        ev
    }
}

/// The closed form's terms deliberately wrong, to show what the 1 % check catches.
fn wrong_variants(lin: &Lin) -> Vec<(&'static str, Lin)> {
    let mut out = vec![
        ("Cmq dropped", Lin { q_q: 0.0, ..*lin }),
        (
            "pivot at the canopy CM (l_c = 0, riser to the CM)",
            Lin {
                l_c: 0.0,
                d: lin.d + lin.l_c,
                ..*lin
            },
        ),
        ("unstretched riser (d = L0)", Lin { d: lin.l0, ..*lin }),
        (
            "payload a point mass on the riser (c = 0)",
            Lin { c: 0.0, ..*lin },
        ),
    ];
    if lin.m11 > 0.0 {
        out.push((
            "Munk moment dropped",
            Lin {
                q_alpha: lin.q_alpha - (lin.m33 - lin.m11) * lin.speed * lin.speed,
                ..*lin
            },
        ));
        out.push(("apparent inertia dropped", Lin { i_a: 0.0, ..*lin }));
    }
    out
}

/// The 12-DOF state of the pendulum at x = (X_C, theta, phi, psi) and its rates: the canopy
/// CM at X_C, its axis x_C tilted by theta from the downward vertical toward north (a turn
/// about east), the riser's direction from the confluence point to the base by phi, the
/// payload's axis by psi; all descending at the steady speed.
fn state_at(dy: &TwelveDof, lin: &Lin, x: &Vector4<f64>, xd: &Vector4<f64>) -> State12 {
    let dir = |a: f64| Vector3::new(a.sin(), 0.0, a.cos());
    let turn = |a: f64| Vector3::new(a.cos(), 0.0, -a.sin());
    let att = |a: f64| {
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), a - 0.5 * std::f64::consts::PI)
    };
    let (th, ph, ps) = (x[1], x[2], x[3]);
    let z_c = -(ALT0_M + lin.l_c + lin.d + lin.c);
    let r_c = Vector3::new(x[0], 0.0, z_c);
    let r_f = r_c + dir(th) * lin.l_c + dir(ph) * lin.d + dir(ps) * lin.c;
    let v_c = Vector3::new(xd[0], 0.0, lin.speed);
    let v_f = v_c
        + turn(th) * (lin.l_c * xd[1])
        + turn(ph) * (lin.d * xd[2])
        + turn(ps) * (lin.c * xd[3]);
    let (q_c, q_f) = (att(th), att(ps));
    let mut y = dy.initial_state();
    let u_f = q_f.inverse() * v_f;
    let put = |y: &mut State12, i: usize, v: &Vector3<f64>| {
        y[i] = v.x;
        y[i + 1] = v.y;
        y[i + 2] = v.z;
    };
    put(&mut y, forebody::X, &r_f);
    put(&mut y, forebody::U, &u_f);
    put(&mut y, forebody::P, &Vector3::new(0.0, xd[3], 0.0));
    put(&mut y, twelve::X, &r_c);
    put(&mut y, twelve::VX, &v_c);
    put(&mut y, twelve::P, &Vector3::new(0.0, xd[1], 0.0));
    for (i, q) in [(forebody::QW, q_f), (twelve::QW, q_c)] {
        y[i] = q.w;
        y[i + 1] = q.i;
        y[i + 2] = q.j;
        y[i + 3] = q.k;
    }
    y
}

/// (theta, phi, psi) of a 12-DOF state (the inverse of `state_at`'s angles).
fn angles(dy: &TwelveDof, lin: &Lin, y: &State12) -> [f64; 3] {
    let quat = |i: usize| {
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            y[i],
            y[i + 1],
            y[i + 2],
            y[i + 3],
        ))
    };
    let (q_c, q_f) = (quat(twelve::QW), quat(forebody::QW));
    let x_c = q_c * Vector3::x();
    let x_f = q_f * Vector3::x();
    let r_c = Vector3::new(y[twelve::X], y[twelve::Y], y[twelve::Z]);
    let r_f = Vector3::new(y[forebody::X], y[forebody::Y], y[forebody::Z]);
    let r_k = r_c + x_c * lin.l_c;
    let r_b = r_f + q_f * dy.model.forebody.base_m;
    let e = r_b - r_k;
    [x_c.x.atan2(x_c.z), e.x.atan2(e.z), x_f.x.atan2(x_f.z)]
}

fn rk4<F: Fn(f64, &State12) -> State12>(f: F, t: f64, y: &State12, h: f64) -> State12 {
    let k1 = f(t, y);
    let k2 = f(t + h / 2.0, &(y + k1 * (h / 2.0)));
    let k3 = f(t + h / 2.0, &(y + k2 * (h / 2.0)));
    let k4 = f(t + h, &(y + k3 * h));
    y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// A flown (or linear) history: the sample times and (theta, phi, psi).
struct History {
    t: Vec<f64>,
    angles: Vec<[f64; 3]>,
    /// Largest |T - T0| / T0 and |v_down - V| / V of the canopy seen (the flown one only).
    tension_dev: f64,
    heave_dev: f64,
}

fn attached(m: &Model, payload_kg: f64) -> Mode {
    let mut mode = common::attached(m, STAGE, 1.0, 1.0);
    mode.forebody_mass_kg = payload_kg;
    mode
}

/// Flies the 12-DOF from `y0` with RK4 steps `h` to `t_end`, sampling every `every` steps.
fn fly(
    dy: &TwelveDof,
    mode: &Mode,
    lin: &Lin,
    y0: State12,
    h: f64,
    t_end: f64,
    every: usize,
) -> History {
    let mut y = y0;
    let mut out = History {
        t: vec![0.0],
        angles: vec![angles(dy, lin, &y)],
        tension_dev: 0.0,
        heave_dev: 0.0,
    };
    let steps = (t_end / h).round() as usize;
    for k in 1..=steps {
        let t = (k - 1) as f64 * h;
        y = rk4(|t, y| dy.derivative(mode, t, y), t, &y, h);
        if k % every == 0 {
            let o = dy.observe(mode, k as f64 * h, &y);
            out.tension_dev = out.tension_dev.max((o.riser_force_n / lin.t0 - 1.0).abs());
            out.heave_dev = out.heave_dev.max((y[twelve::VZ] / lin.speed - 1.0).abs());
            out.t.push(k as f64 * h);
            out.angles.push(angles(dy, lin, &y));
        }
    }
    out
}

/// The linearisation's response from the same start (RK4 on z' = A z, the same steps).
fn linear(lin: &Lin, z0: SMatrix<f64, 8, 1>, h: f64, t_end: f64, every: usize) -> History {
    let a = lin.system();
    let mut z = z0;
    let pick = |z: &SMatrix<f64, 8, 1>| [z[1], z[2], z[3]];
    let mut out = History {
        t: vec![0.0],
        angles: vec![pick(&z)],
        tension_dev: 0.0,
        heave_dev: 0.0,
    };
    let steps = (t_end / h).round() as usize;
    for k in 1..=steps {
        let k1 = a * z;
        let k2 = a * (z + k1 * (h / 2.0));
        let k3 = a * (z + k2 * (h / 2.0));
        let k4 = a * (z + k3 * h);
        z += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        if k % every == 0 {
            out.t.push(k as f64 * h);
            out.angles.push(pick(&z));
        }
    }
    out
}

/// The matrix-pencil fit (Hua & Sarkar 1990) of `order` damped exponentials shared by the
/// channels of `h` (each scaled to its largest value; the Hankel matrices stacked): the
/// continuous-time poles ln(z) / dt, Im >= 0 only, by magnitude.
fn pencil(h: &History, order: usize) -> Vec<Complex<f64>> {
    let n = h.t.len();
    let dt = h.t[1] - h.t[0];
    let l = n / 3;
    let rows = n - l;
    let mut y = DMatrix::<f64>::zeros(3 * rows, l + 1);
    for ch in 0..3 {
        let scale = h.angles.iter().map(|a| a[ch].abs()).fold(0.0, f64::max);
        for i in 0..rows {
            for j in 0..=l {
                y[(ch * rows + i, j)] = h.angles[i + j][ch] / scale;
            }
        }
    }
    let v_t = y.svd(false, true).v_t.unwrap();
    let v = v_t.rows(0, order).transpose();
    let (v1, v2) = (v.rows(0, l), v.rows(1, l));
    let f = (v1.transpose() * v1).try_inverse().unwrap() * v1.transpose() * v2;
    let mut poles: Vec<_> = f
        .complex_eigenvalues()
        .iter()
        .map(|z| Complex::new(z.norm().ln(), z.im.atan2(z.re)) / dt)
        .filter(|s| s.im >= 0.0)
        .collect();
    poles.sort_by(|a, b| a.norm().partial_cmp(&b.norm()).unwrap());
    poles
}

/// Damped period (infinite for a real pole) and damping ratio of a pole.
fn period_zeta(s: Complex<f64>) -> (f64, f64) {
    let period = if s.im > 0.0 {
        2.0 * std::f64::consts::PI / s.im
    } else {
        f64::INFINITY
    };
    (period, -s.re / s.norm())
}

/// For each oscillatory closed-form pole, the nearest fitted pole's relative errors in period
/// and damping ratio; for a real one, in its rate.
fn errors(closed: &[Complex<f64>], fitted: &[Complex<f64>]) -> Vec<PoleError> {
    closed
        .iter()
        .map(|&c| {
            let f = *fitted
                .iter()
                .min_by(|a, b| (**a - c).norm().partial_cmp(&(**b - c).norm()).unwrap())
                .unwrap();
            if c.im > 0.0 {
                let ((tc, zc), (tf, zf)) = (period_zeta(c), period_zeta(f));
                (c, f, tf / tc - 1.0, zf / zc - 1.0)
            } else {
                (c, f, f.re / c.re - 1.0, 0.0)
            }
        })
        .collect()
}

/// Everything one case measures.
struct Run {
    lin: Lin,
    closed: Vec<Complex<f64>>,
    fitted: Vec<Complex<f64>>,
    fitted_linear: Vec<Complex<f64>>,
    flown: History,
    lin_hist: History,
}

fn run(case: &Case) -> Run {
    let dy = TwelveDof::new(model(case));
    let lin = Lin::new(&dy, case);
    let mode = attached(&dy.model, case.payload_kg);
    let closed = lin.eigenvalues();
    // Steps: a tenth of the riser's stretch period / 2 pi and a hundredth of the fastest mode's.
    let riser = dy.riser(&dy.model.stages[STAGE], case.payload_kg);
    let m_red = lin.m_f * lin.m_c / (lin.m_f + lin.m_c);
    let w_stretch = (riser.stiffness_n_per_m / m_red).sqrt();
    let w_fast = closed.iter().map(|s| s.norm()).fold(0.0, f64::max);
    let h = (0.1 / w_stretch).min(0.06 / w_fast);
    // Samples: 16 a period of the fastest mode; to where the slowest has decayed by e^-3.
    let every = ((2.0 * std::f64::consts::PI / w_fast / 16.0 / h).floor() as usize).max(1);
    let slowest = closed.iter().map(|s| -s.re).fold(f64::INFINITY, f64::min);
    let t_end = (3.0 / slowest).min(1200.0 * every as f64 * h);
    let x0 = Vector4::new(0.0, 0.0, SWING0_RAD, 0.0);
    let y0 = state_at(&dy, &lin, &x0, &Vector4::zeros());
    let flown = fly(&dy, &mode, &lin, y0, h, t_end, every);
    let mut z0 = SMatrix::<f64, 8, 1>::zeros();
    z0.fixed_rows_mut::<4>(0).copy_from(&x0);
    let lin_hist = linear(&lin, z0, h, t_end, every);
    // Three angles, four bodies' lateral freedoms less the translation: 7 poles.
    let fitted = pencil(&flown, 7);
    let fitted_linear = pencil(&lin_hist, 7);
    Run {
        lin,
        closed,
        fitted,
        fitted_linear,
        flown,
        lin_hist,
    }
}

fn pole_json(s: &Complex<f64>) -> Value {
    let (t, z) = period_zeta(*s);
    json!({"re": s.re, "im": s.im, "period_s": if t.is_finite() { Some(t) } else { None }, "zeta": z})
}

/// Type of one closed-form pole's match: (closed, fitted, period or rate error, zeta error).
type PoleError = (Complex<f64>, Complex<f64>, f64, f64);

/// The period and damping-ratio checks of every mode (a real one: its rate).
fn mode_checks(errs: &[PoleError]) -> Vec<Value> {
    let mut checks = Vec::new();
    for (k, (c, f, e1, e2)) in errs.iter().enumerate() {
        let (tc, zc) = period_zeta(*c);
        let (tf, zf) = period_zeta(*f);
        if c.im > 0.0 {
            println!(
                "  mode {k}: period {tc:.5} s zeta {zc:.5} | flown {tf:.5} s {zf:.5} | \
                 {e1:+.2e} {e2:+.2e}"
            );
            let name = |what: &str| format!("mode {k} (T {tc:.3} s): {what} error");
            checks.push(figures::abs_at_most(&name("period"), *e1, TOL, ""));
            checks.push(figures::abs_at_most(&name("damping ratio"), *e2, TOL, ""));
        } else {
            println!(
                "  mode {k}: real {:.5} /s | flown {:.5} | {e1:+.2e}",
                c.re, f.re
            );
            let name = format!("mode {k} (real, {:.3} /s): rate error", c.re);
            checks.push(figures::abs_at_most(&name, *e1, TOL, ""));
        }
    }
    checks
}

/// The largest relative error of a list of matches.
fn worst(errs: &[PoleError]) -> f64 {
    errs.iter()
        .map(|e| e.2.abs().max(e.3.abs()))
        .fold(0.0, f64::max)
}

/// The flown history's largest departure from the linear one, over the riser's swing.
fn flown_minus_linear(r: &Run) -> f64 {
    let amp = r
        .lin_hist
        .angles
        .iter()
        .map(|a| a[1].abs())
        .fold(0.0, f64::max);
    r.flown
        .angles
        .iter()
        .zip(&r.lin_hist.angles)
        .map(|(a, b)| (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
        / amp
}

/// Each wrong closed form's largest error against the flown poles; each must fail the check
/// (but the unstretched riser, whose 0.15-1.2 % is about the tolerance itself: reported).
fn wrong_terms(case: &Case, r: &Run) -> Vec<Value> {
    wrong_variants(&r.lin)
        .iter()
        .map(|(name, w)| {
            let worst = worst(&errors(&w.eigenvalues(), &r.fitted));
            println!("  wrong: {name}: largest error {worst:.3e}");
            if !name.starts_with("unstretched") {
                assert!(worst > TOL, "{}: {name} passes: {worst}", case.name);
            }
            json!({"term": name, "largest_error": worst})
        })
        .collect()
}

/// The histories for the report's figure (at most about 600 points each).
fn histories_json(r: &Run) -> Value {
    let stride = (r.flown.t.len() / 600).max(1);
    let series = |h: &History, ch: usize| -> Vec<f64> {
        h.angles.iter().step_by(stride).map(|a| a[ch]).collect()
    };
    json!({
        "t_s": r.flown.t.iter().step_by(stride).collect::<Vec<_>>(),
        "flown_theta_rad": series(&r.flown, 0),
        "flown_phi_rad": series(&r.flown, 1),
        "flown_psi_rad": series(&r.flown, 2),
        "linear_theta_rad": series(&r.lin_hist, 0),
        "linear_phi_rad": series(&r.lin_hist, 1),
        "linear_psi_rad": series(&r.lin_hist, 2),
    })
}

fn check(case: &Case) {
    let r = run(case);
    println!(
        "{}: V = {:.3} m/s, d = {:.4} m",
        case.label, r.lin.speed, r.lin.d
    );
    let errs = errors(&r.closed, &r.fitted);
    let mut checks = mode_checks(&errs);
    // The fit itself, on the linearisation's own response: its poles to 1e-6.
    let fit_err = worst(&errors(&r.closed, &r.fitted_linear));
    let name = "fit on the linear response: largest error";
    checks.push(figures::at_most(name, fit_err, 1e-6, ""));
    let dev = flown_minus_linear(&r);
    let name = "flown - linear response, largest / swing amplitude";
    checks.push(figures::at_most(name, dev, TOL, ""));
    println!(
        "  fit check {fit_err:.2e}, flown - linear {dev:.2e}, tension dev {:.2e}, heave dev \
         {:.2e}",
        r.flown.tension_dev, r.flown.heave_dev
    );
    let mut data = json!({
        "label": case.label,
        "speed_mps": r.lin.speed,
        "riser_d_m": r.lin.d,
        "confluence_m": r.lin.l_c,
        "closed_form": r.closed.iter().map(pole_json).collect::<Vec<_>>(),
        "flown": errs.iter().map(|e| pole_json(&e.1)).collect::<Vec<_>>(),
        "fit_check": fit_err,
        "flown_minus_linear": dev,
        "tension_dev": r.flown.tension_dev,
        "heave_dev": r.flown.heave_dev,
        "wrong": wrong_terms(case, &r),
    });
    if let (Value::Object(d), Value::Object(h)) = (&mut data, histories_json(&r)) {
        d.extend(h);
    }
    figures::record(&format!("canopy_payload.{}", case.name), &checks, &data);
    for (k, (_, _, e1, e2)) in errs.iter().enumerate() {
        assert!(
            e1.abs() < TOL && e2.abs() < TOL,
            "{}: mode {k}: {e1} {e2}",
            case.name
        );
    }
    assert!(
        fit_err < 1e-6,
        "{}: the fit on the linear response: {fit_err}",
        case.name
    );
    assert!(dev < TOL, "{}: flown - linear {dev}", case.name);
}

#[test]
fn notional_canopy_payload_pendulum_matches_its_linearisation() {
    check(&NOTIONAL);
}

#[test]
fn notional_canopy_payload_pendulum_with_the_tensor_matches_its_linearisation() {
    check(&NOTIONAL_TENSOR);
}

#[test]
fn ribbon_drogue_payload_pendulum_matches_its_linearisation() {
    check(&RIBBON);
}

#[test]
fn ribbon_drogue_payload_pendulum_with_the_tensor_matches_its_linearisation() {
    check(&RIBBON_TENSOR);
}

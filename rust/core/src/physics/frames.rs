//! Frames and attitude conventions (one place for all of them).
//!
//! - Inertial I: with the flat Earth (the default) the ground's frame, origin on the ground
//!   below the release point, x north (downrange), y east (crossrange), z down; altitude above
//!   ground = -z. On a rotating Earth (`physics::earth::RotatingEarth`) the same axes and origin
//!   at t = 0, fixed in inertial space (the Earth turns under it); altitudes are then heights
//!   above the ellipsoid less the terrain's, and the local NED axes turn with the Earth and the
//!   vehicle's position (docs/environment.md).
//! - Forebody F: origin at the CM, x forward along the axis, z down in level flight.
//!   Attitude is integrated as the unit quaternion q_IF (rotates F components into I) and
//!   reported as the paper's ordered rotations pitch theta (about y), then yaw psi (about the
//!   new z), then roll phi (about x_F): C_FI = R_x(phi) R_z(psi) R_y(theta).
//! - Parachute P: origin at the centre of the forebody base, x_P on the canopy centreline
//!   pointing from the canopy toward the forebody; relative to F by yaw sigma, negative pitch
//!   -eta, roll xi: C_PF = R_x(xi) R_y(-eta) R_z(sigma). The unit vector from the base toward
//!   the canopy, in F, is e = -x_P = (gamma1, gamma2, gamma3) with gamma1 = -cos(sigma)cos(eta),
//!   gamma2 = -sin(sigma)cos(eta), gamma3 = -sin(eta).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3, Vector4};

use crate::physics::lanes::Real;

use crate::physics::fastmath::sin_cos;

/// Passive rotation about x by `a` (components of a vector in the rotated frame).
pub fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(a);
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)
}
pub fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(a);
    Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
}
pub fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(a);
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// C_FI from the paper's pitch-yaw-roll angles (radians).
pub fn dcm_fi_from_euler(theta: f64, psi: f64, phi: f64) -> Matrix3<f64> {
    rot_x(phi) * rot_z(psi) * rot_y(theta)
}

/// (theta, psi, phi) in radians from C_IF (body to inertial), the paper's order.
/// psi is in [-90, 90] deg; at psi = +-90 deg theta and phi are not separable (gimbal lock of
/// the *reported* angles only: the attitude itself is a quaternion).
pub fn euler_from_dcm_if(c_if: &Matrix3<f64>) -> (f64, f64, f64) {
    let psi = c_if[(1, 0)].clamp(-1.0, 1.0).asin();
    let theta = (-c_if[(2, 0)]).atan2(c_if[(0, 0)]);
    let phi = (-c_if[(1, 2)]).atan2(c_if[(1, 1)]);
    (theta, psi, phi)
}

/// The bank of the body about its x axis, measured from the local vertical plane through
/// x_F: the roll angle of the aerospace heading-pitch-bank (3-2-1) sequence, from C_NF (body
/// to local NED). Zero when y_F is horizontal and z_F points below it ("lift up" for a lift
/// plane x_F-z_F); positive with the right side (y_F) down. Unlike the paper's roll phi, which
/// is measured against the north axis, it does not depend on the heading: it is what the roll
/// controller holds. Singular only with x_F vertical (pitch +-90 deg), where no plane through
/// x_F is "the vertical one". The hot path's atan2 (`fastmath`, within 2 ulp of libm's).
#[inline]
pub fn bank_from_dcm_nf(c_nf: &Matrix3<f64>) -> f64 {
    crate::physics::fastmath::atan2(c_nf[(2, 1)], c_nf[(2, 2)])
}

/// (heading, pitch, bank) in radians from C_NF (body to local NED): the aerospace 3-2-1
/// sequence (heading psi about down, then pitch theta about the new y, then bank phi about
/// x_F), C_FN = R_x(bank) R_y(pitch) R_z(heading). Heading in [0, 2 pi) clockwise from north,
/// pitch in [-pi/2, pi/2], bank in (-pi, pi]. Pitch and bank do not depend on the heading.
pub fn heading_pitch_bank_from_dcm_nf(c_nf: &Matrix3<f64>) -> (f64, f64, f64) {
    let pitch = (-c_nf[(2, 0)]).clamp(-1.0, 1.0).asin();
    let heading = c_nf[(1, 0)]
        .atan2(c_nf[(0, 0)])
        .rem_euclid(std::f64::consts::TAU);
    let bank = c_nf[(2, 1)].atan2(c_nf[(2, 2)]);
    (heading, pitch, bank)
}

/// The 3-2-1 pitch (rad) of the quaternion q_IF (w, x, y, z), not necessarily of unit norm:
/// the body axis's elevation above the I frame's horizontal, asin(-C_IF[2][0]).
pub fn pitch_from_quat(w: f64, x: f64, y: f64, z: f64) -> f64 {
    let n = w * w + x * x + y * y + z * z;
    (2.0 * (w * y - x * z) / n).clamp(-1.0, 1.0).asin()
}

/// Quaternion q_IF from a 4-slice (w, x, y, z), normalised (the state may drift slightly).
pub fn quat_from_slice(w: f64, x: f64, y: f64, z: f64) -> UnitQuaternion<f64> {
    // One division for the four components (nalgebra's normalisation divides each).
    let inv_norm = 1.0 / (w * w + x * x + y * y + z * z).sqrt();
    UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z) * inv_norm)
}

/// The rotation matrix of the quaternion (w, x, y, z) normalised, i.e. R(q) / |q|^2 from the
/// quadratic form: one division and no square root (the state's quaternion drifts slightly
/// from unit norm). The matrix rotates body components into the reference frame (C_IF for
/// q_IF). This sits at the head of the RHS's longest dependency chain (attitude, canopy
/// position, canopy air data, canopy loads, riser tension), so its latency counts.
#[inline]
pub fn dcm_from_quat<T: Real>(w: T, x: T, y: T, z: T) -> Matrix3<T> {
    let one = T::one();
    let s = T::splat(2.0) / (w * w + x * x + y * y + z * z);
    let (xx, yy, zz) = (x * x * s, y * y * s, z * z * s);
    let (xy, xz, yz) = (x * y * s, x * z * s, y * z * s);
    let (wx, wy, wz) = (w * x * s, w * y * s, w * z * s);
    Matrix3::new(
        one - (yy + zz),
        xy - wz,
        xz + wy,
        xy + wz,
        one - (xx + zz),
        yz - wx,
        xz - wy,
        yz + wx,
        one - (xx + yy),
    )
}

/// Time derivative (w, x, y, z) of q_IF for body rates omega (F components), with a gentle
/// pull back onto the unit sphere so the stored quaternion does not drift in norm.
pub fn quat_derivative(q: &Quaternion<f64>, omega: &Vector3<f64>) -> Quaternion<f64> {
    Quaternion::from_vector(quat_derivative_coords(&q.coords, omega))
}

/// [`quat_derivative`] on the quaternion's coordinates (i, j, k, w), for any [`Real`]: the
/// same operations in the same order as nalgebra's quaternion product, scaling and norm.
#[inline(always)]
pub fn quat_derivative_coords<T: Real>(q: &Vector4<T>, omega: &Vector3<T>) -> Vector4<T> {
    let (qi, qj, qk, qw) = (q[0], q[1], q[2], q[3]);
    let zero = T::zero();
    let (ox, oy, oz) = (omega.x, omega.y, omega.z);
    // q * (0, omega): nalgebra's product, with its products by the zero real part kept.
    let pw = qw * zero - qi * ox - qj * oy - qk * oz;
    let pi = qw * ox + qi * zero + qj * oz - qk * oy;
    let pj = qw * oy - qi * oz + qj * zero + qk * ox;
    let pk = qw * oz + qi * oy - qj * ox + qk * zero;
    // |q|^2 as nalgebra's 4-vector dot: (i i + k k) + (j j + w w), after a zero.
    let norm_sq = zero + ((qi * qi + qk * qk) + (qj * qj + qw * qw));
    let norm_err = T::one() - norm_sq;
    let half = T::splat(0.5);
    Vector4::new(
        pi * half + qi * norm_err,
        pj * half + qj * norm_err,
        pk * half + qk * norm_err,
        pw * half + qw * norm_err,
    )
}

/// Release attitude q_IF: heading chi (about down), flight path gamma (pitch up), roll about
/// the velocity, then the body turned by angle of attack alpha and sideslip beta so that the
/// body-axis velocity is V (cos a cos b, sin b, sin a cos b).
pub fn release_attitude(
    heading: f64,
    flight_path: f64,
    roll: f64,
    alpha: f64,
    beta: f64,
) -> UnitQuaternion<f64> {
    let q_iw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), flight_path)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll);
    let q_wb = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -beta)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), alpha);
    q_iw * q_wb
}

/// Canopy angles (sigma, eta) from the direction cosines (gamma1 < 0 on the trailing side).
pub fn canopy_angles(g1: f64, g2: f64, g3: f64) -> (f64, f64) {
    let eta = (-g3).clamp(-1.0, 1.0).asin();
    let sigma = zero_fast_atan2(-g2, -g1);
    (sigma, eta)
}

/// C_PF for the canopy angles.
pub fn dcm_pf(sigma: f64, eta: f64, xi: f64) -> Matrix3<f64> {
    rot_x(xi) * rot_y(-eta) * rot_z(sigma)
}

/// `y.atan2(x)` (libm), bit for bit, without the call where y = ±0 and x > 0: the angle is
/// y itself there (IEEE 754's atan2(±0, x) = ±0 for x > 0). For the canopy's yaw and the
/// 12-DOF's relative roll, exactly zero in a flight in the pitch plane.
#[inline]
pub fn zero_fast_atan2(y: f64, x: f64) -> f64 {
    if y == 0.0 && x > 0.0 {
        y
    } else {
        y.atan2(x)
    }
}

/// C_PF straight from the direction cosines e = (g1, g2, g3) and the roll xi (no inverse
/// trigonometry on the hot path). Requires cos(eta) = sqrt(1 - g3^2) > 0, i.e. a swing short
/// of 90 deg, which the swing limit guarantees.
#[inline]
pub fn dcm_pf_from_gamma<T: Real>(e: &Vector3<T>, xi: T) -> Matrix3<T> {
    let c_eta = (T::one() - e.z * e.z).max(T::splat(1e-24)).sqrt();
    let s_eta = -e.z;
    let (c_sig, s_sig) = (-e.x / c_eta, -e.y / c_eta);
    // The plain call: a zero-roll shortcut (`fastmath::sin_cos`) saved the default flight
    // 48 k instructions but cost a dispersed sample, which rolls, 42 k (docs/performance.md).
    let (s_xi, c_xi) = xi.sin_cos();
    // Rows of R_y(-eta) R_z(sigma), then the roll mixes rows 2 and 3.
    let r2 = Vector3::new(-s_sig, c_sig, T::zero());
    let r3 = Vector3::new(-s_eta * c_sig, -s_eta * s_sig, c_eta);
    let y = r2 * c_xi + r3 * s_xi;
    let z = r3 * c_xi - r2 * s_xi;
    Matrix3::new(-e.x, -e.y, -e.z, y.x, y.y, y.z, z.x, z.y, z.z)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_zero_paths_are_libm_bit_for_bit() {
        // The zero paths keep the sign of zero (sin(-0) = -0, atan2(-0, x) = -0), as libm.
        let args = [
            0.0,
            -0.0,
            5e-324,
            -5e-324,
            1e-300,
            -1e-9,
            0.3,
            -1.3,
            3.0,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        for &a in &args {
            let a = std::hint::black_box(a);
            let ((s, c), (s0, c0)) = (sin_cos(a), a.sin_cos());
            assert!(same(s, s0) && same(c, c0), "sin_cos({a})");
            for &x in &args {
                let x = std::hint::black_box(x);
                assert!(same(zero_fast_atan2(a, x), a.atan2(x)), "atan2({a}, {x})");
            }
        }
        // And the matrix at zero roll is the angle form's (R_x(0) = I).
        let e = Vector3::new(-0.9f64, 0.3, -(1.0f64 - 0.81 - 0.09).sqrt());
        let (sigma, eta) = canopy_angles(e.x, e.y, e.z);
        for xi in [0.0, -0.0] {
            let diff = dcm_pf(sigma, eta, 0.0) - dcm_pf_from_gamma(&e, xi);
            assert!(diff.norm() < 1e-14, "{diff}");
        }
    }

    #[test]
    fn dcm_pf_from_gamma_matches_the_angle_form() {
        let (sigma, eta, xi): (f64, f64, f64) = (0.4, -0.3, 1.3);
        let e = Vector3::new(
            -sigma.cos() * eta.cos(),
            -sigma.sin() * eta.cos(),
            -eta.sin(),
        );
        let diff = dcm_pf(sigma, eta, xi) - dcm_pf_from_gamma(&e, xi);
        assert!(diff.norm() < 1e-14, "{diff}");
    }

    use super::*;
    use approx_eq::close;

    mod approx_eq {
        pub fn close(a: f64, b: f64, tol: f64) -> bool {
            (a - b).abs() <= tol
        }
    }

    #[test]
    fn dcm_from_quat_is_the_normalised_rotation() {
        // Non-unit quaternions (the integrated state drifts) in every quadrant of attitude.
        for (i, &(w, x, y, z)) in [
            (1.0, 0.0, 0.0, 0.0),
            (0.3, -0.5, 0.7, 0.1),
            (-0.9, 0.2, 0.05, -0.4),
            (0.0, 0.0, 0.0, 1.0),
        ]
        .iter()
        .enumerate()
        {
            let scale = 1.0 + 1e-3 * (i as f64 - 1.5);
            let (w, x, y, z) = (w * scale, x * scale, y * scale, z * scale);
            let want = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
                .to_rotation_matrix()
                .into_inner();
            let got = dcm_from_quat(w, x, y, z);
            assert!((got - want).abs().max() < 1e-15, "{got} vs {want}");
            assert!((got * got.transpose() - Matrix3::identity()).abs().max() < 1e-15);
        }
    }

    #[test]
    fn euler_round_trip_paper_order() {
        for &(th, ps, ph) in &[(0.3, -0.2, 1.1), (-1.2, 0.7, -2.9), (0.0, 0.0, 0.0)] {
            let c_fi = dcm_fi_from_euler(th, ps, ph);
            let (a, b, c) = euler_from_dcm_if(&c_fi.transpose());
            assert!(close(a, th, 1e-12) && close(b, ps, 1e-12) && close(c, ph, 1e-12));
        }
    }

    #[test]
    fn heading_pitch_bank_round_trip_aerospace_order() {
        for &(h, p, b) in &[
            (0.3, -0.2, 1.1),
            (4.0, 0.7, -2.9),
            (0.0, 0.0, 0.0),
            (6.2, -1.4, 3.0),
        ] {
            let c_fn = rot_x(b) * rot_y(p) * rot_z(h);
            let (h2, p2, b2) = heading_pitch_bank_from_dcm_nf(&c_fn.transpose());
            assert!(close(h2, h, 1e-12) && close(p2, p, 1e-12) && close(b2, b, 1e-12));
            // The hot path's bank agrees with the reported one.
            assert!((bank_from_dcm_nf(&c_fn.transpose()) - b2).abs() <= 1e-15);
        }
    }

    #[test]
    fn bank_does_not_depend_on_heading() {
        // The same attitude relative to the velocity's vertical plane, turned to any heading:
        // the bank stays, the paper's roll phi does not (it is measured against north).
        let body = rot_x(0.4) * rot_y(0.6);
        let (b0, phi0) = {
            let c_if = body.transpose();
            (bank_from_dcm_nf(&c_if), euler_from_dcm_if(&c_if).2)
        };
        assert!(close(b0, 0.4, 1e-12) && close(phi0, 0.4, 1e-12));
        for k in 1..12 {
            let c_if = (body * rot_z(k as f64 * 0.5)).transpose();
            assert!(close(bank_from_dcm_nf(&c_if), 0.4, 1e-12), "heading {k}");
        }
        let c_if = (body * rot_z(std::f64::consts::PI)).transpose();
        assert!(
            (euler_from_dcm_if(&c_if).2 - 0.4).abs() > 1.0,
            "phi changes with heading"
        );
    }

    #[test]
    fn pitch_from_the_quaternion_is_the_3_2_1_pitch() {
        let q = release_attitude(2.0, 0.7, 0.3, 0.1, -0.2);
        let (w, x, y, z) = (q.w * 1.1, q.i * 1.1, q.j * 1.1, q.k * 1.1);
        let c_if = dcm_from_quat(w, x, y, z);
        let (_, pitch, _) = heading_pitch_bank_from_dcm_nf(&c_if);
        assert!(close(pitch_from_quat(w, x, y, z), pitch, 1e-14));
    }

    #[test]
    fn positive_bank_puts_the_right_side_down() {
        let c_nf = rot_x(0.3).transpose();
        let right = c_nf * Vector3::y();
        assert!(right.z > 0.0 && bank_from_dcm_nf(&c_nf) > 0.0);
    }

    #[test]
    fn positive_pitch_is_nose_up() {
        let c_if = dcm_fi_from_euler(0.5, 0.0, 0.0).transpose();
        let nose = c_if * Vector3::x();
        assert!(nose.z < 0.0, "z is down, so nose-up has negative z");
    }

    #[test]
    fn release_attitude_gives_requested_body_velocity() {
        let (a, b) = (0.1, -0.05);
        let q = release_attitude(0.4, 0.2, 0.3, a, b);
        let q_iw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.2);
        let v_i = q_iw * Vector3::x();
        let v_b = q.inverse() * v_i;
        let want = Vector3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos());
        assert!((v_b - want).norm() < 1e-12);
    }

    #[test]
    fn quaternion_matches_dcm_convention() {
        let (th, ps, ph) = (0.2, 0.1, -0.4);
        let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), th)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), ps)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), ph);
        let c_if = q.to_rotation_matrix().into_inner();
        let (a, b, c) = euler_from_dcm_if(&c_if);
        assert!(close(a, th, 1e-12) && close(b, ps, 1e-12) && close(c, ph, 1e-12));
    }

    #[test]
    fn canopy_direction_cosines() {
        let (sigma, eta): (f64, f64) = (0.3, -0.2);
        let g = Vector3::new(
            -sigma.cos() * eta.cos(),
            -sigma.sin() * eta.cos(),
            -eta.sin(),
        );
        let (s, e) = canopy_angles(g.x, g.y, g.z);
        assert!(close(s, sigma, 1e-12) && close(e, eta, 1e-12));
        // x_P expressed in F is -e
        let x_p_in_f = dcm_pf(sigma, eta, 0.7).transpose() * Vector3::x();
        assert!((x_p_in_f + g).norm() < 1e-12);
    }
}

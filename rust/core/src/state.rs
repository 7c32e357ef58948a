//! State layouts: the one source of truth for which index holds what.
//!
//! Both models share the forebody block (indices 0..13). Units SI, angles in radians.

use nalgebra::SVector;

/// Forebody block, shared by the 9-DOF and 12-DOF states.
pub mod fb {
    /// Inertial position of the forebody CM (north, east, down), m.
    pub const X: usize = 0;
    pub const Y: usize = 1;
    pub const Z: usize = 2;
    /// Inertial velocity of the CM in forebody axes (u, v, w), m/s.
    pub const U: usize = 3;
    pub const V: usize = 4;
    pub const W: usize = 5;
    /// Attitude quaternion q_IF (w, x, y, z).
    pub const QW: usize = 6;
    pub const QX: usize = 7;
    pub const QY: usize = 8;
    pub const QZ: usize = 9;
    /// Body rates (p, q, r) relative to inertial space, F axes, rad/s.
    pub const P: usize = 10;
    pub const Q: usize = 11;
    pub const R: usize = 12;
    pub const LEN: usize = 13;
}

/// 9-DOF canopy block after the forebody: the canopy swing (gamma2, gamma3 and their rates),
/// the relative roll xi and the canopy's absolute spin rate about its axis.
pub mod nine {
    pub const G2: usize = 13;
    pub const G3: usize = 14;
    pub const G2_DOT: usize = 15;
    pub const G3_DOT: usize = 16;
    pub const XI: usize = 17;
    /// Canopy spin rate about x_P relative to inertial space, rad/s.
    pub const SPIN: usize = 18;
    pub const N: usize = 19;
}

/// 12-DOF canopy block: a second rigid body.
pub mod twelve {
    /// Inertial position of the canopy CM, m.
    pub const X: usize = 13;
    pub const Y: usize = 14;
    pub const Z: usize = 15;
    /// Inertial velocity of the canopy CM in inertial axes, m/s.
    pub const VX: usize = 16;
    pub const VY: usize = 17;
    pub const VZ: usize = 18;
    /// Canopy attitude quaternion q_IC (w, x, y, z); canopy body x points from the canopy
    /// toward the forebody (as x_P).
    pub const QW: usize = 19;
    pub const QX: usize = 20;
    pub const QY: usize = 21;
    pub const QZ: usize = 22;
    /// Canopy body rates, canopy axes, rad/s.
    pub const P: usize = 23;
    pub const Q: usize = 24;
    pub const R: usize = 25;
    pub const N: usize = 26;
}

pub type State9 = SVector<f64, { nine::N }>;
pub type State12 = SVector<f64, { twelve::N }>;

//! State layouts: the one source of truth for which index holds what.
//!
//! The 9-DOF and 12-DOF models share the forebody block (indices 0..13); the 3-DOF point mass
//! has a layout of its own (`three`). Units SI, angles in radians.

use nalgebra::SVector;

/// Forebody block, shared by the 9-DOF and 12-DOF states.
pub mod forebody {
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
    /// Characteristic size of each component (what "small" is measured against when the
    /// integrator's absolute tolerance is scaled, `Method::Dopri5 { scale_atol: true }`):
    /// 1 km of position, 100 m/s of velocity, the unit quaternion, 10 rad/s of rate.
    pub const SCALE: [f64; LEN] = {
        use super::scale::{POSITION_M as L, RATE_RPS as W, UNIT as U, VELOCITY_MPS as V};
        [L, L, L, V, V, V, U, U, U, U, W, W, W]
    };
    /// The pairs of components that a turn of the whole flight about the vertical (another
    /// release heading) rotates into each other: the horizontal position (north, east) and,
    /// since q_IF turns into q_z(H) q_IF, the quaternion's (w, z) and (x, y). The body-axis
    /// velocity and rates do not change. See `TurnPairs`.
    pub const TURN_PAIRS: [(usize, usize); 3] = [(X, Y), (QW, QZ), (QX, QY)];
}

/// The state's turn pairs (`forebody::TURN_PAIRS` and a model's own): the integrator measures
/// each pair's size by its length, so that its error norm, hence its step sequence, is the same
/// for a flight turned to any heading (`integrator::Stepper::with_turn_pairs`).
pub type TurnPairs = &'static [(usize, usize)];

/// Characteristic sizes in the same units: 1 km, 100 m/s, 1 (quaternion, direction cosine,
/// rad), 10 rad/s.
pub mod scale {
    pub const POSITION_M: f64 = 1000.0;
    pub const VELOCITY_MPS: f64 = 100.0;
    pub const UNIT: f64 = 1.0;
    pub const RATE_RPS: f64 = 10.0;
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
    /// Characteristic sizes (see `forebody::SCALE`): direction cosines and xi 1, rates 10 rad/s.
    pub const SCALE: [f64; N] = {
        let mut s = [0.0; N];
        let mut i = 0;
        while i < super::forebody::LEN {
            s[i] = super::forebody::SCALE[i];
            i += 1;
        }
        s[G2] = super::scale::UNIT;
        s[G3] = super::scale::UNIT;
        s[G2_DOT] = super::scale::RATE_RPS;
        s[G3_DOT] = super::scale::RATE_RPS;
        s[XI] = super::scale::UNIT;
        s[SPIN] = super::scale::RATE_RPS;
        s
    };
    /// The forebody's turn pairs: the canopy block is relative to the forebody.
    pub const TURN_PAIRS: super::TurnPairs = &super::forebody::TURN_PAIRS;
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
    /// Characteristic sizes (see `forebody::SCALE`), the canopy body like the forebody.
    pub const SCALE: [f64; N] = {
        let mut s = [0.0; N];
        let mut i = 0;
        while i < super::forebody::LEN {
            s[i] = super::forebody::SCALE[i];
            s[X + i] = super::forebody::SCALE[i];
            i += 1;
        }
        s
    };
    /// The forebody's turn pairs and the canopy body's: its horizontal position, its
    /// velocity (inertial axes) and its quaternion q_IC.
    pub const TURN_PAIRS: super::TurnPairs = &{
        let f = super::forebody::TURN_PAIRS;
        [f[0], f[1], f[2], (X, Y), (VX, VY), (QW, QZ), (QX, QY)]
    };
}

/// The 12-DOF with a cluster's canopies each a body of its own (`cluster_model =
/// "independent"`, `dynamics::independent`): the forebody, then one 13-component block per
/// canopy laid out as `twelve`'s canopy block (block 0 is `twelve`'s), so N = 13 + 13 n for n
/// canopies (26, 39, 52, 65). A mode with fewer bodies leaves the further blocks zero.
pub mod independent {
    /// One canopy block's length.
    pub const LEN: usize = 13;
    /// The most canopy blocks (`dynamics::cluster::MAX_CANOPIES`).
    pub const MAX_BLOCKS: usize = 4;
    /// The state size for `blocks` canopy bodies.
    pub const fn n(blocks: usize) -> usize {
        super::forebody::LEN + LEN * blocks
    }
    /// Where canopy k's block starts (its CM's x; the other components at `twelve`'s offsets
    /// from `twelve::X`).
    pub const fn offset(k: usize) -> usize {
        super::twelve::X + LEN * k
    }
    /// Characteristic sizes: every canopy block as the forebody's (`twelve::SCALE`).
    pub const fn scale<const N: usize>() -> [f64; N] {
        let mut s = [0.0; N];
        let mut i = 0;
        while i < N {
            s[i] = super::forebody::SCALE[i % super::forebody::LEN];
            i += 1;
        }
        s
    }
    /// The forebody's turn pairs and each canopy block's as `twelve`'s.
    const ALL_PAIRS: [(usize, usize); 3 + 4 * MAX_BLOCKS] = {
        let f = super::forebody::TURN_PAIRS;
        let mut p = [(0, 0); 3 + 4 * MAX_BLOCKS];
        p[0] = f[0];
        p[1] = f[1];
        p[2] = f[2];
        let mut k = 0;
        while k < MAX_BLOCKS {
            let o = offset(k);
            p[3 + 4 * k] = (o, o + 1);
            p[4 + 4 * k] = (o + 3, o + 4);
            p[5 + 4 * k] = (o + 6, o + 9);
            p[6 + 4 * k] = (o + 7, o + 8);
            k += 1;
        }
        p
    };
    const ALL_PAIRS_REF: &[(usize, usize)] = &ALL_PAIRS;
    /// The turn pairs of an n-component state (n = `n(blocks)`).
    pub const fn turn_pairs(n: usize) -> super::TurnPairs {
        let blocks = (n - super::forebody::LEN) / LEN;
        ALL_PAIRS_REF.split_at(3 + 4 * blocks).0
    }
}

/// 3-DOF point mass (`model = "3dof"`): the system's CM position and velocity only; the
/// attitude is not a state (the store flies along its relative wind, the canopy trails it).
pub mod three {
    /// Inertial position of the CM (north, east, down), m: as `forebody::X..=Z`.
    pub const X: usize = 0;
    pub const Y: usize = 1;
    pub const Z: usize = 2;
    /// Inertial velocity of the CM in inertial axes, m/s.
    pub const VX: usize = 3;
    pub const VY: usize = 4;
    pub const VZ: usize = 5;
    pub const N: usize = 6;
    /// Characteristic sizes (see `forebody::SCALE`): 1 km, 100 m/s.
    pub const SCALE: [f64; N] = {
        use super::scale::{POSITION_M as L, VELOCITY_MPS as V};
        [L, L, L, V, V, V]
    };
    /// A turn about the vertical turns the horizontal position and the horizontal velocity.
    pub const TURN_PAIRS: super::TurnPairs = &[(X, Y), (VX, VY)];
}

pub type State3 = SVector<f64, { three::N }>;
pub type State9 = SVector<f64, { nine::N }>;
pub type State12 = SVector<f64, { twelve::N }>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_follow_the_layouts() {
        // The forebody block's scales by quantity.
        let s = forebody::SCALE;
        assert!(s[forebody::X..=forebody::Z]
            .iter()
            .all(|v| *v == scale::POSITION_M));
        assert!(s[forebody::U..=forebody::W]
            .iter()
            .all(|v| *v == scale::VELOCITY_MPS));
        assert!(s[forebody::QW..=forebody::QZ]
            .iter()
            .all(|v| *v == scale::UNIT));
        assert!(s[forebody::P..=forebody::R]
            .iter()
            .all(|v| *v == scale::RATE_RPS));
        assert_eq!(nine::SCALE[..forebody::LEN], forebody::SCALE);
        assert_eq!(twelve::SCALE[..forebody::LEN], forebody::SCALE);
        // The 12-DOF canopy block mirrors the forebody's (position, velocity, quaternion, rates).
        assert_eq!(twelve::SCALE[twelve::X..], forebody::SCALE);
        assert_eq!(twelve::VX - twelve::X, forebody::U - forebody::X);
        assert_eq!(twelve::QW - twelve::X, forebody::QW - forebody::X);
        assert_eq!(twelve::P - twelve::X, forebody::P - forebody::X);
        assert!(nine::SCALE.iter().chain(&twelve::SCALE).all(|v| *v > 0.0));
        assert_eq!(nine::SCALE[nine::G3_DOT], scale::RATE_RPS);
        assert_eq!(nine::SCALE[nine::G3], scale::UNIT);
        // A pair shares one scale (its length is measured against it), and no component
        // belongs to two pairs.
        assert_eq!(three::SCALE[..3], forebody::SCALE[..3]);
        assert_eq!(
            three::SCALE[three::VX..],
            forebody::SCALE[forebody::U..=forebody::W]
        );
        // The independent layout's first block is the 12-DOF's.
        assert_eq!(independent::scale::<{ twelve::N }>(), twelve::SCALE);
        assert_eq!(independent::turn_pairs(twelve::N), twelve::TURN_PAIRS);
        assert_eq!(independent::offset(1), twelve::N);
        let big = independent::scale::<{ independent::n(4) }>();
        for (pairs, scale) in [
            (independent::turn_pairs(independent::n(4)), &big[..]),
            (three::TURN_PAIRS, &three::SCALE[..]),
            (nine::TURN_PAIRS, &nine::SCALE[..]),
            (twelve::TURN_PAIRS, &twelve::SCALE[..]),
        ] {
            let mut seen = std::collections::HashSet::new();
            for &(a, b) in pairs {
                assert_eq!(scale[a], scale[b]);
                assert!(seen.insert(a) && seen.insert(b));
            }
        }
    }
}

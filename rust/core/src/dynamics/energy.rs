//! What the energy audit (`crate::mission::audit`) asks of a model: the terms of its energy
//! budget at an instant, kept apart from the equations of motion.

use nalgebra::{Matrix3, SVector, Vector3};

use crate::dynamics::{Dynamics, Mode};

/// One instant's terms of the energy audit (`crate::mission::audit`). Energies are relative to the
/// reference air, the wind at the forebody's altitude: in a uniform wind that frame is
/// inertial and drag can only take energy out of it.
#[derive(Clone, Copy, Debug, Default)]
pub struct EnergyTerms {
    /// Kinetic (translation relative to the reference air, the canopy's with its added air
    /// mass; rotation), gravitational potential above the ground, riser strain and torsion
    /// energy, J.
    pub mechanical_j: f64,
    /// Power that the model's non-thrust sources can put in at this instant, W: counted only
    /// where positive, roll control, the forebody's static aerodynamic moment (a
    /// quasi-steady stiffness whose potential is not tracked), the wind difference between
    /// the bodies (the air doing work, as in dynamic soaring), the torsion couple's work on
    /// the swinging riser frame (and on a rotating Earth the Coriolis force's and the local
    /// axes' turn); with its sign, gravity's work on the reference air's motion (-m g.W: a
    /// rising air mass lifts the bodies). The reference air's change along the path (wind
    /// shear, gusts) is not here: the audit integrates it from `air` across the wind
    /// profile's nodes.
    pub source_w: f64,
    /// The attached canopy's added air mass and its squared speed relative to the reference
    /// air: the equations give the added mass no momentum term, so its growth brings in
    /// dm v^2 / 2.
    pub added_mass_kg: f64,
    pub canopy_speed2: f64,
    /// What the work of the changing reference air needs: filled only where the
    /// environment has a wind profile (the audit's air work is zero without one), else the
    /// default.
    pub air: AirExchange,
}

/// The bodies' motion that the work of the moving reference air depends on: with W(h) the
/// wind at the forebody's altitude and p = sum of m (v - W) over the bodies (the canopy
/// with its added mass), that work is -integral p . dW(h(t)) (`crate::mission::audit`).
#[derive(Clone, Copy, Debug, Default)]
pub struct AirExchange {
    /// The forebody's altitude above ground (the reference air's), m, and its rate, m/s.
    pub alt_m: f64,
    pub climb_mps: f64,
    /// Sum of m v over the bodies relative to the Earth, local NED axes at the forebody,
    /// kg m/s.
    pub momentum_ned: Vector3<f64>,
    /// Sum of the bodies' masses (the canopy's with its added mass), kg.
    pub mass_kg: f64,
    /// The canopy's apparent-mass tensor in NED axes (`stages[k].apparent_mass`; zero
    /// without), kg: with it p = q - (M + A) W.
    pub apparent_ned: Matrix3<f64>,
}

/// A model's energy budget, for the audit.
pub trait EnergyBudget<const N: usize>: Dynamics<N> {
    /// The energy audit's terms at (t, y).
    fn energy(&self, mode: &Mode, t: f64, y: &SVector<f64, N>) -> EnergyTerms;
    /// `energy(mode, t, y).air` alone (cheaper: no loads).
    fn air_exchange(&self, mode: &Mode, t: f64, y: &SVector<f64, N>) -> AirExchange;
}

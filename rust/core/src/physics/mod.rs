//! The physics the dynamics call on: the atmosphere and gravity, the Earth (figure, J2 gravity,
//! rotation, geodetic coordinates), the aerodynamic tables and
//! loads of the forebody (and the canopy's force model), the frames and their conventions, and
//! the fast elementary functions of the hot path.

pub mod aero;
pub mod atmosphere;
pub mod earth;
pub mod fastmath;
pub mod frames;
pub mod lanes;
pub mod sounding;
pub mod tables;
pub mod turbulence;

//! What staging does to a model's state: the canopy appearing at line stretch and cut away
//! at release (the mission's actions change the `Mode`; these change the state to match).

use nalgebra::SVector;

use crate::dynamics::{Dynamics, Mode};

/// The state changes of staging.
pub trait Staging<const N: usize>: Dynamics<N> {
    /// The state just after `stage`'s canopy appears at line stretch (trailing along the local
    /// relative wind behind the base, moving with the base), or a reason it cannot.
    fn line_stretch(
        &self,
        mode: &Mode,
        y: &SVector<f64, N>,
        stage: usize,
    ) -> Result<SVector<f64, N>, String>;
    /// The state just after `stage`'s pack leaves the forebody at a `deploy`, if this model
    /// flies the pack (`dynamics::deployment`); None (the default): it cannot, and the line
    /// stretch comes from the closed-form pack deceleration.
    fn deploy(&self, _mode: &Mode, _y: &SVector<f64, N>, _stage: usize) -> Option<SVector<f64, N>> {
        None
    }
    /// The state after the attached canopy is cut away (its block frozen).
    fn release(&self, y: &SVector<f64, N>) -> SVector<f64, N>;
}

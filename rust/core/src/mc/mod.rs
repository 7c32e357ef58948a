//! Batches of flights. A Monte Carlo study (`study`: a base scenario and its declared
//! dispersions, drawn per sample from deterministic random streams) is made of distributions
//! (`dist`), dotted paths into the scenario document (`path`), the numbers written there
//! (`values`: fixed points of the JSON text round trip) and blocks of correlated normals
//! (`correlation`). Explicit design points (`points`: sweeps and space-filling designs) are
//! the other source of samples; the batch engine (`batch`) flies either on a rayon pool,
//! each worker flying up to four 9-DOF samples at once on `lanes` (stackful coroutines whose
//! RHS calls are evaluated together).

pub mod batch;
pub mod columns;
pub mod correlation;
pub mod dist;
pub mod lanes;
pub mod normal;
pub(crate) mod patch;
pub mod path;
pub mod points;
pub mod study;
pub mod values;

use crate::error::CoreError;

/// An `InvalidDispersion` error naming `field` (a path, or the place in the dispersion
/// document).
pub(crate) fn dispersion_error(field: &str, reason: impl Into<String>) -> CoreError {
    CoreError::InvalidDispersion {
        field: field.to_string(),
        reason: reason.into(),
    }
}

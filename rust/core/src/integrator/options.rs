//! The integrator settings a user gives (`method`, `rtol`, `atol`, `h_max`, `h`), declared once
//! with their defaults: the bindings take them as one value, the Python layer's
//! `SolverOptions` reads its defaults from here, and the stepper's checks are their rules.

use nalgebra::SVector;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{Method, Stepper};
use crate::error::{CoreError, CoreResult};

/// Which integrator flies a trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum SolverMethod {
    /// Dormand–Prince 5(4), adaptive (`rtol`, `atol`, `h_max`).
    Dopri5,
    /// Classical RK4 at the fixed step `h`.
    Rk4,
}

impl SolverMethod {
    pub const NAMES: [&'static str; 2] = ["dopri5", "rk4"];

    pub fn name(self) -> &'static str {
        match self {
            SolverMethod::Dopri5 => "dopri5",
            SolverMethod::Rk4 => "rk4",
        }
    }

    /// The method called `name` (an error naming `method` otherwise).
    pub fn from_name(name: &str) -> CoreResult<Self> {
        match name {
            "dopri5" => Ok(SolverMethod::Dopri5),
            "rk4" => Ok(SolverMethod::Rk4),
            other => Err(CoreError::value(
                "method",
                other,
                "must be \"dopri5\" or \"rk4\"",
            )),
        }
    }
}

/// The integrator settings of one flight or study.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SolverOptions {
    pub method: SolverMethod,
    /// DOPRI5's relative tolerance.
    pub rtol: f64,
    /// DOPRI5's absolute tolerance for every component; none: each component's is rtol times
    /// its characteristic size (`state::*::SCALE`: 1 mm of 1 km, 0.1 mm/s of 100 m/s, ...).
    pub atol: Option<f64>,
    /// DOPRI5's largest step, s.
    pub h_max: f64,
    /// RK4's fixed step, s.
    pub h: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            method: SolverMethod::Dopri5,
            rtol: 1e-6,
            atol: None,
            h_max: 1.0,
            h: 1e-3,
        }
    }
}

impl SolverOptions {
    /// The stepper's method for these settings.
    pub fn method(&self) -> Method {
        match self.method {
            SolverMethod::Dopri5 => Method::Dopri5 {
                rtol: self.rtol,
                atol: self.atol.unwrap_or(self.rtol),
                h_max: self.h_max,
                h_init: 0.0,
                scale_atol: self.atol.is_none(),
            },
            SolverMethod::Rk4 => Method::Rk4 { h: self.h },
        }
    }

    /// Checks the settings by the stepper's own rules (each tolerance and step finite and > 0),
    /// whichever method they are for, so that a bad value is refused when it is given.
    pub fn check(&self) -> CoreResult<()> {
        let y0 = SVector::<f64, 1>::zeros();
        let dopri5 = SolverOptions {
            method: SolverMethod::Dopri5,
            ..*self
        };
        Stepper::new(dopri5.method(), 0.0, y0)?;
        Stepper::new(Method::Rk4 { h: self.h }, 0.0, y0)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_apis() {
        let d = SolverOptions::default();
        assert_eq!(d.method(), Method::dopri5(1e-6, true));
        assert!(d.check().is_ok());
    }

    #[test]
    fn bad_settings_name_their_field() {
        for (opts, field) in [
            (
                SolverOptions {
                    rtol: -1.0,
                    ..Default::default()
                },
                "rtol",
            ),
            (
                SolverOptions {
                    atol: Some(0.0),
                    ..Default::default()
                },
                "atol",
            ),
            (
                SolverOptions {
                    h_max: f64::NAN,
                    ..Default::default()
                },
                "h_max",
            ),
            (
                SolverOptions {
                    h: 0.0,
                    ..Default::default()
                },
                "h",
            ),
        ] {
            match opts.check() {
                Err(CoreError::InvalidValue { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        assert!(SolverMethod::from_name("euler").is_err());
        for name in SolverMethod::NAMES {
            assert_eq!(SolverMethod::from_name(name).unwrap().name(), name);
        }
    }

    #[test]
    fn documents_read_with_defaults_and_refuse_unknown_keys() {
        let o: SolverOptions = serde_json::from_str(r#"{"method": "rk4", "h": 0.01}"#).unwrap();
        assert_eq!(o.method(), Method::Rk4 { h: 0.01 });
        assert!(serde_json::from_str::<SolverOptions>(r#"{"rtoll": 1}"#).is_err());
    }
}

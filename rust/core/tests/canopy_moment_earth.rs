//! The 12-DOF canopy's damping moment (`stages[k].aero_moment.cmq_per_rad`, docs/model.md
//! §12.1) on a rotating Earth damps the canopy's rates relative to the air, which turns with
//! the Earth: a canopy turning with the air feels none, one still in inertial space feels the
//! damping of minus the Earth's rate. On a small fast-turning sphere, where that rate is large.

use crate::common;

use chutesim_core::dynamics::twelve::{canopy_inertia, CanopyKinematics, TwelveDof};
use chutesim_core::dynamics::{Dynamics, Mode, Staging};
use chutesim_core::model::Model;
use chutesim_core::state::{twelve, State12};
use serde_json::json;

const STAGE: usize = 1;

/// The notional 12-DOF on a 20 km sphere turning at 0.05 rad/s, its descent canopy with a
/// moment table of no static moment and the damping `cmq`.
fn model(cmq: f64) -> TwelveDof {
    let mut v = common::notional_json();
    v["model"] = json!("12dof");
    v["environment"]["earth"] =
        json!({"kind": "spherical", "radius_m": 2.0e4, "rotation_rps": 0.05});
    v["release"]["lat_deg"] = json!(30.0);
    v["stages"][STAGE]["aero_moment"] =
        json!({"alpha_deg": [0.0, 180.0], "cm": [0.0, 0.0], "cmq_per_rad": cmq});
    TwelveDof::new(Model::compile(&common::scenario(&v)).unwrap())
}

/// The descent canopy at line stretch with body rates `rates` (C axes).
fn with_rates(dy: &TwelveDof, rates: [f64; 3]) -> State12 {
    let y = dy.initial_state();
    let mut y = dy
        .line_stretch(&Mode::at_release(&dy.model), &y, STAGE)
        .unwrap();
    y[twelve::P] = rates[0];
    y[twelve::Q] = rates[1];
    y[twelve::R] = rates[2];
    y
}

/// The damping moment on the canopy (C axes): its inertia times the difference of the
/// angular accelerations with and without Cmq.
fn damping_moment(rates: impl Fn(&State12) -> [f64; 3]) -> [f64; 3] {
    let (damped, free) = (model(-2.0), model(0.0));
    let mode = common::attached(&damped.model, STAGE, 1.0, 1.0);
    // The rates may depend on the canopy's attitude at line stretch.
    let y = with_rates(&damped, [0.0; 3]);
    let y = with_rates(&damped, rates(&y));
    let (a, b) = (
        damped.derivative(&mode, 1.0, &y),
        free.derivative(&mode, 1.0, &y),
    );
    let inertia = canopy_inertia(&damped.model.stages[STAGE]);
    [twelve::P, twelve::Q, twelve::R].map(|i| (a[i] - b[i]) * inertia[i - twelve::P])
}

#[test]
fn the_damping_acts_on_the_rates_relative_to_the_turning_air() {
    let earth = model(0.0).model.env.rotating().unwrap().omega;
    // Turning with the air: its rates in C axes are the Earth's.
    let air_rates = |y: &State12| {
        let w = CanopyKinematics::from_state(y).c_ci * earth;
        [w.x, w.y, w.z]
    };
    let with_air = damping_moment(air_rates);
    assert!(with_air.iter().all(|m| *m == 0.0), "{with_air:?}");
    // Still in inertial space: damped as if turning at minus the Earth's rate.
    let still = damping_moment(|_| [0.0; 3]);
    let turning = damping_moment(|y| air_rates(y).map(|w| -w));
    let size = still.iter().map(|m| m.abs()).fold(0.0, f64::max);
    assert!(size > 0.0, "{still:?}");
    for (s, t) in still.iter().zip(&turning) {
        // omega_r = -Omega in the one case and -2 Omega in the other: twice the moment.
        assert!((2.0 * s - t).abs() <= 1e-9 * size, "{still:?} {turning:?}");
    }
}

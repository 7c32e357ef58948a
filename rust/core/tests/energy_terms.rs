//! The energy audit's terms where they are computed only when needed (`add_canopy_energy`:
//! the canopy's air data, fraction, axes and force; `forebody_energy`: the air exchange):
//! each skipped piece is checked to be present wherever it counts, against what the model's
//! own functions give for it, so a skip taken in the wrong case fails here.

use crate::common;
use chutesim_core::dynamics::canopy::added_mass;
use chutesim_core::dynamics::nine::NineDof;
use chutesim_core::dynamics::twelve::TwelveDof;
use chutesim_core::dynamics::{AirExchange, Dynamics, EnergyBudget, EnergyTerms, Mode, Staging};
use chutesim_core::model::Model;
use nalgebra::{SVector, Vector3};
use serde_json::{json, Value};

/// The descent stage (index 1) of the notional case.
const STAGE: usize = 1;

/// A wind that turns and falls off between the forebody (released at 60 m, flying north)
/// and the canopy trailing above it: the canopy's air moves south of the reference air's,
/// with the canopy's drag.
fn shear() -> Value {
    json!({"alt_m": [0.0, 40.0, 60.0, 100.0], "north_mps": [0.0, 2.0, 9.0, -3.0],
           "east_mps": [0.0, -1.0, 4.0, 0.0]})
}

/// The notional case diving at 30 deg (its canopy trails above the forebody), edited.
fn notional_with(edit: impl FnOnce(&mut Value)) -> Model {
    let mut v = common::notional_json();
    v["release"]["flight_path_deg"] = json!(-30.0);
    edit(&mut v);
    Model::compile(&common::scenario(&v)).unwrap()
}

/// The release state with the descent canopy just stretched behind it (the 9-DOF's swung
/// a little), the canopy mode half way through its fill, at t = 0.3 s.
fn attached<const N: usize, D: Dynamics<N> + Staging<N>>(
    dy: &D,
    m: &Model,
) -> (Mode, SVector<f64, N>) {
    let mode = common::attached(m, STAGE, 0.2, 0.6);
    let mut y = dy.line_stretch(&mode, &dy.initial_state(), STAGE).unwrap();
    // Some swing and its rate, so that the canopy is off the forebody's wake line.
    if N == chutesim_core::state::nine::N {
        y[chutesim_core::state::nine::G2] = 0.1;
        y[chutesim_core::state::nine::G2_DOT] = 0.3;
        y[chutesim_core::state::nine::G3_DOT] = -0.2;
    }
    (mode, y)
}

const T: f64 = 0.3;

fn nine(m: Model) -> (EnergyTerms, AirExchange, NineDof) {
    let dy = NineDof::new(m);
    let (mode, y) = attached(&dy, &dy.model);
    (dy.energy(&mode, T, &y), dy.air_exchange(&mode, T, &y), dy)
}

/// With a wind difference between the forebody and the canopy, the canopy force's work on it
/// is a source: the terms with the canopy's loads on and off differ by it, and it is positive
/// in this wind (a skip taken here would make them equal).
#[test]
fn the_canopy_force_works_on_a_wind_difference() {
    let loads_on = nine(notional_with(|v| v["environment"]["wind"] = shear())).0;
    let loads_off = nine(notional_with(|v| {
        v["environment"]["wind"] = shear();
        common::canopy_loads_off(v);
    }))
    .0;
    let power = loads_on.source_w - loads_off.source_w;
    assert!(
        power > 1.0,
        "canopy force's power on the wind difference: {power} W"
    );
    // Everything else is the same (the torsion's power is positive in neither).
    assert_eq!(
        loads_on.mechanical_j.to_bits(),
        loads_off.mechanical_j.to_bits()
    );
}

/// In a uniform wind the canopy's air moves with the reference air: its force does no work
/// on the (zero) difference, the terms are those without any canopy force, and the audit's
/// air exchange is there (a wind profile) and equal to the one the audit takes inside a step.
#[test]
fn a_uniform_wind_gives_the_canopy_force_no_work_and_keeps_the_air_exchange() {
    let uniform = |v: &mut Value| {
        v["environment"]["wind_perturbation"] = json!({"speed_mps": 6.0, "toward_deg": 30.0});
    };
    let (on, air, _) = nine(notional_with(uniform));
    let off = nine(notional_with(|v| {
        uniform(v);
        common::canopy_loads_off(v);
    }))
    .0;
    assert_eq!(on.source_w.to_bits(), off.source_w.to_bits());
    assert!(on.air.mass_kg > 0.0);
    assert_eq!(on.air.mass_kg.to_bits(), air.mass_kg.to_bits());
    for k in 0..3 {
        assert_eq!(
            on.air.momentum_ned[k].to_bits(),
            air.momentum_ned[k].to_bits()
        );
    }
    assert_eq!(on.air.alt_m.to_bits(), air.alt_m.to_bits());
    assert_eq!(on.air.climb_mps.to_bits(), air.climb_mps.to_bits());
}

/// In calm air the canopy's added mass still needs its air and fraction: it is the one
/// `added_mass` gives at the canopy's altitude and fraction, and its kinetic energy counts.
/// Without a wind profile the air exchange is not filled (the audit's air work is zero).
#[test]
fn calm_air_keeps_the_added_mass_and_leaves_the_air_exchange_out() {
    let with_added = |v: &mut Value| {
        for st in v["stages"].as_array_mut().unwrap() {
            st["added_mass_coeff"] = json!(0.8);
        }
    };
    let (terms, air, dy) = nine(notional_with(with_added));
    let m = &dy.model;
    let (mode, _) = attached(&dy, m);
    let stage = &m.stages[STAGE];
    // The audit's air exchange inside a step computes the canopy's air and added mass on
    // its own path (`add_canopy_air_exchange`): its mass is the bodies' with the added mass.
    let m_a = air.mass_kg - mode.forebody_mass_kg - stage.mass_kg;
    assert!(m_a > 0.1, "added mass {m_a} kg");
    assert!(
        (terms.added_mass_kg - m_a).abs() < 1e-12 * air.mass_kg,
        "{} vs {m_a}",
        terms.added_mass_kg
    );
    // And it is `added_mass` at the canopy's fraction, at a density of the flight's air.
    let f = mode.canopy.unwrap().fraction(stage, T);
    let lo = added_mass(stage, m.env.air(200.0).density_kg_m3, f);
    let hi = added_mass(stage, m.env.air(0.0).density_kg_m3, f);
    assert!(lo <= m_a && m_a <= hi, "{lo} <= {m_a} <= {hi}");
    // Its kinetic energy: the terms without the added mass are lower by m_a v^2 / 2.
    let bare = nine(notional_with(|_| {})).0;
    let want = 0.5 * terms.added_mass_kg * terms.canopy_speed2;
    let got = terms.mechanical_j - bare.mechanical_j;
    assert!(want > 1.0, "{want} J");
    assert!(
        (got - want).abs() < 1e-12 * terms.mechanical_j.abs(),
        "{got} vs {want}"
    );
    // No wind profile: the air exchange is left at its default.
    assert_eq!(terms.air.mass_kg, 0.0);
    assert_eq!(terms.air.momentum_ned, Vector3::zeros());
}

/// The 12-DOF's canopy (its own attitude and position) takes the same lazy path: a sheared
/// wind's work by its force is a source there too.
#[test]
fn the_twelve_dof_canopy_force_works_on_a_wind_difference() {
    let terms = |edit: &dyn Fn(&mut Value)| {
        let dy = TwelveDof::new(notional_with(|v| {
            v["model"] = json!("12dof");
            edit(v)
        }));
        let (mode, y) = attached(&dy, &dy.model);
        dy.energy(&mode, T, &y)
    };
    let on = terms(&|v| v["environment"]["wind"] = shear());
    let off = terms(&|v| {
        v["environment"]["wind"] = shear();
        common::canopy_loads_off(v);
    });
    let power = on.source_w - off.source_w;
    assert!(
        power > 1.0,
        "canopy force's power on the wind difference: {power} W"
    );
}

//! The lane path of the 9-DOF right-hand side against its scalar path, bit for bit: four
//! dispersed samples of the default study in random states and modes, evaluated together
//! (`derivatives_lanes`) and one by one, and the observation path's derivative and loads
//! (`evaluate::<true>`) against the derivative's.

use std::sync::OnceLock;

use proptest::prelude::*;

use super::*;
use crate::config::ScenarioConfig;
use crate::dynamics::CanopyMode;
use crate::mc::study::Study;
use crate::state::forebody;

const SCENARIO: &str = include_str!("../../tests/data/mc_default_scenario.json");
const DISPERSIONS: &str = include_str!("../../tests/data/mc_default_dispersions.json");
const NOTIONAL: &str = include_str!("../../tests/data/notional_laydown.json");

/// Samples 0..4 of the default study (each with its own masses, tables, wind, atmosphere).
fn dispersed() -> &'static [NineDof; 4] {
    static MODELS: OnceLock<[NineDof; 4]> = OnceLock::new();
    MODELS.get_or_init(|| {
        let study = Study::new(SCENARIO, DISPERSIONS).expect("study");
        std::array::from_fn(|i| {
            let json = study.sample_json(11, i as u64).expect("sample");
            let cfg = ScenarioConfig::from_json(&json).expect("scenario");
            NineDof::new(Model::compile(&cfg).expect("compiles"))
        })
    })
}

/// One lane's random inputs: the state's perturbation and the mode's choices.
#[derive(Clone, Debug)]
struct LaneInput {
    y: [f64; nine::N],
    t: f64,
    stage: Option<usize>,
    roll_control: bool,
    f_start: f64,
    t_fill_s: f64,
}

fn lane_input() -> impl Strategy<Value = LaneInput> {
    let forebody = (
        (-2000.0..2000.0f64, -300.0..300.0f64, -800.0..-1.0f64),
        (-60.0..330.0f64, -80.0..80.0f64, -80.0..80.0f64),
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
        (-4.0..4.0f64, -4.0..4.0f64, -4.0..4.0f64),
    );
    let canopy = (
        (-0.75..0.75f64, -0.75..0.75f64, -6.0..6.0f64, -6.0..6.0f64),
        (-3.5..3.5f64, -12.0..12.0f64),
    );
    let mode = (
        prop_oneof![Just(None), Just(Some(0usize)), Just(Some(1usize))],
        any::<bool>(),
        0.0..1.0f64,
        0.05..3.0f64,
        0.0..12.0f64,
    );
    (forebody, canopy, mode).prop_map(|(f, c, m)| {
        let ((x, yy, z), (u, v, w), (qw, qx, qy, qz), (p, q, r)) = f;
        let ((g2, g3, g2d, g3d), (xi, spin)) = c;
        let mut y = [0.0; nine::N];
        y[forebody::X] = x;
        y[forebody::Y] = yy;
        y[forebody::Z] = z;
        y[forebody::U] = u;
        y[forebody::V] = v;
        y[forebody::W] = w;
        // A quaternion off the unit sphere (the state's drifts): kept away from zero.
        y[forebody::QW] = qw + 1.5_f64.copysign(qw);
        y[forebody::QX] = qx;
        y[forebody::QY] = qy;
        y[forebody::QZ] = qz;
        y[forebody::P] = p;
        y[forebody::Q] = q;
        y[forebody::R] = r;
        y[nine::G2] = g2;
        y[nine::G3] = g3;
        y[nine::G2_DOT] = g2d;
        y[nine::G3_DOT] = g3d;
        y[nine::XI] = xi;
        y[nine::SPIN] = spin;
        let (stage, roll_control, f_start, t_fill_s, t) = m;
        LaneInput {
            y,
            t,
            stage,
            roll_control,
            f_start,
            t_fill_s,
        }
    })
}

fn mode_of(d: &NineDof, input: &LaneInput) -> Mode {
    let mut mode = Mode::at_release(&d.model);
    mode.roll_control = input.roll_control;
    if let Some(stage) = input.stage {
        mode.forebody_mass_kg -= d.model.stages[stage].mass_kg;
        mode.canopy = Some(CanopyMode {
            stage,
            t_line_stretch_s: 0.3 * input.t,
            phase: 0,
            t_phase_s: 0.3 * input.t,
            f_start: input.f_start,
            t_fill_s: input.t_fill_s,
            canopies: Default::default(),
        });
    }
    mode
}

fn loads_bits(l: &Loads) -> Vec<u64> {
    let mut v = vec![
        l.alt_m,
        l.q_pa,
        l.axial_accel_mps2,
        l.riser_force_n,
        l.canopy_q_pa,
        l.alpha_total_rad,
        l.mach,
        l.canopy_mach,
        l.canopy_trail_m,
    ];
    v.extend(l.incidence_deg);
    v.extend(l.canopy_riser_force_n);
    v.iter().map(|x| x.to_bits()).collect()
}

fn bits(dy: &State9) -> Vec<u64> {
    dy.iter().map(|x| x.to_bits()).collect()
}

/// Checks every lane of `derivatives_lanes` on `calls` against its scalar evaluation, and the
/// scalar flat path against the observation path.
fn check_lanes(calls: &[LaneCall<'_>]) -> Result<(), TestCaseError> {
    let mut out = vec![None; calls.len()];
    derivatives_lanes(calls, |j, dy, loads| {
        assert!(out[j].is_none(), "one answer a call");
        out[j] = Some((dy, loads));
    });
    for (c, got) in calls.iter().zip(&out) {
        let (dy, loads) = got.as_ref().expect("every call answered");
        let (dy1, loads1) = c.dynamics.derivative_with_loads(c.mode, c.t, c.y);
        prop_assert_eq!(bits(dy), bits(&dy1));
        prop_assert_eq!(loads_bits(loads), loads_bits(&loads1));
        let full = c.dynamics.evaluate::<true>(c.mode, c.t, c.y);
        prop_assert_eq!(bits(&full.dy), bits(&dy1));
        prop_assert_eq!(loads_bits(&full.loads), loads_bits(&loads1));
    }
    Ok(())
}

/// Evaluates the lanes `inputs` (each on its model in `models`, or all on `models[0]`) together
/// and one by one ([`check_lanes`]).
fn check_inputs(models: &[&NineDof], inputs: &[LaneInput]) -> Result<(), TestCaseError> {
    let model = |k: usize| models[k.min(models.len() - 1)];
    let owned: Vec<(Mode, State9)> = inputs
        .iter()
        .enumerate()
        .map(|(k, input)| (mode_of(model(k), input), State9::from_row_slice(&input.y)))
        .collect();
    let calls: Vec<LaneCall<'_>> = owned
        .iter()
        .zip(inputs)
        .enumerate()
        .map(|(k, ((mode, y), input))| LaneCall {
            dynamics: model(k),
            mode,
            t: input.t,
            y,
        })
        .collect();
    check_lanes(&calls)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Four dispersed samples in random states and modes (with and without a canopy, either
    /// stage, roll control on or off), evaluated together and alone.
    #[test]
    fn each_lane_is_its_scalar_evaluation(inputs in proptest::array::uniform4(lane_input())) {
        let models: Vec<&NineDof> = dispersed().iter().collect();
        check_inputs(&models, &inputs)?;
    }

    /// The same four samples all in one mode's shape (the descent stage attached, roll
    /// control on), so that no lane is blended with another arm.
    #[test]
    fn a_full_group_is_each_lane_alone(inputs in proptest::array::uniform4(lane_input())) {
        let models: Vec<&NineDof> = dispersed().iter().collect();
        let same = inputs
            .map(|input| LaneInput { stage: Some(1), roll_control: true, ..input });
        check_inputs(&models, &same)?;
    }
}

/// In still air, lanes at rest (below the minimum air speed: no loads) beside moving lanes,
/// and a canopy in reversed flow: the branches taken by some lanes only.
#[test]
fn lanes_that_branch_apart_keep_their_own_arm() {
    let mut cfg = ScenarioConfig::from_json(NOTIONAL).expect("scenario");
    cfg.environment.wind = None;
    let d = NineDof::new(Model::compile(&cfg).expect("compiles"));
    let base = LaneInput {
        y: [0.0; nine::N],
        t: 1.0,
        stage: Some(1),
        roll_control: false,
        f_start: 0.4,
        t_fill_s: 0.8,
    };
    let mut rest = base.clone();
    rest.y[forebody::QW] = 1.0;
    rest.y[forebody::Z] = -100.0;
    let mut moving = rest.clone();
    moving.y[forebody::U] = 80.0;
    moving.y[forebody::W] = 5.0;
    let mut reversed = rest.clone();
    reversed.y[forebody::U] = -30.0;
    reversed.y[nine::G2] = 0.2;
    let mut swinging = moving.clone();
    swinging.y[nine::G3] = 0.5;
    swinging.y[nine::XI] = 0.7;
    for group in [
        [&rest, &moving, &reversed, &swinging],
        [&moving, &rest, &rest, &rest],
        [&reversed, &swinging, &moving, &rest],
    ] {
        let inputs: Vec<LaneInput> = group.iter().map(|i| (*i).clone()).collect();
        check_inputs(&[&d], &inputs).expect("lanes match");
    }
}

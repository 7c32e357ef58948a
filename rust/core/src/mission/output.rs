//! The outputs of a trajectory, each declared once as (name, unit, accessor): the channels of
//! its time history, and the summary's scalar fields and per-stage fields. The bindings, the
//! Monte Carlo batch columns and the Python layer all take their names from these tables.

use crate::dynamics::Observation;
use crate::mission::{CanopySummary, StageSummary, Summary};

/// One output of `T`: its name, its unit and how to read it.
pub struct Field<T> {
    pub name: &'static str,
    pub unit: &'static str,
    pub get: fn(&T) -> f64,
}

const fn field<T>(name: &'static str, unit: &'static str, get: fn(&T) -> f64) -> Field<T> {
    Field { name, unit, get }
}

/// A scalar field of the trajectory summary (a Monte Carlo output column).
pub type SummaryField = Field<Summary>;

/// A per-stage field of the summary (Monte Carlo column `<stage>.<name>`).
pub type StageField = Field<StageSummary>;

const fn sf(name: &'static str, unit: &'static str, get: fn(&Summary) -> f64) -> SummaryField {
    field(name, unit, get)
}

const fn stf(name: &'static str, unit: &'static str, get: fn(&StageSummary) -> f64) -> StageField {
    field(name, unit, get)
}

/// The summary's scalar fields, in Monte Carlo column order (NaN where the flight never got
/// there).
pub const SUMMARY_FIELDS: &[SummaryField] = &[
    sf("impact_downrange_m", "m", |s| s.impact_downrange_m),
    sf("impact_crossrange_m", "m", |s| s.impact_crossrange_m),
    sf("impact_lat_deg", "deg", |s| s.impact_lat_deg),
    sf("impact_lon_deg", "deg", |s| s.impact_lon_deg),
    sf("impact_time_s", "s", |s| s.impact_time_s),
    sf("impact_speed_mps", "m/s", |s| s.impact_speed_mps),
    sf("impact_path_angle_deg", "deg", |s| s.impact_path_angle_deg),
    sf("impact_theta_deg", "deg", |s| s.impact_theta_deg),
    sf("impact_psi_deg", "deg", |s| s.impact_psi_deg),
    sf("impact_phi_deg", "deg", |s| s.impact_phi_deg),
    sf("impact_heading_deg", "deg", |s| s.impact_heading_deg),
    sf("impact_pitch_deg", "deg", |s| s.impact_pitch_deg),
    sf("impact_bank_deg", "deg", |s| s.impact_bank_deg),
    sf("impact_alpha_total_deg", "deg", |s| {
        s.impact_alpha_total_deg
    }),
    sf("apex_alt_m", "m", |s| s.apex_alt_m),
    sf("apex_time_s", "s", |s| s.apex_time_s),
    sf("peak_axial_g", "g", |s| s.peak_axial_g),
    sf("peak_q_pa", "Pa", |s| s.peak_q_pa),
    sf("end_time_s", "s", |s| s.end_time_s),
];

/// The per-stage fields of the summary.
pub const STAGE_FIELDS: &[StageField] = &[
    stf("line_stretch_time_s", "s", |s| s.line_stretch_time_s),
    stf("line_stretch_speed_mps", "m/s", |s| {
        s.line_stretch_speed_mps
    }),
    stf("peak_riser_force_n", "N", |s| s.peak_riser_force_n),
    stf("peak_riser_force_time_s", "s", |s| {
        s.peak_riser_force_time_s
    }),
    stf("peak_canopy_q_pa", "Pa", |s| s.peak_canopy_q_pa),
    stf("peak_axial_g", "g", |s| s.peak_axial_g),
    stf("margin_of_safety", "-", |s| s.margin_of_safety),
    stf("deploy_time_s", "s", |s| s.deploy_time_s),
    stf("peak_snatch_force_n", "N", |s| s.peak_snatch_force_n),
    stf("snatch_is_estimate", "-", |s| s.snatch_is_estimate),
    stf("snatch_margin_of_safety", "-", |s| {
        s.snatch_margin_of_safety
    }),
];

/// A per-canopy field of a stage's summary (`summary()["stages"][k]["canopies"][i]`).
pub type CanopyField = Field<CanopySummary>;

/// The per-canopy fields of a stage's summary.
pub const CANOPY_FIELDS: &[CanopyField] = &[
    field("peak_riser_force_n", "N", |c: &CanopySummary| {
        c.peak_riser_force_n
    }),
    field("peak_riser_force_time_s", "s", |c: &CanopySummary| {
        c.peak_riser_force_time_s
    }),
];

/// A channel of the time history.
pub type Channel = Field<Observation>;

const fn ch(name: &'static str, unit: &'static str, get: fn(&Observation) -> f64) -> Channel {
    field(name, unit, get)
}

/// Degrees from radians, for the published angle channels.
fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

pub const CHANNELS: &[Channel] = &[
    ch("downrange_m", "m", |o| o.position_m[0]),
    ch("crossrange_m", "m", |o| o.position_m[1]),
    ch("alt_m", "m", |o| o.alt_m),
    ch("lat_deg", "deg", |o| deg(o.lat_rad)),
    ch("lon_deg", "deg", |o| deg(o.lon_rad)),
    ch("vn_mps", "m/s", |o| o.velocity_ned_mps[0]),
    ch("ve_mps", "m/s", |o| o.velocity_ned_mps[1]),
    ch("vd_mps", "m/s", |o| o.velocity_ned_mps[2]),
    ch("u_mps", "m/s", |o| o.velocity_body_mps[0]),
    ch("v_mps", "m/s", |o| o.velocity_body_mps[1]),
    ch("w_mps", "m/s", |o| o.velocity_body_mps[2]),
    ch("speed_mps", "m/s", |o| {
        let v = o.velocity_ned_mps;
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }),
    ch("airspeed_mps", "m/s", |o| o.airspeed_mps),
    ch("wind_n_mps", "m/s", |o| o.wind_ned_mps[0]),
    ch("wind_e_mps", "m/s", |o| o.wind_ned_mps[1]),
    ch("wind_d_mps", "m/s", |o| o.wind_ned_mps[2]),
    ch("flight_path_deg", "deg", |o| {
        let v = o.velocity_ned_mps;
        deg((-v[2]).atan2(v[0].hypot(v[1])))
    }),
    ch("mach", "-", |o| o.mach),
    ch("q_pa", "Pa", |o| o.q_pa),
    ch("alpha_deg", "deg", |o| deg(o.alpha_rad)),
    ch("beta_deg", "deg", |o| deg(o.beta_rad)),
    ch("alpha_total_deg", "deg", |o| deg(o.alpha_total_rad)),
    ch("theta_deg", "deg", |o| deg(o.euler_rad[0])),
    ch("psi_deg", "deg", |o| deg(o.euler_rad[1])),
    ch("phi_deg", "deg", |o| deg(o.euler_rad[2])),
    ch("heading_deg", "deg", |o| deg(o.heading_pitch_bank_rad[0])),
    ch("pitch_deg", "deg", |o| deg(o.heading_pitch_bank_rad[1])),
    ch("bank_deg", "deg", |o| deg(o.heading_pitch_bank_rad[2])),
    ch("p_dps", "deg/s", |o| deg(o.rates_rps[0])),
    ch("q_dps", "deg/s", |o| deg(o.rates_rps[1])),
    ch("r_dps", "deg/s", |o| deg(o.rates_rps[2])),
    ch("axial_accel_mps2", "m/s^2", |o| o.axial_accel_mps2),
    ch("axial_g", "g", |o| o.axial_accel_mps2 / crate::mission::G0),
    ch("riser_force_n", "N", |o| o.riser_force_n),
    ch("riser_strain", "-", |o| o.riser_strain),
    ch("forebody_mass_kg", "kg", |o| o.forebody_mass_kg),
    ch("stage", "-", |o| o.stage),
    ch("sigma_deg", "deg", |o| deg(o.sigma_rad)),
    ch("eta_deg", "deg", |o| deg(o.eta_rad)),
    ch("xi_deg", "deg", |o| deg(o.xi_rad)),
    ch("sigma_dot_dps", "deg/s", |o| deg(o.sigma_dot_rps)),
    ch("eta_dot_dps", "deg/s", |o| deg(o.eta_dot_rps)),
    ch("xi_dot_dps", "deg/s", |o| deg(o.xi_dot_rps)),
    ch("swing_deg", "deg", |o| deg(o.swing_rad)),
    ch("canopy_downrange_m", "m", |o| o.canopy_position_m[0]),
    ch("canopy_crossrange_m", "m", |o| o.canopy_position_m[1]),
    ch("canopy_alt_m", "m", |o| o.canopy_alt_m),
    ch("canopy_mach", "-", |o| o.canopy_mach),
    ch("canopy_q_pa", "Pa", |o| o.canopy_q_pa),
    ch("canopy_alpha_deg", "deg", |o| deg(o.canopy_alpha_rad)),
    ch("drag_area_m2", "m^2", |o| o.drag_area_m2),
    ch("inflation_fraction", "-", |o| o.inflation_fraction),
    ch("canopy0_drag_area_m2", "m^2", |o| o.canopy_drag_area_m2[0]),
    ch("canopy1_drag_area_m2", "m^2", |o| o.canopy_drag_area_m2[1]),
    ch("canopy2_drag_area_m2", "m^2", |o| o.canopy_drag_area_m2[2]),
    ch("canopy3_drag_area_m2", "m^2", |o| o.canopy_drag_area_m2[3]),
    ch("canopy0_riser_force_n", "N", |o| o.canopy_riser_force_n[0]),
    ch("canopy1_riser_force_n", "N", |o| o.canopy_riser_force_n[1]),
    ch("canopy2_riser_force_n", "N", |o| o.canopy_riser_force_n[2]),
    ch("canopy3_riser_force_n", "N", |o| o.canopy_riser_force_n[3]),
];

/// Channel values of one observation in `CHANNELS` order.
pub fn channel_values(o: &Observation) -> impl Iterator<Item = f64> + '_ {
    CHANNELS.iter().map(move |c| (c.get)(o))
}

/// Names of the state components of a model with `n` states (see `state`).
pub fn state_names(n: usize) -> Vec<&'static str> {
    if n == crate::state::three::N {
        return vec!["x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"];
    }
    let forebody_channels = [
        "x_m", "y_m", "z_m", "u_mps", "v_mps", "w_mps", "qw", "qx", "qy", "qz", "p_rps", "q_rps",
        "r_rps",
    ];
    let nine = [
        "gamma2",
        "gamma3",
        "gamma2_dot_ps",
        "gamma3_dot_ps",
        "xi_rad",
        "canopy_spin_rps",
    ];
    let twelve = [
        "canopy_x_m",
        "canopy_y_m",
        "canopy_z_m",
        "canopy_vx_mps",
        "canopy_vy_mps",
        "canopy_vz_mps",
        "canopy_qw",
        "canopy_qx",
        "canopy_qy",
        "canopy_qz",
        "canopy_p_rps",
        "canopy_q_rps",
        "canopy_r_rps",
    ];
    let mut v: Vec<&'static str> = forebody_channels.to_vec();
    if n == crate::state::nine::N {
        v.extend(nine);
    } else {
        v.extend(twelve);
        // The independent canopies' further blocks (`state::independent`).
        for block in INDEPENDENT_BLOCKS
            .iter()
            .take(n.saturating_sub(crate::state::twelve::N) / crate::state::independent::LEN)
        {
            v.extend(block);
        }
    }
    v
}

/// A further canopy body's state names (`state::independent`): as the 12-DOF's canopy's,
/// prefixed `canopy<k>_`.
macro_rules! canopy_block {
    ($k:literal) => {
        [
            concat!("canopy", $k, "_x_m"),
            concat!("canopy", $k, "_y_m"),
            concat!("canopy", $k, "_z_m"),
            concat!("canopy", $k, "_vx_mps"),
            concat!("canopy", $k, "_vy_mps"),
            concat!("canopy", $k, "_vz_mps"),
            concat!("canopy", $k, "_qw"),
            concat!("canopy", $k, "_qx"),
            concat!("canopy", $k, "_qy"),
            concat!("canopy", $k, "_qz"),
            concat!("canopy", $k, "_p_rps"),
            concat!("canopy", $k, "_q_rps"),
            concat!("canopy", $k, "_r_rps"),
        ]
    };
}

const INDEPENDENT_BLOCKS: [[&str; 13]; 3] = [canopy_block!(1), canopy_block!(2), canopy_block!(3)];

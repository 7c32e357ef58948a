//! Physical constants, declared once: the core's models use them and the Python package reads
//! them through `_core.CONSTANTS` (see [`ALL`]), so that no value is written twice.
//!
//! The atmosphere's are those of the U.S. Standard Atmosphere 1976 document.

/// Effective Earth radius of the geopotential formula, m (US76).
pub const R0_M: f64 = 6_356_766.0;
/// Standard sea-level gravity, m/s² (US76).
pub const G0_MPS2: f64 = 9.80665;
/// Universal gas constant of the 1976 standard, J/(kmol·K). (Not the CODATA value: the
/// standard's tables were computed with this one.)
pub const R_STAR_J_KMOL_K: f64 = 8314.32;
/// Sea-level mean molecular weight of air, kg/kmol (US76).
pub const M0_KG_KMOL: f64 = 28.9644;
/// Ratio of specific heats of air (US76).
pub const GAMMA_AIR: f64 = 1.4;
/// Specific gas constant of air R*/M0, J/(kg·K).
pub const R_AIR_J_KG_K: f64 = R_STAR_J_KMOL_K / M0_KG_KMOL;

/// Every constant by the name Python reads it under (`_core.CONSTANTS[name]`).
pub const ALL: [(&str, f64); 6] = [
    ("g0_mps2", G0_MPS2),
    ("r0_m", R0_M),
    ("r_star_j_kmol_k", R_STAR_J_KMOL_K),
    ("m0_kg_kmol", M0_KG_KMOL),
    ("gamma_air", GAMMA_AIR),
    ("r_air_j_kg_k", R_AIR_J_KG_K),
];

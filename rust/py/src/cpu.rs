//! The x86 features this build's code uses, as markers in the extension's read-only data.
//! `python/chutesim/_cpu.py` finds them in the file before loading the extension and refuses
//! a CPU that lacks one (which would otherwise die of SIGILL at the first such instruction).
//! The markers are also the module's `CPU_FEATURES`, which keeps them referenced.

/// The marker of each enabled feature: the prefix `_cpu.MARKER`, the Rust name, `;`.
macro_rules! enabled_markers {
    ($($feature:literal),* $(,)?) => {
        &[$(
            #[cfg(target_feature = $feature)]
            concat!("chutesim-cpu-feature:", $feature, ";"),
        )*]
    };
}

/// Every feature of the x86-64 levels v2 and v3 (`.cargo/config.toml` builds for v3).
pub static MARKERS: &[&str] = enabled_markers!(
    "sse3",
    "ssse3",
    "sse4.1",
    "sse4.2",
    "popcnt",
    "cmpxchg16b",
    "avx",
    "avx2",
    "bmi1",
    "bmi2",
    "f16c",
    "fma",
    "lzcnt",
    "movbe",
    "xsave",
);

/// The length of the markers' prefix (not written out again here: a bare copy of it in the
/// read-only data would look like the start of a marker).
const PREFIX_LEN: usize = 21;

/// The enabled features' names, from the markers.
pub fn features() -> Vec<&'static str> {
    MARKERS
        .iter()
        .map(|m| &m[PREFIX_LEN..m.len() - 1])
        .collect()
}

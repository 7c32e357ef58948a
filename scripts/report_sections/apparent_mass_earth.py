"""Section 8.2 of the validation report: the apparent-mass tensor on a rotating Earth and in a
wind shear (docs/model.md §12.2). The figures are the ones
``rust/core/tests/apparent_mass_earth.rs`` records; nothing is flown here."""

from __future__ import annotations

from .figures import FigureSet, checks_table, missing

CASES = (
    (
        "apparent_mass_earth.jacobi",
        "Every aerodynamic load off, undamped riser and torsion, on a 20 km sphere turning at "
        "0.05 rad/s (at 80° N, released at 40 m/s): the rotating frame's Jacobi energy with "
        "the air's ½(w·Aw + ω_r·A_r ω_r), relative to the kinetic energy relative to the "
        "Earth, over 0.4 s of RK4; constant while the tensor is, falling by the growth's share "
        "while it grows. With the inertial rates in place of ω_r the constant-tensor residual "
        "is 1.4e-8; without the air parcel's acceleration on the tensor, 1.7e-2.",
    ),
    (
        "apparent_mass_earth.frame",
        "The notional 12-DOF with the tensor (1.0, 0.5, 0.1) on a round Earth, still and "
        "turning, at the equator and at 89° N: the rotation's effect on the impact point, "
        "time and speed with the tensor against the same effect without it.",
    ),
    (
        "apparent_mass_earth.shear_budget",
        "The exact energy budget in a linear 0.1 /s wind shear, every other load off: the "
        "audit's energy changes by the moving reference air's work and the tensor's turn "
        "against the wind difference between the bodies (relative to the energy, 0.4 s).",
    ),
    (
        "apparent_mass_earth.shear_flights",
        "Whole flights, every other aerodynamic load off, in a strong shear: the rise the "
        "audit finds.",
    ),
)


def section_apparent_mass_earth(figs: FigureSet) -> list[str]:
    """The lines of §8.2."""
    lines = [
        "### 8.2 The apparent-mass tensor on a rotating Earth and in wind",
        "",
        "On a rotating Earth the tensor acts on the canopy's motion relative to the air that "
        "turns with the Earth ([model.md](model.md) §12.2). An isotropic tensor (k, k, 0) at a "
        "constant fraction in air of constant density is the scalar added mass k term for term "
        "(`an_isotropic_tensor_is_the_scalar_added_mass_on_the_rotating_earth`: the state "
        "derivative to 2e-16 and the audit's energy, sources and air momentum to rounding, on "
        "the flat Earth, WGS-84 and a fast-turning sphere, in wind). "
        "`rust/core/tests/apparent_mass_earth.rs` also records:",
        "",
    ]
    for case, text in CASES:
        fig = figs.get(case)
        lines += [text, "", checks_table(fig) if fig is not None else missing(case), ""]
    return lines

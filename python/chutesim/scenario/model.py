"""The scenario model: frozen, typed containers over the core's scenario document.

The core owns the document: its serde types (``rust/core/src/config/``) declare the fields and
defaults, its compiler (``rust/core/src/compile/``) every rule. These classes name the same
fields (checked against the core's generated JSON Schema at import, see
:func:`chutesim.scenario.fields.core_document`),
with SI units (angles in degrees where the name ends in
``_deg``), the core's defaults and the same ``kind`` tags for the tagged variants
(:class:`Gravity`, :class:`NormalForce`, :class:`Inflation`, :class:`Trigger`, :class:`Action`,
which are one class each with a ``kind`` and the union of the variants' fields; a field that
does not apply to the kind stays ``None``). :meth:`Scenario.to_core_dict` gives exactly the
core's dict (tables as lists); :meth:`Scenario.from_dict` reads it back.

A :class:`Scenario` is validated once, by the core, when it is built; a bad input raises
:class:`~chutesim.errors.ScenarioError` (tables: :class:`~chutesim.errors.TableError`, events:
:class:`~chutesim.errors.EventError`) naming the field by its dotted path
(``stages[1].riser_length_m``) and the value. The parts (a :class:`Stage`, a :class:`Release`)
only check that their values are of the document's types; their rules apply when they are part
of a scenario.
Objects are immutable (tables are read-only numpy arrays); make changed copies with
``dataclasses.replace``, :meth:`~chutesim.scenario.fields.Node.replace`, or with dotted paths::

    s = Scenario.default()
    s.get("stages.descent.ct_scale")              # a stage (or event) by name
    s2 = s.with_value("release.mach", 0.9)
    s3 = s.with_values({"stages[0].mass_kg": 13.0, "forebody.aero.ca[0][5]": 0.4})

Scenario files are TOML with tables inline or in CSV files: see :mod:`chutesim.scenario.toml_io`.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from chutesim import _core
from chutesim.errors import EventError, ScenarioError
from chutesim.scenario.fields import (
    ArrayT,
    BoolT,
    Direction,
    FloatArray,
    FloatT,
    IntT,
    Node,
    NodeT,
    SeqT,
    StrT,
    Tagged,
    core_document,
    typed_field,
)
from chutesim.scenario.html import scenario_html
from chutesim.scenario.toml_io import (
    CsvResolver,
    CsvSpec,
    CsvWriter,
    parse_toml_text,
    read_toml_document,
    write_toml_document,
)

__all__ = [
    "Action",
    "CpasPhase",
    "Atmosphere",
    "Deployment",
    "End",
    "Earth",
    "Environment",
    "Event",
    "Failure",
    "Forebody",
    "ForebodyAero",
    "Gravity",
    "Inflation",
    "NormalForce",
    "ReefStage",
    "Release",
    "Riser",
    "RollControl",
    "Scenario",
    "Stage",
    "Trigger",
    "Turbulence",
    "Wake",
    "Wind",
    "WindPerturbation",
]


# ---------------------------------------------------------------------------------------------
# Environment


@dataclass(frozen=True, eq=False)
@core_document("GravityConfig")
class Gravity(Tagged):
    """``kind="constant"`` (``g_mps2``) or ``"inverse_square"`` (``mu_m3_s2``, ``radius_m``)."""

    kind: str = typed_field(StrT(), "constant")
    g_mps2: float | None = typed_field(FloatT(optional=True), None)
    mu_m3_s2: float | None = typed_field(FloatT(optional=True), None)
    radius_m: float | None = typed_field(FloatT(optional=True), None)

    @classmethod
    def constant(cls, g_mps2: float | None = None) -> Gravity:
        """Uniform gravity; ``None``: the core's standard 9.80665 m/s^2."""
        return cls("constant", g_mps2=g_mps2)

    @classmethod
    def inverse_square(
        cls, mu_m3_s2: float | None = None, radius_m: float | None = None
    ) -> Gravity:
        """Point-mass gravity; ``None``: the core's Earth values."""
        return cls("inverse_square", mu_m3_s2=mu_m3_s2, radius_m=radius_m)


@dataclass(frozen=True, eq=False)
@core_document("EarthConfig")
class Earth(Tagged):
    """The Earth: ``kind="flat"`` (flat and still, the default), ``"wgs84"`` (rotating WGS-84
    ellipsoid with J2 gravity) or ``"spherical"`` (rotating sphere: ``radius_m``,
    ``mu_m3_s2``, ``rotation_rps``). A round Earth has its own gravity (leave
    ``environment.gravity`` unset). See docs/environment.md."""

    kind: str = typed_field(StrT(), "flat")
    radius_m: float | None = typed_field(FloatT(optional=True), None)
    mu_m3_s2: float | None = typed_field(FloatT(optional=True), None)
    rotation_rps: float | None = typed_field(FloatT(optional=True), None)


_WIND_CSV = CsvSpec(
    "wind",
    "alt_m",
    "field",
    "wind toward which the air moves (north, east components, m/s) vs altitude above ground",
)


@dataclass(frozen=True, eq=False)
@core_document("WindConfig")
class Wind(Node):
    """Wind profile (north, east components toward which the air moves) vs altitude AGL."""

    alt_m: FloatArray = typed_field(ArrayT(1))
    north_mps: FloatArray = typed_field(ArrayT(1, grid="alt_m", csv=_WIND_CSV))
    east_mps: FloatArray = typed_field(ArrayT(1, grid="alt_m", csv=_WIND_CSV))
    speed_scale: float = typed_field(FloatT())
    direction_offset_deg: float = typed_field(FloatT(direction=Direction()))


@dataclass(frozen=True, eq=False)
@core_document("WindPerturbationConfig")
class WindPerturbation(Node):
    """A uniform wind added at every altitude on top of ``environment.wind`` (on calm air when
    there is none): ``speed_mps`` (>= 0) toward ``toward_deg`` (clockwise from north, 90 =
    toward east). Zero by default; the handle a dispersion study uses to perturb the
    scenario's own wind."""

    speed_mps: float = typed_field(FloatT())
    toward_deg: float = typed_field(FloatT(direction=Direction(magnitude="speed_mps")))


_SOUNDING_CSV = CsvSpec(
    "sounding",
    "alt_m",
    "field",
    "sounding: temperature_k, pressure_pa and the wind toward which the air moves "
    "(wind_north_mps, wind_east_mps) vs geometric altitude above mean sea level",
)
_SOUNDING_WIND = (
    "wind_alt_m",
    CsvSpec(
        "sounding_wind",
        "wind_alt_m",
        "field",
        "sounding: the wind toward which the air moves (wind_north_mps, wind_east_mps) on its "
        "own levels, vs geometric altitude above mean sea level",
    ),
)


@dataclass(frozen=True, eq=False)
@core_document("AtmosphereConfig")
class Atmosphere(Tagged):
    """``kind="us76"`` (the default) or ``"sounding"``: a profile vs geometric altitude above
    mean sea level (``alt_m``, ``temperature_k``, ``pressure_pa``, optional
    ``virtual_temperature_k`` of moist air, optional ``wind_north_mps`` / ``wind_east_mps``
    toward which the air moves, on ``alt_m`` or on their own levels ``wind_alt_m``,
    ``blend_depth_m`` of the blend into US76 above its top, informational ``source``). In a
    TOML file (or :meth:`from_dict`),
    ``file`` and ``format`` (``"wyoming"``, ``"igra2"``, ``"csv"``) read the arrays from a
    sounding file beside the scenario (:mod:`chutesim.environment.soundings`)."""

    kind: str = typed_field(StrT(), "us76")
    alt_m: FloatArray | None = typed_field(ArrayT(1, optional=True), None)
    temperature_k: FloatArray | None = typed_field(
        ArrayT(1, optional=True, grid="alt_m", csv=_SOUNDING_CSV), None
    )
    pressure_pa: FloatArray | None = typed_field(
        ArrayT(1, optional=True, grid="alt_m", csv=_SOUNDING_CSV), None
    )
    virtual_temperature_k: FloatArray | None = typed_field(
        ArrayT(1, optional=True, grid="alt_m", csv=_SOUNDING_CSV), None
    )
    wind_alt_m: FloatArray | None = typed_field(ArrayT(1, optional=True), None)
    wind_north_mps: FloatArray | None = typed_field(
        ArrayT(1, optional=True, grid="alt_m", csv=_SOUNDING_CSV, own_grid=_SOUNDING_WIND), None
    )
    wind_east_mps: FloatArray | None = typed_field(
        ArrayT(1, optional=True, grid="alt_m", csv=_SOUNDING_CSV, own_grid=_SOUNDING_WIND), None
    )
    blend_depth_m: float | None = typed_field(FloatT(optional=True), None)
    source: str | None = typed_field(StrT(optional=True), None)

    @classmethod
    def _build(cls, raw: Any, path: str, ctx: CsvResolver) -> Atmosphere:
        from chutesim.environment.soundings import sounding_reference

        return super()._build(sounding_reference(raw, path, ctx), path, ctx)


@dataclass(frozen=True, eq=False)
@core_document("TurbulenceConfig")
class Turbulence(Node):
    """MIL-HDBK-1797 turbulence: a frozen field of horizontal and vertical gusts vs altitude
    above ground (``kind`` ``"dryden"`` or ``"von_karman"``, ``severity``
    ``"light"``/``"moderate"``/``"severe"``, optional ``wind_speed_20ft_mps``; ``vertical =
    False`` keeps the horizontal gusts only), realisation ``(seed, realization)``; a Monte
    Carlo study sets both per sample."""

    kind: str = typed_field(StrT())
    severity: str = typed_field(StrT())
    wind_speed_20ft_mps: float | None = typed_field(FloatT(optional=True), None)
    seed: int = typed_field(IntT())
    realization: int = typed_field(IntT())
    vertical: bool = typed_field(BoolT())


@dataclass(frozen=True, eq=False)
@core_document("EnvironmentConfig")
class Environment(Node):
    """Atmosphere (US76 or a sounding) with a temperature offset, flat ground, gravity,
    optional wind (plus an optional uniform ``wind_perturbation``) and turbulence."""

    atmosphere: Atmosphere = typed_field(NodeT(Atmosphere), factory=Atmosphere)
    temperature_offset_k: float = typed_field(FloatT())
    ground_alt_msl_m: float = typed_field(FloatT())
    gravity: Gravity = typed_field(NodeT(Gravity), factory=Gravity)
    wind: Wind | None = typed_field(NodeT(Wind, optional=True), None)
    wind_perturbation: WindPerturbation = typed_field(
        NodeT(WindPerturbation), factory=WindPerturbation
    )
    turbulence: Turbulence | None = typed_field(NodeT(Turbulence, optional=True), None)
    earth: Earth = typed_field(NodeT(Earth), factory=Earth)


# ---------------------------------------------------------------------------------------------
# Forebody


def _aero_csv(group: str, what: str) -> CsvSpec:
    return CsvSpec(group, "alpha_deg", None, f"forebody {what} vs total angle of attack and Mach")


_BODY_AXIS = {"alpha_beta": 3, "alpha_phi": 3}


def _coefficient(group: str, what: str) -> ArrayT:
    """A coefficient table: [alpha][mach] for ``total_alpha`` (a CSV file in a written TOML),
    [angle 1][angle 2][mach] for the body-axis kinds (inline)."""
    return ArrayT(
        2,
        optional=True,
        grid=("alpha_deg", "mach"),
        csv={"total_alpha": _aero_csv(group, what)},
        ndim_by_kind=_BODY_AXIS,
    )


def _body_table(optional: bool = True) -> ArrayT:
    return ArrayT(3, optional=optional)


@dataclass(frozen=True, eq=False)
@core_document("ForebodyAeroConfig")
class ForebodyAero(Tagged):
    """Forebody aerodynamic tables by ``kind``: ``"total_alpha"`` (the default: an
    axisymmetric body, ``ca``, ``cn``, ``cm`` ``[alpha][mach]`` over the total angle of attack
    0-180 deg), ``"alpha_beta"`` (the six body-axis coefficients ``ca``, ``cy``, ``cn``,
    ``cl_roll``, ``cm``, ``cn_yaw`` ``[alpha][beta][mach]``, alpha in -180..180 deg, beta in
    -90..90 deg) or ``"alpha_phi"`` (the same six ``[alpha_t][phi_a][mach]``, total angle
    0..180 deg and aerodynamic roll -180..180 deg). docs/model.md gives the conventions."""

    kind: str = typed_field(StrT(), "total_alpha")
    alpha_deg: FloatArray | None = typed_field(ArrayT(1, optional=True), None)
    beta_deg: FloatArray | None = typed_field(ArrayT(1, optional=True), None)
    alpha_t_deg: FloatArray | None = typed_field(ArrayT(1, optional=True), None)
    phi_a_deg: FloatArray | None = typed_field(ArrayT(1, optional=True), None)
    mach: FloatArray | None = typed_field(ArrayT(1, optional=True), None)
    ca: FloatArray | None = typed_field(_coefficient("forebody_CA", "axial force CA"), None)
    cy: FloatArray | None = typed_field(_body_table(), None)
    cn: FloatArray | None = typed_field(_coefficient("forebody_CN", "normal force CN"), None)
    cl_roll: FloatArray | None = typed_field(_body_table(), None)
    cm: FloatArray | None = typed_field(
        _coefficient("forebody_Cm", "pitching moment Cm about the CM"), None
    )
    cn_yaw: FloatArray | None = typed_field(_body_table(), None)
    cmq_per_rad: float | None = typed_field(FloatT(optional=True), None)
    clp_per_rad: float | None = typed_field(FloatT(optional=True), None)
    cnr_per_rad: float | None = typed_field(FloatT(optional=True), None)
    ca_scale: float | None = typed_field(FloatT(optional=True), None)
    cy_scale: float | None = typed_field(FloatT(optional=True), None)
    cn_scale: float | None = typed_field(FloatT(optional=True), None)
    cl_roll_scale: float | None = typed_field(FloatT(optional=True), None)
    cm_scale: float | None = typed_field(FloatT(optional=True), None)
    cn_yaw_scale: float | None = typed_field(FloatT(optional=True), None)


@dataclass(frozen=True, eq=False)
@core_document("ForebodyConfig")
class Forebody(Node):
    """The forebody (released vehicle) without its packed canopies."""

    structure_mass_kg: float = typed_field(FloatT())
    ixx_kgm2: float = typed_field(FloatT())
    iyy_kgm2: float = typed_field(FloatT())
    izz_kgm2: float = typed_field(FloatT())
    length_m: float = typed_field(FloatT())
    diameter_m: float = typed_field(FloatT())
    ref_area_m2: float = typed_field(FloatT())
    ref_length_m: float = typed_field(FloatT())
    cm_to_base_m: float = typed_field(FloatT())
    cg_offset_y_m: float = typed_field(FloatT())
    cg_offset_z_m: float = typed_field(FloatT())
    aero: ForebodyAero = typed_field(NodeT(ForebodyAero))


# ---------------------------------------------------------------------------------------------
# Parachute stages


@dataclass(frozen=True, eq=False)
@core_document("CanopyNormalForceConfig")
class NormalForce(Tagged):
    """Canopy normal force: ``kind="axisymmetric"`` (``cn_alpha_per_rad``) or ``"lifting"``
    (``cn_alpha_per_rad``, ``trim_alpha_deg``, ``cy_beta_per_rad``)."""

    kind: str = typed_field(StrT())
    cn_alpha_per_rad: float | None = typed_field(FloatT(optional=True), None)
    trim_alpha_deg: float | None = typed_field(FloatT(optional=True), None)
    cy_beta_per_rad: float | None = typed_field(FloatT(optional=True), None)

    @classmethod
    def axisymmetric(cls, cn_alpha_per_rad: float) -> NormalForce:
        return cls("axisymmetric", cn_alpha_per_rad=cn_alpha_per_rad)

    @classmethod
    def lifting(
        cls, cn_alpha_per_rad: float, trim_alpha_deg: float, cy_beta_per_rad: float
    ) -> NormalForce:
        return cls(
            "lifting",
            cn_alpha_per_rad=cn_alpha_per_rad,
            trim_alpha_deg=trim_alpha_deg,
            cy_beta_per_rad=cy_beta_per_rad,
        )


_INFLATION_CSV = {
    "shape": CsvSpec(
        "inflation_shape",
        "tau",
        "label",
        "normalised drag area CdS/CdS_full vs tau = (t - t_line_stretch)/t_fill, "
        "t_fill = n*D0/V at line stretch",
    ),
    "time": CsvSpec(
        "inflation_time",
        "t_s",
        "label",
        "normalised drag area CdS/CdS_full vs time since line stretch, s",
    ),
}


@dataclass(frozen=True, eq=False)
@core_document("InflationConfig")
class Inflation(Tagged):
    """Drag-area history: ``kind="shape"`` (``fill_constant``, ``tau``, ``fraction``),
    ``"time"`` (``t_s``, ``fraction``) or ``"cpas"`` (``fill_distance``, ``expopen``,
    ``overinflation``, ``ramp_down_s``: the CPAS law, docs/model.md §7.1)."""

    kind: str = typed_field(StrT())
    fill_constant: float | None = typed_field(FloatT(optional=True), None)
    fill_distance: float | None = typed_field(FloatT(optional=True), None)
    expopen: float | None = typed_field(FloatT(optional=True), None)
    overinflation: float | None = typed_field(FloatT(optional=True), None)
    ramp_down_s: float | None = typed_field(FloatT(optional=True), None)
    tau: FloatArray | None = typed_field(ArrayT(1, optional=True), None)
    t_s: FloatArray | None = typed_field(ArrayT(1, optional=True), None)
    fraction: FloatArray | None = typed_field(
        ArrayT(
            1,
            optional=True,
            grid={"shape": "tau", "time": "t_s"},
            csv=_INFLATION_CSV,
        ),
        None,
    )

    @classmethod
    def shape(cls, fill_constant: float, tau: Any, fraction: Any) -> Inflation:
        return cls("shape", fill_constant=fill_constant, tau=tau, fraction=fraction)

    @classmethod
    def time(cls, t_s: Any, fraction: Any) -> Inflation:
        return cls("time", t_s=t_s, fraction=fraction)

    @classmethod
    def cpas(
        cls, fill_distance: float, expopen: float, overinflation: float, ramp_down_s: float
    ) -> Inflation:
        return cls(
            "cpas",
            fill_distance=fill_distance,
            expopen=expopen,
            overinflation=overinflation,
            ramp_down_s=ramp_down_s,
        )


@dataclass(frozen=True, eq=False)
@core_document("WakeConfig")
class Wake(Node):
    """The forebody's wake on a canopy: its dynamic pressure over the free stream's
    (``q_ratio``) against the trailing distance, forebody base to canopy CM, over the forebody
    diameter (``x_over_d``); linear between, clamped beyond (docs/model.md §6.2.2)."""

    x_over_d: FloatArray = typed_field(ArrayT(1))
    q_ratio: FloatArray = typed_field(ArrayT(1, grid="x_over_d"))


@dataclass(frozen=True, eq=False)
@core_document("CpasPhaseConfig")
class CpasPhase(Node):
    """The CPAS law's parameters for the fill into one reefed stage (``ReefStage.cpas``)."""

    fill_distance: float = typed_field(FloatT())
    expopen: float = typed_field(FloatT())
    overinflation: float = typed_field(FloatT())
    ramp_down_s: float = typed_field(FloatT())


@dataclass(frozen=True, eq=False)
@core_document("ReefStageConfig")
class ReefStage(Node):
    """One reefed stage: its drag-area fraction, when it disreefs (``None``: by event) and,
    for a ``cpas`` inflation, the law of the fill into it if it is not the stage's."""

    fraction: float = typed_field(FloatT())
    disreef_after_s: float | None = typed_field(FloatT(optional=True), None)
    cpas: CpasPhase | None = typed_field(NodeT(CpasPhase, optional=True), None)


@dataclass(frozen=True, eq=False)
@core_document("RiserConfig")
class Riser(Node):
    """Riser and suspension lines (the 12-DOF model's elastic link)."""

    ea_n: float = typed_field(FloatT())
    damping_ratio: float = typed_field(FloatT())


@dataclass(frozen=True, eq=False)
@core_document("DeploymentConfig")
class Deployment(Node):
    """The pack's deployment before line stretch (a ``deploy`` action): its drag area (pilot
    chute included) and the lines' stiffness and damping from line stretch on (they replace
    ``riser``); docs/model.md §5.4."""

    pack_cds_m2: float = typed_field(FloatT())
    lines_ea_n: float = typed_field(FloatT())
    lines_damping_ratio: float = typed_field(FloatT())


@dataclass(frozen=True, eq=False)
@core_document("CanopyMomentConfig")
class CanopyMoment(Node):
    """The canopy's aerodynamic moment about its CM (12-DOF only; docs/model.md §12.1): the
    pitching-moment coefficient ``cm`` on q S0 D0 over ``alpha_deg`` (the total angle of attack
    from 0 with cm = 0 for an axisymmetric canopy, the in-plane angle for a lifting one; > 0
    nose up, away from the wind) and the damping ``cmq_per_rad`` (<= 0) on omega D0 / 2V."""

    alpha_deg: FloatArray = typed_field(ArrayT(1))
    cm: FloatArray = typed_field(ArrayT(1, grid="alpha_deg"))
    cmq_per_rad: float = typed_field(FloatT())


@dataclass(frozen=True, eq=False)
@core_document("ApparentMassConfig")
class ApparentMass(Node):
    """The canopy's apparent-mass tensor (12-DOF only; docs/model.md §12.2): axial and normal
    apparent masses on rho V and the transverse apparent inertia on rho V (D_p/2)^2 f, with V
    = (pi/6) D_p^3 f^1.5 the inflated volume; it replaces ``added_mass_coeff`` (which must
    then be 0) and carries the growth's momentum term."""

    axial_coeff: float = typed_field(FloatT())
    normal_coeff: float = typed_field(FloatT())
    rotational_coeff: float = typed_field(FloatT())


_CT_CSV = CsvSpec(
    "parachute_CT", "mach", "label", "parachute tangential (axial) force coefficient on S0 vs Mach"
)


@dataclass(frozen=True, eq=False)
@core_document("ClusterCanopyConfig")
class ClusterCanopy(Node):
    """One canopy of a cluster stage (``[[stages.canopies]]``): the stage's values but those
    it gives, and its lag ``delay_s`` after the stage's line stretch (docs/systems.md,
    "Clusters")."""

    diameter_m: float | None = typed_field(FloatT(optional=True), None)
    ref_area_m2: float | None = typed_field(FloatT(optional=True), None)
    mass_kg: float | None = typed_field(FloatT(optional=True), None)
    inflation: Inflation | None = typed_field(NodeT(Inflation, optional=True), None)
    reefing: tuple[ReefStage, ...] | None = typed_field(SeqT(ReefStage, optional=True), None)
    delay_s: float = typed_field(FloatT())
    riser_length_m: float | None = typed_field(FloatT(optional=True), None)
    riser_ea_n: float | None = typed_field(FloatT(optional=True), None)
    riser_damping_ratio: float | None = typed_field(FloatT(optional=True), None)


@dataclass(frozen=True, eq=False)
@core_document("StageConfig")
class Stage(Node):
    """One parachute stage (canopy)."""

    name: str = typed_field(StrT())
    diameter_m: float = typed_field(FloatT())
    ref_area_m2: float = typed_field(FloatT())
    mass_kg: float = typed_field(FloatT())
    roll_inertia_kgm2: float = typed_field(FloatT())
    transverse_inertia_kgm2: float | None = typed_field(FloatT(optional=True), None)
    riser_length_m: float = typed_field(FloatT())
    ct_mach: FloatArray = typed_field(ArrayT(1))
    ct: FloatArray = typed_field(ArrayT(1, grid="ct_mach", csv=_CT_CSV))
    ct_scale: float = typed_field(FloatT())
    normal_force: NormalForce = typed_field(NodeT(NormalForce))
    torsion_stiffness_nm_per_rad: float = typed_field(FloatT())
    torsion_damping_nms_per_rad: float = typed_field(FloatT())
    inflation: Inflation = typed_field(NodeT(Inflation))
    reefing: tuple[ReefStage, ...] = typed_field(SeqT(ReefStage), ())
    added_mass_coeff: float = typed_field(FloatT())
    aero_moment: CanopyMoment | None = typed_field(NodeT(CanopyMoment, optional=True), None)
    apparent_mass: ApparentMass | None = typed_field(NodeT(ApparentMass, optional=True), None)
    riser: Riser = typed_field(NodeT(Riser), factory=Riser)
    wake: Wake | None = typed_field(NodeT(Wake, optional=True), None)
    rated_strength_n: float | None = typed_field(FloatT(optional=True), None)
    design_factor: float = typed_field(FloatT())
    deployment: Deployment | None = typed_field(NodeT(Deployment, optional=True), None)
    count: int | None = typed_field(IntT(optional=True), None)
    cluster_efficiency: float = typed_field(FloatT(), 1.0)  # the core omits it at 1
    canopies: tuple[ClusterCanopy, ...] = typed_field(SeqT(ClusterCanopy), ())
    cluster_model: str = typed_field(StrT(), "composite")  # the core omits it at "composite"

    _label_field: ClassVar[str | None] = "name"

    def _emit_names(self) -> list[str]:
        # A single canopy's document is written without the cluster fields, as the core
        # writes it (so its JSON, and a study's hash, are those of a file without them).
        default = {
            "count": self.count is None,
            "cluster_efficiency": self.cluster_efficiency == 1.0,
            "canopies": not self.canopies,
            "cluster_model": self.cluster_model == "composite",
        }
        return [n for n in super()._emit_names() if not default.get(n, False)]


# ---------------------------------------------------------------------------------------------
# Roll control, release, events, end


@dataclass(frozen=True, eq=False)
@core_document("RollControlConfig")
class RollControl(Node):
    """Saturating PD roll control on the forebody's bank about its axis from the local vertical
    plane (the 3-2-1 bank: heading-independent; docs/model.md §7)."""

    kp_nm_per_rad: float = typed_field(FloatT())
    kd_nms_per_rad: float = typed_field(FloatT())
    max_moment_nm: float = typed_field(FloatT())
    bank_cmd_deg: float = typed_field(FloatT())
    active_at_release: bool = typed_field(BoolT())


@dataclass(frozen=True, eq=False)
@core_document("ReleaseConfig")
class Release(Node):
    """Release state; exactly one of ``mach`` and ``speed_mps`` (air-relative speed)."""

    alt_m: float = typed_field(FloatT())
    mach: float | None = typed_field(FloatT(optional=True), None)
    speed_mps: float | None = typed_field(FloatT(optional=True), None)
    flight_path_deg: float = typed_field(FloatT())
    heading_deg: float = typed_field(FloatT(direction=Direction()))
    alpha_deg: float = typed_field(FloatT())
    beta_deg: float = typed_field(FloatT())
    roll_deg: float = typed_field(FloatT())
    p_dps: float = typed_field(FloatT())
    q_dps: float = typed_field(FloatT())
    r_dps: float = typed_field(FloatT())
    downrange_m: float = typed_field(FloatT())
    crossrange_m: float = typed_field(FloatT())
    #: Geodetic (WGS-84) latitude and longitude of the release point, deg.
    lat_deg: float = typed_field(FloatT())
    lon_deg: float = typed_field(FloatT())
    #: Full forebody state instead of speed/attitude: u, v, w (m/s, body axes), q_IF (w, x, y,
    #: z), p, q, r (rad/s). Excludes ``mach``/``speed_mps``.
    body_state: FloatArray | None = typed_field(ArrayT(1, optional=True), None)


@dataclass(frozen=True, eq=False)
@core_document("TriggerConfig")
class Trigger(Tagged):
    """What makes an event fire (each event fires at most once)."""

    kind: str = typed_field(StrT())
    t_s: float | None = typed_field(FloatT(optional=True), None)
    event: str | None = typed_field(StrT(optional=True), None)
    dt_s: float | None = typed_field(FloatT(optional=True), None)
    alt_m: float | None = typed_field(FloatT(optional=True), None)
    q_pa: float | None = typed_field(FloatT(optional=True), None)
    speed_mps: float | None = typed_field(FloatT(optional=True), None)

    _err: ClassVar[type[ScenarioError]] = EventError

    @classmethod
    def time(cls, t_s: float) -> Trigger:
        return cls("time", t_s=t_s)

    @classmethod
    def after_event(cls, event: str, dt_s: float = 0.0) -> Trigger:
        return cls("after_event", event=event, dt_s=dt_s)

    @classmethod
    def altitude_below(cls, alt_m: float) -> Trigger:
        return cls("altitude_below", alt_m=alt_m)

    @classmethod
    def altitude_above(cls, alt_m: float) -> Trigger:
        return cls("altitude_above", alt_m=alt_m)

    @classmethod
    def dynamic_pressure_below(cls, q_pa: float) -> Trigger:
        return cls("dynamic_pressure_below", q_pa=q_pa)

    @classmethod
    def dynamic_pressure_above(cls, q_pa: float) -> Trigger:
        return cls("dynamic_pressure_above", q_pa=q_pa)

    @classmethod
    def speed_below(cls, speed_mps: float) -> Trigger:
        return cls("speed_below", speed_mps=speed_mps)

    @classmethod
    def speed_above(cls, speed_mps: float) -> Trigger:
        return cls("speed_above", speed_mps=speed_mps)


@dataclass(frozen=True, eq=False)
@core_document("ActionConfig")
class Action(Tagged):
    """What an event does: ``line_stretch`` / ``deploy`` / ``release`` / ``disreef`` a
    stage, or ``roll_control_on`` / ``roll_control_off``."""

    kind: str = typed_field(StrT())
    stage: str | None = typed_field(StrT(optional=True), None)

    _err: ClassVar[type[ScenarioError]] = EventError

    @classmethod
    def line_stretch(cls, stage: str) -> Action:
        return cls("line_stretch", stage=stage)

    @classmethod
    def deploy(cls, stage: str) -> Action:
        """The stage's pack leaves the forebody (a stage with a ``deployment``)."""
        return cls("deploy", stage=stage)

    @classmethod
    def release(cls, stage: str) -> Action:
        return cls("release", stage=stage)

    @classmethod
    def disreef(cls, stage: str) -> Action:
        return cls("disreef", stage=stage)

    @classmethod
    def roll_control_on(cls) -> Action:
        return cls("roll_control_on")

    @classmethod
    def roll_control_off(cls) -> Action:
        return cls("roll_control_off")


@dataclass(frozen=True, eq=False)
@core_document("EventConfig")
class Event(Node):
    """A named event: when (``trigger``) and what (``action``)."""

    name: str = typed_field(StrT())
    trigger: Trigger = typed_field(NodeT(Trigger))
    action: Action = typed_field(NodeT(Action))

    _err: ClassVar[type[ScenarioError]] = EventError


@dataclass(frozen=True, eq=False)
@core_document("EndConfig")
class End(Node):
    """When a trajectory ends (besides a failure): ground impact, time limit, canopy swing, a
    canopy in reversed flow, the step budget, the energy audit (docs/model.md)."""

    t_max_s: float = typed_field(FloatT())
    impact_point: str = typed_field(StrT())
    max_canopy_swing_deg: float = typed_field(FloatT())
    max_canopy_alpha_deg: float = typed_field(FloatT())
    max_steps: int = typed_field(IntT())
    energy_tolerance: float = typed_field(FloatT())


@dataclass(frozen=True, eq=False)
@core_document("FailureConfig")
class Failure(Node):
    """An off-nominal case flown deliberately (docs/scenario-format.md, "Failure modes"):
    ``mode`` (``fail_to_inflate``, ``skip_reef``, ``no_cut_away``, ``riser_break``,
    ``roll_control_fails``), the ``stage`` it strikes (and of a cluster, optionally the one
    ``canopy``, 0-based, for ``fail_to_inflate`` and ``skip_reef``), ``fraction``
    (``fail_to_inflate``) or ``t_s`` (``roll_control_fails``)."""

    mode: str = typed_field(StrT())
    stage: str | None = typed_field(StrT(optional=True), None)
    canopy: int | None = typed_field(IntT(optional=True), None)
    fraction: float | None = typed_field(FloatT(optional=True), None)
    t_s: float | None = typed_field(FloatT(optional=True), None)

    def _emit_names(self) -> list[str]:
        # Without ``canopy`` when it is not given, as the core writes it.
        return [n for n in super()._emit_names() if n != "canopy" or self.canopy is not None]


# ---------------------------------------------------------------------------------------------
# Scenario


_DEFAULT_PACKAGE = "chutesim.data"
_DEFAULT_DIR = "notional_laydown"
_DEFAULT_FILE = "scenario.toml"


@dataclass(frozen=True, eq=False)
@core_document(None)
class Scenario(Node):
    """A complete scenario: vehicle, parachute stages, release, event sequence, end."""

    name: str = typed_field(StrT())
    model: str = typed_field(StrT())
    environment: Environment = typed_field(NodeT(Environment), factory=Environment)
    forebody: Forebody = typed_field(NodeT(Forebody))
    stages: tuple[Stage, ...] = typed_field(SeqT(Stage), ())
    roll_control: RollControl = typed_field(NodeT(RollControl), factory=RollControl)
    release: Release = typed_field(NodeT(Release))
    events: tuple[Event, ...] = typed_field(SeqT(Event), ())
    end: End = typed_field(NodeT(End), factory=End)
    failures: tuple[Failure, ...] = typed_field(SeqT(Failure), ())

    def _check(self) -> None:
        # The one validation of the scenario: the core's, on the document it will fly. The
        # text is kept, so flying or sampling the (frozen) scenario does not emit it again.
        text = json.dumps(self.to_dict(), allow_nan=False)
        _core.validate_scenario(text)
        object.__setattr__(self, "_core_json", text)

    # -- the core's document -------------------------------------------------------------------

    def to_core_dict(self) -> dict[str, Any]:
        """The scenario document the core parses (``json.dumps`` of it is what it receives)."""
        return self.to_dict()

    def to_json(self, **kwargs: Any) -> str:
        """``json.dumps(self.to_core_dict())`` (keyword arguments go to ``json.dumps``); without
        arguments, the text the core validated when the scenario was built."""
        if not kwargs:
            text: str = self.__dict__["_core_json"]
            return text
        return json.dumps(self.to_core_dict(), allow_nan=False, **kwargs)

    @classmethod
    def from_json(cls, text: str) -> Scenario:
        """Reads the core's JSON document."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ScenarioError.invalid("json", None, f"not valid JSON: {exc}") from None
        except RecursionError:
            raise ScenarioError.invalid("json", None, "not valid JSON: nested too deeply") from None
        return cls.from_dict(data)

    def _repr_html_(self) -> str:
        """Compact HTML for notebooks (:func:`chutesim.scenario.html.scenario_html`)."""
        return scenario_html(self)

    # -- lookups -------------------------------------------------------------------------------

    def stage(self, name: str) -> Stage:
        """The stage named ``name``."""
        for stage in self.stages:
            if stage.name == name:
                return stage
        raise ScenarioError.invalid("stages", name, "no stage of that name")

    def event(self, name: str) -> Event:
        """The event named ``name``."""
        for event in self.events:
            if event.name == name:
                return event
        raise EventError.invalid("events", name, "no event of that name")

    # -- files ---------------------------------------------------------------------------------

    @classmethod
    def from_toml(cls, path: str | Path) -> Scenario:
        """Reads a scenario TOML file; CSV tables are looked up beside it (see
        :mod:`chutesim.scenario.toml_io`)."""
        p = Path(path)
        doc = read_toml_document(p)
        return cls._build(doc, "", CsvResolver(p.parent))

    def to_toml(self, path: str | Path, tables: str = "csv") -> Path:
        """Writes the scenario as TOML at ``path``; ``tables="csv"`` (default) writes the tables
        as CSV files beside it (overwriting files of the same names), ``"inline"`` as TOML
        arrays. Returns the path written."""
        if tables not in ("csv", "inline"):
            raise ValueError(f"tables must be 'csv' or 'inline', got {tables!r}")
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        writer = CsvWriter() if tables == "csv" else None
        doc = self._toml(writer, None)
        header = [
            f"chutesim scenario {self.name!r}",
            "Format: the core's scenario schema (see the chutesim.scenario.toml_io docstring).",
        ]
        if writer is not None:
            files = writer.finish()
            for name, text in files.items():
                (p.parent / name).write_text(text, encoding="utf-8")
            if files:
                header.append("Tables: " + ", ".join(files) + " (beside this file).")
        write_toml_document(p, doc, "\n".join(header))
        return p

    @classmethod
    def default(cls) -> Scenario:
        """The embedded notional laydown scenario (``chutesim/data/notional_laydown``)."""
        return _default_scenario()

    @staticmethod
    def write_default(directory: str | Path, overwrite: bool = False) -> Path:
        """Writes the embedded default (``scenario.toml`` and its CSV tables, with their
        comments) into ``directory``; returns the TOML's path. Existing files are an error
        (``FileExistsError``) unless ``overwrite``."""
        out = Path(directory)
        names = [
            res.name
            for res in default_resources().iterdir()
            if res.name.endswith((".toml", ".csv"))
        ]
        if not overwrite:
            clash = [n for n in names if (out / n).exists()]
            if clash:
                raise FileExistsError(f"would overwrite {', '.join(sorted(clash))} in {out}")
        out.mkdir(parents=True, exist_ok=True)
        for name in names:
            data = default_resources().joinpath(name).read_bytes()
            (out / name).write_bytes(data)
        return out / _DEFAULT_FILE


def default_resources() -> Any:
    """The packaged default scenario's folder (an importlib.resources Traversable): its
    scenario.toml and CSV tables, as ``chutesim init`` copies them."""
    from importlib.resources import files

    return files(_DEFAULT_PACKAGE).joinpath(_DEFAULT_DIR)


@functools.lru_cache(maxsize=1)
def _default_scenario() -> Scenario:
    base = default_resources()
    text = base.joinpath(_DEFAULT_FILE).read_text(encoding="utf-8")
    doc = parse_toml_text(text, f"{_DEFAULT_PACKAGE}/{_DEFAULT_DIR}/{_DEFAULT_FILE}")
    return Scenario._build(doc, "", CsvResolver(base))

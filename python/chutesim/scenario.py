"""The scenario model: frozen, validated dataclasses mirroring the core's scenario document.

The single schema is the serde document of the Rust core (``rust/core/src/config.rs``); these
classes have the same field names, SI units (angles in degrees where the name ends in ``_deg``),
the same defaults and the same ``kind`` tags for the tagged variants (:class:`Gravity`,
:class:`NormalForce`, :class:`Inflation`, :class:`Trigger`, :class:`Action`, which are one class
each with a ``kind`` and the union of the variants' fields; a field that does not apply to the
kind stays ``None``). :meth:`Scenario.to_core_dict` gives exactly the core's dict (tables as
lists); :meth:`Scenario.from_dict` reads it back.

Everything is checked on construction, and a bad input raises :class:`~chutesim.errors.
ScenarioError` (tables: :class:`~chutesim.errors.TableError`, events: :class:`~chutesim.errors.
EventError`) naming the field by its dotted path (``stages[1].riser_length_m``) and the value.
Objects are immutable (tables are read-only numpy arrays); make changed copies with
``dataclasses.replace``, :meth:`~chutesim._schema.Node.replace`, or with dotted paths::

    s = Scenario.default()
    s.get("stages.descent.ct_scale")              # a stage (or event) by name
    s2 = s.with_value("release.mach", 0.9)
    s3 = s.with_values({"stages[0].mass_kg": 13.0, "forebody.aero.ca[0][5]": 0.4})

Scenario files are TOML with tables inline or in CSV files: see :mod:`chutesim.toml_io`.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from ._schema import (
    REQUIRED,
    ArrayT,
    BoolT,
    FloatArray,
    FloatT,
    IntT,
    Node,
    NodeT,
    SeqT,
    StrT,
    Tagged,
    typed_field,
)
from .errors import EventError, ScenarioError, TableError
from .toml_io import (
    CsvResolver,
    CsvSpec,
    CsvWriter,
    parse_toml_text,
    read_toml_document,
    write_toml_document,
)

__all__ = [
    "Action",
    "End",
    "Earth",
    "Environment",
    "Event",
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
    "Wind",
    "WindPerturbation",
]

G0_MPS2 = 9.80665
MU_EARTH_M3_S2 = 3.986004418e14
EARTH_RADIUS_M = 6_371_007.1809
EARTH_ROTATION_RPS = 7.292115e-5

# ---------------------------------------------------------------------------------------------
# Environment


@dataclass(frozen=True, eq=False)
class Gravity(Tagged):
    """``kind="constant"`` (``g_mps2``) or ``"inverse_square"`` (``mu_m3_s2``, ``radius_m``)."""

    kind: str = typed_field(StrT(), "constant")
    g_mps2: float | None = typed_field(FloatT(">=0", optional=True), None)
    mu_m3_s2: float | None = typed_field(FloatT(">0", optional=True), None)
    radius_m: float | None = typed_field(FloatT(">0", optional=True), None)

    _KINDS: ClassVar[dict[str, dict[str, Any]]] = {
        "constant": {"g_mps2": G0_MPS2},
        "inverse_square": {"mu_m3_s2": MU_EARTH_M3_S2, "radius_m": EARTH_RADIUS_M},
    }

    @classmethod
    def constant(cls, g_mps2: float = G0_MPS2) -> Gravity:
        return cls("constant", g_mps2=g_mps2)

    @classmethod
    def inverse_square(
        cls, mu_m3_s2: float = MU_EARTH_M3_S2, radius_m: float = EARTH_RADIUS_M
    ) -> Gravity:
        return cls("inverse_square", mu_m3_s2=mu_m3_s2, radius_m=radius_m)


@dataclass(frozen=True, eq=False)
class Earth(Tagged):
    """The Earth: ``kind="flat"`` (flat and still, the default), ``"wgs84"`` (rotating WGS-84
    ellipsoid with J2 gravity) or ``"spherical"`` (rotating sphere: ``radius_m``,
    ``mu_m3_s2``, ``rotation_rps``). A round Earth has its own gravity (leave
    ``environment.gravity`` unset). See docs/environment.md."""

    kind: str = typed_field(StrT(), "flat")
    radius_m: float | None = typed_field(FloatT(optional=True), None)
    mu_m3_s2: float | None = typed_field(FloatT(optional=True), None)
    rotation_rps: float | None = typed_field(FloatT(optional=True), None)

    _KINDS: ClassVar[dict[str, dict[str, Any]]] = {
        "flat": {},
        "wgs84": {},
        "spherical": {
            "radius_m": EARTH_RADIUS_M,
            "mu_m3_s2": MU_EARTH_M3_S2,
            "rotation_rps": EARTH_ROTATION_RPS,
        },
    }


_WIND_CSV = CsvSpec(
    "wind",
    "alt_m",
    "field",
    "wind toward which the air moves (north, east components, m/s) vs altitude above ground",
)


@dataclass(frozen=True, eq=False)
class Wind(Node):
    """Wind profile (north, east components toward which the air moves) vs altitude AGL."""

    alt_m: FloatArray = typed_field(ArrayT(1, increasing=True))
    north_mps: FloatArray = typed_field(ArrayT(1, grid="alt_m", csv=_WIND_CSV))
    east_mps: FloatArray = typed_field(ArrayT(1, grid="alt_m", csv=_WIND_CSV))
    speed_scale: float = typed_field(FloatT(">=0"), 1.0)
    direction_offset_deg: float = typed_field(FloatT(), 0.0)

    def _check(self) -> None:
        for name in ("north_mps", "east_mps"):
            _same_length(name, getattr(self, name), "alt_m", self.alt_m)


@dataclass(frozen=True, eq=False)
class WindPerturbation(Node):
    """A uniform wind added at every altitude on top of ``environment.wind`` (on calm air when
    there is none): ``speed_mps`` (>= 0) toward ``toward_deg`` (clockwise from north, 90 =
    toward east). Zero by default; the handle a dispersion study uses to perturb the
    scenario's own wind."""

    speed_mps: float = typed_field(FloatT(">=0"), 0.0)
    toward_deg: float = typed_field(FloatT(), 0.0)


@dataclass(frozen=True, eq=False)
class Environment(Node):
    """US76 atmosphere with a temperature offset, the ground's height, gravity, optional wind
    (plus an optional uniform ``wind_perturbation``) and the Earth (flat by default)."""

    temperature_offset_k: float = typed_field(FloatT(), 0.0)
    ground_alt_msl_m: float = typed_field(FloatT(), 0.0)
    gravity: Gravity = typed_field(NodeT(Gravity), factory=Gravity)
    wind: Wind | None = typed_field(NodeT(Wind, optional=True), None)
    wind_perturbation: WindPerturbation = typed_field(
        NodeT(WindPerturbation), factory=WindPerturbation
    )
    earth: Earth = typed_field(NodeT(Earth), factory=Earth)


# ---------------------------------------------------------------------------------------------
# Forebody


def _aero_csv(group: str, what: str) -> CsvSpec:
    return CsvSpec(group, "alpha_deg", None, f"forebody {what} vs total angle of attack and Mach")


@dataclass(frozen=True, eq=False)
class ForebodyAero(Node):
    """Forebody aerodynamic tables ``[alpha][mach]`` (total angle of attack 0-180 deg)."""

    alpha_deg: FloatArray = typed_field(ArrayT(1, rule="[0,180]", increasing=True))
    mach: FloatArray = typed_field(ArrayT(1, rule=">=0", increasing=True))
    ca: FloatArray = typed_field(
        ArrayT(2, grid=("alpha_deg", "mach"), csv=_aero_csv("forebody_CA", "axial force CA"))
    )
    cn: FloatArray = typed_field(
        ArrayT(2, grid=("alpha_deg", "mach"), csv=_aero_csv("forebody_CN", "normal force CN"))
    )
    cm: FloatArray = typed_field(
        ArrayT(
            2,
            grid=("alpha_deg", "mach"),
            csv=_aero_csv("forebody_Cm", "pitching moment Cm about the CM"),
        )
    )
    cmq_per_rad: float = typed_field(FloatT(), 0.0)
    clp_per_rad: float = typed_field(FloatT(), 0.0)
    cnr_per_rad: float | None = typed_field(FloatT(optional=True), None)
    ca_scale: float = typed_field(FloatT(">=0"), 1.0)
    cn_scale: float = typed_field(FloatT(">=0"), 1.0)
    cm_scale: float = typed_field(FloatT(">=0"), 1.0)

    def _check(self) -> None:
        shape = (len(self.alpha_deg), len(self.mach))
        for name in ("ca", "cn", "cm"):
            table = getattr(self, name)
            if table.shape != shape:
                raise TableError.invalid(
                    name,
                    table.shape,
                    f"shape must be (len(alpha_deg), len(mach)) = {shape}",
                )


@dataclass(frozen=True, eq=False)
class Forebody(Node):
    """The forebody (released vehicle) without its packed canopies."""

    structure_mass_kg: float = typed_field(FloatT(">0"))
    ixx_kgm2: float = typed_field(FloatT(">0"))
    iyy_kgm2: float = typed_field(FloatT(">0"))
    izz_kgm2: float = typed_field(FloatT(">0"))
    length_m: float = typed_field(FloatT(">0"))
    diameter_m: float = typed_field(FloatT(">0"))
    ref_area_m2: float = typed_field(FloatT(">0"))
    ref_length_m: float = typed_field(FloatT(">0"))
    cm_to_base_m: float = typed_field(FloatT(">0"))
    cg_offset_y_m: float = typed_field(FloatT(), 0.0)
    cg_offset_z_m: float = typed_field(FloatT(), 0.0)
    aero: ForebodyAero = typed_field(NodeT(ForebodyAero))

    def _check(self) -> None:
        if self.cm_to_base_m >= self.length_m:
            raise ScenarioError.invalid(
                "cm_to_base_m",
                self.cm_to_base_m,
                f"must be shorter than length_m = {self.length_m!r} (the CM is in the body)",
            )
        inertia = {"ixx_kgm2": self.ixx_kgm2, "iyy_kgm2": self.iyy_kgm2, "izz_kgm2": self.izz_kgm2}
        total = sum(inertia.values())
        for name, value in inertia.items():
            if value > (total - value) * (1.0 + 1e-9):
                raise ScenarioError.invalid(
                    name,
                    value,
                    "principal inertias must satisfy the triangle inequality "
                    "(each <= the sum of the other two)",
                )


# ---------------------------------------------------------------------------------------------
# Parachute stages


@dataclass(frozen=True, eq=False)
class NormalForce(Tagged):
    """Canopy normal force: ``kind="axisymmetric"`` (``cn_alpha_per_rad``) or ``"lifting"``
    (``cn_alpha_per_rad``, ``trim_alpha_deg``, ``cy_beta_per_rad``)."""

    kind: str = typed_field(StrT())
    cn_alpha_per_rad: float | None = typed_field(FloatT(">=0", optional=True), None)
    trim_alpha_deg: float | None = typed_field(FloatT("[-80,80]", optional=True), None)
    cy_beta_per_rad: float | None = typed_field(FloatT(">=0", optional=True), None)

    _KINDS: ClassVar[dict[str, dict[str, Any]]] = {
        "axisymmetric": {"cn_alpha_per_rad": REQUIRED},
        "lifting": {
            "cn_alpha_per_rad": REQUIRED,
            "trim_alpha_deg": REQUIRED,
            "cy_beta_per_rad": REQUIRED,
        },
    }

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
class Inflation(Tagged):
    """Drag-area history: ``kind="shape"`` (``fill_constant``, ``tau``, ``fraction``) or
    ``"time"`` (``t_s``, ``fraction``)."""

    kind: str = typed_field(StrT())
    fill_constant: float | None = typed_field(FloatT(">0", optional=True), None)
    tau: FloatArray | None = typed_field(
        ArrayT(1, rule=">=0", increasing=True, optional=True), None
    )
    t_s: FloatArray | None = typed_field(
        ArrayT(1, rule=">=0", increasing=True, optional=True), None
    )
    fraction: FloatArray | None = typed_field(
        ArrayT(
            1,
            rule=">=0",
            optional=True,
            grid={"shape": "tau", "time": "t_s"},
            csv=_INFLATION_CSV,
        ),
        None,
    )

    _KINDS: ClassVar[dict[str, dict[str, Any]]] = {
        "shape": {"fill_constant": REQUIRED, "tau": REQUIRED, "fraction": REQUIRED},
        "time": {"t_s": REQUIRED, "fraction": REQUIRED},
    }

    @classmethod
    def shape(cls, fill_constant: float, tau: Any, fraction: Any) -> Inflation:
        return cls("shape", fill_constant=fill_constant, tau=tau, fraction=fraction)

    @classmethod
    def time(cls, t_s: Any, fraction: Any) -> Inflation:
        return cls("time", t_s=t_s, fraction=fraction)

    def _check(self) -> None:
        grid = "tau" if self.kind == "shape" else "t_s"
        _same_length("fraction", self.fraction, grid, getattr(self, grid))


@dataclass(frozen=True, eq=False)
class ReefStage(Node):
    """One reefed stage: its drag-area fraction, and when it disreefs (``None``: by event)."""

    fraction: float = typed_field(FloatT("[0,1]"))
    disreef_after_s: float | None = typed_field(FloatT(">0", optional=True), None)


@dataclass(frozen=True, eq=False)
class Riser(Node):
    """Riser and suspension lines (the 12-DOF model's elastic link)."""

    ea_n: float = typed_field(FloatT(">0"), 2.0e6)
    damping_ratio: float = typed_field(FloatT(">=0"), 0.2)


_CT_CSV = CsvSpec(
    "parachute_CT", "mach", "label", "parachute tangential (axial) force coefficient on S0 vs Mach"
)


@dataclass(frozen=True, eq=False)
class Stage(Node):
    """One parachute stage (canopy)."""

    name: str = typed_field(StrT(name_like=True))
    diameter_m: float = typed_field(FloatT(">0"))
    ref_area_m2: float = typed_field(FloatT(">0"))
    mass_kg: float = typed_field(FloatT(">0"))
    roll_inertia_kgm2: float = typed_field(FloatT(">0"))
    transverse_inertia_kgm2: float | None = typed_field(FloatT(">0", optional=True), None)
    riser_length_m: float = typed_field(FloatT(">0"))
    ct_mach: FloatArray = typed_field(ArrayT(1, rule=">=0", increasing=True))
    ct: FloatArray = typed_field(ArrayT(1, rule=">=0", grid="ct_mach", csv=_CT_CSV))
    ct_scale: float = typed_field(FloatT(">=0"), 1.0)
    normal_force: NormalForce = typed_field(NodeT(NormalForce))
    torsion_stiffness_nm_per_rad: float = typed_field(FloatT(">=0"), 0.0)
    torsion_damping_nms_per_rad: float = typed_field(FloatT(">=0"), 0.0)
    inflation: Inflation = typed_field(NodeT(Inflation))
    reefing: tuple[ReefStage, ...] = typed_field(SeqT(ReefStage), ())
    added_mass_coeff: float = typed_field(FloatT(">=0"), 0.0)
    riser: Riser = typed_field(NodeT(Riser), factory=Riser)

    _label_field: ClassVar[str | None] = "name"

    def _check(self) -> None:
        _same_length("ct", self.ct, "ct_mach", self.ct_mach)
        previous: ReefStage | None = None
        last_time: tuple[int, float] | None = None
        for i, reef in enumerate(self.reefing):
            if previous is not None and reef.fraction < previous.fraction:
                raise ScenarioError.invalid(
                    f"reefing[{i}].fraction",
                    reef.fraction,
                    f"disreefing only opens the canopy: must be >= reefing[{i - 1}].fraction "
                    f"= {previous.fraction!r}",
                )
            if reef.disreef_after_s is not None:
                if last_time is not None and reef.disreef_after_s <= last_time[1]:
                    raise ScenarioError.invalid(
                        f"reefing[{i}].disreef_after_s",
                        reef.disreef_after_s,
                        f"must be later than reefing[{last_time[0]}].disreef_after_s "
                        f"= {last_time[1]!r}",
                    )
                last_time = (i, reef.disreef_after_s)
            previous = reef


# ---------------------------------------------------------------------------------------------
# Roll control, release, events, end


@dataclass(frozen=True, eq=False)
class RollControl(Node):
    """Saturating PD roll control on the forebody roll angle."""

    kp_nm_per_rad: float = typed_field(FloatT(">=0"), 2000.0)
    kd_nms_per_rad: float = typed_field(FloatT(">=0"), 400.0)
    max_moment_nm: float = typed_field(FloatT(">=0"), 600.0)
    phi_cmd_deg: float = typed_field(FloatT(), 0.0)
    active_at_release: bool = typed_field(BoolT(), False)


@dataclass(frozen=True, eq=False)
class Release(Node):
    """Release state; exactly one of ``mach`` and ``speed_mps`` (air-relative speed)."""

    alt_m: float = typed_field(FloatT(">0"))
    mach: float | None = typed_field(FloatT(">0", optional=True), None)
    speed_mps: float | None = typed_field(FloatT(">=0", optional=True), None)
    flight_path_deg: float = typed_field(FloatT("[-90,90]"), 0.0)
    heading_deg: float = typed_field(FloatT(), 0.0)
    alpha_deg: float = typed_field(FloatT(), 0.0)
    beta_deg: float = typed_field(FloatT(), 0.0)
    roll_deg: float = typed_field(FloatT(), 0.0)
    p_dps: float = typed_field(FloatT(), 0.0)
    q_dps: float = typed_field(FloatT(), 0.0)
    r_dps: float = typed_field(FloatT(), 0.0)
    downrange_m: float = typed_field(FloatT(), 0.0)
    crossrange_m: float = typed_field(FloatT(), 0.0)
    #: Geodetic (WGS-84) latitude and longitude of the release point, deg.
    lat_deg: float = typed_field(FloatT(), 0.0)
    lon_deg: float = typed_field(FloatT(), 0.0)
    #: Full forebody state instead of speed/attitude: u, v, w (m/s, body axes), q_IF (w, x, y,
    #: z), p, q, r (rad/s). Excludes ``mach``/``speed_mps``.
    body_state: FloatArray | None = typed_field(ArrayT(1, optional=True), None)

    def _check(self) -> None:
        if self.body_state is not None:
            if len(self.body_state) != 10:
                raise ScenarioError.invalid(
                    "body_state",
                    self.body_state,
                    "must hold 10 values: u, v, w (m/s), qw, qx, qy, qz, p, q, r (rad/s)",
                )
            if self.mach is not None or self.speed_mps is not None:
                raise ScenarioError.invalid(
                    "body_state",
                    self.body_state,
                    "a full body state replaces mach and speed_mps: give one or the other",
                )
            return
        if (self.mach is None) == (self.speed_mps is None):
            which = "both" if self.mach is not None else "neither"
            raise ScenarioError.invalid(
                "mach",
                {"mach": self.mach, "speed_mps": self.speed_mps},
                f"exactly one of `mach` and `speed_mps` must be set, got {which}",
            )


@dataclass(frozen=True, eq=False)
class Trigger(Tagged):
    """What makes an event fire (each event fires at most once)."""

    kind: str = typed_field(StrT())
    t_s: float | None = typed_field(FloatT(">=0", optional=True), None)
    event: str | None = typed_field(StrT(name_like=True, optional=True), None)
    dt_s: float | None = typed_field(FloatT(">=0", optional=True), None)
    alt_m: float | None = typed_field(FloatT(optional=True), None)
    q_pa: float | None = typed_field(FloatT(">=0", optional=True), None)
    speed_mps: float | None = typed_field(FloatT(">=0", optional=True), None)

    _err: ClassVar[type[ScenarioError]] = EventError
    _KINDS: ClassVar[dict[str, dict[str, Any]]] = {
        "time": {"t_s": REQUIRED},
        "after_event": {"event": REQUIRED, "dt_s": REQUIRED},
        "altitude_below": {"alt_m": REQUIRED},
        "altitude_above": {"alt_m": REQUIRED},
        "dynamic_pressure_below": {"q_pa": REQUIRED},
        "dynamic_pressure_above": {"q_pa": REQUIRED},
        "speed_below": {"speed_mps": REQUIRED},
        "speed_above": {"speed_mps": REQUIRED},
    }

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
class Action(Tagged):
    """What an event does: ``line_stretch`` / ``release`` / ``disreef`` a stage, or
    ``roll_control_on`` / ``roll_control_off``."""

    kind: str = typed_field(StrT())
    stage: str | None = typed_field(StrT(name_like=True, optional=True), None)

    _err: ClassVar[type[ScenarioError]] = EventError
    _KINDS: ClassVar[dict[str, dict[str, Any]]] = {
        "line_stretch": {"stage": REQUIRED},
        "release": {"stage": REQUIRED},
        "disreef": {"stage": REQUIRED},
        "roll_control_on": {},
        "roll_control_off": {},
    }

    @classmethod
    def line_stretch(cls, stage: str) -> Action:
        return cls("line_stretch", stage=stage)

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
class Event(Node):
    """A named event: when (``trigger``) and what (``action``)."""

    name: str = typed_field(StrT(name_like=True))
    trigger: Trigger = typed_field(NodeT(Trigger))
    action: Action = typed_field(NodeT(Action))

    _err: ClassVar[type[ScenarioError]] = EventError


@dataclass(frozen=True, eq=False)
class End(Node):
    """When a trajectory ends (besides a failure): ground impact, time limit, canopy swing, a
    canopy in reversed flow, the step budget, the energy audit (docs/model.md)."""

    t_max_s: float = typed_field(FloatT(">0"), 120.0)
    impact_point: str = typed_field(StrT(choices=("cm", "nose")), "cm")
    max_canopy_swing_deg: float = typed_field(FloatT("[1,89.9]"), 85.0)
    max_canopy_alpha_deg: float = typed_field(FloatT("[1,180]"), 90.0)
    max_steps: int = typed_field(IntT(low=1), 200_000)
    energy_tolerance: float = typed_field(FloatT(">=0"), 1e-3)


# ---------------------------------------------------------------------------------------------
# Scenario


_DEFAULT_PACKAGE = "chutesim.data"
_DEFAULT_DIR = "notional_laydown"
_DEFAULT_FILE = "scenario.toml"


@dataclass(frozen=True, eq=False)
class Scenario(Node):
    """A complete scenario: vehicle, parachute stages, release, event sequence, end."""

    name: str = typed_field(StrT(), "scenario")
    model: str = typed_field(StrT(choices=("9dof", "12dof")), "9dof")
    environment: Environment = typed_field(NodeT(Environment), factory=Environment)
    forebody: Forebody = typed_field(NodeT(Forebody))
    stages: tuple[Stage, ...] = typed_field(SeqT(Stage), ())
    roll_control: RollControl = typed_field(NodeT(RollControl), factory=RollControl)
    release: Release = typed_field(NodeT(Release))
    events: tuple[Event, ...] = typed_field(SeqT(Event), ())
    end: End = typed_field(NodeT(End), factory=End)

    def _check(self) -> None:
        seen: dict[str, int] = {}
        for i, stage in enumerate(self.stages):
            if stage.name in seen:
                raise ScenarioError.invalid(
                    f"stages[{i}].name",
                    stage.name,
                    f"duplicate stage name (stages[{seen[stage.name]}])",
                )
            seen[stage.name] = i
        _check_events(self)

    # -- the core's document -------------------------------------------------------------------

    def to_core_dict(self) -> dict[str, Any]:
        """The scenario document the core parses (``json.dumps`` of it is what it receives)."""
        return self.to_dict()

    def to_json(self, **kwargs: Any) -> str:
        """``json.dumps(self.to_core_dict())`` (keyword arguments go to ``json.dumps``)."""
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
        :mod:`chutesim.toml_io`)."""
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
            "Format: the core's scenario schema, see the chutesim.toml_io module docstring.",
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
                raise FileExistsError(f"would overwrite {', '.join(clash)} in {out}")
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


# ---------------------------------------------------------------------------------------------
# Checks between fields


def _same_length(name: str, values: FloatArray | None, grid_name: str, grid: Any) -> None:
    if values is None or grid is None:
        return
    if len(values) != len(grid):
        raise TableError.invalid(
            name,
            len(values),
            f"length must equal len({grid_name}) = {len(grid)}",
        )


def _check_events(s: Scenario) -> None:
    """Event references, after_event cycles and, for statically timed events, the staging order."""
    stage_index = {stage.name: i for i, stage in enumerate(s.stages)}
    event_index: dict[str, int] = {}
    for i, ev in enumerate(s.events):
        if ev.name in event_index:
            raise EventError.invalid(
                f"events[{i}].name",
                ev.name,
                f"duplicate event name (events[{event_index[ev.name]}])",
            )
        event_index[ev.name] = i

    parent: dict[int, int] = {}
    for i, ev in enumerate(s.events):
        trig, act = ev.trigger, ev.action
        if trig.kind == "after_event":
            assert trig.event is not None
            if trig.event not in event_index:
                raise EventError.invalid(
                    f"events[{i}].trigger.event",
                    trig.event,
                    f"unknown event; events are {sorted(event_index)}",
                )
            if trig.event == ev.name:
                raise EventError.invalid(
                    f"events[{i}].trigger.event", trig.event, "an event cannot follow itself"
                )
            parent[i] = event_index[trig.event]
        if act.stage is not None:
            if act.stage not in stage_index:
                raise EventError.invalid(
                    f"events[{i}].action.stage",
                    act.stage,
                    f"unknown stage; stages are {list(stage_index)}",
                )
            if act.kind == "line_stretch":
                for j in range(i):
                    prev = s.events[j].action
                    if prev.kind == "line_stretch" and prev.stage == act.stage:
                        raise EventError.invalid(
                            f"events[{i}].action.stage",
                            act.stage,
                            f"stage line-stretched twice (also by events[{j}] "
                            f"`{s.events[j].name}`)",
                        )
            elif not any(
                o.action.kind == "line_stretch" and o.action.stage == act.stage for o in s.events
            ):
                raise EventError.invalid(
                    f"events[{i}].action.stage",
                    act.stage,
                    f"{act.kind} of a stage that is never line-stretched",
                )
            if act.kind == "disreef" and not s.stages[stage_index[act.stage]].reefing:
                raise EventError.invalid(
                    f"events[{i}].action.stage", act.stage, "the stage has no reefing to disreef"
                )

    for i in parent:
        chain = [i]
        j = parent[i]
        while j in parent and j not in chain:
            chain.append(j)
            j = parent[j]
        if j in chain:
            names = " -> ".join(s.events[k].name for k in [*chain[chain.index(j) :], j])
            raise EventError.invalid(
                f"events[{i}].trigger.event",
                s.events[i].trigger.event,
                f"after_event cycle: {names}",
            )

    # Static time (since release) and depth of each event whose time is known before flight.
    static: dict[int, tuple[float, int]] = {}

    def resolve(i: int) -> tuple[float, int] | None:
        if i in static:
            return static[i]
        trig = s.events[i].trigger
        if trig.kind == "time":
            assert trig.t_s is not None
            static[i] = (trig.t_s, 0)
        elif trig.kind == "after_event":
            up = resolve(parent[i])
            if up is None:
                return None
            assert trig.dt_s is not None
            static[i] = (up[0] + trig.dt_s, up[1] + 1)
        else:
            return None
        return static[i]

    for i in range(len(s.events)):
        resolve(i)

    by_stage: dict[tuple[str, str], list[int]] = {}
    for i, ev in enumerate(s.events):
        if ev.action.stage is not None:
            by_stage.setdefault((ev.action.kind, ev.action.stage), []).append(i)

    def all_static(kind: str, stage: str) -> bool:
        return all(i in static for i in by_stage.get((kind, stage), []))

    stretched: dict[str, tuple[int, float]] = {}
    released: dict[str, tuple[int, float]] = {}
    for i in sorted(static, key=lambda k: (static[k][0], static[k][1], k)):
        ev, t = s.events[i], static[i][0]
        kind, stage = ev.action.kind, ev.action.stage
        if stage is None:
            continue
        field = f"events[{i}].action.stage"
        k = stage_index[stage]
        if kind == "line_stretch":
            if stage in stretched:
                j = stretched[stage][0]
                raise EventError.invalid(
                    field,
                    stage,
                    f"stage line-stretched twice (also by events[{j}] `{s.events[j].name}`)",
                )
            for other, (_, tj) in stretched.items():
                if other not in released and all_static("release", other):
                    raise EventError.invalid(
                        field,
                        stage,
                        f"line stretch of `{stage}` at t = {t:g} s while stage `{other}` "
                        f"(line stretch at t = {tj:g} s) is still attached: no release before it",
                    )
            for lower in s.stages[:k]:
                pending = by_stage.get(("line_stretch", lower.name), [])
                if (
                    lower.name not in stretched
                    and pending
                    and all_static("line_stretch", lower.name)
                ):
                    tl = min(static[j][0] for j in pending)
                    kl = stage_index[lower.name]
                    raise EventError.invalid(
                        field,
                        stage,
                        f"line stretch of stage-{k + 1} `{stage}` at t = {t:g} s comes before that "
                        f"of stage-{kl + 1} `{lower.name}` at t = {tl:g} s "
                        f"(stage-{k + 1} before stage-{kl + 1})",
                    )
            stretched[stage] = (i, t)
        elif kind in ("release", "disreef"):
            if stage not in stretched:
                if all_static("line_stretch", stage):
                    raise EventError.invalid(
                        field, stage, f"{kind} of `{stage}` at t = {t:g} s before its line stretch"
                    )
                continue
            if stage in released:
                j = released[stage][0]
                raise EventError.invalid(
                    field,
                    stage,
                    f"{kind} of `{stage}` at t = {t:g} s after its release by events[{j}]",
                )
            if kind == "release":
                released[stage] = (i, t)

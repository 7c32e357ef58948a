"""``simulate()``: fly one scenario and get a :class:`~chutesim.trajectory.Trajectory`."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, Union

from . import _core
from ._schema import to_float
from .errors import ScenarioError
from .scenario import Scenario
from .trajectory import Trajectory

__all__ = ["simulate", "load_scenario", "MODELS", "METHODS"]

MODELS = ("9dof", "12dof")
METHODS = ("dopri5", "rk4")

ScenarioLike = Union[Scenario, str, Path, Mapping[str, Any]]

#: Most samples a recording on a uniform grid may have: ``end.t_max_s / dt_out`` above this is
#: refused before flying (a ScenarioError naming ``dt_out``), so that a tiny ``dt_out`` cannot
#: exhaust memory. The core enforces the same bound.
MAX_OUTPUT_SAMPLES: int = _core.MAX_OUTPUT_SAMPLES


def _option(name: str, value: Any, finite: bool = False) -> float:
    """A numeric option as a float (a 0-d array as its scalar); a ScenarioError naming it if
    it is not a number (or, with ``finite``, not finite; the core checks the ranges)."""
    return to_float(value, name, ScenarioError, finite=finite)


def check_output_size(t_max_s: float, dt_out: float | None) -> None:
    """Refuses a ``dt_out`` whose grid over ``t_max_s`` has more than
    :data:`MAX_OUTPUT_SAMPLES` samples (or that is not > 0)."""
    if dt_out is None:
        return
    if not dt_out > 0.0:
        raise ScenarioError.invalid("dt_out", dt_out, "must be finite and > 0")
    samples = t_max_s / dt_out
    if not samples <= MAX_OUTPUT_SAMPLES:
        raise ScenarioError.invalid(
            "dt_out",
            dt_out,
            f"end.t_max_s / dt_out = {t_max_s!r} s / {dt_out!r} s = {samples:.3e} output "
            f"samples, more than the limit of {MAX_OUTPUT_SAMPLES}; use dt_out >= "
            f"{t_max_s / MAX_OUTPUT_SAMPLES!r} s",
        )


def load_scenario(scenario: ScenarioLike) -> Scenario:
    """A :class:`Scenario` from a Scenario, a TOML path (str or Path) or a core-schema dict."""
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, Path)):
        return Scenario.from_toml(scenario)
    if isinstance(scenario, Mapping):
        return Scenario.from_dict(scenario)
    raise TypeError(
        f"scenario must be a Scenario, a TOML path or a dict, not {type(scenario).__name__}"
    )


def simulate(
    scenario: ScenarioLike,
    *,
    dt_out: float | None = 0.01,
    rtol: float = 1e-6,
    atol: float | None = None,
    method: str = "dopri5",
    h: float = 1e-3,
    h_max: float = 1.0,
    model: str | None = None,
) -> Trajectory:
    """Flies ``scenario`` from release to its end and returns the :class:`Trajectory`.

    ``scenario`` is a :class:`Scenario`, a path to a scenario TOML file, or a core-schema dict.
    ``dt_out`` is the output spacing in s (plus every event and the end point), at most
    :data:`MAX_OUTPUT_SAMPLES` samples over ``end.t_max_s``; ``None`` records every
    integrator step. ``method`` is ``"dopri5"`` (adaptive: ``rtol``, ``atol``,
    ``h_max``) or ``"rk4"`` (fixed step ``h``). ``model`` (``"9dof"`` or ``"12dof"``) overrides
    ``scenario.model``.

    Tolerances: each state component's error is held below ``atol_i + rtol * |y_i|``. With
    ``atol=None`` (the default) ``atol_i`` is ``rtol`` times that component's characteristic
    size (1 km of position, 100 m/s of velocity, 1 for quaternions, direction cosines and
    angles, 10 rad/s of rate; ``chutesim._core.state_scale(model)`` lists them in the order
    of ``state_layout(model)``), so one ``rtol``
    means the same fraction of every quantity, also where it passes through zero. A number
    applies that absolute tolerance to every component.

    Bad input raises :class:`~chutesim.errors.ScenarioError` (or a subclass) naming the field;
    a flight that ends other than by impact is still returned, with ``traj.ok`` False and
    ``traj.status`` / ``traj.message`` saying how it ended.
    """
    sc = load_scenario(scenario)
    if model is not None:
        if model not in MODELS:
            raise ScenarioError.invalid("model", model, f"must be one of {', '.join(MODELS)}")
        if model != sc.model:
            sc = sc.with_value("model", model)
    if method not in METHODS:
        raise ScenarioError.invalid("method", method, f"must be one of {', '.join(METHODS)}")
    if dt_out is not None:
        dt_out = _option("dt_out", dt_out, finite=True)
    check_output_size(sc.end.t_max_s, dt_out)
    rtol = _option("rtol", rtol)
    atol = None if atol is None else _option("atol", atol)
    h_max = _option("h_max", h_max)
    h = _option("h", h)
    result = _core.simulate(
        sc.to_json(),
        method=method,
        rtol=rtol,
        atol=atol,
        h_max=h_max,
        h=h,
        dt_out=dt_out,
        record=True,
    )
    options: dict[str, Any] = {
        "method": method,
        "dt_out": dt_out,
        "model": sc.model,
    }
    if method == "dopri5":
        options.update(rtol=rtol, atol=atol, h_max=h_max)
    else:
        options.update(h=h)
    return Trajectory(result, sc, options=options)

"""The integrator settings of a flight or a study, declared once.

:class:`SolverOptions` is a frozen dataclass whose defaults are the core's
(``rust/core/src/integrator/options.rs``, read through ``_core.solver_defaults()``) and whose
values are checked by the core's rules when it is built. Every API that flies takes one as
``solver=``; the keywords ``method``, ``rtol``, ``atol``, ``h_max``, ``h`` stay as a shorthand
that overrides it (:meth:`SolverOptions.of`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from chutesim import _core
from chutesim.errors import ScenarioError
from chutesim.scenario.fields import to_float

__all__ = ["SolverOptions"]

_DEFAULTS: dict[str, Any] = dict(_core.solver_defaults())


@dataclass(frozen=True)
class SolverOptions:
    """``method`` ``"dopri5"`` (adaptive: ``rtol``, ``atol``, ``h_max`` in s) or ``"rk4"``
    (fixed step ``h`` in s). ``atol=None`` gives each state component the absolute tolerance
    ``rtol`` times its characteristic size (1 km of position, 100 m/s of velocity, 1 for
    quaternions, direction cosines and angles, 10 rad/s of rate); a number applies to every
    component. A bad value is a :class:`~chutesim.errors.ScenarioError` naming it."""

    method: str = _DEFAULTS["method"]
    rtol: float = _DEFAULTS["rtol"]
    atol: float | None = _DEFAULTS["atol"]
    h_max: float = _DEFAULTS["h_max"]
    h: float = _DEFAULTS["h"]

    def __post_init__(self) -> None:
        if not isinstance(self.method, str):
            raise ScenarioError.invalid("method", self.method, "must be a string")
        for name in ("rtol", "h_max", "h") + (() if self.atol is None else ("atol",)):
            value = to_float(getattr(self, name), name, ScenarioError, finite=False)
            object.__setattr__(self, name, value)
        _core.check_solver(self.as_dict())  # the core's rules (finite and > 0)

    def as_dict(self) -> dict[str, Any]:
        """The settings as the core takes them (``solver=``) and a study records them."""
        return dataclasses.asdict(self)

    @classmethod
    def of(
        cls, solver: SolverOptions | Mapping[str, Any] | None = None, **shorthand: Any
    ) -> SolverOptions:
        """``solver`` (the defaults if None; a mapping of some settings, e.g. a spec file's
        ``[integrator]`` table) with the keyword shorthands that are not None on top."""
        if solver is None:
            base = cls()
        elif isinstance(solver, SolverOptions):
            base = solver
        elif isinstance(solver, Mapping):
            unknown = sorted(set(solver) - set(_DEFAULTS))
            if unknown:
                raise ScenarioError.invalid(
                    "solver",
                    unknown[0],
                    f"unknown setting; the settings are {', '.join(_DEFAULTS)}",
                )
            base = cls(**solver)
        else:
            raise ScenarioError.invalid("solver", solver, "must be a SolverOptions or a mapping")
        given = {k: v for k, v in shorthand.items() if v is not None}
        return dataclasses.replace(base, **given) if given else base

"""chutesim: flight of an aircraft-released vehicle retarded by a two-stage parachute system.

A Rust core (9-DOF and 12-DOF models, Dormand-Prince integrator, events, Monte Carlo on rayon
threads) behind a Python API::

    import chutesim
    traj = chutesim.simulate(chutesim.Scenario.default())
    print(traj.summary())

See the README and docs/model.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._core import __version__
from .atmosphere import atmosphere
from .compiled import CompiledScenario, compile
from .design.fit import fit
from .design.optimize import optimize
from .errors import (
    ChutesimError,
    DesignError,
    DispersionError,
    EventError,
    IntegrationError,
    ScenarioError,
    TableError,
)
from .scenario import (
    Action,
    End,
    Environment,
    Event,
    Forebody,
    ForebodyAero,
    Gravity,
    Inflation,
    NormalForce,
    ReefStage,
    Release,
    Riser,
    RollControl,
    Scenario,
    Stage,
    Trigger,
    Wind,
    WindPerturbation,
)
from .simulate import simulate
from .trajectory import Trajectory

__all__ = [
    "Action",
    "atmosphere",
    "ChutesimError",
    "CompiledScenario",
    "compile",
    "DesignError",
    "DispersionError",
    "End",
    "Environment",
    "Event",
    "EventError",
    "fit",
    "Forebody",
    "ForebodyAero",
    "Gravity",
    "Inflation",
    "IntegrationError",
    "NormalForce",
    "optimize",
    "ReefStage",
    "Release",
    "Riser",
    "RollControl",
    "Scenario",
    "ScenarioError",
    "Stage",
    "TableError",
    "Trajectory",
    "Trigger",
    "Wind",
    "WindPerturbation",
    "__version__",
    "simulate",
]

# Monte Carlo lives in chutesim.monte_carlo (imported on use: it pulls in more); the design
# studies (sweep, sobol, ...) in chutesim.design, loaded on first use of their names here.
_DESIGN = ("sweep", "sobol", "SweepResult", "SobolResult", "load_sweep")

if TYPE_CHECKING:  # pragma: no cover
    from .design import SobolResult as SobolResult
    from .design import SweepResult as SweepResult
    from .design import load_sweep as load_sweep
    from .design import sobol as sobol
    from .design import sweep as sweep


def __getattr__(name: str) -> object:
    if name in _DESIGN:
        from . import design

        return getattr(design, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

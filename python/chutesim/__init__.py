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

# First, before the extension loads: a CPU without the x86 features the core was compiled
# with would die of SIGILL; importing _cpu checks them and raises an ImportError naming them.
from chutesim import _cpu  # noqa: F401
from chutesim._core import __version__
from chutesim.design.fit import fit
from chutesim.design.optimize import optimize
from chutesim.environment.atmosphere import atmosphere
from chutesim.errors import (
    ChutesimError,
    DesignError,
    DispersionError,
    EventError,
    IntegrationError,
    ScenarioError,
    TableError,
)
from chutesim.flight.compiled import CompiledScenario, compile
from chutesim.flight.simulate import simulate
from chutesim.flight.solver import SolverOptions
from chutesim.flight.trajectory import Trajectory
from chutesim.reliability import probability
from chutesim.scenario.model import (
    Action,
    ApparentMass,
    CanopyMoment,
    CpasPhase,
    Deployment,
    Earth,
    End,
    Environment,
    Event,
    Failure,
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
    Wake,
    Wind,
    WindPerturbation,
)

__all__ = [
    "Action",
    "ApparentMass",
    "CanopyMoment",
    "CpasPhase",
    "atmosphere",
    "ChutesimError",
    "CompiledScenario",
    "compile",
    "Deployment",
    "DesignError",
    "DispersionError",
    "Earth",
    "End",
    "Environment",
    "Event",
    "EventError",
    "Failure",
    "fit",
    "Forebody",
    "ForebodyAero",
    "Gravity",
    "Inflation",
    "IntegrationError",
    "NormalForce",
    "optimize",
    "probability",
    "ReefStage",
    "Release",
    "Riser",
    "RollControl",
    "Scenario",
    "ScenarioError",
    "SolverOptions",
    "Stage",
    "TableError",
    "Trajectory",
    "Trigger",
    "Wake",
    "Wind",
    "WindPerturbation",
    "__version__",
    "simulate",
]

# Monte Carlo lives in chutesim.mc (imported on use: it pulls in more); the design
# studies (sweep, sobol, ...) in chutesim.design, loaded on first use of their names here.
_DESIGN = ("sweep", "sobol", "SweepResult", "SobolResult", "load_sweep")

if TYPE_CHECKING:  # pragma: no cover
    from chutesim.design import SobolResult as SobolResult
    from chutesim.design import SweepResult as SweepResult
    from chutesim.design import load_sweep as load_sweep
    from chutesim.design.sobol import sobol as sobol
    from chutesim.design.sweep import sweep as sweep


def __getattr__(name: str) -> object:
    if name in _DESIGN:
        from chutesim import design

        return getattr(design, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

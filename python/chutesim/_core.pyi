"""Type stub of the compiled extension ``chutesim._core`` (rust/py). Checked by
``python -m mypy.stubtest chutesim._core``."""

from typing import Any, final

import numpy as np
import numpy.typing as npt

__version__: str
MAX_OUTPUT_SAMPLES: int
CPU_FEATURES: list[str]
CONSTANTS: dict[str, float]
__all__ = [
    "CONSTANTS",
    "CPU_FEATURES",
    "CompiledModel",
    "MAX_OUTPUT_SAMPLES",
    "__version__",
    "atmosphere",
    "cancel_batches",
    "channels",
    "check_dispersion",
    "check_dispersion_set",
    "check_weather",
    "check_distribution",
    "distribution_from_normal",
    "environment_profile",
    "json_schema",
    "normal_point_scenario",
    "normal_space",
    "point_scenario",
    "run_batch",
    "run_normal_points",
    "run_points",
    "sample_inputs",
    "sample_scenario",
    "simulate",
    "stage_fields",
    "canopy_fields",
    "output_names",
    "state_layout",
    "state_scale",
    "solver_defaults",
    "solver_method_names",
    "check_solver",
    "status_names",
    "summary_fields",
    "warning_names",
    "warnings_kept_out",
    "validate_dispersions",
    "validate_points",
    "validate_scenario",
]

def validate_scenario(scenario_json: str) -> None: ...
def solver_defaults() -> dict[str, Any]: ...
def solver_method_names() -> list[str]: ...
def check_solver(solver: dict[str, Any]) -> None: ...
def simulate(
    scenario_json: str,
    *,
    solver: dict[str, Any] | None = None,
    dt_out: float | None = None,
    record: bool = True,
    channels: list[str] | None = None,
) -> dict[str, Any]: ...

@final
class CompiledModel:
    def __new__(cls, scenario_json: str) -> CompiledModel: ...
    @property
    def stage_names(self) -> list[str]: ...
    @property
    def t_max_s(self) -> float: ...
    def simulate(
        self,
        *,
        solver: dict[str, Any] | None = None,
        dt_out: float | None = None,
        record: bool = True,
        channels: list[str] | None = None,
    ) -> dict[str, Any]: ...

def channels() -> list[tuple[str, str]]: ...
def state_layout(model: str) -> list[str]: ...
def state_scale(model: str) -> list[float]: ...
def status_names() -> list[str]: ...
def warning_names() -> list[str]: ...
def warnings_kept_out() -> list[str]: ...
def summary_fields() -> list[tuple[str, str]]: ...
def stage_fields() -> list[tuple[str, str]]: ...
def canopy_fields() -> list[tuple[str, str]]: ...
def output_names(scenario_json: str) -> list[str]: ...
def atmosphere(
    alt_m: list[float], temperature_offset_k: float = 0.0
) -> list[tuple[float, float, float, float]]: ...
def environment_profile(scenario_json: str, alt_agl_m: list[float]) -> dict[str, Any]: ...
def json_schema(document: str) -> str: ...
def cancel_batches() -> None: ...
def run_batch(
    scenario_json: str,
    dispersions_json: str,
    seed: int,
    start: int,
    count: int,
    *,
    threads: int | None = None,
    lanes: int = 1,
    solver: dict[str, Any] | None = None,
) -> dict[str, Any]: ...
def sample_scenario(scenario_json: str, dispersions_json: str, seed: int, index: int) -> str: ...
def sample_inputs(
    scenario_json: str, dispersions_json: str, seed: int, index: int
) -> list[float]: ...
def check_dispersion(entry_json: str) -> str: ...
def check_distribution(dist_json: str) -> None: ...
def check_dispersion_set(set_json: str) -> None: ...
def check_weather(table_json: str) -> str: ...
def validate_dispersions(
    scenario_json: str, dispersions_json: str, n: int | None = None
) -> tuple[list[str], list[str]]: ...
def run_points(
    scenario_json: str,
    paths: list[str],
    values: npt.NDArray[np.float64],
    start: int,
    *,
    threads: int | None = None,
    lanes: int = 1,
    solver: dict[str, Any] | None = None,
) -> dict[str, Any]: ...
def point_scenario(scenario_json: str, paths: list[str], values: list[float]) -> str: ...
def validate_points(scenario_json: str, paths: list[str]) -> tuple[list[str], list[str]]: ...
def normal_space(scenario_json: str, dispersions_json: str) -> dict[str, Any]: ...
def run_normal_points(
    scenario_json: str,
    dispersions_json: str,
    u: npt.NDArray[np.float64],
    levels: npt.NDArray[np.uint64],
    start: int,
    *,
    threads: int | None = None,
    lanes: int = 1,
    solver: dict[str, Any] | None = None,
) -> dict[str, Any]: ...
def normal_point_scenario(
    scenario_json: str, dispersions_json: str, u: list[float], levels: list[int]
) -> str: ...
def distribution_from_normal(
    dist_json: str, u: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]: ...

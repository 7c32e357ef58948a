"""The lane path of a Monte Carlo batch through the binding (``lanes=4``: each worker flies
four 9-DOF samples at once, their right-hand sides evaluated together in AVX2 lanes) gives
the scalar path's numbers bit for bit, for any thread count and any split of the index range,
including the rows that fail; and refuses a lane count outside 1..4 with a typed error.

The Rust suite checks the same for the lanes' right-hand side state by state
(``dynamics::nine::lanes_tests``) and for the driver on the default study
(``mc::lanes::tests``); this is the binding's path, on the default dispersions and on a set
whose edges fail some samples.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

import chutesim
from chutesim import _core
from chutesim.errors import ChutesimError
from chutesim.mc import Dispersions

SEED = 2026


def _columns(raw: dict[str, Any]) -> dict[str, Any]:
    """The batch's every column, floats as their bits (NaN rows compare too)."""
    out: dict[str, Any] = {
        "index": np.asarray(raw["index"]).tolist(),
        "status": np.asarray(raw["status"]).tolist(),
        "message": list(raw["message"]),
        "n_steps": np.asarray(raw["n_steps"]).tolist(),
        "warning_flags": np.asarray(raw["warning_flags"]).tolist(),
    }
    for key in ("inputs", "outputs"):
        for name, col in raw[key].items():
            out[f"{key}.{name}"] = np.asarray(col, dtype=np.float64).view(np.uint64).tolist()
    return out


def _default_study() -> tuple[str, str]:
    ds = Dispersions.default()
    return ds.prepare(chutesim.Scenario.default()).to_json(), ds.to_json()


@pytest.mark.parametrize("threads", [1, 2])
def test_lanes_fly_the_default_study_bit_for_bit(threads: int) -> None:
    sj, dj = _default_study()
    scalar = _columns(_core.run_batch(sj, dj, SEED, 0, 48, threads=threads, lanes=1))
    for lanes in (2, 4):
        got = _columns(_core.run_batch(sj, dj, SEED, 0, 48, threads=threads, lanes=lanes))
        assert got.keys() == scalar.keys()
        for name in scalar:
            assert got[name] == scalar[name], f"column {name} differs with lanes={lanes}"


def test_lanes_in_pieces_are_the_whole_batch() -> None:
    sj, dj = _default_study()
    whole = _columns(_core.run_batch(sj, dj, SEED, 0, 30, threads=2, lanes=1))
    pieces = [_core.run_batch(sj, dj, SEED, a, b - a, threads=2, lanes=4) for a, b in
              ((0, 7), (7, 19), (19, 30))]  # fmt: skip
    joined = [_columns(p) for p in pieces]
    for name, col in whole.items():
        assert sum((j[name] for j in joined), []) == col, name


def test_failing_rows_keep_their_status_on_the_lane_path() -> None:
    """Rows whose dispersed input is refused (a negative mass) or whose flight ends early
    (a short time limit) beside rows that land: the same rows, statuses and messages."""
    base = json.loads(chutesim.Scenario.default().to_json())
    base["end"]["t_max_s"] = 6.0
    dj = json.dumps(
        {
            "dispersions": [
                {"path": "forebody.structure_mass_kg", "dist": "normal", "mean": 0.0,
                 "std": 900.0},
                {"path": "end.t_max_s", "dist": "uniform", "low": 0.0, "high": 60.0},
            ]
        }
    )  # fmt: skip
    sj = json.dumps(base)
    scalar = _core.run_batch(sj, dj, SEED, 0, 40, threads=2, lanes=1)
    lanes = _core.run_batch(sj, dj, SEED, 0, 40, threads=2, lanes=4)
    assert _columns(lanes) == _columns(scalar)
    statuses = set(np.asarray(scalar["status"]).tolist())
    assert len(statuses) >= 2, f"the set should fail some rows and fly others: {statuses}"


@pytest.mark.parametrize("lanes", [0, 5, 64])
def test_a_lane_count_outside_one_to_four_is_refused(lanes: int) -> None:
    sj, dj = _default_study()
    with pytest.raises(ChutesimError, match="lanes"):
        _core.run_batch(sj, dj, SEED, 0, 4, threads=1, lanes=lanes)

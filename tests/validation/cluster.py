"""Clusters of canopies (``stages[k].count``, ``cluster_efficiency``, ``[[stages.canopies]]``,
docs/systems.md "Clusters") against closed forms and against the single canopy they reduce
to. Asserted by ``tests/test_cluster.py``; drawn by the validation report
(``report_sections.cluster``) and, for the worked example, by ``scripts/cluster_example.py``.

The cases fly the default scenario with its descent stage (D0 7.8 m, S0 47.78 m^2, 38 kg,
the tabulated inflation shape with fill constant 8) replaced by a cluster:

- ``equal_cluster``: three canopies of a third of its area and mass, D0 / sqrt(3), the fill
  constant times sqrt(3) (the same fill time n D0 / V): the composite is exactly the single
  canopy, so every model must fly the same trajectory (to rounding).
- ``descent_cluster``: the worked example, three canopies of D0 4.5 m (S0 = pi D0^2 / 4),
  12.7 kg each, reefed to 25 % of their drag area for 1.5 s, cluster efficiency 0.93; with
  one canopy skipping its reef (``skip_reef`` with ``canopy = 1``) or lagging.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from chutesim import Scenario, Trajectory, simulate

STAGE = 1  # the descent stage of the default scenario


def _doc() -> dict[str, Any]:
    return json.loads(Scenario.default().to_json())


def _scenario(doc: dict[str, Any], model: str = "9dof") -> Scenario:
    doc = dict(doc, model=model)
    if model == "3dof":
        # The 3-DOF's default flight lands before the descent stage: release it higher.
        doc["release"] = dict(doc["release"], alt_m=1000.0)
    return Scenario.from_json(json.dumps(doc))


def single(model: str = "9dof", **stage: Any) -> Scenario:
    """The default scenario, its descent stage's fields changed by ``stage``."""
    d = _doc()
    d["stages"][STAGE].update(stage)
    return _scenario(d, model)


def equal_cluster(model: str = "9dof", n: int = 3, efficiency: float = 1.0) -> Scenario:
    """The descent stage as ``n`` equal canopies of 1/n its area and mass and its fill time."""
    d = _doc()
    st = d["stages"][STAGE]
    st["ref_area_m2"] /= n
    st["mass_kg"] /= n
    st["diameter_m"] /= math.sqrt(n)
    st["inflation"]["fill_constant"] *= math.sqrt(n)
    st["count"] = n
    if efficiency != 1.0:
        st["cluster_efficiency"] = efficiency
    return _scenario(d, model)


#: The worked example's canopy (each of three).
CANOPY_D0_M = 4.5
CANOPY_MASS_KG = 12.7
REEF_FRACTION = 0.25
REEF_TIME_S = 1.5
EFFICIENCY = 0.93


def descent_cluster(
    skip_reef: int | None = None,
    lag: tuple[int, float] | None = None,
    fail_to_inflate: tuple[int, float] | None = None,
    model: str = "9dof",
) -> Scenario:
    """The worked example: three reefed canopies; ``skip_reef``: the index of a canopy whose
    reefing fails; ``lag``: (index, delay_s) of a lagging canopy; ``fail_to_inflate``:
    (index, fraction) of a canopy that stays a streamer."""
    d = _doc()
    st = d["stages"][STAGE]
    st.update(
        diameter_m=CANOPY_D0_M,
        ref_area_m2=math.pi / 4 * CANOPY_D0_M**2,
        mass_kg=CANOPY_MASS_KG,
        count=3,
        cluster_efficiency=EFFICIENCY,
        reefing=[{"fraction": REEF_FRACTION, "disreef_after_s": REEF_TIME_S}],
    )
    if lag is not None:
        canopies: list[dict[str, Any]] = [{}, {}, {}]
        canopies[lag[0]] = {"delay_s": lag[1]}
        st["canopies"] = canopies
        del st["count"]
    failures = []
    if skip_reef is not None:
        failures.append({"mode": "skip_reef", "stage": "descent", "canopy": skip_reef})
    if fail_to_inflate is not None:
        k, f = fail_to_inflate
        failures.append({"mode": "fail_to_inflate", "stage": "descent", "canopy": k, "fraction": f})
    d["failures"] = failures
    return _scenario(d, model)


def fly(s: Scenario) -> Trajectory:
    return simulate(s, dt_out=2e-3)


def canopy_channels(tr: Trajectory, kind: str, n: int = 3) -> np.ndarray:
    """The per-canopy channel ``kind`` (``drag_area_m2``, ``riser_force_n``), [canopy][t]."""
    return np.array([np.asarray(tr[f"canopy{k}_{kind}"]) for k in range(n)])


def shape_fraction(tau: np.ndarray) -> np.ndarray:
    """The default descent stage's tabulated inflation shape at tau (1 beyond its end)."""
    d = _doc()["stages"][STAGE]["inflation"]
    grid = np.asarray(d["tau"], dtype=float)
    frac = np.asarray(d["fraction"], dtype=float)
    return np.interp(tau, grid, frac, left=0.0, right=frac[-1])


def lag_closed_form(tr: Trajectory, delay_s: float) -> dict[str, np.ndarray]:
    """The lagging canopy's drag-area fraction against its closed form in its reefed phase:
    f(t) = 0.25 shape((t - t_ls - delay) / t_fill), t_fill = n D0 / V_ls, read from the
    ratio of its drag area to a canopy that is not lagging once that one is fully reefed-open
    (the composite's CT and dynamic pressure cancel)."""
    st = tr.summary()["stages"][STAGE]
    t_ls, v_ls = st["line_stretch_time_s"], st["line_stretch_speed_mps"]
    n_fill = _doc()["stages"][STAGE]["inflation"]["fill_constant"]
    t_fill = n_fill * CANOPY_D0_M / v_ls
    t = np.asarray(tr.t)
    cds = canopy_channels(tr, "drag_area_m2")
    # Window: the lead canopy fully at its reefed fraction, before the disreef.
    grid_end = float(_doc()["stages"][STAGE]["inflation"]["tau"][-1])
    w = (t > t_ls + grid_end * t_fill + 1e-6) & (t < t_ls + REEF_TIME_S - 1e-6)
    ratio = cds[1][w] / cds[0][w]
    want = shape_fraction((t[w] - t_ls - delay_s) / t_fill)
    return {"t": t[w], "ratio": ratio, "closed_form": want, "t_ls": np.array(t_ls)}

"""The 12-DOF's independent cluster (``stages[k].cluster_model = "independent"``,
docs/systems.md "Clusters"): each canopy its own rigid body on its own riser. Asserted by
``tests/test_independent_cluster.py``; drawn by the validation report §9.1
(``report_sections.independent``).

The cases fly the worked example of ``validation.cluster`` (the default scenario's descent
stage as three reefed canopies of D0 4.5 m, 12.7 kg, η = 0.93) in the 12-DOF:

- ``equivalent_pair``: the independent cluster of ``n`` identical canopies and the composite
  that it must equal. Started coincident, identical canopies stay together, so the
  independent model is the composite canopy of n times each canopy's mass, drag area, added
  mass, inertia (roll and transverse) and riser stiffness EA and torsion constants (the same
  riser length, damping ratio and confluence fraction: the damping c = 2 ζ sqrt(k m_red) of the
  n-fold stiffness on the n-fold mass is n times each canopy's,
  ``dynamics::independent``). The composite is written with exactly those values.
- ``skip_reef_pair``: canopy 1 skips its reef, as the independent cluster and the composite.
"""

from __future__ import annotations

import copy
import json
from typing import Any

from chutesim import Scenario, Trajectory, simulate
from validation import cluster as c

STAGE = c.STAGE
#: The tight tolerance of the equivalence (DOPRI5 rtol; atol 1e-3 of it).
TIGHT_RTOL = 1e-11


def _doc(s: Scenario) -> dict[str, Any]:
    return json.loads(s.to_json())


def _scenario(d: dict[str, Any]) -> Scenario:
    return Scenario.from_json(json.dumps(d))


def independent(s: Scenario) -> Scenario:
    """``s`` with its descent cluster flown as independent canopies."""
    d = _doc(s)
    d["stages"][STAGE]["cluster_model"] = "independent"
    return _scenario(d)


def worked_example(**kw: Any) -> Scenario:
    """The worked example in the 12-DOF (``validation.cluster.descent_cluster``'s options)."""
    return c.descent_cluster(model="12dof", **kw)


def equivalent_pair(n: int = 3) -> tuple[Scenario, Scenario]:
    """(composite, independent): ``n`` identical canopies and the composite they equal (module
    docs); the canopies' transverse inertia written out (each m (0.35 D0)^2)."""
    d = _doc(worked_example())
    st = d["stages"][STAGE]
    st["count"] = n
    st["transverse_inertia_kgm2"] = st["mass_kg"] * (0.35 * st["diameter_m"]) ** 2
    ind = copy.deepcopy(d)
    ind["stages"][STAGE]["cluster_model"] = "independent"
    comp = st
    comp["riser"] = dict(comp["riser"], ea_n=n * comp["riser"]["ea_n"])
    for key in (
        "torsion_stiffness_nm_per_rad",
        "torsion_damping_nms_per_rad",
        "roll_inertia_kgm2",
        "transverse_inertia_kgm2",
    ):
        comp[key] = n * comp[key]
    return _scenario(d), _scenario(ind)


def fly_tight(s: Scenario, dt_out: float = 0.01) -> Trajectory:
    return simulate(s, dt_out=dt_out, rtol=TIGHT_RTOL, atol=TIGHT_RTOL * 1e-3)


def skip_reef_pair(canopy: int = 1) -> tuple[Trajectory, Trajectory]:
    """(composite, independent) worked example with ``canopy`` skipping its reef."""
    s = worked_example(skip_reef=canopy)
    return c.fly(s), c.fly(independent(s))


def permuted(
    canopies: list[dict[str, Any]], order: list[int], failure: int | None = None
) -> Scenario:
    """The independent worked example with ``[[stages.canopies]]`` ``canopies`` taken in
    ``order`` (canopy i of the result is ``canopies[order[i]]``), and the canopy that was
    ``failure`` skipping its reef."""
    d = _doc(worked_example())
    st = d["stages"][STAGE]
    del st["count"]
    st["cluster_model"] = "independent"
    st["canopies"] = [canopies[i] for i in order]
    if failure is not None:
        d["failures"] = [{"mode": "skip_reef", "stage": "descent", "canopy": order.index(failure)}]
    return _scenario(d)

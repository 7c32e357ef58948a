"""Makes docs/img/snatch_vs_speed.png, the worked example "Snatch load against deployment
speed" of docs/systems.md: the notional descent stage alone, its pack deployed (``deploy``)
0.2 s after a level release at 1000 m at each speed, the 12-DOF's flown snatch force (lines
undamped and at a damping ratio of 0.2) against the 9-DOF's spring-mass estimate
ΔV·√(k·m_red), and the time from ``deploy`` to line stretch of each.

Run: ``python scripts/snatch_speed_figure.py [--out docs/img/snatch_vs_speed.png]``
(prints the table of docs/systems.md).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import chutesim
from chutesim import Action, Deployment, Event, Scenario, Trigger

SPEEDS_MPS = [30.0, 45.0, 60.0, 80.0, 100.0, 125.0, 150.0, 175.0, 200.0]
PACK_CDS_M2 = 0.5
LINES_EA_N = 1.0e6
T_DEPLOY_S = 0.2


def example(speed_mps: float, damping_ratio: float) -> Scenario:
    """The descent stage alone with its deployment, released level at 1000 m at the speed."""
    base = Scenario.default()
    d = next(s for s in base.stages if s.name == "descent")
    stage = d.replace(deployment=Deployment(PACK_CDS_M2, LINES_EA_N, damping_ratio))
    sc = dataclasses.replace(
        base,
        stages=(stage,),
        events=(Event("deploy", Trigger.time(T_DEPLOY_S), Action.deploy("descent")),),
    )
    return sc.with_values(
        {
            "release.mach": None,
            "release.speed_mps": speed_mps,
            "release.alt_m": 1000.0,
            "end.t_max_s": 10.0,
        }
    )


def fly(speed_mps: float, model: str, damping_ratio: float) -> dict[str, float]:
    s = chutesim.simulate(example(speed_mps, damping_ratio), model=model, summary_only=True)
    st = s.summary()["stages"][0]
    return {
        "force_kn": st["peak_snatch_force_n"] / 1e3,
        "t_ls_s": st["line_stretch_time_s"] - st["deploy_time_s"],
        "estimate": st["snatch_is_estimate"],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/img/snatch_vs_speed.png"))
    args = p.parse_args(argv)
    rows = []
    for v in SPEEDS_MPS:
        rows.append((v, fly(v, "12dof", 0.0), fly(v, "12dof", 0.2), fly(v, "9dof", 0.2)))
    print(
        "| speed [m/s] | 12-DOF, ζ = 0 [kN] | 12-DOF, ζ = 0.2 [kN] | 9-DOF estimate [kN] "
        "| t_ls 12-DOF [s] | t_ls 9-DOF [s] |"
    )
    print("|---:|---:|---:|---:|---:|---:|")
    for v, a, b, c in rows:
        print(
            f"| {v:.0f} | {a['force_kn']:.1f} | {b['force_kn']:.1f} | {c['force_kn']:.1f} "
            f"| {a['t_ls_s']:.3f} | {c['t_ls_s']:.3f} |"
        )
    v = np.array([r[0] for r in rows])
    col = lambda i, key: np.array([r[i][key] for r in rows])  # noqa: E731
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    ax, bx = fig.subplots(1, 2)
    ax.plot(v, col(3, "force_kn"), "s--", color="C0", label="9-DOF estimate ΔV·√(k·m_red)")
    ax.plot(v, col(1, "force_kn"), "o-", color="C1", label="12-DOF, lines undamped")
    ax.plot(v, col(2, "force_kn"), "^-", color="C2", label="12-DOF, ζ = 0.2")
    ax.set_xlabel("speed at deploy [m/s]")
    ax.set_ylabel("snatch force [kN]")
    ax.set_title("snatch load", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    bx.plot(v, col(3, "t_ls_s"), "s--", color="C0", label="9-DOF: closed-form pack deceleration")
    bx.plot(v, col(1, "t_ls_s"), "o-", color="C1", label="12-DOF: flown pack")
    bx.set_xlabel("speed at deploy [m/s]")
    bx.set_ylabel("deploy to line stretch [s]")
    bx.set_title("line stretch time", fontsize=10)
    bx.grid(True, alpha=0.3)
    bx.legend(fontsize=8)
    fig.suptitle(
        f"Descent stage deployed 0.2 s after a level release at 1000 m: pack CdS {PACK_CDS_M2} "
        f"m², lines EA {LINES_EA_N:.0e} N over 13 m",
        fontsize=10,
    )
    fig.savefig(args.out, dpi=90)
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

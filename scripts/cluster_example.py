"""The worked three-canopy descent cluster of docs/systems.md ("Clusters"): its figure and
numbers, nominal and with one canopy skipping its reef.

Run: ``python scripts/cluster_example.py`` (writes ``docs/img/cluster/descent_cluster.png``
and prints the Markdown table of the per-canopy peaks).

The default scenario's descent stage is replaced by three canopies of D0 4.5 m (S0 = pi D0^2
/ 4 = 15.9 m^2 each, 47.7 m^2 together: the single canopy's 47.8), 12.7 kg each, reefed to 25 %
of their drag area for 1.5 s, cluster efficiency 0.93 (``tests/validation/cluster.py``,
``descent_cluster``); the off-nominal case adds ``[[failures]] mode = "skip_reef", stage =
"descent", canopy = 1``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from validation import cluster as c  # noqa: E402

OUT = ROOT / "docs" / "img" / "cluster" / "descent_cluster.png"


def main() -> None:
    cases = {
        "nominal": c.fly(c.descent_cluster()),
        "canopy 1 skips its reef": c.fly(c.descent_cluster(skip_reef=1)),
    }
    fig = Figure(figsize=(11, 7), layout="constrained")
    ax = fig.subplots(2, 2, sharex=True)
    rows = []
    for j, (name, tr) in enumerate(cases.items()):
        st = tr.summary()["stages"][1]
        t = np.asarray(tr.t) - st["line_stretch_time_s"]
        on = np.asarray(tr["stage"]) == 1
        for k in range(3):
            ls = ["-", "--", ":"][k]
            cds = c.canopy_channels(tr, "drag_area_m2")[k]
            f = c.canopy_channels(tr, "riser_force_n")[k] / 1e3
            ax[0, j].plot(t[on], cds[on], ls, color=f"C{k}", label=f"canopy {k}")
            ax[1, j].plot(t[on], f[on], ls, color=f"C{k}", label=f"canopy {k}")
        ax[1, j].plot(
            t[on], np.asarray(tr["riser_force_n"])[on] / 1e3, color="0.4", lw=0.8, label="stage"
        )
        ax[0, j].set_title(f"{name}: each canopy's drag area")
        ax[1, j].set_title(f"{name}: each canopy's riser force")
        ax[0, j].set(ylabel="drag area CdS [m²]", ylim=(0, 14))
        ax[1, j].set(xlabel="t − line stretch [s]", ylabel="riser force [kN]", xlim=(-0.1, 4.0))
        for a in ax[:, j]:
            a.grid(True, alpha=0.3)
            a.axvline(c.REEF_TIME_S, color="k", lw=0.6, ls=":")
            a.legend(fontsize=8)
        peaks = [p["peak_riser_force_n"] for p in st["canopies"]]
        rows.append((name, st["peak_riser_force_n"], peaks, tr.summary()["impact_speed_mps"]))
    ymax = max(a.get_ylim()[1] for a in ax[1])
    for a in ax[1]:
        a.set_ylim(0, ymax)
    fig.suptitle(
        "three-canopy descent cluster (D0 4.5 m, reefed to 25 % for 1.5 s, efficiency 0.93); "
        "dotted: disreef"
    )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=110)
    nominal_canopy = rows[0][2][0]
    print(f"wrote {OUT.relative_to(ROOT)}")
    print(
        "| case | stage peak [kN] | canopy 0 [kN] | canopy 1 [kN] | canopy 2 [kN] | impact [m/s] |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    for name, peak, peaks, v in rows:
        cells = " | ".join(f"{p / 1e3:.2f}" for p in peaks)
        print(f"| {name} | {peak / 1e3:.2f} | {cells} | {v:.3f} |")
    print(
        f"overload of the skipped canopy: {rows[1][2][1] / nominal_canopy:.2f} x its nominal peak"
    )


if __name__ == "__main__":
    main()

"""Makes docs/img/notional_trajectory.png, the README's figure: the comparison set of the
notional laydown case (velocity, dynamic pressure, axial deceleration, trajectory to scale).

Run: ``python scripts/notional_trajectory_figure.py [--out docs/img/notional_trajectory.png]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import chutesim
from chutesim.plots.flight import plot_comparison_set


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/img/notional_trajectory.png"))
    args = p.parse_args(argv)
    traj = chutesim.simulate(chutesim.Scenario.default())
    plot_comparison_set(traj).savefig(args.out, dpi=90)
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

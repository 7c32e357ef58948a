"""Makes the figures and numbers of the "Sweeps" and "Sobol sensitivity" sections of
docs/design-studies.md (the notional laydown case; deterministic: fixed designs and seeds).

Run: ``python scripts/figures_sweeps_sobol.py [--out docs/figures] [--threads 2]``; prints the
numbers the text quotes.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import chutesim
from chutesim import Scenario

CT = "stages.descent.ct_scale"
MASS = "forebody.structure_mass_kg"
LIMIT = 22.0  # m/s, the impact-speed requirement of the examples


def crossing(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """x where y (monotone along x) crosses level, by linear interpolation."""
    order = np.argsort(y)
    return float(np.interp(level, y[order], x[order]))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/figures"))
    p.add_argument("--threads", type=int, default=None)
    args = p.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    sc = Scenario.default()
    req = ("<=", LIMIT)

    # 1. One parameter: the descent canopy's drag-area scale.
    t0 = time.perf_counter()
    line = chutesim.sweep(sc, {CT: np.linspace(0.6, 1.4, 17)}, threads=args.threads)
    wall = time.perf_counter() - t0
    fig = line.plot_line("impact_speed_mps", requirement=req)
    fig.savefig(out / "sweep_line_impact_speed.png", dpi=110)
    ct_min = crossing(line[CT], line["impact_speed_mps"], LIMIT)
    print(f"1-D: {line.n} points in {wall:.2f} s; impact speed 22 m/s at ct_scale {ct_min:.4f}")
    print("     speeds:", np.round(line["impact_speed_mps"], 3).tolist())

    # Refine: the smallest descent canopy that lands at or below 22 m/s, to 1e-3.
    fine = chutesim.sweep(
        sc, {CT: np.linspace(ct_min - 0.01, ct_min + 0.01, 21)}, threads=args.threads
    )
    ok = fine[CT][fine["impact_speed_mps"] <= LIMIT]
    print(f"     refined: smallest ct_scale meeting 22 m/s on the 0.001 grid: {ok.min():.3f}")

    # 2. Two parameters: drag-area scale x vehicle mass, with the 22 m/s boundary.
    t0 = time.perf_counter()
    grid = chutesim.sweep(
        sc,
        {CT: np.linspace(0.6, 1.4, 17), MASS: np.linspace(800.0, 1300.0, 11)},
        threads=args.threads,
    )
    wall = time.perf_counter() - t0
    fig = grid.plot_contour("impact_speed_mps", requirement=req)
    fig.savefig(out / "sweep_contour_impact_speed.png", dpi=110)
    fig = grid.plot_line("impact_speed_mps", MASS, requirement=req)
    fig.savefig(out / "sweep_lines_mass.png", dpi=110)
    z = grid.grid("impact_speed_mps")
    need = [crossing(grid.axes()[CT], z[:, k], LIMIT) for k in range(z.shape[1])]
    print(f"2-D: {grid.n} points in {wall:.2f} s; ct_scale needed per mass:")
    for m, c in zip(grid.axes()[MASS], need):
        print(f"     mass {m:7.1f} kg -> ct_scale >= {c:.3f}")

    # 3. One at a time about the nominal.
    oat = chutesim.sweep(
        sc,
        {
            CT: np.linspace(0.8, 1.2, 9),
            "stages.lifting.ct_scale": np.linspace(0.8, 1.2, 9),
            MASS: np.linspace(940.0, 1140.0, 9),
            "release.mach": np.linspace(0.85, 1.0, 9),
        },
        mode="oat",
        threads=args.threads,
    )
    paths = oat.save_plots(
        out / "_oat", outputs=["impact_speed_mps"], requirements={"impact_speed_mps": req}
    )
    (out / "sweep_oat_impact_speed.png").write_bytes(paths[0].read_bytes())
    for q in paths:
        q.unlink()
    (out / "_oat").rmdir()
    for path in oat.params:
        x, y = oat.oat(path, "impact_speed_mps")
        print(f"OAT {path:28s} impact speed {y.min():.3f} .. {y.max():.3f} m/s")

    # 4. Space filling: 256 Latin-hypercube points of the same box, triangulated.
    lhs = chutesim.sweep(
        sc,
        bounds={CT: (0.6, 1.4), MASS: (800.0, 1300.0)},
        mode="lhs",
        n=256,
        seed=1,
        threads=args.threads,
    )
    fig = lhs.plot_contour("impact_speed_mps", requirement=req)
    fig.savefig(out / "sweep_lhs_impact_speed.png", dpi=110)
    print(f"LHS: {lhs.n} points, {lhs.samples_per_s:.0f} points/s")

    # 5. Sobol' indices of five design and release parameters.
    t0 = time.perf_counter()
    sob = chutesim.sobol(
        sc,
        bounds={
            CT: (0.9, 1.1),
            "stages.lifting.ct_scale": (0.85, 1.15),
            MASS: (1000.0, 1080.0),
            "release.mach": (0.92, 0.98),
            "release.flight_path_deg": (-1.0, 1.0),
        },
        n=512,
        outputs=["impact_speed_mps", "impact_downrange_m", "apex_alt_m"],
        threads=args.threads,
    )
    wall = time.perf_counter() - t0
    fig = sob.plot()
    fig.savefig(out / "sobol_indices.png", dpi=110)
    print(f"Sobol: {sob.sweep.n} flights in {wall:.2f} s")
    print(sob.table())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Python-side benchmark of chutesim (not a test: timings are printed, never asserted).

Measures, in one run on one machine, on the notional laydown case:
- one 9-DOF trajectory release-to-impact through the Python API (summary only, no recording);
- the 3-DOF quick sizing mode against the 9-DOF on the same flight (the notional case from
  600 m, where the drag-only 3-DOF also lands under its descent canopy) and the speed-up;
- Monte Carlo throughput (trajectories/s) on 1 and 2 threads and the speed-up;
- the NumPy/SciPy oracle (tests/oracle, solve_ivp at the same tolerance) and the ratio;
- peak memory (the child process's max RSS) of streamed, summary-only Monte Carlo runs,
  measured at each size asked for (never projected: a line through two small runs said 2.8 GB
  for 10^6 samples where the measured run peaks far lower);
- import + first trajectory time (in a fresh interpreter).

Run: ``python benches/bench_python.py [--n-mc 20000] [--rtol 1e-6] [--mem-n 100000 200000]``
(``--mem-n 1000000`` measures the 10^6 run itself, about 8 min on 2 cores).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_trajectory(rtol: float) -> dict:
    from chutesim import Scenario, _core

    text = Scenario.default().to_json()
    n = 200
    dt = _best_of(
        lambda: [_core.simulate(text, solver={"rtol": rtol}, record=False) for _ in range(n)], 5
    )
    summary = _core.simulate(text, solver={"rtol": rtol}, record=False)["summary"]
    return {
        "trajectory_ms": dt / n * 1e3,
        "n_steps": summary["n_steps"],
        "n_rhs": summary["n_rhs"],
    }


def bench_three_dof(rtol: float) -> dict:
    """The notional case released from 600 m, flown by the 9-DOF and by the 3-DOF."""
    from chutesim import Scenario, _core

    out: dict = {}
    n = 200
    for model in ("9dof", "3dof"):
        sc = Scenario.default().with_values({"release.alt_m": 600.0, "model": model})
        text = sc.to_json()
        out[f"trajectory_600m_{model}_ms"] = (
            _best_of(
                lambda text=text: [
                    _core.simulate(text, solver={"rtol": rtol}, record=False) for _ in range(n)
                ],
                5,
            )
            / n
            * 1e3
        )
    out["three_dof_speedup"] = out["trajectory_600m_9dof_ms"] / out["trajectory_600m_3dof_ms"]
    return out


def bench_oracle(rtol: float) -> dict:
    sys.path.insert(0, str(ROOT / "tests"))
    import numpy as np
    from oracle import ninedof_numpy

    from chutesim import _core

    scenario = ninedof_numpy.load_notional()
    # RK45 is solve_ivp's Dormand-Prince 5(4): the same method as the core, at the same
    # tolerance (the core's default: atol of each component = rtol x its characteristic size).
    atol = rtol * np.array(_core.state_scale("9dof"))
    t0 = time.perf_counter()
    out = ninedof_numpy.fly(scenario, rtol=rtol, atol=atol, method="RK45")
    return {"oracle_s": time.perf_counter() - t0, "oracle_n_rhs": out.get("n_rhs")}


def bench_monte_carlo(n: int, rtol: float) -> dict:
    import numpy as np

    from chutesim import Scenario
    from chutesim.mc import MonteCarlo
    from chutesim.mc.dispersions import Dispersions

    mc = MonteCarlo(Scenario.default(), Dispersions.default(), seed=1, rtol=rtol)
    out = {}
    tables = {}
    for threads in (1, 2):
        mc.run(min(n, 2000), threads=threads)  # warm-up
        t0 = time.perf_counter()
        res = mc.run(n, threads=threads)
        wall = time.perf_counter() - t0
        out[f"mc_{threads}t_per_s"] = n / wall
        out[f"mc_{threads}t_wall_s"] = wall
        tables[threads] = res
    out["mc_speedup"] = out["mc_2t_per_s"] / out["mc_1t_per_s"]
    a, b = tables[1].table, tables[2].table
    # NaN is a value here (an output a flight never reached, a margin without a rating):
    # equal where both are NaN.
    out["mc_identical_1t_2t"] = all(
        np.array_equal(
            np.asarray(a[k]), np.asarray(b[k]), equal_nan=np.asarray(a[k]).dtype.kind == "f"
        )
        for k in a
    )
    return out


def bench_memory(n: int, rtol: float) -> dict:
    """Peak RSS of a streamed summary-only run in a child process (so this process's own
    allocations do not count)."""
    code = f"""
import resource, tempfile, time
from chutesim import Scenario
from chutesim.mc.dispersions import Dispersions
from chutesim.mc import MonteCarlo
mc = MonteCarlo(Scenario.default(), Dispersions.default(), seed=3, rtol={rtol})
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
with tempfile.TemporaryDirectory() as d:
    t0 = time.perf_counter()
    mc.run({n}, threads=2, out=d, chunk_size=10000)
    wall = time.perf_counter() - t0
print(base, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, wall)
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    base_kb, rss_kb, wall = res.stdout.split()
    return {
        "mem_n": n,
        "mem_base_mb": int(base_kb) / 1024,
        "mem_peak_mb": int(rss_kb) / 1024,
        "mem_wall_s": float(wall),
    }


def bench_import() -> dict:
    code = (
        "import time; t0 = time.perf_counter(); import chutesim; "
        "chutesim.simulate(chutesim.Scenario.default()); print(time.perf_counter() - t0)"
    )
    best = min(
        float(
            subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, check=True
            ).stdout
        )
        for _ in range(3)
    )
    return {"import_first_trajectory_s": best}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rtol", type=float, default=1e-6)
    p.add_argument("--n-mc", type=int, default=20000)
    p.add_argument("--mem-n", type=int, nargs="+", default=[100_000, 200_000])
    p.add_argument("--skip-oracle", action="store_true")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)

    results: dict = {
        "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.processor() or ''}",
        "load_average": os.getloadavg(),
        "rtol": args.rtol,
    }
    results.update(bench_trajectory(args.rtol))
    results.update(bench_three_dof(args.rtol))
    if not args.skip_oracle:
        results.update(bench_oracle(args.rtol))
        results["oracle_ratio"] = results["oracle_s"] / (results["trajectory_ms"] * 1e-3)
    results.update(bench_monte_carlo(args.n_mc, args.rtol))
    results["mem"] = [bench_memory(n, args.rtol) for n in args.mem_n]
    largest = results["mem"][-1]
    results["mc_streamed_per_s"] = largest["mem_n"] / largest["mem_wall_s"]
    results.update(bench_import())
    results["self_peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    rows = [
        ("machine", results["machine"], ""),
        ("load average at start", " ".join(f"{x:.2f}" for x in results["load_average"]), ""),
        ("9-DOF trajectory, one core", f"{results['trajectory_ms']:.3f} ms", "<= 0.3 ms"),
        ("  integrator steps / RHS", f"{results['n_steps']} / {results['n_rhs']}", ""),
        ("9-DOF, released at 600 m", f"{results['trajectory_600m_9dof_ms']:.3f} ms", ""),
        ("3-DOF, released at 600 m", f"{results['trajectory_600m_3dof_ms']:.3f} ms", ""),
        ("  3-DOF speed-up", f"{results['three_dof_speedup']:.1f}x", ">= 10x"),
        ("Monte Carlo, 1 thread", f"{results['mc_1t_per_s']:.0f} traj/s", ""),
        ("Monte Carlo, 2 threads", f"{results['mc_2t_per_s']:.0f} traj/s", ">= 5000 /s"),
        ("speed-up 2 threads / 1", f"{results['mc_speedup']:.2f}x", ">= 1.9x"),
        ("bit-identical 1 vs 2 threads", str(results["mc_identical_1t_2t"]), "True"),
    ]
    if "oracle_s" in results:
        rows += [
            ("NumPy/SciPy oracle (RK45)", f"{results['oracle_s']:.3f} s", ""),
            ("core speed-up over oracle", f"{results['oracle_ratio']:.0f}x", ">= 200x"),
        ]
    for m in results["mem"]:
        rows += [
            (f"peak RSS, {m['mem_n']} streamed (2 t)", f"{m['mem_peak_mb']:.0f} MB", "<= 1 GB"),
            (f"wall time, {m['mem_n']} streamed (2 t)", f"{m['mem_wall_s']:.1f} s", ""),
        ]
    per_min = results["mc_streamed_per_s"] * 60
    rows.append(("streamed samples per minute (2 t)", f"{per_min:.0f}", ">= 285714"))
    rows.append(("import + first trajectory", f"{results['import_first_trajectory_s']:.3f} s", ""))
    w = max(len(r[0]) for r in rows)
    for name, value, target in rows:
        print(f"{name:<{w}}  {value:>22}  {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

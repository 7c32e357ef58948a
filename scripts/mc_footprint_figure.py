"""Makes docs/img/mc_footprint.png, the footprint of docs/dispersions.md: the default
dispersion set (with its roll control) on the notional laydown, seed 1, n = 10^5.

Run: ``python scripts/mc_footprint_figure.py [--out docs/img/mc_footprint.png] [--n 100000]
[--threads 2]``; prints CEP50 and CEP90.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from chutesim.mc import MonteCarlo


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/img/mc_footprint.png"))
    p.add_argument("--n", type=int, default=100_000)
    p.add_argument("--threads", type=int, default=None)
    args = p.parse_args(argv)
    res = MonteCarlo(None, None, seed=1).run(args.n, threads=args.threads)
    res.plot_footprint().savefig(args.out, dpi=120)
    s = res.statistics()
    print(f"{args.out}: n = {res.n}, CEP50 {s['cep50_m']:.1f} m, CEP90 {s['cep90_m']:.1f} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""What a trajectory's instructions are, by kind: callgrind's per-instruction counts of
`profile_loop N scaled` minus a 1-trajectory run, each instruction classified by its mnemonic
from `objdump -d`, per kind and per function (docs/performance.md, "Compiling for x86-64-v3").

    cargo build --release --example profile_loop -p chutesim-core
    python benches/instruction_mix.py [--exe target/release/examples/profile_loop] [--n 20]
        [--functions 8] [ARGS...]     # ARGS go to profile_loop after `N scaled` (noaudit, 12dof)

Needs valgrind and binutils' objdump.
"""

from __future__ import annotations

import argparse
import collections
import re
import subprocess
import tempfile
from pathlib import Path

Cost = collections.Counter[tuple[str, str, int]]

_ARITH = ("add", "sub", "mul", "div", "sqrt", "min", "max", "fmadd", "fmsub", "fnmadd", "hadd")
_SHUFFLE = (
    "movs", "movap", "movup", "movhp", "movlp", "movdd", "movhl", "movlh", "movq", "movd",
    "unpck", "shuf", "perm", "blend", "broadcast", "insert", "extract", "pshufd", "punpck",
    "movdq",
)  # fmt: skip


def kind(mnemonic: str, operands: str) -> str:
    """The kind of an x86 instruction, from its mnemonic (VEX forms as their SSE names) and,
    for the moves, whether a vector register takes part (AT&T's `movq`/`movslq` are also
    integer moves)."""
    m = mnemonic[1:] if mnemonic.startswith("v") else mnemonic
    vector = "%xmm" in operands or "%ymm" in operands
    fp = m.endswith(("sd", "pd", "ss", "ps"))
    if fp and m.startswith(_ARITH):
        return "FP arithmetic, " + ("packed" if m.endswith(("pd", "ps")) else "scalar")
    if fp and m.startswith(("and", "xor", "or")):
        return "FP logic (abs, negate, select)"
    if fp and m.startswith(("ucomi", "comi", "cmp")):
        return "FP compare"
    if m.startswith(("cvt", "round")):
        return "FP conversion"
    if vector and m.startswith(_SHUFFLE):
        return "vector/FP moves and shuffles"
    if m.startswith("j") or m.startswith(("call", "ret")):
        return "branches and calls"
    if m.startswith(("mov", "lea", "push", "pop", "xchg")):
        return "integer moves, lea, stack"
    return "integer arithmetic and logic"


def self_costs(path: Path) -> Cost:
    """Per (object, function, address) self cost of a `--dump-instr=yes` callgrind file."""
    cost: Cost = collections.Counter()
    obj = fn = ""
    after_call = False
    for line in path.read_text().splitlines():
        if line.startswith("ob="):
            obj = line[3:]
        elif line.startswith("fn="):
            fn = line[3:]
        elif line.startswith("calls="):
            after_call = True  # the next cost line is the call's inclusive cost
        elif line.startswith("0x"):
            if after_call:
                after_call = False
                continue
            addr, _, count = line.split()
            cost[(obj, fn, int(addr, 16))] += int(count)
    return cost


def mnemonics(exe: Path) -> dict[int, tuple[str, str]]:
    out = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", str(exe)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    found = {}
    for line in out.splitlines():
        m = re.match(r"\s+([0-9a-f]+):\s+(\S+)\s*(.*)", line)
        if m:
            found[int(m.group(1), 16)] = (m.group(2), m.group(3))
    return found


def callgrind(exe: Path, n: int, args: list[str], out: Path) -> Cost:
    subprocess.run(
        ["valgrind", "--tool=callgrind", "--dump-instr=yes", "--compress-pos=no",
         "--compress-strings=no", f"--callgrind-out-file={out}", str(exe), str(n), "scaled",
         *args],
        capture_output=True,
        check=True,
    )  # fmt: skip
    return self_costs(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--exe", type=Path, default=Path("target/release/examples/profile_loop"))
    ap.add_argument("--n", type=int, default=20, help="trajectories of the long run")
    ap.add_argument("--functions", type=int, default=8, help="functions to list")
    ap.add_argument("args", nargs="*", help="profile_loop's further arguments")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        many = callgrind(a.exe, a.n, a.args, Path(tmp) / "many.out")
        one = callgrind(a.exe, 1, a.args, Path(tmp) / "one.out")
    names = mnemonics(a.exe)
    exe_name = a.exe.resolve().name
    totals: collections.Counter[str] = collections.Counter()
    per_fn: dict[str, collections.Counter[str]] = collections.defaultdict(collections.Counter)
    for key in many.keys() | one.keys():
        obj, fn, addr = key
        count = (many.get(key, 0) - one.get(key, 0)) / (a.n - 1)
        if count == 0:
            continue
        if obj.endswith(exe_name):
            k = kind(*names.get(addr, ("?", "")))
        else:
            k = "libm and libc"
        totals[k] += count
        per_fn[fn][k] += count
    total = sum(totals.values())
    print(f"{total:,.0f} instructions per trajectory ({a.exe}, {' '.join(a.args) or 'default'})")
    for k, v in totals.most_common():
        print(f"  {k:34s} {v:12,.0f} {100 * v / total:5.1f} %")
    print("\nby function (self cost):")
    ranked = sorted(per_fn.items(), key=lambda kv: -sum(kv[1].values()))
    for fn, kinds in ranked[: a.functions]:
        print(f"  {sum(kinds.values()):12,.0f}  {fn[:100]}")
        for k, v in kinds.most_common(3):
            print(f"      {v:12,.0f}  {k}")


if __name__ == "__main__":
    main()

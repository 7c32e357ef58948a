"""The import-time CPU check: the extension's x86 features against this CPU's.

The core is compiled for x86-64-v3 on x86-64 (`.cargo/config.toml`). On a CPU without those
features its first instruction would kill the interpreter with SIGILL, so before loading
`chutesim._core` this module reads the features the build used from markers the extension
carries (`rust/py/src/cpu.rs`), without loading it, and raises an ImportError naming the
missing ones. The CPU's features come from /proc/cpuinfo; where that file is absent (not
Linux) the check is skipped. Importing this module runs the check (`chutesim/__init__.py`
imports it first).
"""

from __future__ import annotations

import mmap
import platform
import re
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path

#: The prefix of each marker in the extension's read-only data: the feature's Rust name follows.
MARKER = b"chutesim-cpu-feature:"
#: A whole marker: the prefix, a feature's name and `;`.
_MARKER_RE = re.compile(re.escape(MARKER) + rb"([a-z0-9.]{1,16});")

#: Rust's names of x86 features where /proc/cpuinfo's flags differ.
_CPUINFO_NAME = {
    "sse3": "pni",
    "sse4.1": "sse4_1",
    "sse4.2": "sse4_2",
    "lzcnt": "abm",
    "cmpxchg16b": "cx16",
}


class CpuFeatureError(ImportError):
    """The CPU lacks features the compiled core uses."""


def features_in(binary: bytes | mmap.mmap) -> frozenset[str]:
    """The feature names the markers in an extension's bytes declare."""
    found = set()
    start = binary.find(MARKER)  # find() skips ahead far faster than a regex scan
    while start >= 0:
        whole = _MARKER_RE.match(binary[start : start + len(MARKER) + 17])
        if whole:
            found.add(whole.group(1).decode("ascii"))
        start = binary.find(MARKER, start + len(MARKER))
    return frozenset(found)


def cpu_flags(cpuinfo: str) -> frozenset[str] | None:
    """The flags of the first processor in /proc/cpuinfo's text (None without a flags line)."""
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "flags":
            return frozenset(value.split())
    return None


def missing_features(required: frozenset[str], flags: frozenset[str]) -> list[str]:
    """The required features (Rust's names) that the CPU's flags lack, sorted."""
    return sorted(f for f in required if _CPUINFO_NAME.get(f, f) not in flags)


def extension_path() -> Path | None:
    """The file of the `chutesim._core` extension next to this module, if found."""
    here = Path(__file__).parent
    for suffix in EXTENSION_SUFFIXES:
        candidate = here / f"_core{suffix}"
        if candidate.is_file():
            return candidate
    return None


def check(extension: Path | None = None, cpuinfo: Path = Path("/proc/cpuinfo")) -> None:
    """Raise CpuFeatureError if the extension uses x86 features this CPU lacks."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return
    extension = extension if extension is not None else extension_path()
    if extension is None or not cpuinfo.is_file():
        return
    try:
        flags = cpu_flags(cpuinfo.read_text(errors="replace"))
        with open(extension, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as m:
            required = features_in(m)
    except (OSError, ValueError):
        return  # Unreadable: loading the extension will say what is wrong.
    if flags is None:
        return
    missing = missing_features(required, flags)
    if missing:
        raise CpuFeatureError(
            f"chutesim's core ({extension.name}) was compiled with x86 features this CPU lacks: "
            f"{', '.join(missing)}; rebuild it for this CPU with "
            '`RUSTFLAGS="-C target-cpu=native" pip install .`'
        )


check()

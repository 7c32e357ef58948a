"""The import-time CPU check (python/chutesim/_cpu.py) against the extension's markers.

The extension is compiled for x86-64-v3 on x86-64 (.cargo/config.toml); on a CPU without
those features loading it would die of SIGILL, so `import chutesim` checks first.
"""

from __future__ import annotations

import platform
import subprocess
import sys
from pathlib import Path

import pytest

from chutesim import _core, _cpu

ROOT = Path(__file__).resolve().parents[1]
X86 = platform.machine().lower() in ("x86_64", "amd64")

# /proc/cpuinfo of a 2010 Westmere core (SSE4.2, no AVX) and of an AVX2 core.
WESTMERE = """processor\t: 0
vendor_id\t: GenuineIntel
model name\t: Intel(R) Xeon(R) CPU X5650 @ 2.67GHz
flags\t\t: fpu vme de pse tsc msr pae mce cx8 apic sep mtrr pge mca cmov pat pse36 clflush \
mmx fxsr sse sse2 ht syscall nx rdtscp lm constant_tsc pni pclmulqdq ssse3 cx16 sse4_1 sse4_2 \
popcnt aes lahf_lm
"""
HASWELL = WESTMERE.replace("lahf_lm", "lahf_lm avx avx2 bmi1 bmi2 f16c fma abm movbe xsave")


def extension_bytes() -> bytes:
    path = _cpu.extension_path()
    assert path is not None, "the extension beside chutesim/_cpu.py"
    return path.read_bytes()


def test_the_file_declares_the_features_the_module_reports() -> None:
    # The markers the check reads without loading the extension are the ones the loaded
    # extension says it was compiled with.
    assert _cpu.features_in(extension_bytes()) == frozenset(_core.CPU_FEATURES)


@pytest.mark.skipif(not X86, reason="the x86-64-v3 build is for x86-64")
def test_an_x86_build_is_compiled_for_x86_64_v3() -> None:
    # .cargo/config.toml's level: a build without it would not be the benchmarked one.
    assert {"avx2", "fma", "bmi2", "lzcnt", "movbe"} <= set(_core.CPU_FEATURES)
    config = (ROOT / ".cargo" / "config.toml").read_text()
    assert 'rustflags = ["-C", "target-cpu=x86-64-v3"]' in config


def test_rust_names_map_to_cpuinfo_flags() -> None:
    required = frozenset({"avx2", "fma", "lzcnt", "sse4.1", "sse3", "cmpxchg16b"})
    haswell = _cpu.cpu_flags(HASWELL)
    westmere = _cpu.cpu_flags(WESTMERE)
    assert haswell is not None and westmere is not None
    assert _cpu.missing_features(required, haswell) == []
    assert _cpu.missing_features(required, westmere) == ["avx2", "fma", "lzcnt"]
    assert _cpu.cpu_flags("processor\t: 0\n") is None


def test_markers_are_read_between_other_bytes() -> None:
    blob = b"\x7fELF\0junk" + _cpu.MARKER + b"avx2;" + b"\0" * 7 + _cpu.MARKER + b"fma;tail"
    assert _cpu.features_in(blob) == {"avx2", "fma"}
    assert _cpu.features_in(b"no markers here") == frozenset()
    # A bare prefix run into other strings (as the linker packs them) is not a marker.
    assert _cpu.features_in(_cpu.MARKER + b"0.3.0CPU_FEATURESMAX_OUTPUT_SAMPLES") == frozenset()


@pytest.mark.skipif(not X86, reason="the check runs on x86-64 only")
def test_an_old_cpu_is_refused_by_name(tmp_path: Path) -> None:
    ext = tmp_path / "_core.so"
    ext.write_bytes(extension_bytes())
    westmere = tmp_path / "cpuinfo"
    westmere.write_text(WESTMERE)
    with pytest.raises(_cpu.CpuFeatureError) as err:
        _cpu.check(ext, westmere)
    message = str(err.value)
    assert "avx2" in message and "fma" in message and "target-cpu=native" in message
    assert isinstance(err.value, ImportError)
    haswell = tmp_path / "cpuinfo-haswell"
    haswell.write_text(HASWELL)
    _cpu.check(ext, haswell)  # every feature present: no error


def test_without_cpuinfo_or_markers_nothing_is_refused(tmp_path: Path) -> None:
    westmere = tmp_path / "cpuinfo"
    westmere.write_text(WESTMERE)
    portable = tmp_path / "_core.so"
    portable.write_bytes(b"\x7fELF a build without markers")
    _cpu.check(portable, westmere)  # a baseline build needs nothing the old CPU lacks
    _cpu.check(_cpu.extension_path(), tmp_path / "absent")


@pytest.mark.skipif(not X86 or not Path("/proc/cpuinfo").is_file(), reason="x86-64 Linux")
def test_import_reports_an_old_cpu_instead_of_dying(tmp_path: Path) -> None:
    # The whole import path, in a fresh interpreter whose CPU check reads a Westmere's
    # cpuinfo: `import chutesim` raises the ImportError before the extension is loaded.
    westmere = tmp_path / "cpuinfo"
    westmere.write_text(WESTMERE)
    code = (
        "import pathlib, sys\n"
        "real = pathlib.Path.read_text\n"
        "def fake(self, *a, **k):\n"
        f"    return real(pathlib.Path({str(westmere)!r}) if str(self) == '/proc/cpuinfo' "
        "else self, *a, **k)\n"
        "pathlib.Path.read_text = fake\n"
        "try:\n"
        "    import chutesim\n"
        "except ImportError as e:\n"
        "    print(type(e).__name__, 'chutesim._core' in sys.modules, e)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.startswith("CpuFeatureError False "), out
    assert "avx2" in out

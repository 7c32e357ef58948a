"""The hand-written type stub of the extension matches the compiled module (mypy.stubtest)."""

from __future__ import annotations

import subprocess
import sys


def test_core_stub_matches_the_extension() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "chutesim._core"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr

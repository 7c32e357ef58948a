"""Shared pytest configuration.

The tests' own helper modules (``oracle/``, ``flight_bounds.py``) and the validation report's
renderer (``scripts/report_sections/``) are imported by name: this folder and ``scripts/`` are
put on ``sys.path`` here, once, whatever pytest's import mode.

Hypothesis runs deterministically by default (profile ``ci``: ``derandomize=True``, no example
database, no deadline), so the property tests give the same examples on every machine and in
CI. ``CHUTESIM_HYPOTHESIS_PROFILE=explore`` draws fresh random examples (and more of them) for
hunting new counterexamples locally; pin what it finds in ``tests/data/property_reproducers.json``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

_HERE = Path(__file__).resolve().parent
for _path in (str(_HERE.parent / "scripts"), str(_HERE)):
    if _path not in sys.path:
        sys.path.insert(0, _path)

try:
    from hypothesis import HealthCheck, settings
except ImportError:  # pragma: no cover - hypothesis is in the `test` extra
    settings = None

if settings is not None:
    settings.register_profile(
        "ci",
        derandomize=True,
        database=None,
        deadline=None,
        print_blob=True,
        suppress_health_check=[HealthCheck.too_slow],
    )
    settings.register_profile(
        "explore",
        derandomize=False,
        database=None,
        deadline=None,
        max_examples=2000,
        suppress_health_check=[HealthCheck.too_slow],
    )
    settings.load_profile(os.environ.get("CHUTESIM_HYPOTHESIS_PROFILE", "ci"))


# ---------------------------------------------------------------------------------------------
# Shared fixtures: the embedded default scenario (frozen, so one object serves every test) and
# its nominal flight.

import pytest  # noqa: E402

import chutesim  # noqa: E402


@pytest.fixture(scope="session")
def default_scenario() -> chutesim.Scenario:
    """``chutesim.Scenario.default()``, built once for the session (a frozen object: tests
    derive others from it with ``with_values``)."""
    return chutesim.Scenario.default()

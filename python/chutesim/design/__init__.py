"""Design studies: what does a parameter do, and how much of the variance is it? What design
meets the requirements, and what parameters explain a measured flight?

- :func:`sweep` (:mod:`.sweep`): flights over parameter points (``grid``, ``oat``, ``lhs``,
  ``sobol``, ``points``) on the Monte Carlo batch engine; a :class:`SweepResult` of columns,
  resumable on disk (:func:`load_sweep`);
- :func:`sobol` (:mod:`.sobol`): variance-based sensitivity indices, first and total order,
  with bootstrap intervals, from a Saltelli design flown as one sweep
  (:func:`sobol_function` for a Python function);
- :mod:`.points`: the design matrices; :mod:`.plots`: line, contour and Sobol' plots;
  :mod:`.cli_sweep`: ``chutesim sweep``.

Optimisation to requirements (:mod:`.optimize`) and calibration to a measured flight
(:mod:`.fit`) are exported as ``chutesim.optimize`` and ``chutesim.fit``.
``chutesim.sweep``, ``chutesim.sobol``, ``chutesim.load_sweep`` are the names above.
"""

from __future__ import annotations

from .sobol import SobolResult, sobol, sobol_function, sobol_indices
from .sweep import MODES, Sweep, SweepResult, load_sweep, sweep

__all__ = [
    "MODES",
    "SobolResult",
    "Sweep",
    "SweepResult",
    "load_sweep",
    "sobol",
    "sobol_function",
    "sobol_indices",
    "sweep",
]

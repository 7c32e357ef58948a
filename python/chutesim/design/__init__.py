"""Design studies: what does a parameter do, how much of the variance is it, which design meets
the requirements, and what explains a measured flight?

- :func:`sweep` (:mod:`.sweep`): flights over parameter points (``grid``, ``oat``, ``lhs``,
  ``sobol``, ``points``) on the Monte Carlo batch engine; a :class:`SweepResult` of columns,
  resumable on disk (:func:`load_sweep`);
- :func:`sobol` (:mod:`.sobol`): variance-based sensitivity indices, first and total order,
  with bootstrap intervals, from a Saltelli design flown as one sweep
  (:func:`sobol_function` for a Python function);
- :mod:`.points`: the design matrices; :mod:`.plots`: line, contour and Sobol' plots;
  :mod:`.cli_sweep`: ``chutesim sweep``.

- :func:`output_names`: a scenario's summary outputs, the batch columns every study names
  (``impact_speed_mps``, ``descent.peak_riser_force_n``, a cluster's
  ``descent.canopy1.peak_riser_force_n``);
- :func:`optimize` (:mod:`.optimize`): optimisation to requirements, also on a Monte Carlo
  statistic; :func:`fit` (:mod:`.fit`): calibration to a measured flight.

``chutesim.sweep``, ``chutesim.sobol``, ``chutesim.load_sweep``, ``chutesim.optimize`` and
``chutesim.fit`` are these.
"""

from __future__ import annotations

from chutesim.design._eval import output_names
from chutesim.design.sobol import SobolResult, sobol, sobol_function, sobol_indices
from chutesim.design.sweep import MODES, Sweep, SweepResult, load_sweep, sweep

__all__ = [
    "MODES",
    "SobolResult",
    "Sweep",
    "SweepResult",
    "load_sweep",
    "output_names",
    "sobol",
    "sobol_function",
    "sobol_indices",
    "sweep",
]

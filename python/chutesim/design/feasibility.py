"""Landing on the feasible side of an active constraint.

A local optimiser ends *on* an active constraint only to within its own tolerance and the
outputs' integration noise: its point may violate the constraint by a hair (a margin of
-1e-5 m on a 1040 m limit). :func:`feasible_step` moves such a point the least distance toward
a known feasible point that makes every margin >= 0: a bracketed search on the segment between
them, which keeps the feasible end of its bracket and so always returns a feasible point.
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["feasible_step"]


def feasible_step(
    slack: Callable[[float], float],
    slack_0: float,
    slack_1: float,
    *,
    target: float,
    max_evaluations: int = 12,
) -> float:
    """The least ``t`` in ``(0, 1]`` found with ``slack(t) >= 0``, aiming at
    ``0 <= slack(t) <= target``.

    ``slack(t)`` is the least scaled constraint margin (>= 0 feasible; ``-inf`` for a point
    that cannot be flown) at ``u(t) = u_0 + t (u_1 - u_0)``: ``slack_0 = slack(0) < 0`` (the
    optimiser's point), ``slack_1 = slack(1) >= 0`` (a feasible point). Regula falsi with the
    Illinois modification (superlinear on a smooth margin, never worse than bisection) on
    ``slack - aim``, ``aim = min(target, slack_1) / 2`` > 0, so that rounding and integration
    noise land on the feasible side; the bracket's feasible end ``hi`` is kept throughout, and
    it is what is returned: after at most ``max_evaluations`` calls of ``slack``, ``hi`` is
    feasible whatever ``slack`` does.
    """
    if not slack_0 < 0.0 <= slack_1:
        raise ValueError(f"need slack(0) < 0 <= slack(1), got {slack_0}, {slack_1}")
    aim = 0.5 * min(target, slack_1)
    lo, g_lo = 0.0, slack_0 - aim
    hi, g_hi = 1.0, slack_1 - aim
    side = 0
    for _ in range(max_evaluations):
        if g_hi >= 0.0 and g_lo < 0.0 and math.isfinite(g_lo) and math.isfinite(g_hi):
            t = hi - g_hi * (hi - lo) / (g_hi - g_lo)
        else:
            t = 0.5 * (lo + hi)
        if not lo < t < hi:
            t = 0.5 * (lo + hi)
        if not lo < t < hi:  # the bracket is down to adjacent floats
            break
        s = slack(t)
        g = s - aim
        if s >= 0.0:
            hi, g_hi = t, g
            if s <= target:
                break
            if side == 1:  # hi moved twice in a row: halve the stale end's weight (Illinois)
                g_lo *= 0.5
            side = 1
        else:
            lo, g_lo = t, g if math.isfinite(g) else -1.0
            if side == -1:
                g_hi *= 0.5
            side = -1
    return hi

"""Small text and JSON helpers shared by the result types, the reports and the CLI."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["format_number", "json_safe"]


def format_number(v: float, fmt: str, width: int = 0) -> str:
    """Formats a number ("-" for NaN/inf, no negative zero), right-aligned to ``width``."""
    if not math.isfinite(v):
        text = "-"
    else:
        text = format(v, fmt)
        if text.startswith("-") and float(text) == 0.0:
            text = text[1:]
    return f"{text:>{width}}"


def json_safe(obj: Any) -> Any:
    """A copy for strict JSON: NaN/inf floats become None, numpy scalars Python numbers,
    tuples lists."""
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, Mapping):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj

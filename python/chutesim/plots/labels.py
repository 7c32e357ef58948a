"""Moved to :mod:`chutesim.presentation` (the one presentation layer); kept so that code written
against ``chutesim.plots.labels`` still imports."""

from __future__ import annotations

from chutesim.presentation import Display, channel_display, output_display

__all__ = ["Display", "channel_display", "output_display"]

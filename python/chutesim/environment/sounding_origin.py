"""Where a sounding's text came from, so that every error names the file (and line) and the
input field that named the file."""

from __future__ import annotations

from dataclasses import dataclass

from chutesim.errors import ScenarioError

__all__ = ["SCENARIO_FIELD", "Origin"]

#: The scenario field a sounding file is named by.
SCENARIO_FIELD = "environment.atmosphere.file"


@dataclass(frozen=True)
class Origin:
    """A sounding file as the user named it: ``file`` (its name, as messages show it),
    ``field`` (the input field that named it: ``environment.atmosphere.file`` in a scenario,
    ``weather.ensemble[3]`` for a dispersion file's fourth member) and ``tag`` (the profile's
    informational ``source``, e.g. ``"wyoming:72520.txt"``)."""

    file: str
    field: str = SCENARIO_FIELD
    tag: str = ""

    def error(self, reason: str, line: int | None = None) -> ScenarioError:
        """A :class:`ScenarioError` of ``field`` whose reason starts with ``file:line:``
        (``file:`` alone when no line applies)."""
        where = f"{self.file}:{line}" if line else self.file
        return ScenarioError.invalid(self.field, self.file, f"{where}: {reason}")

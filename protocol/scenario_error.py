"""The error every scenario input raises (scenario TOML, city and point CSVs): file, field, value."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario file is unusable; the message names file, field and value."""


__all__ = ["ScenarioError"]

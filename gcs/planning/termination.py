"""When a search stops: OMPL's ``PlannerTerminationCondition`` as a frozen value.

The planner's phases each get one: the leg's wall-clock deadline (shared by
every phase of a leg, from ``PlannerConfig.time_limit_s``) plus the budgets of
that one call, so a search never reads the clock or a budget from anywhere
else and the orchestrator never reaches into a search to stop it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace


@dataclass(frozen=True)
class TerminationCondition:
    """A deadline and budgets; a search stops at whichever comes first."""

    deadline_s: float | None = None
    """Value of ``clock`` after which the search stops (None: no time limit)."""
    max_iterations: int | None = None
    """Iterations of one search call (sampling schedules depend on it: eq. (8)'s ``i_lim``)."""
    max_nodes: int | None = None
    """Stop once the tree holds this many nodes (None: no node budget)."""
    clock: Callable[[], float] = field(default=time.perf_counter, compare=False)
    """Seconds, monotonic; the same clock as ``deadline_s``."""

    def __post_init__(self) -> None:
        for name in ("max_iterations", "max_nodes"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int) and v >= 0):
                raise ValueError(f"TerminationCondition.{name} = {v!r}: must be an integer >= 0 or None")

    def time_up(self) -> bool:
        """The deadline has passed (never without one)."""
        return self.deadline_s is not None and self.clock() > self.deadline_s

    def with_budget(self, max_iterations: int, max_nodes: int | None = None) -> TerminationCondition:
        """The same deadline with the budgets of one search call."""
        return replace(self, max_iterations=max_iterations, max_nodes=max_nodes)

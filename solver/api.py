"""The solver's front door: `solve(scenario) -> Solution` and `prepare(num_nodes)` to build ahead of time."""

from __future__ import annotations

from solver.scenario import Scenario
from solver.solution import Solution
from solver.solve import DEFAULT_TIME_LIMIT_S, ProgressFn, prepare, solve_raw

__all__ = ["Scenario", "Solution", "prepare", "solve"]


def solve(
    scenario: Scenario,
    progress: ProgressFn | None = None,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
    starts: list[str] | None = None,
) -> Solution:
    """Solve one scenario with the full robustness strategy; raises solver.exceptions.SolveFailed."""
    return Solution(
        scenario, solve_raw(scenario, progress=progress, time_limit_s=time_limit_s, starts=starts)
    )

"""The solver's front door: `solve(scenario) -> Solution` and `prepare(num_nodes)` to build ahead of time."""

from __future__ import annotations

import time

from solver.exceptions import SolveFailed
from solver.ipopt import ProgressFn
from solver.scenario import Scenario
from solver.solution import Solution
from solver.solve import WarmSeed, prepare, solve_raw
from solver.time_limit import DEFAULT_TIME_LIMIT_S

__all__ = ["Scenario", "Solution", "WarmSeed", "prepare", "solve"]


def solve(
    scenario: Scenario,
    progress: ProgressFn | None = None,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
    starts: list[str] | None = None,
    seed: WarmSeed | None = None,
    unassisted_fails: bool = False,
) -> Solution:
    """Solve one scenario with the full robustness strategy; raises solver.exceptions.SolveFailed.

    An assisted scenario (a share or a profile) is solved twice: with the device, and without it for the
    comparison in the result; when the person cannot rise without the device (that solve fails), the assisted result
    stands alone, without the comparison (what a least-assistance search probes). `unassisted_fails`: the caller
    knows that solve fails (a least-assistance search, whose first probe is it), so it is not repeated."""
    t0 = time.perf_counter()
    solution = Solution(
        scenario, solve_raw(scenario, progress=progress, time_limit_s=time_limit_s, starts=starts, seed=seed)
    )
    if scenario.assisted and not unassisted_fails:
        plain = scenario.with_changes(assist_knee_pct=0.0, assist_hip_pct=0.0, assist_profile=None)
        remaining = max(time_limit_s - (time.perf_counter() - t0), 1e-3)
        try:
            solution.baseline = Solution(plain, solve_raw(plain, time_limit_s=remaining, starts=starts))
        except SolveFailed:
            solution.baseline = None
    return solution

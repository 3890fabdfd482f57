"""The one solution type of a solve: each IPOPT call as a run, and the raw solution they lead to.

| name      | meaning                                                                       | unit      |
|-----------|-------------------------------------------------------------------------------|-----------|
| run       | one start on one grid: "hold40" on the coarse grid, "hold40@100" on 100 nodes | -         |
| J         | the objective, in the cost's own scale (COST_SCALE times IPOPT's f)           | N^2 m^2 s |
| w         | the two-phase decision vector (solver/phased.py): [r_k, s_k, eta_k] per node  | -         |
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from solver.conditions import Conditions
from solver.phased import PhasedProblem
from solver.result import Stage


@dataclass
class StartRun:
    name: str  # "hold40" on the coarse grid, "hold40@100" on 100 nodes
    stages: list[Stage]
    w: np.ndarray
    objective: float
    success: bool
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    num_nodes: int = 0  # the grid it ran on
    origin: str = ""  # the start it descends from; "" = its name
    seat_off_pct: float | None = None  # the phase switch of its optimum, % of the movement
    conditions: Conditions | None = (
        None  # what it was solved with, when not the grid's own (a profile device)
    )

    @property
    def iterations(self) -> int:
        return sum(st.iterations for st in self.stages)

    @property
    def start(self) -> str:
        """The start this run descends from ("hold40" for "hold40@100")."""
        return self.origin or self.name


@dataclass
class RawSolution:
    conditions: Conditions
    problem: PhasedProblem
    w: np.ndarray
    chosen: StartRun
    starts: list[StartRun] = field(default_factory=list)
    wall_s: float = 0.0
    compiled: bool = False
    # how the solve began: "cold" (the guess), "neighbour" (a given seed), "cold_after_neighbour" (the seed did
    # not carry over)
    path: str = "cold"

    @property
    def time_s(self) -> np.ndarray:
        """The nodes' times, s: each phase on its own step."""
        return self.problem.views.times(self.w, self.conditions.scenario.duration_s)

    @property
    def objective_spread(self) -> float:
        """Relative spread of the converged objectives of the coarse grid's starts (0 with one start)."""
        coarse = [s.objective for s in self.starts if s.success and "@" not in s.name]
        return (max(coarse) - min(coarse)) / abs(min(coarse)) if len(coarse) > 1 else 0.0

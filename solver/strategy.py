"""The search over starts on one grid: each start through the contact continuation, the retry ladder for cold
starts, the early drop of a start that is clearly worse, and the distinct basins found.

| name            | meaning                                                                     | unit       |
|-----------------|-----------------------------------------------------------------------------|------------|
| start           | a named initial point: a guess of the seat-off scan (solver.guess.STARTS), a  | -          |
|                 | neighbour's optimum ("neighbour"), or a coarser optimum refined (seeds)      |            |
| stage           | one IPOPT call at one contact smoothing width                                | -          |
| rung            | one attempt of a cold stage: (IPOPT instance, iteration budget)              | -          |
| J               | the objective, in the cost's own scale (COST_SCALE times IPOPT's f)          | N^2 m^2 s  |
| bar             | the lowest first-stage J a cold start has converged to so far               | as J       |
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from solver.conditions import COST_SCALE, Conditions, shared_conditions
from solver.exceptions import SolveFailed
from solver.guess import STARTS, Start, guess
from solver.ipopt import Prepared, ProgressFn, prepare_grid
from solver.problem import BuiltProblem
from solver.result import Stage
from solver.scenario import Scenario
from solver.version import SOLVER_SETTINGS

CONTACT_WIDTHS_M: list[float] = list(SOLVER_SETTINGS["contact_widths_m"])  # type: ignore[call-overload]
# Distinct coarse basins within this share of the best objective are refined and compared on the finer grid.
LINEAGE_TOLERANCE = float(SOLVER_SETTINGS["basin_tolerance"])  # type: ignore[arg-type]
# Two starts whose optima differ by less than this share of the objective found the same basin.
SAME_BASIN = 1e-6
# A refinement that needs more IPOPT iterations than this has left its basin: it is stopped and dropped.
REFINE_MAX_ITER = 100
# A cold start from a guess sometimes wanders for hundreds of iterations where a neighbouring path takes fifty
# (IPOPT's path is chaotic in this nonconvex problem): cap it, then retry with IPOPT's default initial barrier
# parameter, then with a wider cap. A start that fails its first rung while another start has converged is
# dropped at once (the others carry the solve); the later rungs run only while nothing has converged.
# (instance, iteration budget) per rung; budgets in iterations keep it deterministic. The first rung starts with
# mu_init 1e-2: on model 2.0's default it took 37-49 iterations where mu_init 0.1 took 93-314 (25-100 nodes).
COLD_LADDER: tuple[tuple[str, int | None], ...] = (("retry", 150), ("cold", 200), ("retry", 400))
# A cold start whose objective, after DROP_AFTER iterations, is still above CLEARLY_WORSE times the lowest
# first-stage optimum found so far is heading for a worse basin or nowhere: it is stopped there. Seen on model 2.0:
# the 5 %-hold start converging to J 15-22 times the best (default scenario), and the 5 % and 15 % holds at 1.0 s
# wandering at J 80 times the best until their 148-iteration budget ran out (60 % of that solve's time). At 1.5
# times and 20 iterations, a start that later reached the best basin was dropped.
CLEARLY_WORSE = 5.0
DROP_AFTER = 30
DROPPED_STATUS = "Dropped_Clearly_Worse"


@dataclass
class StartRun:
    name: str  # "hold35" on the coarse grid, "hold35@100" refined on 100 nodes
    stages: list[Stage]
    w: np.ndarray
    objective: float
    success: bool
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    num_nodes: int = 0  # the grid it ran on
    origin: str = ""  # the start of the scan it descends from; "" = its name

    @property
    def iterations(self) -> int:
        return sum(st.iterations for st in self.stages)

    @property
    def start(self) -> str:
        """The start this run descends from ("hold35" for "hold35@100")."""
        return self.origin or self.name


@dataclass
class RawSolution:
    conditions: Conditions
    problem: BuiltProblem
    w: np.ndarray
    chosen: StartRun
    starts: list[StartRun] = field(default_factory=list)
    wall_s: float = 0.0
    compiled: bool = False
    coarse_objectives: dict[str, float] = field(default_factory=dict)
    # how the coarse grid was started: "atlas", "atlas_far" (farther points, and a walk from the nearest),
    # "cold" (the scan), "cold_after_atlas" (no atlas point carried
    # over), "neighbour" / "cold_after_neighbour" (a given seed), "dense" (the atlas builder's search)
    path: str = "cold"
    atlas_neighbours: list[dict[str, float]] = field(default_factory=list)  # the atlas points tried: index, d
    # per start seeded from an atlas point ("atlas1"), the seat-off (% of the movement) that point's own line
    # search reached: where the seat-off line search of its lineage begins (solver/shift.py)
    seat_off_hints: dict[str, float] = field(default_factory=dict)
    seat_off_hint_pct: float | None = None  # the hint the line search of the chosen lineage began at
    # the runs at the waypoints of a walk from a far atlas point (solver/walk.py): other scenarios' optima, so
    # never among `starts`, whose basins are refined; counted in the solve's iterations
    walk: list[StartRun] = field(default_factory=list)

    @property
    def objective_spread(self) -> float:
        """Relative spread of the multi-start's objectives (on the coarse grid when one was used)."""
        ok = [s.objective for s in self.starts if s.success and s.name in STARTS]  # the coarse grid's
        return (max(ok) - min(ok)) / abs(min(ok)) if len(ok) > 1 else 0.0


def basins(runs: list[StartRun], best: float) -> list[StartRun]:
    """The distinct converged optima within the basin tolerance of the best, in start order: two starts whose
    objectives agree to SAME_BASIN found one basin, and the first of them stands for it."""
    out: list[StartRun] = []
    for run in runs:
        if not run.success or run.objective > best * (1 + LINEAGE_TOLERANCE):
            continue
        if all(abs(run.objective - b.objective) > SAME_BASIN * abs(b.objective) for b in out):
            out.append(run)
    return out


def _violation(g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> float:
    return float(np.max(np.maximum(0.0, np.maximum(lbg - g, g - ubg)), initial=0.0))


@dataclass
class Seeds:
    """Given initial points (instead of the scan's guesses): primal and dual per start name, the start each
    descends from, and the iteration budget of each (None: REFINE_MAX_ITER when several compete)."""

    w: dict[str, np.ndarray]
    duals: dict[str, tuple[np.ndarray, np.ndarray]]
    origins: dict[str, str] = field(default_factory=dict)
    budget: int | None = None


class Search:
    """One search over starts on one grid, with the state its IPOPT callback reads: iteration counts for the
    progress reports, and the bar below which a cold start must come to be kept."""

    def __init__(
        self,
        scenario: Scenario,
        progress: ProgressFn | None,
        deadline: float,
        names: list[str],
        seeds: Seeds | None,
        activity: str,
        table: Mapping[str, Start] = STARTS,
    ) -> None:
        self.scenario, self.progress, self.deadline, self.table = scenario, progress, deadline, table
        self.names, self.seeds, self.activity = names, seeds, activity
        self.n = scenario.num_nodes
        self.prepared: Prepared = prepare_grid(self.n, progress)
        self.lbg, self.ubg = self.prepared.problem.constraint_bounds(scenario.balanced)
        # a seeded search starts at the last contact width: its points are optima already
        self.widths = CONTACT_WIDTHS_M[-1:] if seeds else CONTACT_WIDTHS_M
        self.conds = [shared_conditions(scenario, eps) for eps in self.widths]
        self.t_start = time.perf_counter()
        self.iterations = 0
        self.stage_total = len(names) * len(self.widths)
        self.stage_index = 0
        self.stage_iterations = 0
        self.bar: float | None = None
        self.watching = False  # true while a cold start's first stage runs
        self.dropped = False

    def on_iteration(self, f: float, g: np.ndarray) -> bool:
        self.iterations += 1
        self.stage_iterations += 1
        if (
            self.watching
            and self.bar is not None
            and self.stage_iterations > DROP_AFTER
            and f * COST_SCALE > CLEARLY_WORSE * self.bar
        ):
            self.dropped = True
        if self.progress is not None:
            self.progress(self._report(f, g))
        return self.dropped

    def _report(self, f: float, g: np.ndarray) -> dict[str, Any]:
        # within this search: finished stages plus the running one's share of a typical 100 iterations
        running = min(self.stage_iterations / 100.0, 0.9)
        return {
            "iteration": self.iterations,
            "objective": f,
            "constraint_violation": _violation(g, self.lbg, self.ubg),
            "elapsed_s": time.perf_counter() - self.t_start,
            "stage": self.stage_index + 1,
            "stages": self.stage_total,
            "activity": self.activity,
            "num_nodes": self.n,
            "starts": len(self.names),
            "fraction": min(1.0, (self.stage_index + running) / self.stage_total),
        }

    def _check_deadline(self, name: str) -> None:
        if time.perf_counter() > self.deadline:
            raise SolveFailed(
                "timed_out", f"the time limit was reached before start {name}", solver_status="time limit"
            )

    def _rungs(self, warm: bool, ladder: tuple[tuple[str, int | None], ...]) -> list[tuple[Any, int | None]]:
        instances = self.prepared.instances
        if not warm:
            return [(instances[kind], cap) for kind, cap in ladder]
        # a cold start's later stages run warm too, without a budget; seeds compete under REFINE_MAX_ITER
        if self.seeds is None:
            return [(instances["warm"], None)]
        competing = REFINE_MAX_ITER if len(self.seeds.w) > 1 else None
        return [(instances["warm"], self.seeds.budget if self.seeds.budget is not None else competing)]

    def _stage(
        self,
        name: str,
        args: dict[str, Any],
        rungs: list[tuple[Any, int | None]],
        eps: float,
        first_cold: bool,
    ) -> tuple[dict[str, Any], dict[str, Any], list[Stage]]:
        """One contact width: each rung in turn until one converges (or time runs out, or the start drops)."""
        stages: list[Stage] = []
        listener = self.prepared.listener
        for solver, cap in rungs:
            t0 = time.perf_counter()
            listener.calls = 0
            listener.budget = cap
            self.watching, self.dropped = first_cold, False
            out = solver(**args)
            self.watching = False
            stats = solver.stats()
            status = DROPPED_STATUS if self.dropped else stats["return_status"]
            objective = float(out["f"]) * COST_SCALE
            stages.append(
                Stage(
                    start=name,
                    contact_width_m=eps,
                    status=status,
                    success=bool(stats["success"]),
                    iterations=int(stats["iter_count"]),
                    objective=objective,
                    wall_s=time.perf_counter() - t0,
                )
            )
            if stats["success"] or time.perf_counter() > self.deadline or self.dropped:
                break
        return out, stats, stages

    def run_start(self, name: str, ladder: tuple[tuple[str, int | None], ...]) -> StartRun:
        stages: list[Stage] = []
        if self.seeds is not None:
            w = self.seeds.w[name]
            lam_x, lam_g = self.seeds.duals[name]
        else:
            w = guess(self.conds[0], self.table[name], self.widths[0])
            lam_x, lam_g = None, None
        for eps, cond in zip(self.widths, self.conds, strict=True):
            self._check_deadline(name)
            args: dict[str, Any] = {
                "x0": w,
                "p": cond.nlp_params(eps),
                "lbx": cond.lbx,
                "ubx": cond.ubx,
                "lbg": self.lbg,
                "ubg": self.ubg,
            }
            if lam_x is not None:
                args.update(lam_x0=lam_x, lam_g0=lam_g)
            first_cold = lam_x is None and eps == self.widths[0]
            out, stats, tried = self._stage(
                name, args, self._rungs(lam_x is not None, ladder), eps, first_cold
            )
            stages += tried
            if first_cold and stats["success"]:
                self.bar = tried[-1].objective if self.bar is None else min(self.bar, tried[-1].objective)
            self.stage_index += 1
            self.stage_iterations = 0
            w = np.asarray(out["x"]).ravel()
            lam_x, lam_g = out["lam_x"], out["lam_g"]
            if stats["return_status"] == "Maximum_WallTime_Exceeded" or (
                stats["return_status"] == "User_Requested_Stop" and time.perf_counter() > self.deadline
            ):
                raise SolveFailed(
                    "timed_out",
                    "IPOPT stopped at the solve's time limit",
                    solver_status=stats["return_status"],
                )
            if not stats["success"]:
                break  # a stage that failed on every rung ends this start: continuing from it wastes time
        last = stages[-1]
        origin = self.seeds.origins.get(name, "") if self.seeds is not None else ""
        return StartRun(
            name,
            stages,
            w,
            last.objective,
            last.success,
            np.asarray(lam_x).ravel(),
            np.asarray(lam_g).ravel(),
            self.n,
            origin,
        )

    def run(self) -> list[StartRun]:
        listener = self.prepared.listener
        listener.target, listener.deadline = self.on_iteration, self.deadline
        try:
            # Breadth first: every start gets the ladder's first rung; the later rungs only run when no start
            # converged, so a start that will not converge costs one budget, not the whole ladder.
            runs = [self.run_start(name, COLD_LADDER[:1]) for name in self.names]
            if self.seeds is None and not any(r.success for r in runs):
                retried = {r.name: self.run_start(r.name, COLD_LADDER[1:]) for r in runs}
                runs = [_merged(r, retried[r.name]) for r in runs]
        finally:
            listener.target = listener.deadline = listener.budget = None
        return runs


def _merged(first: StartRun, second: StartRun) -> StartRun:
    """A start's first rung and its later rungs as one run: the stages of both, the outcome of the second."""
    return StartRun(
        first.name,
        first.stages + second.stages,
        second.w,
        second.objective,
        second.success,
        second.lam_x,
        second.lam_g,
        first.num_nodes,
        first.origin,
    )


def search(
    scenario: Scenario,
    progress: ProgressFn | None,
    deadline: float,
    starts: list[str] | None = None,
    seeds: Seeds | None = None,
    activity: str = "searching",
    table: Mapping[str, Start] = STARTS,
) -> RawSolution:
    """Each start (the scan's, or the given seeds) through the contact continuation; the lowest converged one is
    chosen (the first of equal objectives). `activity` names what this is in the progress reports: "searching"
    (the scan of starts), "starting" (from atlas points) or "refining" (a finer grid); `table` resolves the
    starts' names (the scan's own by default). Raises SolveFailed when no start converges."""
    names = list(seeds.w) if seeds else (starts or list(table))
    s = Search(scenario, progress, deadline, names, seeds, activity, table)
    runs = s.run()
    ok = [r for r in runs if r.success]
    if not ok:
        statuses = ", ".join(f"{r.name}: {r.stages[-1].status}" for r in runs)
        kind = "infeasible" if any("Infeasible" in r.stages[-1].status for r in runs) else "did_not_converge"
        raise SolveFailed(kind, f"no start converged ({statuses})", solver_status=runs[-1].stages[-1].status)
    best = min(ok, key=lambda r: r.objective)  # min keeps the first of equal objectives
    return RawSolution(
        s.conds[-1],
        s.prepared.problem,
        best.w,
        best,
        runs,
        time.perf_counter() - s.t_start,
        s.prepared.compiled,
    )


def search_or_none(
    scenario: Scenario, progress: ProgressFn | None, deadline: float, **kwargs: Any
) -> RawSolution | None:
    """`search`, or None when no start converges; the solve's time limit still raises (it ends the solve)."""
    try:
        return search(scenario, progress, deadline, **kwargs)
    except SolveFailed as exc:
        if exc.kind == "timed_out":
            raise
        return None


def lower(first: RawSolution, second: RawSolution) -> RawSolution:
    """The answer with the lower objective (the first on a tie), reporting every run of both."""
    best = second if second.chosen.objective < first.chosen.objective else first
    best.starts = first.starts + second.starts
    return best

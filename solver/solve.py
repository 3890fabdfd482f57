"""Solving: prepared IPOPT instances per node count, contact continuation, and the seat-off scan.

Strategy (reported in every result): on the coarse grid, each start of the scan (solver.guess.STARTS: seat-off
placed from early to late) is solved with the contact smoothing width 4 mm from its guess, then at 0.5 mm
warm-started from it (primal and dual). A start that does not converge within its first budget while another
has converged is dropped there. The distinct basins it finds within the basin tolerance of the best are refined
on the compare grid and the lowest is kept; ties go to the first start, so the answer is reproducible.
"""

from __future__ import annotations

import glob
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from solver.body import N_LINKS
from solver.codegen import compiler_available, ensure_compiled, library_path, nlp_options
from solver.conditions import COST_SCALE, Conditions, conditions_for
from solver.exceptions import SolveFailed
from solver.guess import STARTS, guess
from solver.problem import (
    N_VARS_PER_NODE,
    ROWS_PER_NODE,
    BuiltProblem,
    ConstraintViews,
    VariableViews,
    build_problem,
)
from solver.version import SOLVER_SETTINGS

CONTACT_WIDTHS_M: list[float] = list(SOLVER_SETTINGS["contact_widths_m"])  # type: ignore[call-overload]
TOLERANCE = float(SOLVER_SETTINGS["tol"])  # type: ignore[arg-type]
# The scan runs on this grid; finer grids start from its optimum, interpolated.
COARSE_NODES = int(SOLVER_SETTINGS["coarse_nodes"])  # type: ignore[call-overload]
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
# (solver, iteration budget) per rung; budgets in iterations keep it deterministic. The first rung starts with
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
# A warm start from a neighbour's optimum that needs more than this has not carried over: the full strategy runs.
SEED_MAX_ITER = 60
# The grid on which the refined coarse basins are compared.
COMPARE_NODES = int(SOLVER_SETTINGS["compare_nodes"])  # type: ignore[call-overload]
MAX_ITER = 800
DEFAULT_TIME_LIMIT_S = float(os.environ.get("STS_SOLVER_TIME_LIMIT_S", "300"))

ProgressFn = Callable[[dict[str, Any]], None]

_BASE_OPTIONS: dict[str, Any] = {
    "print_time": False,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "ipopt.tol": TOLERANCE,
    "ipopt.max_iter": MAX_ITER,
    "ipopt.linear_solver": "mumps",
    # MUMPS scaling off: about 30 % faster on this problem with the same iterates (model.md).
    "ipopt.mumps_scaling": 0,
    "ipopt.mumps_permuting_scaling": 0,
}
_RETRY_OPTIONS: dict[str, Any] = {"ipopt.mu_init": 1e-2}
_WARM_OPTIONS: dict[str, Any] = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.warm_start_bound_push": 1e-9,
    "ipopt.warm_start_mult_bound_push": 1e-9,
    "ipopt.mu_init": 1e-5,
}


def ipopt_version() -> str:
    libs = glob.glob(os.path.join(os.path.dirname(ca.__file__), "libipopt.so.*.*.*"))
    return libs[0].rsplit(".so.", 1)[1] if libs else "unknown"


class _Listener(ca.Callback):
    """IPOPT iteration callback; forwards (iteration, objective, violation, elapsed) to whoever listens
    now."""

    def __init__(self, name: str, nx: int, ng: int, np_: int) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_ = nx, ng, np_
        # called with (objective, g) at every iteration; a true answer stops IPOPT (the start is dropped)
        self.target: Callable[[float, np.ndarray], bool] | None = None
        self.deadline: float | None = None  # time.perf_counter() value past which IPOPT is asked to stop
        self.budget: int | None = None  # iterations this IPOPT call may take
        self.calls = 0
        self.construct(name, {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = ca.nlpsol_out(i)
        if n in ("f",):
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        if n == "lam_p":
            return ca.Sparsity.dense(self.np_)
        return ca.Sparsity(0, 0)

    def eval(self, arg: Sequence[ca.DM]) -> list[ca.DM]:
        drop = False
        if self.target is not None:
            drop = bool(self.target(float(arg[1]), np.asarray(arg[2]).ravel()))
        # A nonzero return stops IPOPT (User_Requested_Stop): one time limit for the whole solve, without
        # rebuilding solvers per limit.
        self.calls += 1
        stop = self.deadline is not None and time.perf_counter() > self.deadline
        stop = stop or (self.budget is not None and self.calls > self.budget) or drop
        return [ca.DM(1 if stop else 0)]


@dataclass
class Prepared:
    """What is built once per node count: the problem and its cold and warm IPOPT instances."""

    problem: BuiltProblem
    cold: ca.Function
    warm: ca.Function
    retry: ca.Function  # cold, with a smaller initial barrier parameter: the second rung of the retry ladder
    listener: _Listener
    compiled: bool
    prepare_s: float
    options: dict[str, dict[str, Any]] = field(default_factory=dict)  # per instance, as passed to nlpsol


_PREPARED: dict[int, Prepared] = {}
# IPOPT's own wall-time cap, a backstop behind the per-solve deadline of the iteration callback.
IPOPT_WALL_CAP_S = 3600.0


def prepare(num_nodes: int) -> Prepared:
    """Everything a solve at this node count needs (its grid, the coarse grid and the refinement grids)."""
    for level in [COARSE_NODES, *refinement_levels(num_nodes)] if num_nodes > COARSE_NODES else []:
        _prepare_grid(level)
    return _prepare_grid(num_nodes)


def _prepare_grid(num_nodes: int, progress: ProgressFn | None = None) -> Prepared:
    """Build (or load the compiled) NLP for this node count; cached for the life of the process."""
    key = num_nodes
    if key in _PREPARED:
        return _PREPARED[key]
    t0 = time.perf_counter()
    built = build_problem(num_nodes)
    if progress is not None and not library_path(num_nodes).exists() and compiler_available():
        progress({"activity": "compiling", "num_nodes": num_nodes, "iteration": 0})
    library = ensure_compiled(num_nodes)
    source: Any = str(library) if library is not None else built.nlp
    extra = {} if library is not None else nlp_options(built)
    listener = _Listener(
        f"listener{num_nodes}", built.views.size, built.num_constraints, built.nlp["p"].numel()
    )
    opts = dict(
        _BASE_OPTIONS, **{"ipopt.max_wall_time": IPOPT_WALL_CAP_S, "iteration_callback": listener}, **extra
    )
    options = {
        "cold": opts,
        "warm": dict(opts, **_WARM_OPTIONS),
        "retry": dict(opts, **_RETRY_OPTIONS),
    }
    cold, warm, retry = (
        ca.nlpsol(f"sts_{kind}_{num_nodes}", "ipopt", source, options[kind])
        for kind in ("cold", "warm", "retry")
    )
    prepared = Prepared(
        built, cold, warm, retry, listener, library is not None, time.perf_counter() - t0, options
    )
    _PREPARED[key] = prepared
    return prepared


@dataclass
class StageRun:
    start: str
    contact_width_m: float
    status: str
    success: bool
    iterations: int
    objective: float
    wall_s: float


@dataclass
class StartRun:
    name: str
    stages: list[StageRun]
    w: np.ndarray
    objective: float
    success: bool
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    num_nodes: int = 0  # the grid it ran on

    @property
    def iterations(self) -> int:
        return sum(st.iterations for st in self.stages)

    @property
    def start(self) -> str:
        """The start of the scan this run descends from ("hold35" for "hold35@100")."""
        return self.name.split("@")[0]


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

    @property
    def objective_spread(self) -> float:
        """Relative spread of the multi-start's objectives (on the coarse grid when one was used)."""
        ok = [s.objective for s in self.starts if s.success and s.name in STARTS]  # the coarse grid's
        return (max(ok) - min(ok)) / abs(min(ok)) if len(ok) > 1 else 0.0


def _violation(prepared: Prepared, g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> float:
    return float(np.max(np.maximum(0.0, np.maximum(lbg - g, g - ubg)), initial=0.0))


@dataclass
class WarmSeed:
    """A finished solve's optimum (primal and dual), to warm-start a nearby scenario from. JSON-friendly."""

    num_nodes: int
    w: list[float]
    lam_x: list[float]
    lam_g: list[float]

    @classmethod
    def of(cls, raw: RawSolution) -> WarmSeed:
        run = raw.chosen
        assert run.lam_x is not None and run.lam_g is not None
        return cls(
            raw.problem.num_intervals,
            list(map(float, run.w)),
            list(map(float, run.lam_x)),
            list(map(float, run.lam_g)),
        )

    def as_run(self) -> StartRun:
        return StartRun(
            "neighbour",
            [],
            np.asarray(self.w),
            0.0,
            True,
            np.asarray(self.lam_x),
            np.asarray(self.lam_g),
            self.num_nodes,
        )


def solve_raw(
    scenario_obj: Any,
    progress: ProgressFn | None = None,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
    starts: list[str] | None = None,
    seed: WarmSeed | None = None,
) -> RawSolution:
    """Multi-start on the coarse grid, then the fine grid from the coarse optimum; raises SolveFailed.

    Seeding every fine grid from the same coarse optimum keeps the answer in one basin of the seat-off
    ripple, so results at 100 and 200 nodes belong together (grid convergence) and the fine solve is short.
    With `seed` (a neighbouring scenario's optimum), a warm-started solve from it on the coarse grid replaces the
    multi-start there, and the refinement runs as usual; if it does not converge within its budget, the full
    strategy runs. A seeded answer may lie in another basin than the unseeded one.
    """
    t_start = time.perf_counter()
    deadline = t_start + time_limit_s
    n = scenario_obj.num_nodes
    if progress is not None:
        progress = _monotone(progress)
    coarse_scenario = scenario_obj if n <= COARSE_NODES else scenario_obj.with_changes(num_nodes=COARSE_NODES)
    # Seeding the coarse grid, not the target one: a warm start that does not carry over then costs only cheap
    # coarse iterations (at 100 nodes a failing one ran at 40 ms an iteration), and the seeded basin still goes
    # through the refinement. Measured over four sweeps (bench/study_warm.py): 23 s against 40 s when the target
    # grid was seeded, and no seeded objective more than 1 % above the full strategy's (5.8 % before).
    coarse = _from_seed(coarse_scenario, seed, progress, deadline) if seed is not None else None
    if coarse is None:
        coarse = _multistart(coarse_scenario, progress, deadline, starts)
    if n <= COARSE_NODES:
        coarse.wall_s = time.perf_counter() - t_start
        return coarse
    history = list(coarse.starts)
    current = coarse
    levels = refinement_levels(n)
    for level in levels:
        # Every converged basin is carried to the finer grid and the best is chosen there: which basin is
        # lowest can change with the grid, and choosing on the coarse grid alone gave non-monotone convergence.
        # Beyond the first refinement only the best goes on (finer grids cost more; the basins are sorted by
        # then), and basins far above the best are not worth refining at all. Competing basins get an
        # iteration budget: one that needs more has left its basin.
        lineages = (basins(current.starts, current.chosen.objective) if level == levels[0] else []) or [
            current.chosen
        ]
        n_prev = current.problem.num_intervals
        prepared = _prepare_grid(level)
        seeds: dict[str, np.ndarray] = {}
        duals: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for run in lineages:
            r_c, u_c = current.problem.views.split(run.w)
            name = f"{run.name.split('@')[0]}@{level}"
            seeds[name] = prepared.problem.views.join(
                _interp_rows(r_c, n_prev + 1, N_LINKS, level).reshape(-1, N_LINKS),
                _interp_rows(u_c, n_prev + 1, N_LINKS, level).reshape(-1, N_LINKS),
            )
            duals[name] = _refine_duals(run, n_prev, level)
        target = scenario_obj.with_changes(num_nodes=level)
        try:
            current = _multistart(
                target,
                progress,
                deadline,
                None,
                seeds=seeds,
                first_width=-1,
                duals=duals,
                activity="refining",
            )
        except SolveFailed as exc:  # no seed carried over: search this grid afresh
            if exc.kind == "timed_out":
                raise
            current = _multistart(target, progress, deadline, starts)
        history += current.starts
    current.starts = history
    current.coarse_objectives = {r.name: r.objective for r in coarse.starts}
    current.wall_s = time.perf_counter() - t_start
    return current


def _from_seed(
    scenario_obj: Any, seed: WarmSeed, progress: ProgressFn | None, deadline: float
) -> RawSolution | None:
    n = scenario_obj.num_nodes
    prepared = _prepare_grid(n)
    run = seed.as_run()
    r_c, u_c = VariableViews(seed.num_nodes).split(run.w)
    w0 = prepared.problem.views.join(
        _interp_rows(r_c, seed.num_nodes + 1, N_LINKS, n).reshape(-1, N_LINKS),
        _interp_rows(u_c, seed.num_nodes + 1, N_LINKS, n).reshape(-1, N_LINKS),
    )
    duals = _refine_duals(run, seed.num_nodes, n)
    try:
        out = _multistart(
            scenario_obj,
            progress,
            deadline,
            None,
            seeds={"neighbour": w0},
            first_width=-1,
            duals={"neighbour": duals},
            budget=SEED_MAX_ITER,
        )
    except SolveFailed as exc:
        if exc.kind == "timed_out":
            raise
        return None
    return out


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


def ipopt_settings(num_nodes: int) -> dict[str, dict[str, Any]]:
    """The IPOPT options each instance (cold, warm, retry) was created with: what was used, not a copy."""
    prepared = _prepare_grid(num_nodes)
    return {
        kind: {k.removeprefix("ipopt."): v for k, v in opts.items() if k.startswith("ipopt.")}
        for kind, opts in prepared.options.items()
    }


def refinement_levels(n: int) -> list[int]:
    """Grids after the coarse one: 100 nodes (where the coarse basins are compared), then n itself.

    200 -> [100, 200]; 400 -> [100, 400]; 80 -> [80]. Going 100 -> 400 directly took fewer iterations in all
    than through 200 (80 against 54 + 93)."""
    if n <= COMPARE_NODES:
        return [n]
    return [COMPARE_NODES, n]


def _interp_rows(values: np.ndarray, rows: int, width: int, n_fine: int) -> np.ndarray:
    grid = np.asarray(values).reshape(rows, width)
    s_c = np.linspace(0.0, 1.0, rows)
    s_f = np.linspace(0.0, 1.0, n_fine + 1)
    return np.column_stack([np.interp(s_f, s_c, col) for col in grid.T]).ravel()


def _refine_duals(run: StartRun, n_c: int, n_fine: int) -> tuple[np.ndarray, np.ndarray]:
    """The coarse multipliers on the fine grid: interpolated per node and scaled by the step ratio, since the
    cost and the scaled DEL residuals of one node are proportional to h."""
    assert run.lam_x is not None and run.lam_g is not None
    ratio = n_c / n_fine
    lam_x = _interp_rows(run.lam_x, n_c + 1, N_VARS_PER_NODE, n_fine) * ratio
    rows, pen = ConstraintViews(n_c).split(run.lam_g)
    # The DEL rows scale with h (as the cost does); the floor rows are forces per body weight at a node, whose
    # multipliers carry the cost's h as well.
    lam_rows = _interp_rows(rows, n_c + 1, ROWS_PER_NODE, n_fine).reshape(-1, ROWS_PER_NODE) * ratio
    lam_pen = _interp_rows(pen, n_c + 1, 1, n_fine) * ratio
    return lam_x, ConstraintViews(n_fine).join(lam_rows, lam_pen)


# Progress: the share of a whole solve the scan of starts stands for; refinement takes the rest.
SEARCH_SHARE = 0.7


def _tail(run: StartRun) -> tuple[np.ndarray, float, bool, np.ndarray | None, np.ndarray | None]:
    """A run's outcome (w, objective, success, multipliers), to carry over when its stages are merged."""
    return run.w, run.objective, run.success, run.lam_x, run.lam_g


def _monotone(progress: ProgressFn) -> ProgressFn:
    """Iterations and elapsed time counted across the coarse and the fine solves, as a client expects, and one
    `fraction` of the whole solve that never goes back."""
    state: dict[str, float] = {"offset": 0, "last": 0, "t0": time.perf_counter(), "fraction": 0.0}

    def forward(info: dict[str, Any]) -> None:
        if info["iteration"] < state["last"]:
            state["offset"] += state["last"]
        state["last"] = info["iteration"]
        part = float(info.get("fraction", 0.0))
        whole = (
            SEARCH_SHARE * part
            if info.get("activity") == "searching"
            else SEARCH_SHARE + (1 - SEARCH_SHARE) * part
        )
        if info.get("activity") in ("searching", "refining"):
            state["fraction"] = max(state["fraction"], min(whole, 1.0))
        progress(
            dict(
                info,
                iteration=int(info["iteration"] + state["offset"]),
                elapsed_s=time.perf_counter() - state["t0"],
                fraction=state["fraction"],
            )
        )

    return forward


def _multistart(
    scenario_obj: Any,
    progress: ProgressFn | None,
    deadline: float,
    starts: list[str] | None,
    seeds: dict[str, np.ndarray] | None = None,
    first_width: int = 0,
    duals: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
    budget: int | None = None,
    activity: str = "searching",
) -> RawSolution:
    """Each start through the contact continuation (from width index first_width on). `activity` names what
    this is in the progress reports: "searching" (the scan of starts) or "refining" (a finer grid)."""
    n = scenario_obj.num_nodes
    prepared = _prepare_grid(n, progress)
    lbg, ubg = prepared.problem.constraint_bounds(scenario_obj.balanced)
    t_start = time.perf_counter()
    iterations = 0
    names = list(seeds) if seeds else (starts or list(STARTS))
    stage_total = len(names) * len(CONTACT_WIDTHS_M)
    stage_index = 0

    stage_iterations = 0
    # the lowest first-stage objective a cold start has converged to so far: a later cold start still clearly above
    # it after DROP_AFTER iterations is heading for a worse basin (or nowhere) and is dropped there
    bar: float | None = None
    watching = False  # true while a cold start's first stage runs
    dropped = False

    def on_iteration(f: float, g: np.ndarray) -> bool:
        nonlocal iterations, stage_iterations, dropped
        iterations += 1
        stage_iterations += 1
        if (
            watching
            and bar is not None
            and stage_iterations > DROP_AFTER
            and f * COST_SCALE > CLEARLY_WORSE * bar
        ):
            dropped = True
        if progress is not None:
            progress(
                {
                    "iteration": iterations,
                    "objective": f,
                    "constraint_violation": _violation(prepared, g, lbg, ubg),
                    "elapsed_s": time.perf_counter() - t_start,
                    "stage": stage_index + 1,
                    "stages": stage_total,
                    "activity": activity,
                    "num_nodes": n,
                    "starts": len(names),
                    # within this call: finished stages plus the running one's share of a typical 100 iterations
                    "fraction": min(1.0, (stage_index + min(stage_iterations / 100.0, 0.9)) / stage_total),
                }
            )
        return dropped

    prepared.listener.target = on_iteration
    prepared.listener.deadline = deadline
    widths = CONTACT_WIDTHS_M[first_width:]
    conds = [conditions_for(scenario_obj, eps) for eps in widths]

    def run_start(name: str, ladder: tuple[tuple[str, int | None], ...]) -> StartRun:
        nonlocal stage_index, stage_iterations, bar, watching, dropped
        stages: list[StageRun] = []
        w = seeds[name] if seeds else guess(conds[0], STARTS[name], widths[0])
        lam_x, lam_g = duals[name] if duals else (None, None)
        for eps, cond in zip(widths, conds, strict=True):
            if time.perf_counter() > deadline:
                raise SolveFailed(
                    "timed_out", f"the time limit was reached before start {name}", solver_status="time limit"
                )
            args: dict[str, Any] = {
                "x0": w,
                "p": cond.nlp_params(eps),
                "lbx": cond.lbx,
                "ubx": cond.ubx,
                "lbg": lbg,
                "ubg": ubg,
            }
            if lam_x is None:
                rungs = [(getattr(prepared, kind), cap) for kind, cap in ladder]
            else:
                competing = REFINE_MAX_ITER if seeds and len(seeds) > 1 else None
                rungs = [(prepared.warm, budget if budget is not None else competing)]
                args.update(lam_x0=lam_x, lam_g0=lam_g)
            first_cold = lam_x is None and eps == widths[0]
            for solver, cap in rungs:
                t0 = time.perf_counter()
                prepared.listener.calls = 0
                prepared.listener.budget = cap
                watching, dropped = first_cold, False
                out = solver(**args)
                watching = False
                stats = solver.stats()
                stages.append(
                    StageRun(
                        name,
                        eps,
                        DROPPED_STATUS if dropped else stats["return_status"],
                        bool(stats["success"]),
                        int(stats["iter_count"]),
                        float(out["f"]) * COST_SCALE,
                        time.perf_counter() - t0,
                    )
                )
                if stats["success"] or time.perf_counter() > deadline or dropped:
                    break
            if first_cold and stats["success"]:
                objective = float(out["f"]) * COST_SCALE
                bar = objective if bar is None else min(bar, objective)
            stage_index += 1
            stage_iterations = 0
            w = np.asarray(out["x"]).ravel()
            lam_x, lam_g = out["lam_x"], out["lam_g"]
            if stats["return_status"] == "Maximum_WallTime_Exceeded" or (
                stats["return_status"] == "User_Requested_Stop" and time.perf_counter() > deadline
            ):
                raise SolveFailed(
                    "timed_out",
                    "IPOPT stopped at the solve's time limit",
                    solver_status=stats["return_status"],
                )
            if not stats["success"]:
                break  # a stage that failed on every rung ends this start: continuing from it wastes time
        last = stages[-1]
        return StartRun(
            name,
            stages,
            w,
            last.objective,
            last.success,
            np.asarray(lam_x).ravel(),
            np.asarray(lam_g).ravel(),
            n,
        )

    try:
        # Breadth first: every start gets the ladder's first rung; the later rungs only run when no start
        # converged, so a start that will not converge costs one budget, not the whole ladder.
        runs = [run_start(name, COLD_LADDER[:1]) for name in names]
        if not seeds and not any(r.success for r in runs):
            retried = {r.name: run_start(r.name, COLD_LADDER[1:]) for r in runs}
            runs = [
                StartRun(r.name, r.stages + retried[r.name].stages, *_tail(retried[r.name]), n) for r in runs
            ]
    finally:
        prepared.listener.target = None
        prepared.listener.deadline = None
        prepared.listener.budget = None
    ok = [r for r in runs if r.success]
    if not ok:
        statuses = ", ".join(f"{r.name}: {r.stages[-1].status}" for r in runs)
        kind = "infeasible" if any("Infeasible" in r.stages[-1].status for r in runs) else "did_not_converge"
        raise SolveFailed(kind, f"no start converged ({statuses})", solver_status=runs[-1].stages[-1].status)
    best = min(ok, key=lambda r: r.objective)  # min keeps the first of equal objectives
    return RawSolution(
        conds[-1], prepared.problem, best.w, best, runs, time.perf_counter() - t_start, prepared.compiled
    )

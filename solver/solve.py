"""Solving one scenario: the search on the coarse grid (the scan of starts, or a neighbour's optimum), then the
refinement to the scenario's node count, under one deadline and one monotone progress.

Strategy (reported in every result): on the coarse grid, each start of the scan (solver.guess.STARTS: seat-off
placed from early to late) is solved with the contact smoothing width 4 mm from its guess, then at 0.5 mm
warm-started from it (primal and dual). A start that does not converge within its first budget while another
has converged is dropped there (solver/strategy.py). The distinct basins it finds within the basin tolerance of
the best are refined on the compare grid and the lowest is kept (solver/refine.py); ties go to the first start,
so the answer is reproducible.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from solver import atlas, walk
from solver.exceptions import SolveFailed
from solver.guess import STARTS, start_named
from solver.ipopt import Prepared, ProgressFn, prepare_grid
from solver.refine import duals_on, primal_on, refine, refinement_levels
from solver.scenario import Scenario
from solver.solution import seat_off_finder
from solver.strategy import RawSolution, Seeds, StartRun, lower, search, search_or_none
from solver.time_limit import DEFAULT_TIME_LIMIT_S
from solver.version import SOLVER_SETTINGS

# The scan runs on this grid; finer grids start from its optimum, interpolated. The atlas is stored on it, and the
# dense search (the atlas builder's) always runs on it.
COARSE_NODES = int(SOLVER_SETTINGS["coarse_nodes"])  # type: ignore[call-overload]
# A long rise's cold scan runs on a second, finer coarse grid as well: the 30-node step ranked its basins
# otherwise than 100 nodes do, and so did the 50-node one, each for other rises (docs/decisions.md).
_LONG: dict[str, float] = SOLVER_SETTINGS["long_rise"]  # type: ignore[assignment]
LONG_RISE_S = float(_LONG["above_duration_s"])
LONG_COARSE_NODES = int(_LONG["second_coarse_nodes"])


def _second_scan(scenario: Scenario, path: str) -> bool:
    """Whether this solve's cold scan also runs on LONG_COARSE_NODES (a long rise refined beyond that grid)."""
    return (
        path.startswith("cold")
        and scenario.duration_s > LONG_RISE_S
        and scenario.num_nodes > LONG_COARSE_NODES
    )


# A warm start from a neighbour's optimum that needs more than this has not carried over: the full strategy runs.
SEED_MAX_ITER = 60
# The atlas path: this many nearest atlas points start the coarse search (solver/atlas.py).
ATLAS_NEIGHBOURS = int(SOLVER_SETTINGS["atlas_neighbours"])  # type: ignore[call-overload]
ATLAS_RADIUS = float(SOLVER_SETTINGS["atlas_radius"])  # type: ignore[arg-type]
# Beyond the radius: the walk from the nearest ATLAS_WALKS points takes strides of at most ATLAS_STEP
# (solver/walk.py), and the cold scan joins the far seeds when FAR_WITH_SCAN.
_FAR: dict[str, Any] = SOLVER_SETTINGS["atlas_far"]  # type: ignore[assignment]
ATLAS_STEP = float(_FAR["step"])
ATLAS_WALKS = int(_FAR["walks"])
FAR_WITH_SCAN = bool(_FAR["with_scan"])
# The dense search: one start per hold of atlas.DENSE_HOLDS_PCT, cold (the atlas builder's search).
DENSE_TABLE = {s.name: s for s in map(start_named, atlas.DENSE_HOLDS_PCT)}
# The start a given seed (a neighbouring scenario's optimum) stands for, in the strategy's report.
NEIGHBOUR_START = "neighbour"
# Progress: the share of a whole solve the scan of starts stands for; refinement takes the rest.
SEARCH_SHARE = 0.7


def prepare(num_nodes: int) -> Prepared:
    """Everything a solve at this node count needs (its grid, the coarse grid and the refinement grids)."""
    for level in [COARSE_NODES, *refinement_levels(num_nodes)] if num_nodes > COARSE_NODES else []:
        prepare_grid(level)
    if num_nodes > LONG_COARSE_NODES:
        prepare_grid(LONG_COARSE_NODES)  # a long rise's second scan
    return prepare_grid(num_nodes)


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
            NEIGHBOUR_START,
            [],
            np.asarray(self.w),
            0.0,
            True,
            np.asarray(self.lam_x),
            np.asarray(self.lam_g),
            self.num_nodes,
        )


def solve_raw(
    scenario: Scenario,
    progress: ProgressFn | None = None,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
    starts: list[str] | None = None,
    seed: WarmSeed | None = None,
    dense: bool = False,
) -> RawSolution:
    """Multi-start on the coarse grid, then the fine grid from the coarse optimum; raises SolveFailed.

    Seeding every fine grid from the same coarse optimum keeps the answer in one basin of the seat-off
    ripple, so results at 100 and 200 nodes belong together (grid convergence) and the fine solve is short.
    With `seed` (a neighbouring scenario's optimum), a warm-started solve from it on the coarse grid replaces the
    multi-start there, and the refinement runs as usual; if it does not converge within its budget, the full
    strategy runs. A seeded answer may lie in another basin than the unseeded one.

    Without a seed or given starts, the coarse grid starts from the nearest atlas points (solver/atlas.py); when
    none of them converges within its budget, the cold scan runs, and `path` says which was taken. `dense` runs
    the atlas builder's search instead (twelve holds, cold): what the atlas stores, and what benchmarks compare
    the atlas path with.
    """
    t_start = time.perf_counter()
    deadline = t_start + time_limit_s
    n = scenario.num_nodes
    if progress is not None:
        progress = _monotone(progress)
    coarse_scenario = scenario if n <= COARSE_NODES else scenario.with_changes(num_nodes=COARSE_NODES)
    # Seeding the coarse grid, not the target one: a warm start that does not carry over then costs only cheap
    # coarse iterations (at 100 nodes a failing one ran at 40 ms an iteration), and the seeded basin still goes
    # through the refinement. Measured over four sweeps (bench/study_warm.py): 23 s against 40 s when the target
    # grid was seeded, and no seeded objective more than 1 % above the full strategy's (5.8 % before).
    coarse: RawSolution | None = None
    tried: list[dict[str, float]] = []  # the atlas points tried: index and distance
    if seed is not None:
        coarse, fallback = _from_seed(coarse_scenario, seed, progress, deadline), "cold_after_neighbour"
    elif starts is None and not dense:
        coarse, tried = _from_atlas(coarse_scenario, progress, deadline)
        fallback = "cold_after_atlas" if tried else "cold"
    else:
        fallback = "dense" if dense else "cold"
    if coarse is not None and coarse.path == "atlas_far" and FAR_WITH_SCAN:
        coarse = _joined(coarse, coarse_scenario, progress, deadline)
    if coarse is None:
        coarse = search(coarse_scenario, progress, deadline, starts, table=DENSE_TABLE if dense else STARTS)
        coarse.path = fallback
        coarse.atlas_neighbours = tried
    # the dense search stays what the atlas was built with (its points store the refined J without the shift or
    # the second chance)
    current = (
        coarse
        if n <= COARSE_NODES
        else refine(coarse, scenario, progress, deadline, starts, shift=not dense, second_chance=not dense)
    )
    if _second_scan(scenario, coarse.path):
        current = _lower_of(current, _scan_on(LONG_COARSE_NODES, scenario, progress, deadline, starts))
    current.path, current.atlas_neighbours, current.walk = coarse.path, coarse.atlas_neighbours, coarse.walk
    current.wall_s = time.perf_counter() - t_start
    return current


def _scan_on(
    nodes: int, scenario: Scenario, progress: ProgressFn | None, deadline: float, starts: list[str] | None
) -> RawSolution | None:
    """The cold scan on a `nodes` grid, refined and walked like the first; None when no start converges there or
    the time limit comes first (the first grid's answer then stands: a second opinion must not cost the answer)."""
    try:
        coarse = search(scenario.with_changes(num_nodes=nodes), progress, deadline, starts)
        return refine(coarse, scenario, progress, deadline, starts)
    except SolveFailed:
        return None


def _lower_of(first: RawSolution, second: RawSolution | None) -> RawSolution:
    """The lower of two answers (the first on a tie), reporting every run of both."""
    if second is None:
        return first
    best = lower(first, second)
    best.coarse_objectives = {**second.coarse_objectives, **first.coarse_objectives}
    return best


def _joined(
    far: RawSolution, scenario: Scenario, progress: ProgressFn | None, deadline: float
) -> RawSolution:
    """A far atlas start joined by the cold scan on the same grid: the lower chosen, every run of both, so that
    the refinement compares the basins of both (the far seeds alone missed the scan's basin on 7 of 50 random
    scenarios, by up to 8.6 %; the scan alone missed theirs on others, by up to 18 %)."""
    scan = search_or_none(scenario, progress, deadline)
    if scan is None:
        return far
    best = lower(far, scan)
    best.path, best.atlas_neighbours, best.seat_off_hints, best.walk = (
        far.path,
        far.atlas_neighbours,
        far.seat_off_hints,
        far.walk,
    )
    return best


def _from_seed(
    scenario: Scenario, seed: WarmSeed, progress: ProgressFn | None, deadline: float
) -> RawSolution | None:
    n = scenario.num_nodes
    run = seed.as_run()
    seeds = Seeds(
        {NEIGHBOUR_START: primal_on(run.w, seed.num_nodes, n)},
        {NEIGHBOUR_START: duals_on(run, seed.num_nodes, n)},
        budget=SEED_MAX_ITER,
    )
    out = search_or_none(scenario, progress, deadline, seeds=seeds)
    if out is None:
        return None
    out.path = NEIGHBOUR_START
    return out


def _from_atlas(
    scenario: Scenario, progress: ProgressFn | None, deadline: float
) -> tuple[RawSolution | None, list[dict[str, float]]]:
    """The coarse search from the nearest atlas points (each optimum moved to the scenario, a warm start with its
    multipliers within SEED_MAX_ITER), and the points tried; None when there is none or none of them converges.

    Within ATLAS_RADIUS, the nearest points seed it ("atlas"). Farther, the nearest points whatever their
    distance seed it, and so do the nearest ATLAS_WALKS of them walked to the scenario through waypoints
    ATLAS_STEP apart ("atlas_far"; the cold scan then joins them, `_joined`): on a random set, each of the two
    kinds of seed found the lower answer where the other did not."""
    shipped = atlas.shipped()
    if shipped is None:
        return None, []
    near = shipped.nearest(scenario, ATLAS_NEIGHBOURS, ATLAS_RADIUS)
    far = not near
    if far:
        near = shipped.nearest(scenario, ATLAS_NEIGHBOURS)
    if near and near[0][0] == 0.0:
        # an atlas point's own scenario: its stored optimum is the dense search's answer to this very scenario,
        # and a second seed (a line point nearby) only cost a refinement to reach the same J (docs/decisions.md)
        near = near[:1]
    tried = [{"index": e.index, "distance": round(d, 6)} for d, e in near]
    if not near:
        return None, tried
    n, seeds = scenario.num_nodes, Seeds({}, {}, budget=SEED_MAX_ITER)
    n_atlas = int(shipped.meta["coarse_nodes"])
    hints: dict[str, float] = {}
    ways: list[StartRun] = []
    for rank, (_, entry) in enumerate(near, 1):
        own, source = walk.at_entry(entry, n_atlas, n)
        names = [f"atlas{rank}"]
        moved = [walk.moved(own, source, scenario)]
        if far and rank <= ATLAS_WALKS:
            walked = walk.walk(
                own, source, scenario, ATLAS_STEP, SEED_MAX_ITER, f"atlas{rank}_path", progress, deadline
            )
            if walked is not None:
                names.append(f"atlas{rank}_path")
                moved.append(walked[0])
                ways += walked[1]
        for name, seed in zip(names, moved, strict=True):
            seeds.w[name], seeds.duals[name] = seed.w, (seed.lam_x, seed.lam_g)
            if entry.seat_off_pct is not None:
                hints[name] = entry.seat_off_pct
    out = search_or_none(scenario, progress, deadline, seeds=seeds, activity="starting")
    if out is None:
        return None, tried
    out.path = "atlas_far" if far else "atlas"
    out.atlas_neighbours, out.seat_off_hints, out.walk = tried, hints, ways
    return out, tried


def seat_off_of_atlas_point(scenario: Scenario, run: StartRun) -> float | None:
    """s_off of an atlas point (solver/atlas.py): the seat-off, % of the movement, that the line search reaches
    on the compare grid from this coarse optimum alone (refined, walked without a hint); None when it does not
    carry over. What the atlas stores beside the optimum, so that an online solve begins its walk there."""
    compare = scenario.with_changes(num_nodes=int(SOLVER_SETTINGS["compare_nodes"]))  # type: ignore[call-overload]
    assert run.lam_x is not None and run.lam_g is not None
    seed = WarmSeed(
        run.num_nodes, list(map(float, run.w)), list(map(float, run.lam_x)), list(map(float, run.lam_g))
    )
    try:
        raw = solve_raw(compare, seed=seed)
    except SolveFailed:
        return None
    if raw.path != NEIGHBOUR_START:
        return None
    finder = seat_off_finder(compare, raw.conditions.params(raw.chosen.stages[-1].contact_width_m))
    return finder(raw.chosen.w)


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
            if info.get("activity") in ("searching", "starting")
            else SEARCH_SHARE + (1 - SEARCH_SHARE) * part
        )
        if info.get("activity") in ("searching", "starting", "refining"):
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

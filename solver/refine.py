"""Refinement: a coarser optimum carried to a finer grid (primal interpolated per node, multipliers
interpolated and scaled by the step ratio through the named constraint views), and the grids a solve passes.

| symbol | meaning                                        | unit |
|--------|------------------------------------------------|------|
| n_c    | intervals of the coarser grid                  | 1    |
| n_f    | intervals of the finer grid                    | 1    |
| h      | time step, T / n                               | s    |
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from solver.body import N_LINKS
from solver.exceptions import SolveFailed
from solver.ipopt import ProgressFn, prepare_grid
from solver.problem import N_VARS_PER_NODE, ROWS_PER_NODE, ConstraintViews, VariableViews
from solver.scenario import Scenario
from solver.shift import seat_off_search
from solver.strategy import (
    LINEAGE_TOLERANCE,
    RawSolution,
    Seeds,
    StartRun,
    basins,
    lower,
    search,
    search_or_none,
)
from solver.version import SOLVER_SETTINGS

# The grid on which the refined coarse basins are compared.
COMPARE_NODES = int(SOLVER_SETTINGS["compare_nodes"])  # type: ignore[call-overload]


def refinement_levels(n: int) -> list[int]:
    """Grids after the coarse one: 100 nodes (where the coarse basins are compared), then n itself.

    200 -> [100, 200]; 400 -> [100, 400]; 80 -> [80]. Going 100 -> 400 directly took fewer iterations in all
    than through 200 (80 against 54 + 93)."""
    if n <= COMPARE_NODES:
        return [n]
    return [COMPARE_NODES, n]


def interp_rows(values: np.ndarray, rows: int, width: int, n_fine: int) -> np.ndarray:
    grid = np.asarray(values).reshape(rows, width)
    s_c = np.linspace(0.0, 1.0, rows)
    s_f = np.linspace(0.0, 1.0, n_fine + 1)
    return np.column_stack([np.interp(s_f, s_c, col) for col in grid.T]).ravel()


def primal_on(w: np.ndarray, n_c: int, n_fine: int) -> np.ndarray:
    """A primal point of the n_c grid on the n_fine grid, poses and torques interpolated per node."""
    r_c, u_c = VariableViews(n_c).split(w)
    return VariableViews(n_fine).join(
        interp_rows(r_c, n_c + 1, N_LINKS, n_fine).reshape(-1, N_LINKS),
        interp_rows(u_c, n_c + 1, N_LINKS, n_fine).reshape(-1, N_LINKS),
    )


def duals_on(run: StartRun, n_c: int, n_fine: int) -> tuple[np.ndarray, np.ndarray]:
    """The coarse multipliers on the fine grid: interpolated per node and scaled by the step ratio, since the
    cost and the scaled DEL residuals of one node are proportional to h."""
    assert run.lam_x is not None and run.lam_g is not None
    ratio = n_c / n_fine
    lam_x = interp_rows(run.lam_x, n_c + 1, N_VARS_PER_NODE, n_fine) * ratio
    rows, pen = ConstraintViews(n_c).split(run.lam_g)
    # The DEL rows scale with h (as the cost does); the floor rows are forces per body weight at a node, whose
    # multipliers carry the cost's h as well.
    lam_rows = interp_rows(rows, n_c + 1, ROWS_PER_NODE, n_fine).reshape(-1, ROWS_PER_NODE) * ratio
    lam_pen = interp_rows(pen, n_c + 1, 1, n_fine) * ratio
    return lam_x, ConstraintViews(n_fine).join(lam_rows, lam_pen)


def seeds_on(runs: list[StartRun], n_c: int, level: int) -> Seeds:
    """The runs' optima as the starts of a search on the `level` grid, each named after its start."""
    seeds = Seeds({}, {})
    for run in runs:
        name = f"{run.start}@{level}"
        seeds.w[name] = primal_on(run.w, n_c, level)
        seeds.duals[name] = duals_on(run, n_c, level)
        seeds.origins[name] = run.start
    return seeds


def refine(
    coarse: RawSolution,
    scenario: Scenario,
    progress: ProgressFn | None,
    deadline: float,
    starts: list[str] | None,
    shift: bool = True,
    second_chance: bool = True,
) -> RawSolution:
    """The coarse answer carried grid by grid to the scenario's own node count.

    Every converged basin is carried to the first finer grid and the best is chosen there: which basin is lowest
    can change with the grid, and choosing on the coarse grid alone gave non-monotone convergence. Beyond the
    first refinement only the best goes on (finer grids cost more), and basins far above the best are not worth
    refining at all. Competing basins get an iteration budget: one that needs more has left its basin. When no
    basin carries over, that grid is searched afresh. With `shift`, the first finer grid's answer then walks
    the seat-off ripple downhill there (solver/shift.py) before it goes on, beginning at the seat-off hint of the
    chosen lineage's atlas point when it has one. With `second_chance`, basins left out on the first finer grid
    are refined too when the refinement rose above them (`_second_chance`)."""
    history = list(coarse.starts)
    current = coarse
    hint: float | None = None
    levels = refinement_levels(scenario.num_nodes)
    for level in levels:
        lineages = (basins(current.starts, current.chosen.objective) if level == levels[0] else []) or [
            current.chosen
        ]
        prepare_grid(level)
        seeds = seeds_on(lineages, current.problem.num_intervals, level)
        target = scenario.with_changes(num_nodes=level)
        try:
            current = search(target, progress, deadline, seeds=seeds, activity="refining")
        except SolveFailed as exc:
            if exc.kind == "timed_out":
                raise
            current = search(target, progress, deadline, starts)
        if second_chance and level == levels[0]:
            current = _second_chance(coarse, lineages, current, target, progress, deadline)
        if shift and level == levels[0]:
            hint = coarse.seat_off_hints.get(current.chosen.start)
            rival = _hinted_rival(coarse, current, level)
            current = seat_off_search(current, target, progress, deadline, hint)
            if rival is not None:
                current = _lower_walk(
                    current, rival, coarse.seat_off_hints[rival.chosen.start], target, progress, deadline
                )
        history += current.starts
    current.starts = history
    current.seat_off_hint_pct = hint
    current.coarse_objectives = {r.name: r.objective for r in coarse.starts}
    return current


def _second_chance(
    coarse: RawSolution,
    refined: list[StartRun],
    current: RawSolution,
    target: Scenario,
    progress: ProgressFn | None,
    deadline: float,
) -> RawSolution:
    """The coarse basins left out as too high, refined as well when their coarse J lies within the tolerance of
    the refined best's: a refinement can rise above a basin that was left out (seen on a far atlas start: coarse
    J 30713 refined to 38996, while a basin left out at 35123 refined to 33582). The lower answer is kept, with
    every run of both; when none of them carries over, the first answer stands."""
    names = {run.name for run in refined}
    rest = [run for run in basins(coarse.starts, current.chosen.objective) if run.name not in names]
    if not rest:
        return current
    other = search_or_none(
        target,
        progress,
        deadline,
        seeds=seeds_on(rest, coarse.problem.num_intervals, target.num_nodes),
        activity="refining",
    )
    return current if other is None else lower(current, other)


def _hinted_rival(coarse: RawSolution, current: RawSolution, level: int) -> RawSolution | None:
    """When the chosen lineage has no seat-off hint (a scan's start beside far atlas seeds), the lowest refined
    lineage that has one and lies within the basin tolerance, as a solution of its own: its walk begins at its
    hint. Seen on a far scenario: the scan's lineage won the refinement by 0.9 % and its walk found nothing
    lower, while the atlas lineage's walk from its hint ended 1 % below it (docs/decisions.md)."""
    if current.chosen.start in coarse.seat_off_hints:
        return None
    bar = current.chosen.objective * (1 + LINEAGE_TOLERANCE)
    hinted = [
        run
        for run in current.starts
        if run.success
        and run.num_nodes == level
        and run.start in coarse.seat_off_hints
        and run.objective <= bar
    ]
    if not hinted:
        return None
    best = min(hinted, key=lambda run: run.objective)
    return replace(current, chosen=best, w=best.w, starts=list(current.starts))


def _lower_walk(
    first: RawSolution,
    rival: RawSolution,
    hint: float,
    target: Scenario,
    progress: ProgressFn | None,
    deadline: float,
) -> RawSolution:
    """The rival lineage walked from its hint; the lower of the two walks' ends, with the probes of both."""
    before = len(rival.starts)
    walked = seat_off_search(rival, target, progress, deadline, hint)
    probes = walked.starts[before:]
    best = walked if walked.chosen.objective < first.chosen.objective else first
    best.starts = first.starts + probes
    return best

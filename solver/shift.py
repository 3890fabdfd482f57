"""The seat-off line search on one grid: the chosen optimum moved, node by node, to earlier and later seat-off.

On a grid, every seat-off node holds its own local optimum (the objective's ripple along the seat-off time,
model.md): the seat force switches off within one interval, so the optimizer keeps the seat-off node it started
near. Refined from a coarse grid, the answer keeps the coarse grid's seat-off, and a direct solve of another
hold on the fine grid could find a lower ripple (by 0.1-2 % on long rises: bench/optimality.py). Here the chosen
optimum is time-warped so that its seat-off lies on another node and warm-started there (5-25 IPOPT iterations
each, every probe landing on the node it was sent to), and the search walks the ripple downhill: the two
neighbours, steps doubling in the better direction while the objective falls, then a golden-section bracket
and the neighbours of the best. Deterministic: the probes depend only on the optimum it starts from.

| symbol | meaning                                                              | unit |
|--------|----------------------------------------------------------------------|------|
| n      | intervals of the grid                                                | 1    |
| k      | seat-off node (the first node whose seat force is below 1 % BW)      | 1    |
| s      | normalized time t / T                                                | 1    |
| phi    | the warp: the shifted trajectory at s is the original at phi(s)      | 1    |
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from solver.exceptions import SolveFailed
from solver.ipopt import ProgressFn
from solver.problem import N_VARS_PER_NODE, ROWS_PER_NODE, ConstraintViews
from solver.scenario import Scenario
from solver.solution import seat_off_finder
from solver.strategy import RawSolution, Seeds, StartRun, search
from solver.version import SOLVER_SETTINGS

_SETTINGS: dict[str, Any] = SOLVER_SETTINGS["seat_off_search"]  # type: ignore[assignment]
# A probe that needs more IPOPT iterations than this has left the ripple it was sent to: it counts as failed.
SHIFT_MAX_ITER = int(_SETTINGS["max_iter"])
# Seat-off nodes the search may visit, as shares of the movement (a rise that leaves the seat at once or at the
# very end is no sit-to-stand; the scan's holds span 5-60 %).
SEAT_OFF_RANGE = (float(_SETTINGS["range"][0]), float(_SETTINGS["range"][1]))
# At most this many probes per solve (bounds the time on a ripple that keeps falling).
MAX_PROBES = int(_SETTINGS["max_probes"])


def warp(values: np.ndarray, n: int, width: int, k_from: int, k_to: int) -> np.ndarray:
    """Node-major values (n + 1 rows of `width`) time-warped so that node k_from's state lies at node k_to:
    piecewise linear in s, the two ends kept (the start and end poses are boundary conditions)."""
    grid = np.asarray(values, dtype=float).reshape(n + 1, width)
    s = np.linspace(0.0, 1.0, n + 1)
    s0, s1 = k_from / n, k_to / n
    phi = np.where(s <= s1, s * s0 / s1, s0 + (s - s1) * (1.0 - s0) / (1.0 - s1))
    return np.column_stack([np.interp(phi, s, col) for col in grid.T]).ravel()


def shifted_seed(run: StartRun, n: int, k_from: int, k_to: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(w, lam_x, lam_g) of `run` warped from seat-off node k_from to k_to, multipliers through the named views."""
    assert run.lam_x is not None and run.lam_g is not None
    views = ConstraintViews(n)
    rows, pen = views.split(run.lam_g)
    return (
        warp(run.w, n, N_VARS_PER_NODE, k_from, k_to),
        warp(run.lam_x, n, N_VARS_PER_NODE, k_from, k_to),
        views.join(
            warp(rows, n, ROWS_PER_NODE, k_from, k_to).reshape(-1, ROWS_PER_NODE),
            warp(pen, n, 1, k_from, k_to),
        ),
    )


class _Walk:
    """The probes of one search: seat-off node -> the optimum found there (None: the probe failed)."""

    def __init__(
        self,
        current: RawSolution,
        scenario: Scenario,
        progress: ProgressFn | None,
        deadline: float,
        node_of: Callable[[np.ndarray], int | None],
    ) -> None:
        self.current, self.scenario, self.progress, self.deadline = current, scenario, progress, deadline
        self.n = current.problem.num_intervals
        self.node_of = node_of
        self.runs: list[StartRun] = []
        self.probes = 0
        self.timed_out = False  # the solve's time limit came during a probe: the answer so far stands
        self.at: dict[int, StartRun | None] = {}
        lo, hi = SEAT_OFF_RANGE
        self.k_lo, self.k_hi = max(1, int(np.ceil(lo * self.n))), min(self.n - 1, int(np.floor(hi * self.n)))

    def objective(self, k: int) -> float:
        run = self.at.get(k)
        return run.objective if run is not None else float("inf")

    def probe(self, k: int) -> float:
        """J at seat-off node k, warm-started from the solved node nearest to k (the lower J on a tie)."""
        if k in self.at:
            return self.objective(k)
        if not self.k_lo <= k <= self.k_hi or self.probes >= MAX_PROBES or self.timed_out:
            return float("inf")
        self.probes += 1
        solved = [(abs(j - k), r.objective, j, r) for j, r in self.at.items() if r is not None]
        _, _, k_from, base = min(solved, key=lambda t: t[:3])
        name = f"{self.current.chosen.start}@{self.n}/so{k}"
        w, lam_x, lam_g = shifted_seed(base, self.n, k_from, k)
        seeds = Seeds(
            {name: w}, {name: (lam_x, lam_g)}, {name: self.current.chosen.start}, budget=SHIFT_MAX_ITER
        )
        try:
            out = search(self.scenario, self.progress, self.deadline, seeds=seeds, activity="refining")
        except SolveFailed as exc:
            # a probe cut by the time limit ends the walk, not the solve: the optimum it started from stands
            self.timed_out = self.timed_out or exc.kind == "timed_out"
            self.at[k] = None
            return float("inf")
        run = out.chosen
        self.runs.append(run)
        landed = self.node_of(run.w)
        # a probe that slid back to a node already known adds nothing new there; it stands for where it landed
        self.at[k] = run if landed == k else None
        if landed is not None and landed not in self.at:
            self.at[landed] = run
        return self.objective(k)


def seat_off_search(
    current: RawSolution,
    scenario: Scenario,
    progress: ProgressFn | None,
    deadline: float,
    hint_pct: float | None = None,
) -> RawSolution:
    """The lowest optimum along the seat-off nodes of `current`'s grid, downhill from its chosen one; the probes
    join `current.starts`, and the chosen one is replaced when a probe is lower.

    `hint_pct` (seat-off, % of the movement) is where the walk is expected to end: the atlas point's own (the
    seat-off its line search reached). That node is probed first, and the walk goes on from it when it is lower,
    so that a walk already made offline is not made again (the default's 8 probes became 3)."""
    n = current.problem.num_intervals
    finder = seat_off_finder(scenario, current.conditions.params(current.chosen.stages[-1].contact_width_m))

    def node_of(w: np.ndarray) -> int | None:
        pct = finder(w)
        return None if pct is None else int(round(pct * n / 100.0))

    k0 = node_of(current.chosen.w)
    if k0 is None or current.chosen.lam_x is None:
        return current
    walk = _Walk(current, scenario, progress, deadline, node_of)
    walk.at[k0] = current.chosen
    k_start = k0
    if hint_pct is not None:
        k_hint = int(round(hint_pct * n / 100.0))
        if k_hint != k0 and walk.probe(k_hint) < walk.objective(k0):
            k_start = k_hint
    best_k = _downhill(walk, k_start)
    current.starts = current.starts + walk.runs
    best = walk.at[best_k]
    if best is not None and best.objective < current.chosen.objective:
        current.chosen, current.w = best, best.w
    return current


def _downhill(walk: _Walk, k0: int) -> int:
    """The seat-off node of the lowest J found: neighbours, doubling steps, golden section, neighbours again."""
    j0, below, above = walk.objective(k0), walk.probe(k0 - 1), walk.probe(k0 + 1)
    if min(below, above) >= j0:
        return k0
    step = -1 if below < above else 1
    # doubling steps while J falls: the bracket is (previous, next) around the last improvement
    prev, best, dist = k0, k0 + step, 2
    while True:
        k = k0 + step * dist
        if walk.probe(k) >= walk.objective(best):
            nxt = k
            break
        prev, best, dist = best, k, 2 * dist
        if not walk.k_lo <= k0 + step * dist <= walk.k_hi:
            nxt = max(walk.k_lo, min(walk.k_hi, k0 + step * dist))
            walk.probe(nxt)
            break
    lo, hi = sorted((prev, nxt))
    _golden(walk, lo, hi)
    best_k = min((k for k in walk.at if walk.at[k] is not None), key=lambda k: (walk.objective(k), k))
    for k in (best_k - 1, best_k + 1):
        walk.probe(k)
    return min((k for k in walk.at if walk.at[k] is not None), key=lambda k: (walk.objective(k), k))


def _golden(walk: _Walk, lo: int, hi: int) -> None:
    """Golden-section search on the integer nodes of [lo, hi] (the ripple's envelope falls, then rises)."""
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    while hi - lo > 2:
        a = int(round(hi - ratio * (hi - lo)))
        b = int(round(lo + ratio * (hi - lo)))
        if a == b:
            b = a + 1
        if walk.probe(a) <= walk.probe(b):
            hi = b
        else:
            lo = a

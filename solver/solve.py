"""Solving one scenario on the two-phase transcription (solver/phased.py): one start on the coarse grid, then the
scenario's own grid from its optimum, under one deadline and one monotone progress.

The seat-off time is a decision of the NLP, so there is no search over seat-off left to do: on the coarse grid
the old scan's starts (seated for 5 to 60 % of the movement) reach one optimum, and a dense search of twelve
starts on the target grid finds nothing lower by more than 0.1 % (docs/solver.md, bench/phased.py). The other
starts of SETTINGS.hold_shares run only when the first does not converge.

| name  | meaning                                                                  | unit |
|-------|--------------------------------------------------------------------------|------|
| hold  | a start's seat-off guess, share of the movement                          | 1    |
| eta   | an interval's step over the uniform step T/N                             | 1    |
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from solver.body import N_LINKS
from solver.conditions import COST_SCALE, Conditions, shared_conditions
from solver.exceptions import SolveFailed
from solver.guess import Start, guess
from solver.ipopt import Prepared, ProgressFn, prepare_grid
from solver.phased import PhasedProblem, PhasedViews, seated_intervals
from solver.problem import MAX_PENETRATION_M, VariableViews
from solver.result import Stage
from solver.run import RawSolution, StartRun
from solver.scenario import Scenario, fewest_nodes
from solver.settings import SETTINGS
from solver.time_limit import DEFAULT_TIME_LIMIT_S

# The start a given seed (a neighbouring scenario's optimum) stands for, in the strategy's report.
NEIGHBOUR_START = "neighbour"
# Progress: the share of a whole solve the coarse grid stands for; the scenario's grid takes the rest.
SEARCH_SHARE = 0.5
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def start_name(hold: float) -> str:
    return f"hold{round(100 * hold):02d}"


def prepare(num_nodes: int) -> Prepared:
    """Everything a solve at this node count needs: its grid and the coarse grid."""
    if num_nodes > SETTINGS.coarse_nodes:
        prepare_grid(SETTINGS.coarse_nodes)
    return prepare_grid(num_nodes)


# --- bounds, guesses and grids


def bounds(cond: Conditions, prob: PhasedProblem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lbx, ubx, lbg, ubg): the bounds on r and u (solver/conditions.py), each phase's step within
    SETTINGS.step_ratio_range (the last node's unused eta fixed at 1), and the seat rows: in phase 1 the hips
    between the seat's surface and SETTINGS.penetration_margin_m below their seated rest."""
    n = prob.num_intervals
    lo, hi = cond.lbx.reshape(n + 1, 2 * N_LINKS), cond.ubx.reshape(n + 1, 2 * N_LINKS)
    eta_lo, eta_hi = SETTINGS.step_ratio_range
    e_lo, e_hi = np.full((n + 1, 1), eta_lo), np.full((n + 1, 1), eta_hi)
    e_lo[-1] = e_hi[-1] = 1.0
    lbx, ubx = np.hstack([lo, e_lo]).ravel(), np.hstack([hi, e_hi]).ravel()
    lbg, ubg = prob.rows.bounds(cond.scenario.balanced)
    pen = prob.rows.num_node_rows
    deepest = (cond.penetration_start_m + SETTINGS.penetration_margin_m) / MAX_PENETRATION_M
    ubg[pen + 1 : pen + prob.seated] = np.minimum(ubg[pen + 1 : pen + prob.seated], deepest)
    # node 0 is the fixed seated start: its row would be active at a point with no free variable (degenerate)
    lbg[pen], ubg[pen] = -np.inf, np.inf
    if not cond.scenario.balanced:  # the paper variant: its constant bounds alone (solver/conditions.py)
        lbg[prob.rows.first_strength_row :] = -np.inf
    return lbx, ubx, lbg, ubg


def _eta(n: int, n1: int, seat_off_share: float) -> np.ndarray:
    return np.r_[
        np.full(n1, seat_off_share * n / n1), np.full(n - n1, (1 - seat_off_share) * n / (n - n1)), 1.0
    ]


def initial(cond: Conditions, prob: PhasedProblem, hold: float) -> np.ndarray:
    """solver/guess.py's guess seated for `hold` of the movement, on the two phases' nodes (seat-off at hold)."""
    n, n1 = prob.num_intervals, prob.seated
    start = Start(start_name(hold), hold, 30.0 if hold < 0.2 else 45.0)
    r, u = VariableViews(n).split(guess(cond, start, SETTINGS.contact_width_m))
    s_uniform = np.linspace(0.0, 1.0, n + 1)
    s = np.concatenate([np.linspace(0.0, hold, n1 + 1), np.linspace(hold, 1.0, n - n1 + 1)[1:]])
    ri = np.column_stack([np.interp(s, s_uniform, col) for col in r.T])
    ui = np.column_stack([np.interp(s, s_uniform, col) for col in u.T])
    ui[0], ui[-1] = cond.u_start, cond.u_end
    return prob.views.join(ri, ui, _eta(n, n1, hold))


def to_grid(w: np.ndarray, coarse: PhasedViews, fine: PhasedViews, duration_s: float) -> np.ndarray:
    """An optimum on another grid: each phase interpolated over its own normalised time, the same seat-off."""
    r, u, _ = coarse.split(w)
    share = coarse.seat_off_s(w, duration_s) / duration_s
    parts_r, parts_u = [], []
    spans = (
        ((0, coarse.seated), (0, fine.seated)),
        ((coarse.seated, coarse.num_intervals), (fine.seated, fine.num_intervals)),
    )
    for (a, b), (fa, fb) in spans:
        tau_c, tau_f = np.linspace(0.0, 1.0, b - a + 1), np.linspace(0.0, 1.0, fb - fa + 1)
        seg_r = np.column_stack([np.interp(tau_f, tau_c, col) for col in r[a : b + 1].T])
        seg_u = np.column_stack([np.interp(tau_f, tau_c, col) for col in u[a : b + 1].T])
        skip = 1 if a > 0 else 0  # the switch node belongs to the first phase's span
        parts_r.append(seg_r[skip:])
        parts_u.append(seg_u[skip:])
    return fine.join(np.vstack(parts_r), np.vstack(parts_u), _eta(fine.num_intervals, fine.seated, share))


# --- one IPOPT call, and the solve


@dataclass
class WarmSeed:
    """A finished solve's optimum (primal and dual), to start a nearby scenario from. JSON-friendly."""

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

    def on(self, prob: PhasedProblem, duration_s: float) -> np.ndarray | None:
        """The seed's optimum on the grid of `prob`; None when it is not a two-phase optimum of this model."""
        n = self.num_nodes
        if n < 4:
            return None
        source = PhasedViews(n, seated_intervals(n, SETTINGS.seated_share))
        if len(self.w) != source.size:
            return None
        return to_grid(np.asarray(self.w), source, prob.views, duration_s)


class _Call:
    """One IPOPT call on one grid, with the solve's progress and deadline."""

    def __init__(self, solve: _Solve, prepared: Prepared, kind: str, name: str, activity: str) -> None:
        self.solve, self.prepared, self.kind, self.name, self.activity = solve, prepared, kind, name, activity
        self.iterations = 0
        self.lbg = self.ubg = np.zeros(0)

    def on_iteration(self, f: float, g: np.ndarray) -> bool:
        self.iterations += 1
        s = self.solve
        if s.progress is not None:
            running = min(self.iterations / 100.0, 0.9)
            share = (
                SEARCH_SHARE * running
                if self.activity == "searching"
                else SEARCH_SHARE + (1 - SEARCH_SHARE) * running
            )
            s.progress(
                {
                    "iteration": s.iterations + self.iterations,
                    "objective": f,
                    "constraint_violation": float(
                        np.max(np.maximum(0.0, np.maximum(self.lbg - g, g - self.ubg)), initial=0.0)
                    ),
                    "elapsed_s": time.perf_counter() - s.t0,
                    "stage": s.calls + 1,
                    "stages": s.stages,
                    "activity": self.activity,
                    "num_nodes": self.prepared.problem.num_intervals,
                    "starts": 1,
                    "fraction": share,
                }
            )
        return False

    def run(self, cond: Conditions, w0: np.ndarray, origin: str) -> StartRun:
        """One IPOPT call; with a profile device, repeated from its optimum with the profile sampled at the
        optimum's own node times until the device's torque moves by less than SETTINGS.profile_tolerance_Nm (the nodes'
        times move with the seat-off). The run's `conditions` are those it was solved with."""
        if cond.scenario.assist_profile is None:
            return self._once(cond, w0, origin)
        duration = cond.scenario.duration_s
        pct = 100.0 * self.prepared.problem.views.times(w0, duration) / duration
        for _ in range(SETTINGS.profile_rounds):
            sampled = cond.at_node_pct(pct)
            run = self._once(sampled, w0, origin)
            new = 100.0 * self.prepared.problem.views.times(run.w, duration) / duration
            moved = np.abs(sampled.at_node_pct(new).device() - sampled.device()).max()
            if not run.success or moved < SETTINGS.profile_tolerance_Nm:
                break
            pct, w0 = new, run.w
        run.conditions = sampled
        return run

    def _once(self, cond: Conditions, w0: np.ndarray, origin: str) -> StartRun:
        s = self.solve
        if time.perf_counter() > s.deadline:
            raise SolveFailed("timed_out", f"the time limit was reached before {self.name}", "time limit")
        prob = self.prepared.problem
        lbx, ubx, lbg, ubg = bounds(cond, prob)
        self.lbg, self.ubg = lbg, ubg
        listener = self.prepared.listener
        listener.target, listener.deadline, listener.budget, listener.calls = (
            self.on_iteration,
            s.deadline,
            None,
            0,
        )
        solver = self.prepared.instances[self.kind]
        t0 = time.perf_counter()
        try:
            out = solver(
                x0=w0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=cond.nlp_params(SETTINGS.contact_width_m)
            )
        finally:
            listener.target = None
        stats = solver.stats()
        status = str(stats["return_status"])
        if status == "Maximum_WallTime_Exceeded" or (
            status == "User_Requested_Stop" and time.perf_counter() > s.deadline
        ):
            raise SolveFailed("timed_out", "IPOPT stopped at the solve's time limit", status)
        objective = float(out["f"]) * COST_SCALE
        stage = Stage(
            start=self.name,
            contact_width_m=SETTINGS.contact_width_m,
            status=status,
            success=status in SUCCESS,
            iterations=int(stats["iter_count"]),
            objective=objective,
            wall_s=time.perf_counter() - t0,
        )
        s.iterations += stage.iterations
        s.calls += 1
        w = np.asarray(out["x"]).ravel()
        return StartRun(
            self.name,
            [stage],
            w,
            objective,
            stage.success,
            np.asarray(out["lam_x"]).ravel(),
            np.asarray(out["lam_g"]).ravel(),
            prob.num_intervals,
            origin,
            100.0 * prob.views.seat_off_s(w, cond.scenario.duration_s) / cond.scenario.duration_s,
        )


@dataclass
class _Solve:
    progress: ProgressFn | None
    deadline: float
    t0: float
    stages: int
    iterations: int = 0
    calls: int = 0


def _failed(runs: list[StartRun], where: str) -> SolveFailed:
    statuses = [run.stages[-1].status for run in runs]
    kind = "infeasible" if statuses and all("Infeasible" in st for st in statuses) else "did_not_converge"
    why = ": IPOPT found the problem locally infeasible" if kind == "infeasible" else ""
    message = f"no start converged on {where}{why} ({', '.join(statuses)})"
    return SolveFailed(kind, message, statuses[-1] if statuses else None)


def solve_raw(
    scenario: Scenario,
    progress: ProgressFn | None = None,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
    starts: list[str] | None = None,
    seed: WarmSeed | None = None,
    holds: tuple[float, ...] | None = None,
    direct: bool = False,
) -> RawSolution:
    """The coarse grid from the guess (or a seed), then the scenario's grid from the coarse optimum; raises
    SolveFailed. `holds` replaces SETTINGS.hold_shares and `starts` names them as start_name does; `direct` solves
    on the scenario's grid alone, from the guess (the dense check of bench/model3.py)."""
    t0 = time.perf_counter()
    n = scenario.num_nodes
    if starts is not None:
        holds = tuple(int(name.removeprefix("hold")) / 100 for name in starts)
    holds = holds or SETTINGS.hold_shares
    coarse = max(SETTINGS.coarse_nodes, fewest_nodes(scenario.duration_s))  # the grid rule holds there too
    levels = [n] if n <= coarse or direct else [coarse, n]
    state = _Solve(progress, t0 + time_limit_s, t0, len(levels))
    first = prepare_grid(levels[0], progress)
    cond = shared_conditions(scenario.with_changes(num_nodes=levels[0]), SETTINGS.contact_width_m)
    runs: list[StartRun] = []
    chosen: StartRun | None = None
    path = "cold"
    if seed is not None:
        w0 = seed.on(first.problem, scenario.duration_s)
        if w0 is not None:
            run = _Call(state, first, "warm", NEIGHBOUR_START, "starting").run(cond, w0, NEIGHBOUR_START)
            runs.append(run)
            chosen, path = (run, NEIGHBOUR_START) if run.success else (None, "cold_after_neighbour")
    for hold in holds if chosen is None else ():
        run = _Call(state, first, "cold", start_name(hold), "searching").run(
            cond, initial(cond, first.problem, hold), ""
        )
        runs.append(run)
        if run.success:
            chosen = run
            break
    if chosen is None:
        raise _failed(runs, f"{levels[0]} nodes")
    for level in levels[1:]:
        prepared = prepare_grid(level, progress)
        cond = shared_conditions(scenario, SETTINGS.contact_width_m)
        w0 = to_grid(chosen.w, first.problem.views, prepared.problem.views, scenario.duration_s)
        name = f"{chosen.start}@{level}"
        run = _Call(state, prepared, "warm", name, "refining").run(cond, w0, chosen.start)
        runs.append(run)
        if not run.success:
            raise _failed([run], f"{level} nodes from the coarse optimum")
        chosen, first = run, prepared
    used = chosen.conditions or cond  # a profile device's: sampled at the optimum's node times
    raw = RawSolution(used, first.problem, chosen.w, chosen, runs, compiled=first.compiled, path=path)
    raw.wall_s = time.perf_counter() - t0
    return raw

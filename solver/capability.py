"""Capability questions: what can this person do? Searches over solves, with feasibility as an answer.

- `lowest_seat(base)`: the lowest seat_height_pct (to 1 %) from which a rise is feasible;
- `least_assistance(base, joints)`: the smallest constant share (knee, hip or both, to 1 point) that makes a rise
  feasible, or with `profile` the smallest scale of a given torque profile (to 0.01), with the device's peak
  torque, power and speed there (the actuator specification);
- `best_duration(base, goal)`: the duration with the least effort ("least_effort", golden section to 0.05 s) or the
  fastest feasible rise ("fastest", bisection to 0.05 s).

Every probe is one solve of an ordinary scenario and gets a verdict (VERDICTS): "can_rise" (IPOPT converged: every
bound holds), "proved_infeasible" (IPOPT reported the problem locally infeasible at every start: no motion within
the bounds was found and the solver says none is near), or "not_found_in_budget" (no start converged within its
iterations, or the time limit was reached: the answer is not known). The searches assume feasibility is monotone in
the searched value (a higher seat, more help, a slower rise never make a rise impossible); a probe not found within
the budget counts as "cannot" for the bracket, so the answer is always a value from which a rise was found, and
`certain` is false when such a probe decided the bracket.

A rise that needs a bound relaxed is never reported as a success: `evidence` is a separate solve of the blocking
scenario with every strength bound relaxed to a healthy adult's (solver/conditions.py), reporting per joint the peak
torque that rise needs against this person's limit and by how much it exceeds it.

Probes go through `evaluate(scenario, seed)`: in this process by default (`solve_in_process`); the worker passes
one that reads and writes the service's cache, so every probe is an ordinary cached solve. Pure numerics: no HTTP,
no Redis here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from solver.scenario import RANGES, Scenario
from solver.settings import SETTINGS

VERDICTS = {
    "can_rise": "can rise",
    "proved_infeasible": "cannot rise: proved infeasible by the solver",
    "not_found_in_budget": "not found within the budget",
}
QUESTIONS = ("lowest_seat", "least_assistance", "best_duration")
QUESTION_NAMES = {
    "lowest-seat": "lowest_seat",
    "least-assistance": "least_assistance",
    "best-duration": "best_duration",
}
# Resolutions of the answers (the issue: the seat to 1 %), and the search's limits.
SEAT_STEP_PCT = 1.0
ASSIST_STEP_PCT = 1.0
PROFILE_SCALE_STEP = 0.01
PROFILE_SCALE_MAX = 10.0
DURATION_STEP_S = 0.05
ASSIST_JOINTS = {"knee": ("knee",), "hip": ("hip",), "both": ("knee", "hip")}
DURATION_GOALS = ("least_effort", "fastest")
DEFAULT_PROBE_TIME_LIMIT_S = 120.0
MAX_PROBES = 20
# The person's strength relaxed for the evidence: a healthy adult's bounds (solver/conditions.py).
RELAXED_STRENGTH = {
    "knee_strength_pct": 100.0,
    "knee_extensor_torque_Nm": None,
    "knee_measured_angle_deg": None,
    "hip_extensor_torque_Nm": None,
    "hip_measured_angle_deg": None,
}
ANSWER_KEYS = {
    "lowest_seat": "lowest_seat_height_pct",
    "least_assistance": "least_assist_pct",
    "best_duration": "best_duration_s",
}


@dataclass
class Outcome:
    """One probe's solve: the verdict, and the result (a Solution.to_dict()) when it can rise."""

    verdict: str
    scenario_id: str
    result: dict[str, Any] | None = None
    failure: dict[str, Any] | None = None  # SolveFailed.as_dict()
    seed: Any = None  # a WarmSeed for the next probe, when the solve gives one
    wall_s: float = 0.0
    cached: bool = False


class Evaluate(Protocol):
    """Solve one probe (`seed`: a neighbour's optimum to start from, or None). `unassisted_fails`: the probe is
    assisted and the caller knows its unassisted twin cannot rise, so the solve skips that comparison."""

    def __call__(self, scenario: Scenario, seed: Any, *, unassisted_fails: bool = False) -> Outcome: ...


ProgressFn = Callable[[dict[str, Any]], None]


def verdict_of(kind: str) -> str:
    """SolveFailed.kind -> the verdict: IPOPT's infeasibility is a proof (locally); anything else is the budget."""
    return "proved_infeasible" if kind == "infeasible" else "not_found_in_budget"


def solve_in_process(time_limit_s: float = DEFAULT_PROBE_TIME_LIMIT_S) -> Evaluate:
    """Probes solved here with solver.api.solve (the same call the worker's task makes)."""
    from solver.api import WarmSeed, solve
    from solver.exceptions import SolveFailed

    def evaluate(scenario: Scenario, seed: Any, *, unassisted_fails: bool = False) -> Outcome:
        t0 = time.perf_counter()
        sid = scenario.scenario_id()
        try:
            solution = solve(
                scenario, time_limit_s=time_limit_s, seed=seed, unassisted_fails=unassisted_fails
            )
        except SolveFailed as exc:
            return Outcome(verdict_of(exc.kind), sid, failure=exc.as_dict(), wall_s=time.perf_counter() - t0)
        return Outcome(
            "can_rise",
            sid,
            result=solution.to_dict(),
            seed=WarmSeed.of(solution.raw),
            wall_s=time.perf_counter() - t0,
        )

    return evaluate


@dataclass
class Search:
    """The probes of one question, in the order solved."""

    question: str
    base: Scenario
    evaluate: Evaluate
    progress: ProgressFn | None
    max_probes: int
    probes: list[dict[str, Any]] = field(default_factory=list)
    outcomes: dict[float, Outcome] = field(default_factory=dict)
    t0: float = field(default_factory=time.perf_counter)
    # set once the unassisted scenario has failed (a least-assistance search's low end): assisted probes then skip
    # re-solving it for their comparison, which cost as much as an infeasible probe each time
    unassisted_fails: bool = False

    def run(self, value: float, scenario: Scenario, seed: Any = None, role: str = "bisection") -> Outcome:
        if value in self.outcomes:
            return self.outcomes[value]
        if len(self.probes) >= self.max_probes:
            raise _OutOfProbes
        if self.unassisted_fails and scenario.assisted:
            out = self.evaluate(scenario, seed, unassisted_fails=True)
        else:
            out = self.evaluate(scenario, seed)
        self.outcomes[value] = out
        self.probes.append(_probe_record(value, role, out, scenario, seed is not None))
        if self.progress is not None:
            self.progress(
                {
                    "question": self.question,
                    "probes_done": len(self.probes),
                    "probes_max": self.max_probes,
                    "last_probe": self.probes[-1],
                }
            )
        return out

    def seed_near(self, value: float) -> Any:
        """The optimum of the feasible probe nearest `value` (None: no feasible probe yet, or no seed)."""
        ok = [(abs(v - value), v) for v, o in self.outcomes.items() if o.verdict == "can_rise" and o.seed]
        return self.outcomes[min(ok)[1]].seed if ok else None


class _OutOfProbes(Exception):
    pass


def _probe_record(value: float, role: str, out: Outcome, scenario: Scenario, seeded: bool) -> dict[str, Any]:
    rec: dict[str, Any] = {
        "value": value,
        "role": role,
        "verdict": out.verdict,
        "verdict_text": VERDICTS[out.verdict],
        "scenario_id": out.scenario_id,
        "warm_started": seeded,
        "cached": out.cached,
        "wall_s": round(out.wall_s, 3),
    }
    if out.failure is not None:
        rec["reason"] = out.failure.get("kind")
        rec["solver_status"] = out.failure.get("solver_status")
    if out.result is not None:
        rec["strength_used_pct"] = strength_used(out.result)
        rec["person_effort_N2m2s"] = person_effort(out.result)
        rec["solver_status"] = out.result["solver"]["status"]
    return rec


def person_torques(result: dict[str, Any]) -> dict[str, list[float]]:
    """The person's torque per joint, extensor positive (the device's taken off when assisted)."""
    assist = result.get("assistance")
    if assist:
        return dict(assist["person_torque_Nm"])
    return dict(result["torque_Nm"])


def person_effort(result: dict[str, Any]) -> float:
    """Integral of the person's summed squared torques over the rise, N^2 m^2 s (trapezoidal)."""
    torques = person_torques(result)
    t = result["time_s"]
    total = 0.0
    for k in range(len(t) - 1):
        a = sum(v[k] ** 2 for v in torques.values())
        b = sum(v[k + 1] ** 2 for v in torques.values())
        total += 0.5 * (a + b) * (t[k + 1] - t[k])
    return total


def strength_used(result: dict[str, Any]) -> dict[str, float]:
    """Per joint, the person's peak extensor (or flexor) torque as % of their limit in that direction: what
    Hughes et al. (1996) measured at the knee (97 % at the lowest seat)."""
    limits = result["torque_limits_Nm"]
    out = {}
    for joint, tq in person_torques(result).items():
        up, down = max(tq), min(tq)
        lim = limits[joint]
        shares = [100.0 * up / lim["max_Nm"] if lim["max_Nm"] > 0 else 0.0]
        shares.append(100.0 * down / lim["min_Nm"] if lim["min_Nm"] < 0 else 0.0)
        out[joint] = round(max(shares), 2)
    return out


def evidence(scenario: Scenario, evaluate: Evaluate) -> dict[str, Any]:
    """Why `scenario` cannot rise: the same scenario with every strength bound relaxed to a healthy adult's, and
    per joint the peak torque that rise needs against this person's limit (exceeds_pct > 0: the bound blocks)."""
    from solver.limits import person_torque_limits

    relaxed = scenario.with_changes(**RELAXED_STRENGTH)
    limits = person_torque_limits(scenario)
    out: dict[str, Any] = {"relaxed": "strength (every joint at a healthy adult's bounds)"}
    if relaxed.canonical() == scenario.canonical():
        out["relaxed_verdict"] = None
        out["blocking"] = []
        out["text"] = (
            "the strength bounds are already a healthy adult's: what blocks is another bound (joint angles, the "
            "centre of pressure under the foot, friction, the seat)"
        )
        return out
    attempt = evaluate(relaxed, None)
    out["relaxed_scenario_id"] = attempt.scenario_id
    out["relaxed_verdict"] = attempt.verdict
    if attempt.result is None:
        out["blocking"] = []
        out["text"] = (
            "no rise even at a healthy adult's strength: what blocks is another bound (joint angles, the centre of "
            "pressure under the foot, friction, the seat)"
        )
        return out
    joints: list[dict[str, Any]] = []
    for joint, tq in person_torques(attempt.result).items():
        lim = limits[joint]
        for sense, peak, bound in (("extensor", max(tq), lim["max_Nm"]), ("flexor", min(tq), lim["min_Nm"])):
            if bound == 0 or peak * bound <= 0:
                continue
            exceeds = 100.0 * (peak / bound - 1.0)
            if exceeds > 0.5:
                joints.append(
                    {
                        "joint": joint,
                        "sense": sense,
                        "needed_Nm": round(abs(peak), 1),
                        "limit_Nm": round(abs(bound), 1),
                        "exceeds_pct": round(exceeds, 1),
                    }
                )
    joints.sort(key=lambda j: -j["exceeds_pct"])
    out["blocking"] = joints
    out["text"] = (
        "; ".join(
            f"the {j['joint']} {j['sense']} bound blocks: the best rise needs {j['needed_Nm']:g} N m against a "
            f"limit of {j['limit_Nm']:g} N m ({j['exceeds_pct']:g} % over)"
            for j in joints
        )
        or "relaxing strength alone finds a rise within this person's limits at another optimum: the bound blocks "
        "only in combination (the search's monotonicity assumption may not hold here)"
    )
    return out


def _grid(lo: float, hi: float, step: float) -> list[float]:
    n = int(math.floor((hi - lo) / step + 1e-9))
    vals = [round(lo + k * step, 6) for k in range(n + 1)]
    if vals[-1] < hi - 1e-9:
        vals.append(hi)
    return vals


def _smallest_feasible(
    search: Search, grid: list[float], make: Callable[[float], Scenario], warm: bool
) -> dict[str, Any]:
    """Bisection for the smallest grid value that can rise, feasibility assumed to grow with the value.

    Probes the low end (already feasible: the answer), then the high end (still not: no answer), then halves."""
    lo, hi = 0, len(grid) - 1
    exhausted = False
    uncertain = False
    try:
        first = search.run(grid[lo], make(grid[lo]), role="low end")
        if first.verdict == "can_rise":
            return {"answer": grid[lo], "bracket": [None, grid[lo]], "certain": True, "exhausted": False}
        uncertain |= first.verdict == "not_found_in_budget"
        last = search.run(grid[hi], make(grid[hi]), role="high end")
        if last.verdict != "can_rise":
            return {
                "answer": None,
                "bracket": [grid[hi], None],
                "certain": last.verdict == "proved_infeasible",
                "exhausted": False,
            }
        while hi - lo > 1:
            mid = (lo + hi) // 2
            seed = search.seed_near(grid[mid]) if warm else None
            out = search.run(grid[mid], make(grid[mid]), seed=seed)
            if out.verdict == "can_rise":
                hi = mid
            else:
                uncertain |= out.verdict == "not_found_in_budget"
                lo = mid
    except _OutOfProbes:
        exhausted = True
    ok = search.outcomes.get(grid[hi])
    answer = grid[hi] if ok is not None and ok.verdict == "can_rise" else None
    return {
        "answer": answer,
        "bracket": [grid[lo], grid[hi]],
        "certain": not uncertain and not exhausted,
        "exhausted": exhausted,
    }


def _finish(search: Search, found: dict[str, Any], answer_text: str, **extra: Any) -> dict[str, Any]:
    key = ANSWER_KEYS[search.question]
    out: dict[str, Any] = {
        "question": search.question,
        key: found["answer"],
        "answer_text": answer_text,
        "bracket": found["bracket"],
        "certain": found["certain"],
        "probes_exhausted": found["exhausted"],
        "base_scenario": search.base.canonical(),
        "probes": search.probes,
        "solves": len(search.probes),
        "wall_s": round(time.perf_counter() - search.t0, 3),
    }
    out.update(extra)
    return out


def _answer_outcome(search: Search, value: float | None) -> Outcome | None:
    return None if value is None else search.outcomes.get(value)


def _blocking_scenario(search: Search, found: dict[str, Any], make: Callable[[float], Scenario]) -> Scenario:
    """The scenario just below the answer (the bracket's failing end), or the base when nothing was found."""
    low = found["bracket"][0]
    return make(low) if low is not None else search.base


def lowest_seat(
    base: Scenario,
    evaluate: Evaluate | None = None,
    progress: ProgressFn | None = None,
    max_probes: int = MAX_PROBES,
    with_evidence: bool = True,
    step_pct: float = SEAT_STEP_PCT,
) -> dict[str, Any]:
    """The lowest seat_height_pct (to `step_pct`, the issue's 1 % by default; the slow tests search a coarser grid
    to probe fewer seats near the threshold, the costly ones) from which `base` can rise."""
    evaluate = evaluate or solve_in_process()
    lo, hi = RANGES["seat_height_pct"][:2]
    search = Search("lowest_seat", base, evaluate, progress, max_probes)

    def make(v: float) -> Scenario:
        return base.with_changes(seat_height_pct=v)

    # No warm start along the seat height: it moves the fixed start pose, and fresh solves were faster there
    # (app/study_plan.py FRESH_FIELDS, bench/study_warm.py).
    found = _smallest_feasible(search, _grid(float(lo), float(hi), step_pct), make, warm=False)
    best = _answer_outcome(search, found["answer"])
    if found["answer"] is None:
        text = f"cannot rise from any allowed seat ({lo:g} to {hi:g} % of knee height)"
    elif found["bracket"][0] is None:
        text = f"can rise from the lowest allowed seat, {found['answer']:g} % of knee height"
    else:
        text = f"the lowest seat this person can rise from is {found['answer']:g} % of knee height"
    extra: dict[str, Any] = {}
    if best is not None and best.result is not None:
        extra["strength_used_pct"] = strength_used(best.result)
        extra["answer_scenario_id"] = best.scenario_id
    if with_evidence and found["bracket"][0] is not None:
        extra["evidence"] = evidence(_blocking_scenario(search, found, make), evaluate)
    return _finish(search, found, text, **extra)


def _profile_scaled(base: Scenario, profile: dict[str, Any], scale: float) -> Scenario:
    joints = {}
    for joint, p in profile.items():
        joints[joint] = {
            "points": [[pct, tq * scale] for pct, tq in p["points"]],
            "limit_Nm": p["limit_Nm"],
        }
    return base.with_changes(assist_profile=joints)


def profile_scale_max(profile: dict[str, Any]) -> float:
    """The largest scale that keeps every point within the profile's torque range."""
    from solver.scenario import PROFILE_TORQUE_RANGE_NM

    peak = max(abs(tq) for p in profile.values() for _, tq in p["points"])
    limit = PROFILE_TORQUE_RANGE_NM[1]
    return min(PROFILE_SCALE_MAX, math.floor(100 * limit / peak) / 100) if peak > 0 else PROFILE_SCALE_MAX


def actuator_spec(result: dict[str, Any]) -> dict[str, Any]:
    """The device's peak torque, power and speed per assisted joint at the answer (both legs summed)."""
    assist = result.get("assistance") or {}
    out: dict[str, Any] = {}
    for joint, torque in (assist.get("device_torque_Nm") or {}).items():
        speed = [math.radians(w) for w in result["angular_velocity_deg_s"][joint]]
        power = [tq * w for tq, w in zip(torque, speed, strict=True)]
        out[joint] = {
            "peak_torque_Nm": round(max(abs(t) for t in torque), 2),
            "peak_power_W": round(max(abs(p) for p in power), 2),
            "peak_positive_power_W": round(max(max(power), 0.0), 2),
            "peak_speed_rad_s": round(max(abs(w) for w in speed), 3),
            "peak_speed_deg_s": round(max(abs(w) for w in result["angular_velocity_deg_s"][joint]), 1),
        }
    return out


# About 60 lines, kept whole: one bisection and its answer, read top to bottom like lowest_seat.
def least_assistance(
    base: Scenario,
    joints: str = "knee",
    profile: dict[str, Any] | None = None,
    evaluate: Evaluate | None = None,
    progress: ProgressFn | None = None,
    max_probes: int = MAX_PROBES,
    with_evidence: bool = True,
    step: float | None = None,
) -> dict[str, Any]:
    """The smallest constant share at `joints` ("knee", "hip", "both"; to ASSIST_STEP_PCT), or with `profile`
    ({joint: {points, limit_Nm}}) the smallest scale of its torques (to PROFILE_SCALE_STEP), that lets `base`
    rise; `least_assist_pct` is the share (null for a profile: then `least_profile_scale`). `step` replaces that
    resolution (the slow tests search a coarser grid)."""
    evaluate = evaluate or solve_in_process()
    search = Search("least_assistance", base, evaluate, progress, max_probes)
    plain = base.with_changes(assist_knee_pct=0.0, assist_hip_pct=0.0, assist_profile=None)
    if profile is not None:

        def make(v: float) -> Scenario:
            return plain if v == 0 else _profile_scaled(plain, profile, v)

        grid = _grid(0.0, profile_scale_max(profile), step or PROFILE_SCALE_STEP)
        what = "scale of the given torque profile"
    else:
        names = ASSIST_JOINTS[joints]

        def make(v: float) -> Scenario:
            return plain.with_changes(**{f"assist_{j}_pct": v for j in names})

        grid = _grid(0.0, float(RANGES["assist_knee_pct"][1]), step or ASSIST_STEP_PCT)
        what = f"share at the {' and the '.join(names)}"
    # the low end first: every assisted probe's unassisted twin is this scenario, solved once
    search.unassisted_fails = search.run(grid[0], make(grid[0]), role="low end").verdict != "can_rise"
    found = _smallest_feasible(search, grid, make, warm=True)
    answer = found["answer"]
    if answer is None:
        text = f"no {what} up to {grid[-1]:g} lets this person rise"
    elif answer == 0:
        text = "this person can rise without help"
    elif profile is not None:
        text = f"the least help is the given torque profile scaled by {answer:g}"
    else:
        text = f"the least help is a device supplying {answer:g} % of the torque at the {' and the '.join(names)}"
    extra: dict[str, Any] = {"joints": joints if profile is None else sorted(profile), "kind": "share"}
    if profile is not None:
        extra["kind"] = "profile"
        extra["least_profile_scale"] = answer
        found = dict(found)
        extra["least_assist_pct"] = None
    best = _answer_outcome(search, answer)
    if best is not None and best.result is not None:
        extra["actuator"] = actuator_spec(best.result)
        extra["strength_used_pct"] = strength_used(best.result)
        extra["answer_scenario_id"] = best.scenario_id
    if with_evidence:
        extra["evidence"] = evidence(_blocking_scenario(search, found, make), evaluate)
    out = _finish(search, found, text, **extra)
    if profile is not None:
        out["least_assist_pct"] = None
    return out


# About 70 lines, kept whole: one golden section whose bracket, probes and budget the answer reads at its end;
# split, that state would travel through five arguments.
def best_duration(
    base: Scenario,
    goal: str = "least_effort",
    evaluate: Evaluate | None = None,
    progress: ProgressFn | None = None,
    max_probes: int = MAX_PROBES,
) -> dict[str, Any]:
    """goal "fastest": the shortest duration_s (to DURATION_STEP_S) that can rise (bisection); "least_effort": the
    duration with the least person effort (golden section over the allowed durations, to DURATION_STEP_S)."""
    evaluate = evaluate or solve_in_process()
    lo, hi = (float(x) for x in RANGES["duration_s"][:2])
    # the grid rule (solver.scenario.fewest_nodes): the base's node count resolves durations up to this
    hi = min(hi, math.floor(base.num_nodes * SETTINGS.max_step_s / DURATION_STEP_S + 1e-9) * DURATION_STEP_S)
    search = Search("best_duration", base, evaluate, progress, max_probes)

    def make(v: float) -> Scenario:
        return base.with_changes(duration_s=v)

    if goal == "fastest":
        # The base's own duration first: when it can rise, the fastest lies at or below it (a long rise is not
        # always feasible when a shorter one is: the bisection's high end must be a duration that can rise).
        top = hi
        try:
            if search.run(base.duration_s, base, role="base").verdict == "can_rise":
                top = base.duration_s
        except _OutOfProbes:
            pass
        grid = _grid(lo, top, DURATION_STEP_S)
        found = _smallest_feasible(search, grid, make, warm=True)
        answer = found["answer"]
        text = (
            f"the fastest rise within this person's strength takes {answer:g} s"
            if answer is not None
            else f"no rise within this person's strength at any duration up to {hi:g} s"
        )
        return _finish(search, found, text, goal=goal)
    # Golden section on the effort; a duration that cannot rise counts as infinite effort.
    inv_phi = (math.sqrt(5) - 1) / 2

    def effort(v: float) -> float:
        v = round(round(v / DURATION_STEP_S) * DURATION_STEP_S, 6)
        out = search.run(v, make(v), seed=search.seed_near(v))
        return person_effort(out.result) if out.result is not None else math.inf

    a, b = lo, hi
    exhausted = False
    try:
        c, d = b - inv_phi * (b - a), a + inv_phi * (b - a)
        fc, fd = effort(c), effort(d)
        while b - a > 2 * DURATION_STEP_S:
            if fc <= fd:
                b, d, fd = d, c, fc
                c = b - inv_phi * (b - a)
                fc = effort(c)
            else:
                a, c, fc = c, d, fd
                d = a + inv_phi * (b - a)
                fd = effort(d)
    except _OutOfProbes:
        exhausted = True
    feasible = {v: person_effort(o.result) for v, o in search.outcomes.items() if o.result is not None}
    answer = min(feasible, key=lambda v: feasible[v]) if feasible else None
    uncertain = any(o.verdict == "not_found_in_budget" for o in search.outcomes.values())
    found = {
        "answer": answer,
        "bracket": [round(a, 3), round(b, 3)],
        "certain": not uncertain and not exhausted,
        "exhausted": exhausted,
    }
    text = (
        f"the least effortful rise takes {answer:g} s (person effort {feasible[answer]:.0f} N^2 m^2 s)"
        if answer is not None
        else "no rise within this person's strength at the durations tried"
    )
    return _finish(search, found, text, goal=goal)

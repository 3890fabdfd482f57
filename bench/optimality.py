"""Is the reported optimum the best found? python -m bench.optimality [--random N] [--seed S] [--holds a,b,...] [--no-paper]

For each scenario (the 9 distinct paper scenarios, then N random valid ones from a fixed seed), the service's
strategy (solver.api.solve) is compared with a dense scan: one start per hold of the thighs on the seat (default
12, from 5 to 60 % of the movement), each solved on the target grid itself through the contact continuation with
the whole retry ladder, independently of the strategy's coarse grid and basin selection. Prints, per scenario, the
reported J, the scan's best J and the hold that found it, and at the end how often the scan found a J lower than
the reported one by more than 0.1 % (target: never). A benchmark, not a test: it takes minutes.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from app.presets import EXPERIMENTS
from solver import guess
from solver.api import solve
from solver.exceptions import SolveFailed
from solver.scenario import RANGES, Scenario
from solver.strategy import search

WORSE_BY = 0.001  # the scan "beats" the strategy when its J is lower by more than 0.1 %
DEFAULT_HOLDS = tuple(range(5, 61, 5))  # 12 holds, % of the movement


def paper_scenarios() -> list[dict[str, Any]]:
    seen: dict[str, dict[str, Any]] = {}
    for _, field, values, _ in EXPERIMENTS.values():
        for v in values:
            sc = Scenario(**{field: v})
            seen.setdefault(sc.canonical_json(), {field: v})
    return list(seen.values())


def random_scenarios(count: int, seed: int) -> list[dict[str, Any]]:
    """Valid scenarios across the ranges (fixed seed): a quarter on the paper variant, half on de Leva bodies."""
    rng = np.random.default_rng(seed)

    def uniform(name: str) -> float:
        lo, hi, _, _ = RANGES[name]
        return float(rng.uniform(lo, hi))

    out = []
    for _ in range(count):
        fields: dict[str, Any] = {
            "duration_s": round(uniform("duration_s"), 2),
            "seat_height_pct": round(uniform("seat_height_pct"), 1),
            "knee_effort_weight": round(float(np.exp(rng.uniform(0, np.log(20)))), 2),
            "trunk_flexion_deg": round(uniform("trunk_flexion_deg") / 2, 1),
            "shank_angle_deg": round(uniform("shank_angle_deg"), 1),
            "model_variant": "paper" if rng.random() < 0.25 else "physical",
        }
        if rng.random() < 0.5:
            fields["body_mass_kg"] = round(float(rng.uniform(50, 100)), 1)
            fields["body_height_m"] = round(float(rng.uniform(1.55, 1.95)), 3)
        out.append(fields)
    return out


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{value:.0f}"


def scan(scenario: Scenario, holds: tuple[int, ...]) -> tuple[float, str, int]:
    """(lowest J, the hold that found it, how many holds converged) of the dense scan on the target grid."""
    best, best_name, converged = float("inf"), "", 0
    for pct in holds:
        start = guess.start_named(pct)
        try:
            raw = search(scenario, None, time.perf_counter() + 300, table={start.name: start})
        except SolveFailed:
            continue
        converged += 1
        if raw.chosen.objective < best:
            best, best_name = raw.chosen.objective, start.name
    return best, best_name, converged


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--random", type=int, default=20, help="random valid scenarios (default 20)")
    parser.add_argument("--seed", type=int, default=11, help="their seed (default 11)")
    parser.add_argument(
        "--holds", default=",".join(map(str, DEFAULT_HOLDS)), help="scan holds, %% of the movement"
    )
    parser.add_argument(
        "--no-paper", action="store_true", help="leave out the 9 paper scenarios (a held-out random set alone)"
    )
    args = parser.parse_args(argv)
    holds = tuple(int(h) for h in args.holds.split(","))
    cases = [("paper", f) for f in ([] if args.no_paper else paper_scenarios())] + [
        ("random", f) for f in random_scenarios(args.random, args.seed)
    ]
    solve(Scenario())  # build and load the solvers first
    beaten, failed, rows, cpu = 0, 0, [], 0.0
    print(
        "| set | scenario | reported J | reported seat-off % | scan best J | by hold | scan - reported | time s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for kind, fields in cases:
        sc = Scenario(**fields)
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            result = solve(sc).to_dict()
        except SolveFailed as exc:
            failed += 1
            print(f"| {kind} | {fields} | failed: {exc.kind} | | | | | |", flush=True)
            continue
        wall = time.perf_counter() - t0
        cpu += time.process_time() - c0
        reported = result["solver"]["objective"]
        best, name, _ = scan(sc, holds)
        gap = (best - reported) / reported
        beaten += gap < -WORSE_BY
        rows.append(gap)
        shown = ", ".join(f"{k}={v}" for k, v in fields.items())
        print(
            f"| {kind} | {shown} | {reported:.1f} | {_pct(result['phases']['seat_off']['pct'])} | {best:.1f} | {name} | "
            f"{100 * gap:+.2f} % | {wall:.2f} |",
            flush=True,
        )
    print()
    print(
        f"The scan of {len(holds)} holds found a J lower than the reported one by more than {100 * WORSE_BY:g} % in "
        f"{beaten} of {len(rows)} solved scenarios (target: never); {failed} reported solves failed. "
        f"Median gap {100 * float(np.median(rows)):+.2f} %, lowest {100 * min(rows):+.2f} %. "
        f"The strategy's solves took {cpu:.1f} CPU s in all ({', '.join(guess.STARTS)})."
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

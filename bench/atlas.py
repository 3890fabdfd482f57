"""The atlas path against the cold strategy and the dense search, side by side in one run:
python -m bench.atlas [--random N] [--one-field M] [--seed S] [--repeats R]

For the 9 distinct paper scenarios of the physical variant, the same on the paper variant, N random valid
scenarios (bench/optimality.py's generator, fixed seed) and M one-field changes of the default (a random axis
of solver.atlas.AXES at a random value of its range, either variant, bodies within the atlas' body-mass index:
what a form user or a one-field study asks), at 100 nodes in one warm process: the service's solve
(the atlas path, solver.api.solve), the cold strategy (six starts, `starts=` the scan's own) and the dense search
(`dense=True`, what the atlas stores). Prints per scenario the time, IPOPT iterations, J and path, then the
median, p95 and max time of the atlas path, how often its J is more than 0.1 % above the dense search's (target:
never) or lower, and the ratio of times and iterations against the cold strategy. Then the default scenario's warm
median and fresh-process time, and t(400)/t(100). A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from typing import Any

import numpy as np

from bench.optimality import paper_scenarios, random_scenarios
from solver import atlas
from solver.api import solve
from solver.exceptions import SolveFailed
from solver.guess import STARTS
from solver.scenario import Scenario
from solver.solve import solve_raw

WORSE_BY = 0.001


def timed(fn: Any) -> tuple[float, Any]:
    t0 = time.perf_counter()
    try:
        out = fn()
    except SolveFailed:
        out = None
    return time.perf_counter() - t0, out


def iterations(raw: Any) -> int:
    """Every IPOPT iteration of the solve: its starts' and, from a far atlas point, its walk's."""
    return sum(run.iterations for run in [*raw.walk, *raw.starts])


def row(fields: dict[str, Any]) -> dict[str, Any]:
    sc = Scenario(**fields)
    t_atlas, sol = timed(lambda: solve(sc))
    t_cold, cold = timed(lambda: solve_raw(sc, starts=list(STARTS)))
    t_dense, dense = timed(lambda: solve_raw(sc, dense=True))
    return {
        "fields": fields,
        "t_atlas": t_atlas,
        "t_cold": t_cold,
        "t_dense": t_dense,
        "J_atlas": sol.raw.chosen.objective if sol else None,
        "J_cold": cold.chosen.objective if cold else None,
        "J_dense": dense.chosen.objective if dense else None,
        "it_atlas": iterations(sol.raw) if sol else 0,
        "it_cold": iterations(cold) if cold else 0,
        "path": sol.raw.path if sol else "failed",
    }


def one_field_scenarios(count: int, seed: int) -> list[dict[str, Any]]:
    rng = np.random.default_rng(seed)
    out: list[dict[str, Any]] = []
    while len(out) < count:
        axis = atlas.AXES[int(rng.integers(len(atlas.AXES)))]
        one = atlas.one_axis_fields(axis.field, round(axis.from_unit(float(rng.uniform())), 3))
        if one is None:
            continue
        fields: dict[str, Any] = dict(one)
        fields["model_variant"] = "paper" if rng.random() < 0.25 else "physical"
        out.append(fields)
    return out


def percentile(values: list[float], q: float) -> float:
    s = sorted(values)
    return s[min(len(s) - 1, round(q * (len(s) - 1)))]


def default_figures(repeats: int) -> tuple[float, float, float]:
    sc = Scenario()
    solve(sc)  # warm this process
    warm = statistics.median(timed(lambda: solve(sc))[0] for _ in range(repeats))
    code = "import time; t=time.perf_counter(); from solver.api import solve; from solver.scenario import Scenario; " \
           "solve(Scenario()); print(time.perf_counter()-t)"
    fresh = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
    t100 = statistics.median(timed(lambda: solve(Scenario(num_nodes=100)))[0] for _ in range(repeats))
    solve(Scenario(num_nodes=400))
    t400 = statistics.median(timed(lambda: solve(Scenario(num_nodes=400)))[0] for _ in range(repeats))
    return warm, fresh, t400 / t100


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--random", type=int, default=50)
    ap.add_argument("--one-field", type=int, default=0)
    ap.add_argument("--seed", type=int, default=15)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    solve(Scenario())
    paper = paper_scenarios()
    sets = [("paper", p) for p in paper] + [("paper-variant", dict(p, model_variant="paper")) for p in paper]
    sets += [("random", f) for f in random_scenarios(args.random, args.seed)]
    sets += [("one-field", f) for f in one_field_scenarios(args.one_field, args.seed)]
    rows = []
    print("| set | scenario | path | atlas s | cold s | atlas its | cold its | J atlas | J dense | atlas - dense |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, fields in sets:
        r = row(fields)
        r["set"] = name
        rows.append(r)
        gap = (r["J_atlas"] - r["J_dense"]) / r["J_dense"] * 100 if r["J_atlas"] and r["J_dense"] else float("nan")
        print(f"| {name} | {json.dumps(fields)[1:-1]} | {r['path']} | {r['t_atlas']:.2f} | {r['t_cold']:.2f} | "
              f"{r['it_atlas']} | {r['it_cold']} | {r['J_atlas'] or float('nan'):.1f} | "
              f"{r['J_dense'] or float('nan'):.1f} | {gap:+.2f} % |", flush=True)
    solved = [r for r in rows if r["J_atlas"] and r["J_dense"]]
    rand = [r for r in solved if r["set"] == "random"]
    above = [r for r in solved if r["J_atlas"] > r["J_dense"] * (1 + WORSE_BY)]
    below = [r for r in solved if r["J_atlas"] < r["J_dense"] * (1 - WORSE_BY)]
    t_rand = [r["t_atlas"] for r in rand] or [float("nan")]
    t_paper = [r["t_atlas"] for r in solved if r["set"].startswith("paper")] or [float("nan")]
    t_one = [r["t_atlas"] for r in solved if r["set"] == "one-field"] or [float("nan")]
    print(f"\n{len(solved)} of {len(rows)} solved by both; paths: "
          + ", ".join(f"{p} {sum(r['path'] == p for r in rows)}" for p in sorted({r['path'] for r in rows})))
    print(f"random ({len(rand)}): median {statistics.median(t_rand):.3f} s, p95 {percentile(t_rand, 0.95):.3f} s, "
          f"max {max(t_rand):.3f} s; paper scenarios (both variants): max {max(t_paper):.3f} s")
    print(f"one-field changes ({len(t_one) if args.one_field else 0}): median {statistics.median(t_one):.3f} s, "
          f"p95 {percentile(t_one, 0.95):.3f} s, max {max(t_one):.3f} s")
    print(f"J more than 0.1 % above the dense search: {len(above)} of {len(solved)}; more than 0.1 % below: "
          f"{len(below)}")
    ta, tc = sum(r["t_atlas"] for r in solved), sum(r["t_cold"] for r in solved)
    ia, ic = sum(r["it_atlas"] for r in solved), sum(r["it_cold"] for r in solved)
    print(f"against the cold strategy: time {ta:.1f} s vs {tc:.1f} s (x{tc / ta:.2f} faster), iterations {ia} vs "
          f"{ic} (x{ic / ia:.2f} fewer)")
    warm, fresh, ratio = default_figures(args.repeats)
    print(f"default scenario, 100 nodes: warm median {warm:.3f} s, fresh process {fresh:.3f} s; t(400)/t(100) "
          f"{ratio:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

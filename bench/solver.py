"""Solver benchmark: per node count, the first solve in a fresh process and repeated solves in a warm one.

    python bench/solver.py              # node counts 50 100 200 400, then the paper's experiment set
    python bench/solver.py --nodes 100 --repeats 5 --no-paper

Every figure of one run is measured side by side on this machine; ratios are printed against 100 nodes.
A fresh process is a subprocess (the compiled NLP cached on disk, as after a worker's first start).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

# This file is named solver.py: keep its folder off the path so that `solver` is the package.
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]
sys.path.insert(0, ROOT)

# The 9 distinct scenarios of the paper's four experiments, on the default (physical) model and on the paper variant.
PAPER_FIELDS = (
    [{"duration_s": d} for d in (1.0, 1.3, 1.8, 2.3)]
    + [{"knee_effort_weight": w} for w in (5.0, 20.0)]
    + [{"seat_height_pct": h} for h in (80.0, 120.0)]
    + [{"trunk_flexion_deg": 30.0}]
)
PAPER = PAPER_FIELDS + [dict(f, model_variant="paper") for f in PAPER_FIELDS]


def _one(fields: dict) -> dict:
    from solver.api import solve
    from solver.scenario import Scenario

    t0 = time.perf_counter()
    sol = solve(Scenario(**fields))
    wall = time.perf_counter() - t0
    stages = sol.raw.starts
    iters = sum(st.iterations for run in stages for st in run.stages)
    return {"wall_s": wall, "iterations": iters, "objective": sol.raw.chosen.objective}


def fresh(nodes: int, cache_dir: str | None = None) -> dict:
    """Import, prepare and solve in a new interpreter; reports its own phases.

    With cache_dir set to an empty folder this is the very first solve on a new machine (code generated and
    compiled for every grid the solve uses)."""
    code = (
        "import time, json; t0 = time.perf_counter();"
        "from solver.solve import prepare;"
        f"prepare({nodes}); t1 = time.perf_counter();"
        "import bench.solver as b;"
        f"r = b._one({{'num_nodes': {nodes}}}); t2 = time.perf_counter();"
        "print(json.dumps({'import_prepare_s': t1 - t0, 'solve_s': r['wall_s'], 'total_s': t2 - t0}))"
    )
    env = dict(os.environ, **({"STS_CACHE_DIR": cache_dir} if cache_dir else {}))
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT, env=env
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def evaluation_share(nodes: int) -> float:
    """Share of IPOPT's wall time spent in function evaluations, on one cold stage of the default scenario."""
    from solver.conditions import conditions_for
    from solver.scenario import Scenario
    from solver.settings import SETTINGS
    from solver.solve import bounds, initial, prepare

    prep = prepare(nodes)
    cond = conditions_for(Scenario(num_nodes=nodes), SETTINGS.contact_width_m)
    lbx, ubx, lbg, ubg = bounds(cond, prep.problem)
    t0 = time.perf_counter()
    prep.instances["cold"](
        x0=initial(cond, prep.problem, SETTINGS.hold_shares[0]),
        p=cond.nlp_params(SETTINGS.contact_width_m),
        lbx=lbx,
        ubx=ubx,
        lbg=lbg,
        ubg=ubg,
    )
    total = time.perf_counter() - t0
    stats = prep.instances["cold"].stats()
    evals = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp_"))
    return evals / total


def breakdown(fields: dict) -> str:
    """Where one solve's time goes: per start and grid, its iterations, wall time and outcome."""
    from solver.scenario import Scenario
    from solver.solve import solve_raw

    raw = solve_raw(Scenario(**fields))
    lines, total = [], 0.0
    for run in raw.starts:
        wall = sum(st.wall_s for st in run.stages)
        total += wall
        outcome = "chosen" if run is raw.chosen else ("converged" if run.success else run.stages[-1].status)
        lines.append(
            f"  {run.name:<12} {run.num_nodes:>4} nodes {run.iterations:>4} iterations {wall:6.3f} s  {outcome}"
        )
    head = f"where the time goes, {json.dumps(fields)}: {raw.wall_s:.2f} s in all, {total:.2f} s inside IPOPT"
    return "\n".join([head, *lines])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", type=int, nargs="*", default=[50, 100, 200, 400])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-paper", action="store_true")
    args = ap.parse_args()
    from solver.solve import prepare

    rows = []
    for n in args.nodes:
        t0 = time.perf_counter()
        prepare(n)
        build = time.perf_counter() - t0
        first = fresh(n)
        warm = [_one({"num_nodes": n}) for _ in range(args.repeats)]
        rows.append(
            {
                "nodes": n,
                "build_or_load_s": build,
                "fresh_total_s": first["total_s"],
                "fresh_solve_s": first["solve_s"],
                "warm_median_s": statistics.median(r["wall_s"] for r in warm),
                "iterations": warm[0]["iterations"],
                "eval_share": evaluation_share(n),
                "objective": warm[0]["objective"],
            }
        )
    base = next((r for r in rows if r["nodes"] == 100), rows[0])
    print(
        f"{'nodes':>5} {'build/load s':>12} {'fresh total s':>13} {'fresh solve s':>13} "
        f"{'warm median s':>13} "
        f"{'x vs 100':>8} {'IPOPT iters':>11} {'eval share':>10} {'objective':>10}"
    )
    for r in rows:
        print(
            f"{r['nodes']:>5} {r['build_or_load_s']:>12.3f} {r['fresh_total_s']:>13.2f} "
            f"{r['fresh_solve_s']:>13.2f} "
            f"{r['warm_median_s']:>13.2f} {r['warm_median_s'] / base['warm_median_s']:>8.2f} "
            f"{r['iterations']:>11} "
            f"{100 * r['eval_share']:>9.0f}% {r['objective']:>10.1f}"
        )
    import tempfile

    with tempfile.TemporaryDirectory() as empty:
        first_ever = fresh(100, cache_dir=empty)
    print(
        f"very first solve on a new machine (empty cache), 100 nodes: {first_ever['total_s']:.1f} s "
        f"(of which prepare incl. code generation and gcc {first_ever['import_prepare_s']:.1f} s)"
    )
    print(breakdown({}))
    print(breakdown({"duration_s": 1.0}))
    if not args.no_paper:
        t0 = time.perf_counter()
        results = [(f, _one(dict(f, num_nodes=100))) for f in PAPER]
        total = time.perf_counter() - t0
        print(f"paper experiment set, {len(PAPER)} distinct scenarios at 100 nodes: {total:.1f} s end to end")
        worst = max(results, key=lambda fr: fr[1]["wall_s"])
        print(f"  slowest: {json.dumps(worst[0])} {worst[1]['wall_s']:.2f} s")
        for f, r in results:
            print(
                f"  {json.dumps(f):<58} {r['wall_s']:6.2f} s  {r['iterations']:5d} iterations  "
                f"J {r['objective']:.1f}"
            )


if __name__ == "__main__":
    main()

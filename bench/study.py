"""A 20-point study through the real service on 2 workers (issue 15's target: <= 10 s), with and without warm
starts, side by side in one run:

    python bench/study.py                  # three 20-point studies at 100 nodes, 2 workers (about 3 min)
    python bench/study.py --workers 1 --repeats 1 --only "duration_s x20"

Each study is posted on an emptied Redis (nothing cached: every point is solved), and its time runs from the POST
to the study's `finished`. The studies: the duration over its whole range (20 values, 0.8-4 s), a 4 x 5 grid of
knee effort weight by duration, and the seat height over its range (20 values; the seat is a fresh-solve field,
so every point takes its own path). Per study: the median wall time over --repeats, IPOPT iterations over all
points (`solver.iterations_total`), and how the points' coarse grids were started (strategy.path: "atlas", "cold",
"neighbour", ...). "warm_start": false is the same study of independent solves.
"""

from __future__ import annotations

import argparse
import collections
import os
import statistics
import sys
from typing import Any

import httpx
import redis

# Run as a script, bench/ comes first on sys.path, where bench/solver.py would shadow the solver package.
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != os.path.join(ROOT, "bench")]
sys.path.insert(0, ROOT)

from bench.stack import run_study, service  # noqa: E402

TARGET_S = 10.0
STUDIES: dict[str, list[dict[str, Any]]] = {
    "duration_s x20": [{"field": "duration_s", "start": 0.8, "stop": 4.0, "num": 20}],
    "knee_effort_weight x4 by duration_s x5": [
        {"field": "knee_effort_weight", "values": [1.0, 3.0, 10.0, 30.0]},
        {"field": "duration_s", "values": [1.0, 1.4, 1.8, 2.3, 3.0]},
    ],
    "seat_height_pct x20": [{"field": "seat_height_pct", "start": 65.0, "stop": 140.0, "num": 20}],
}


def figures(c: httpx.Client, study: dict[str, Any]) -> tuple[int, collections.Counter[str], int]:
    """(IPOPT iterations over all points, paths taken, failed points) of a finished study."""
    iterations, paths, failed = 0, collections.Counter[str](), 0
    for pt in study["points"]:
        solve = c.get(f"/api/v1/solves/{pt['solve_id']}").json()
        if solve["status"] != "finished":
            failed += 1
            continue
        iterations += solve["result"]["solver"]["iterations_total"]
        paths[solve["result"]["solver"]["strategy"]["path"]] += 1
    return iterations, paths, failed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--nodes", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--only", choices=list(STUDIES), help="this study alone")
    args = ap.parse_args()
    with service(args.workers) as (base, redis_url), httpx.Client(base_url=base, timeout=30) as c:
        db = redis.Redis.from_url(redis_url)
        print(f"{args.nodes} nodes, {args.workers} worker(s), median of {args.repeats}; target <= {TARGET_S:g} s")
        print(f"{'study':<40}{'warm s':>8}{'iters':>7}{'indep. s':>10}{'iters':>7}{'x':>6}  paths (warm-started)")
        for name, sweep in STUDIES.items():
            if args.only and name != args.only:
                continue
            row = {}
            for warm in (True, False):
                walls, study = [], {}
                for _ in range(args.repeats):
                    db.flushdb()  # nothing cached: every point is solved
                    body = {"base": {"num_nodes": args.nodes}, "sweep": sweep, "warm_start": warm}
                    wall, study = run_study(c, body, poll_s=0.02)
                    walls.append(wall)
                iterations, paths, failed = figures(c, study)
                row[warm] = (statistics.median(walls), iterations, paths, failed, len(study["points"]))
            (w_s, w_it, w_paths, w_failed, count), (i_s, i_it, _, i_failed, _) = row[True], row[False]
            shown = ", ".join(f"{p} {k}" for p, k in sorted(w_paths.items()))
            fails = f"; failed points {w_failed} / {i_failed}" if w_failed or i_failed else ""
            head = f"{name} ({count})"
            print(f"{head:<40}{w_s:>8.2f}{w_it:>7}{i_s:>10.2f}{i_it:>7}{i_s / w_s:>6.2f}  {shown}{fails}")


if __name__ == "__main__":
    main()

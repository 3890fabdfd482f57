"""Studies with and without warm starts, through the real service, side by side in one run.

    python bench/study_warm.py                 # four 5-point sweeps at 100 nodes, one worker (about 2 min)
    python bench/study_warm.py --workers 2 --nodes 50
    python bench/study_warm.py --more          # knee strength, body mass and height, knee assistance share

For each sweep the same study is posted twice, without warm starts (`"warm_start": false`: independent solves)
and with them (the default: chained outward from the middle point), on an emptied Redis each time so that nothing
is cached. Figures: wall time from POST to finished, IPOPT iterations over all points (every iteration, an
abandoned warm start's too: the worker counts them as `solver.iterations_total`), how many seeded points kept
their warm start, and how far the seeded points' objectives lie from the independent ones.
"""

from __future__ import annotations

import argparse
import os
import sys

import httpx
import redis

# Run as a script, bench/ comes first on sys.path, where bench/solver.py would shadow the solver package.
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != os.path.join(ROOT, "bench")]
sys.path.insert(0, ROOT)

from bench.stack import run_study, service  # noqa: E402

SWEEPS = {
    "duration_s": [1.0, 1.3, 1.8, 2.3, 3.0],
    "knee_effort_weight": [1.0, 5.0, 10.0, 20.0, 40.0],
    "trunk_flexion_deg": [0.0, 10.0, 20.0, 30.0, 40.0],
    "seat_height_pct": [70.0, 85.0, 100.0, 115.0, 130.0],
}
MORE_SWEEPS = {
    "knee_strength_pct": [40.0, 55.0, 70.0, 85.0, 100.0],
    "body_mass_kg": [50.0, 65.0, 80.0, 95.0, 110.0],
    "body_height_m": [1.5, 1.6, 1.7, 1.8, 1.9],
    "assist_knee_pct": [0.0, 15.0, 30.0, 45.0, 60.0],
}


def results(c: httpx.Client, study: dict, field: str) -> dict[float, dict]:
    out = {}
    for pt in study["points"]:
        out[pt["values"][field]] = c.get(f"/api/v1/solves/{pt['solve_id']}").json()["result"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", type=int, default=100)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--more", action="store_true", help="the other sweepable fields instead (about 2 min)")
    args = ap.parse_args()
    sweeps = MORE_SWEEPS if args.more else SWEEPS
    with service(args.workers) as (base, redis_url), httpx.Client(base_url=base, timeout=30) as c:
        db = redis.Redis.from_url(redis_url)
        print(f"{args.nodes} nodes, {args.workers} worker(s)")
        print(
            f"{'sweep':<20}{'independent s':>14}{'iters':>7}{'warm s':>9}{'iters':>7}{'kept':>6}"
            f"{'time x':>8}{'iters x':>8}{'dJ % (min..max)':>18}"
        )
        tot = {"cold_s": 0.0, "warm_s": 0.0, "cold_it": 0, "warm_it": 0}
        for field, values in sweeps.items():
            body = {"base": {"num_nodes": args.nodes}, "sweep": [{"field": field, "values": values}]}
            figures = {}
            for warm in (False, True):
                db.flushdb()  # nothing cached: both studies solve every point
                wall, study = run_study(c, {**body, "warm_start": warm})
                assert study["status"] == "finished", study["points"]
                res = results(c, study, field)
                figures[warm] = (wall, res, study)
            cold_s, cold_res, _ = figures[False]
            warm_s, warm_res, warm_study = figures[True]
            cold_it = sum(r["solver"]["iterations_total"] for r in cold_res.values())
            warm_it = sum(r["solver"]["iterations_total"] for r in warm_res.values())
            seeded = [p for p in warm_study["summary"]["points"] if p["warm_started"] is not None]
            kept = sum(bool(p["warm_started"]) for p in seeded)
            dj = [
                100 * (warm_res[v]["solver"]["objective"] / cold_res[v]["solver"]["objective"] - 1)
                for v in values
                if warm_res[v]["warm_start"] is not None
            ]
            print(
                f"{field:<20}{cold_s:>14.2f}{cold_it:>7}{warm_s:>9.2f}{warm_it:>7}{kept:>3}/{len(seeded)}"
                f"{cold_s / warm_s:>8.2f}{cold_it / warm_it:>8.2f}"
                + (f"{min(dj):>+9.2f}..{max(dj):+.2f}" if dj else "   (fresh solves: FRESH_FIELDS)")
            )
            tot["cold_s"] += cold_s
            tot["warm_s"] += warm_s
            tot["cold_it"] += cold_it
            tot["warm_it"] += warm_it
        print(
            f"all sweeps: independent {tot['cold_s']:.1f} s / {tot['cold_it']} iterations; warm-started "
            f"{tot['warm_s']:.1f} s / {tot['warm_it']} iterations (time x{tot['cold_s'] / tot['warm_s']:.2f}, "
            f"iterations x{tot['cold_it'] / tot['warm_it']:.2f})"
        )


if __name__ == "__main__":
    main()

"""Warm starts from a neighbouring scenario's optimum, as a study would use them, against the full strategy.

    python bench/warm_start.py            # seat heights 70-130 % and durations 1.0-2.3 s at 100 nodes

Each point is solved twice side by side in this process: with the full strategy (multi-start, refinement), and
warm-started (primal and dual) from the previous point's optimum in the sweep's order. Prints iterations, time
and objective of both, and their ratios.
"""

from __future__ import annotations

import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

SWEEPS = {
    "seat_height_pct": [70.0, 85.0, 100.0, 115.0, 130.0],
    "duration_s": [1.0, 1.3, 1.8, 2.3],
    "knee_effort_weight": [1.0, 5.0, 20.0],
}


def main() -> None:
    from solver.api import WarmSeed, prepare, solve
    from solver.scenario import Scenario

    prepare(100)
    solve(Scenario())
    total = {"plain_s": 0.0, "seeded_s": 0.0, "plain_it": 0, "seeded_it": 0}
    print(
        f"{'point':<28}{'full s':>8}{'iters':>7}{'J':>10}   {'seeded s':>9}{'iters':>7}{'J':>10}  {'dJ %':>6}"
    )
    for field, values in SWEEPS.items():
        seed = None
        for v in values:
            sc = Scenario(**{field: v})
            t0 = time.perf_counter()
            plain = solve(sc)
            t1 = time.perf_counter()
            seeded = solve(sc, seed=seed) if seed is not None else plain
            t2 = time.perf_counter()
            it_p = sum(st.iterations for r in plain.raw.starts for st in r.stages)
            it_s = (
                sum(st.iterations for r in seeded.raw.starts for st in r.stages) if seed is not None else it_p
            )
            j_p, j_s = plain.raw.chosen.objective, seeded.raw.chosen.objective
            ts = (t2 - t1) if seed is not None else (t1 - t0)
            total["plain_s"] += t1 - t0
            total["seeded_s"] += ts
            total["plain_it"] += it_p
            total["seeded_it"] += it_s
            print(
                f"{field + ' = ' + format(v, 'g'):<28}{t1 - t0:>8.2f}{it_p:>7}{j_p:>10.1f}   {ts:>9.2f}{it_s:>7}"
                f"{j_s:>10.1f}  {100 * (j_s - j_p) / j_p:>+6.2f}"
            )
            seed = WarmSeed.of(seeded.raw)
    print(
        f"all points: full strategy {total['plain_s']:.1f} s / {total['plain_it']} iterations; warm-started "
        f"{total['seeded_s']:.1f} s / {total['seeded_it']} iterations "
        f"(x{total['plain_s'] / total['seeded_s']:.1f} time, x{total['plain_it'] / total['seeded_it']:.1f} iterations)"
    )


if __name__ == "__main__":
    main()

"""python -m bench.model3 [--random N] [--seed S] [--dense K] [--base REF] [--repeats R]

Model 3.0 (the two-phase transcription, solver/phased.py) side by side with model 2.0 as main had it before (REF,
default 6575f62: the uniform grid, seat-off a node, the atlas and its search), in one run on this machine: the
paper's 9 distinct scenarios and N random valid ones (bench/scenarios.py, fixed seed, each with a random knee
strength and node count). Model 2.0 runs in a subprocess on a git worktree of REF; both are warm (every grid
compiled and loaded, one solve done) before the clock starts, and they alternate scenario by scenario.

Per scenario and model: the solve's time and IPOPT iterations; the seat: the largest seat force after the reported
seat-off (% BW), the reported seat-off against the end of the last interval with a seat force above 1 % BW, the
largest seat force (BW). With --dense K, model 3.0's answer on the first K scenarios against a dense search: the
two-phase NLP solved on the target grid alone from 12 seat-off starts (5 to 60 %); more than 0.1 % lower = missed.
The default scenario warm (median of R) and t(400)/t(100) for both models close the run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from bench.scenarios import paper_scenarios, random_scenarios

ROOT = Path(__file__).resolve().parent.parent
CONTACT_SHARE_OF_BW = 0.01  # seat contact: the seat force above 1 % of body weight (model.md's seat-off)
DENSE_HOLDS = tuple(h / 100 for h in range(5, 61, 5))
MISSED_BY = 0.001
NODE_CHOICES = (50, 100, 150, 200)

# Runs in either model's tree: one scenario per line in (JSON), one answer per line out.
PROBE = r"""
import json, sys, time
import numpy as np
from solver.api import solve
from solver.exceptions import SolveFailed
from solver.scenario import Scenario

def measure(fields):
    t0 = time.perf_counter()
    try:
        sc = Scenario(**fields)
        sol = solve(sc)
    except (SolveFailed, ValueError) as e:
        return {"ok": False, "t": time.perf_counter() - t0, "why": str(e)}
    t = time.perf_counter() - t0
    bw = sol.weight_N
    fy = sol.seat_mid[:, 1]
    reported = sol.phases().seat_off.pct
    ends = 100 * sol.time_s[1:] / sc.duration_s
    after = fy[ends > reported + 1e-9] if reported is not None else fy
    contact = np.nonzero(fy > 0.01 * bw)[0]
    runs = [*getattr(sol.raw, "walk", []), *sol.raw.starts]
    return {
        "ok": True, "t": t, "J": sol.raw.chosen.objective, "it": sum(r.iterations for r in runs),
        "seat_off": reported, "last_contact": float(ends[contact[-1]]) if contact.size else 0.0,
        "after_pct_bw": 100 * float(after.max(initial=0.0)) / bw, "max_bw": float(fy.max()) / bw,
    }

for line in sys.stdin:
    msg = json.loads(line)
    if msg.get("warm"):
        for n in msg["warm"]:
            solve(Scenario(num_nodes=n))
        print(json.dumps({"ok": True}), flush=True)
    else:
        print(json.dumps(measure(msg["fields"])), flush=True)
"""


class Model:
    """One model's probe process, fed one scenario at a time."""

    def __init__(self, tree: Path) -> None:
        env = dict(os.environ, PYTHONPATH=str(tree))
        self.proc = subprocess.Popen(
            [sys.executable, "-c", PROBE],
            cwd=tree,
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )

    def ask(self, msg: dict[str, Any]) -> dict[str, Any]:
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write(json.dumps(msg) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait(timeout=60)


def scenario_set(count: int, seed: int) -> list[dict[str, Any]]:
    rng = np.random.default_rng(seed + 1)
    out = [dict(f) for f in paper_scenarios()]
    for fields in random_scenarios(count, seed):
        fields["knee_strength_pct"] = round(float(rng.uniform(30, 100)), 1)
        fields["num_nodes"] = int(rng.choice(NODE_CHOICES))
        out.append(fields)
    return out


def dense_best(fields: dict[str, Any]) -> float | None:
    from solver.exceptions import SolveFailed
    from solver.scenario import Scenario
    from solver.solve import solve_raw

    best = None
    for hold in DENSE_HOLDS:
        try:
            raw = solve_raw(Scenario(**fields), holds=(hold,), direct=True)
        except SolveFailed:
            continue
        best = raw.chosen.objective if best is None else min(best, raw.chosen.objective)
    return best


def summary(name: str, rows: list[dict[str, Any]]) -> None:
    ok = [r for r in rows if r["ok"]]
    times = [r["t"] for r in ok]
    print(
        f"{name}: {len(ok)}/{len(rows)} solved; time median {statistics.median(times):.3f} s, "
        f"p95 {np.quantile(times, 0.95):.3f} s, max {max(times):.3f} s; iterations median "
        f"{statistics.median([r['it'] for r in ok]):.0f}"
    )
    after = [r["after_pct_bw"] for r in ok]
    late = [r for r in ok if r["seat_off"] is not None and r["last_contact"] > r["seat_off"] + 0.5]
    print(
        f"  seat force after the reported seat-off: max {max(after):.2f} % BW, {sum(a > 1 for a in after)} of "
        f"{len(ok)} above 1 % BW; last contact later than the reported seat-off (by > 0.5 %): {len(late)}; "
        f"largest seat force {max(r['max_bw'] for r in ok):.2f} BW, {sum(r['max_bw'] > 1.0 for r in ok)} above 1 BW"
    )


def timing(model: Model, repeats: int) -> tuple[float, float]:
    """(default warm median, t(400)/t(100)) of one model, from its own probe."""
    default = statistics.median(model.ask({"fields": {}})["t"] for _ in range(repeats))
    t100 = statistics.median(model.ask({"fields": {"num_nodes": 100}})["t"] for _ in range(repeats))
    t400 = statistics.median(model.ask({"fields": {"num_nodes": 400}})["t"] for _ in range(repeats))
    return default, t400 / t100


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--random", type=int, default=50)
    ap.add_argument("--seed", type=int, default=20261221)
    ap.add_argument("--dense", type=int, default=0, help="dense check on the first K scenarios (model 3.0)")
    ap.add_argument("--base", default="6575f62", help="the commit whose model 2.0 runs beside model 3.0")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    specs = scenario_set(args.random, args.seed)
    nodes = sorted({f.get("num_nodes", 100) for f in specs} | {30, 50, 400})
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "model2"
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(base), args.base],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
        try:
            old, new = Model(base), Model(ROOT)
            old.ask({"warm": nodes})
            new.ask({"warm": nodes})
            rows: dict[str, list[dict[str, Any]]] = {"old": [], "new": []}
            for i, fields in enumerate(specs):
                o, n = old.ask({"fields": fields}), new.ask({"fields": fields})
                rows["old"].append(o)
                rows["new"].append(n)
                line = (
                    f"{i:3d} {json.dumps(fields)}\n    model 2.0 "
                    + (
                        f"{o['t']:.2f} s J {o['J']:.1f} seat-off {o['seat_off']:.1f} % max seat {o['max_bw']:.2f} BW"
                        if o["ok"]
                        else "failed"
                    )
                    + " | model 3.0 "
                    + (
                        f"{n['t']:.2f} s J {n['J']:.1f} seat-off {n['seat_off']:.1f} % max seat {n['max_bw']:.2f} BW"
                        if n["ok"]
                        else f"failed: {n.get('why', '')[:80]}"
                    )
                )
                if args.dense and i < args.dense and n["ok"]:
                    n["dense_J"] = dense_best(fields)
                    line += f" dense {n['dense_J']:.1f}" if n["dense_J"] is not None else " dense failed"
                print(line, flush=True)
            summary("model 2.0", rows["old"])
            summary("model 3.0", rows["new"])
            both = [(o, n) for o, n in zip(rows["old"], rows["new"], strict=True) if o["ok"] and n["ok"]]
            ratios = [n["t"] / o["t"] for o, n in both]
            print(
                f"time model 3.0 / model 2.0 per scenario: median {statistics.median(ratios):.2f} over {len(both)}"
            )
            dense = [n for n in rows["new"] if n.get("dense_J") is not None]
            if dense:
                missed = [n for n in dense if n["dense_J"] < n["J"] * (1 - MISSED_BY)]
                worst = max((n["J"] - n["dense_J"]) / n["J"] for n in dense)
                print(
                    f"dense search lower by > 0.1 %: {len(missed)} of {len(dense)} (largest gap {100 * worst:.3f} %)"
                )
            for name, model in (("model 2.0", old), ("model 3.0", new)):
                default, ratio = timing(model, args.repeats)
                warm = f"default scenario warm {default:.3f} s (median of {args.repeats})"
                print(f"{name}: {warm}; t(400)/t(100) {ratio:.2f}")
            old.close()
            new.close()
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=ROOT, capture_output=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

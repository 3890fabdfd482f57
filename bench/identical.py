"""Byte-identity of results across two checkouts: the 9 distinct scenarios of the paper's four experiments are
solved by the whole service of each checkout (its redis-server, worker and API, started by tests/support), and
the answers of GET /api/v1/solves/{id} and GET /api/v1/solves/{id}/result.csv are compared byte for byte.

Only what measures time differs between two runs of the same code: the values of `wall_time_s`, `wall_s`,
`elapsed_s` and `compiled` are blanked on both sides before comparing (named in VOLATILE); everything else must
be identical.

    python bench/identical.py --base main            # this checkout against main (a temporary git worktree)
    python bench/identical.py --base HEAD~1 --nodes 50

Exits 1 when any answer differs, printing the first difference.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.support.processes import start_api, start_redis_server, start_worker, stop_worker  # noqa: E402

VOLATILE = ("wall_time_s", "wall_s", "elapsed_s", "compiled")
_VOLATILE = re.compile(
    rb'"(' + b"|".join(k.encode() for k in VOLATILE) + rb')":(-?[0-9.eE+-]+|true|false|null)'
)
EXPERIMENTS = {  # the paper's four experiments (app/presets.py, bench/validation.py); defaults elsewhere
    "duration_s": [1.0, 1.3, 1.8, 2.3],
    "knee_effort_weight": [1, 5, 20],
    "seat_height_pct": [80, 100, 120],
    "trunk_flexion_deg": [0, 30],
}


def scenarios(nodes: int | None) -> list[dict[str, float]]:
    """The experiments' scenarios, each once (the default scenario is in three experiments)."""
    out: list[dict[str, float]] = []
    for field, values in EXPERIMENTS.items():
        for v in values:
            body = {field: v, **({"num_nodes": nodes} if nodes else {})}
            if not any(_same_as(body, seen) for seen in out):
                out.append(body)
    return out


def _same_as(a: dict[str, float], b: dict[str, float]) -> bool:
    from solver.scenario import Scenario

    return Scenario(**a).scenario_id() == Scenario(**b).scenario_id()


def blank(body: bytes) -> bytes:
    return _VOLATILE.sub(rb'"\1":0', body)


def answers(
    repo: Path, bodies: list[dict[str, float]], nodes: int | None, tmp: Path
) -> list[tuple[bytes, bytes]]:
    """(solve JSON, CSV) per scenario, from the service of checkout `repo`."""
    redis = start_redis_server(tmp / "redis")
    env = {"STS_RATE_LIMIT_PER_MIN": "0", "STS_WARMUP_SOLVE": "false"}
    worker = start_worker(redis.url, tmp / "worker.log", nodes, repo=repo, **env)
    api = start_api(redis.url, tmp / "api.log", repo=repo, **env)
    out = []
    try:
        with api.client(timeout=60) as c:
            for body in bodies:
                sid = c.post("/api/v1/solves", json=body).json()["id"]
                deadline = time.monotonic() + 600
                while (state := c.get(f"/api/v1/solves/{sid}")).json()["status"] not in (
                    "finished",
                    "failed",
                ):
                    assert time.monotonic() < deadline, f"{body} not solved in 600 s"
                    time.sleep(0.2)
                out.append((state.content, c.get(f"/api/v1/solves/{sid}/result.csv").content))
                print(f"  {repo.name}: {body} {state.json()['status']} ({len(state.content) / 1e3:.0f} kB)")
    finally:
        api.stop()
        stop_worker(worker)
        redis.stop()
    return out


def first_difference(a: bytes, b: bytes) -> str:
    k = next((i for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), min(len(a), len(b)))
    return f"at byte {k}: base ...{a[max(k - 120, 0) : k + 80]!r}\n        head ...{b[max(k - 120, 0) : k + 80]!r}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default="main", help="git revision to compare against (default main)")
    ap.add_argument("--head", type=Path, default=REPO, help="checkout to compare (default this one)")
    ap.add_argument(
        "--nodes", type=int, default=None, help="num_nodes of every scenario (default: the default)"
    )
    args = ap.parse_args()
    bodies = scenarios(args.nodes)
    with tempfile.TemporaryDirectory(prefix="sts-identical-") as tmp_s:
        tmp = Path(tmp_s)
        base = tmp / "base"
        rev = subprocess.run(["git", "-C", str(REPO), "rev-parse", args.base], capture_output=True, text=True,
                             check=True).stdout.strip()  # fmt: skip
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(base), rev], check=True,
                       capture_output=True)  # fmt: skip
        try:
            (tmp / "b").mkdir()
            (tmp / "h").mkdir()
            print(f"base {args.base} ({rev[:10]}) against {args.head}: {len(bodies)} scenarios")
            old = answers(base, bodies, args.nodes, tmp / "b")
            new = answers(args.head.resolve(), bodies, args.nodes, tmp / "h")
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(base)], check=False)
    differ = 0
    for body, (oj, oc), (nj, nc) in zip(bodies, old, new, strict=True):
        for what, a, b in (("JSON", blank(oj), blank(nj)), ("CSV", oc, nc)):
            if a != b:
                differ += 1
                print(f"DIFFERENT {what} for {json.dumps(body)} {first_difference(a, b)}")
    same = 2 * len(bodies) - differ
    print(f"{same} of {2 * len(bodies)} answers byte-identical (JSON with {', '.join(VOLATILE)} blanked)")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())

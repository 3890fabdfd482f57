"""Progress of a running solve, written to Redis while IPOPT iterates (throttled, the last one always written).

Each report keeps the solver's keys (iteration, objective, stage, stages; and, from Model 2.0 on, `activity`,
`num_nodes`, `starts`, `fraction`) and gains two in human terms: `text` ("Compiling the solver for 150 nodes (once)",
"Finding the rise on a coarse grid (30 nodes)", "Starting from a neighbouring solve" (a study's seed), "Refining
the rise at 100 nodes"; "Solving" while the solver names no activity) and
`fraction`, which never decreases over a solve (the solver's own when it gives one, else the stages done).
"""

from __future__ import annotations

import time
from typing import Any

from redis import Redis

from worker import store

WORDS = {
    "compiling": "Compiling the solver for {num_nodes} nodes (once per node count)",
    "searching": "Finding the rise on a coarse grid ({num_nodes} nodes)",
    "starting": "Starting from a neighbouring solve",
    "refining": "Refining the rise at {num_nodes} nodes",
    None: "Solving",
}


def human_text(report: dict[str, Any]) -> str:
    """The activity in words, from the solver's keys; the generic word when a key it needs is missing."""
    activity = report.get("activity")
    try:
        return WORDS.get(activity, WORDS[None]).format(**report)
    except (KeyError, IndexError):
        return WORDS[None]


def raw_fraction(report: dict[str, Any]) -> float:
    if isinstance(report.get("fraction"), (int, float)):
        return min(1.0, max(0.0, float(report["fraction"])))
    stage, stages = report.get("stage"), report.get("stages")
    if isinstance(stage, int) and isinstance(stages, int) and stages > 0:
        return min(1.0, max(0.0, (stage - 1) / stages))
    return 0.0


class ProgressWriter:
    """The `progress` callable for solver.api.solve: keeps at most one write per `interval_s`.

    Called from the solving thread at every IPOPT iteration; `flush()` writes the last report if it was held back.
    """

    def __init__(
        self,
        conn: Redis,
        scenario_id: str,
        interval_s: float = 0.15,
        ttl_s: int | None = 86400,
        clock=time.monotonic,
    ) -> None:
        self.conn = conn
        self.scenario_id = scenario_id
        self.interval_s = interval_s
        self.ttl_s = ttl_s
        self.clock = clock
        self.writes = 0
        self._last_write = float("-inf")
        self._pending: dict[str, Any] | None = None
        self._fraction = 0.0

    def __call__(self, report: dict[str, Any]) -> None:
        self._fraction = max(self._fraction, raw_fraction(report))  # the bar only moves forward
        self._pending = {k: _plain(v) for k, v in report.items()}
        self._pending.update(text=human_text(report), fraction=self._fraction)
        now = self.clock()
        if now - self._last_write >= self.interval_s:
            self._write(now)

    def flush(self) -> None:
        if self._pending is not None:
            self._write(self.clock())

    def _write(self, now: float) -> None:
        assert self._pending is not None
        try:
            store.write_progress(self.conn, self.scenario_id, self._pending, self.ttl_s)
            self.writes += 1
        except Exception:  # progress is best effort: a Redis hiccup must not fail the solve
            pass
        self._pending = None
        self._last_write = now


def _plain(v: Any) -> Any:
    """Numbers as JSON-safe Python floats/ints (IPOPT may report inf/nan objective early on)."""
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, int):
        return v
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return f if f == f and f not in (float("inf"), float("-inf")) else None

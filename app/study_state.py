"""A study's state: per point its status (and a summary once finished), the study's status and progress, as its
public schema (StudyPublic). Reads app/study_store.py's record and summary cache and each point's solve."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

from redis import Redis

from app import solves
from app.study_schemas import StudyPublic
from app.study_store import cache_summaries, cached_summaries, load
from solver.result import Result
from worker import store

API_PREFIX = "/api/v1"
# A finished study's figures from its summary and label (app/study_figures.py; the route builds them under its
# figure slot, app/limits.py)
Figures = Callable[[dict[str, Any], str | None], dict[str, Any]]
_MISSING = {
    "kind": "worker_error",
    "message": "the solve is no longer known; POST the study again to resubmit it",
    "solver_status": None,
}


def links(study_id: str) -> dict[str, str]:
    base = f"{API_PREFIX}/studies/{study_id}"
    return {
        "self": base,
        "actuators": f"{base}/actuators",
        "actuators_csv": f"{base}/actuators.csv",
        "page": f"/study?id={study_id}",
    }


def point_summary(result: Result, values: dict[str, Any], solve_id: str) -> dict[str, Any]:
    """A finished point in the study's summary (StudySummaryPointPublic), from its typed result."""
    peaks, seat_off, solver = result.peaks, result.phases.seat_off, result.solver
    return {
        "values": values,
        "solve_id": solve_id,
        "warm_started": None if result.warm_start is None else result.warm_start.used,
        "peak_torque_Nm": {j: peaks.joints[j].peak_abs_torque_Nm for j in result.joints},
        "peak_torque_Nm_per_kg": {j: peaks.joints[j].peak_abs_torque_Nm_per_kg for j in result.joints},
        "peak_grf_N": peaks.grf_vertical_max_N,
        "peak_grf_bw": peaks.grf_vertical_max_bw,
        "seat_off_pct": seat_off.pct,
        "seat_off_s": seat_off.t_s,
        "peak_trunk_flexion_deg": peaks.trunk_flexion_max_deg,
        "objective": solver.objective,
        "iterations": solver.iterations,
        "wall_time_s": solver.wall_time_s,
    }


class _Tally:
    """The points' states, counted as they are read."""

    def __init__(self, conn: Redis, cached: dict[bytes, bytes]) -> None:
        self.conn, self.cached = conn, cached
        self.finished = self.failed = self.started = 0
        self.summaries: list[dict[str, Any]] = []
        self.new: dict[str, str] = {}  # summaries to cache

    def point(self, pt: dict[str, Any]) -> dict[str, Any]:
        """One point's StudyPointPublic body; its summary, once finished, into `summaries`."""
        sid = pt["solve_id"]
        out = {"index": pt["index"], "values": pt["values"], "solve_id": sid, "seed_id": pt.get("seed_id")}
        summary_raw = self.cached.get(sid.encode())
        if summary_raw is not None:
            s = json.loads(summary_raw)
            s["values"] = pt["values"]
            self.summaries.append(s)
            self.finished += 1
            return {**out, "error": None, "status": "finished"}
        st = solves.state(self.conn, sid)
        if st is None:
            self.failed += 1
            return {**out, "error": _MISSING, "status": "missing"}
        if st.status == "finished" and st.result_raw is not None:
            s = point_summary(Result.from_json(st.result_raw), pt["values"], sid)
            self.summaries.append(s)
            self.new[sid] = store.dumps(s)
            self.finished += 1
        elif st.status == "failed":
            self.failed += 1
        elif st.status == "started":
            self.started += 1
        return {**out, "error": st.error, "status": st.status}

    def status(self, total: int) -> str:
        if self.finished == total:
            return "finished"
        if self.finished + self.failed == total:
            return "failed"
        return "running" if self.finished or self.failed or self.started else "queued"


def state(
    conn: Redis,
    study_id: str,
    label: str | None = None,
    summary_ttl_s: int = 0,
    figures: Figures | None = None,
) -> StudyPublic | None:
    """The study's public state, or None for an unknown id; `label` is the requester's (app.labels), never the
    one an older record may carry. `figures` makes a finished study's figures (none without it)."""
    record = load(conn, study_id)
    if record is None:
        return None
    tally = _Tally(conn, cached_summaries(conn, study_id))
    points = [tally.point(pt) for pt in record["points"]]
    cache_summaries(conn, study_id, tally.new, summary_ttl_s)
    total = len(record["points"])
    status = tally.status(total)
    fields = [ax["field"] for ax in record["sweep"]]
    summaries = sorted(tally.summaries, key=lambda s: tuple(s["values"][f] for f in reversed(fields)))
    summary = (
        {"fields": fields, "points": summaries} if status in ("finished", "failed") and summaries else None
    )
    done = tally.finished + tally.failed
    return StudyPublic.model_validate(
        {
            "id": study_id,
            "status": status,
            "label": label,
            "base": record["base"],
            "sweep": record["sweep"],
            "progress": {
                "finished": tally.finished,
                "failed": tally.failed,
                "total": total,
                "fraction": done / total if total else 1.0,
            },
            "points": points,
            "summary": summary,
            "figures": None if summary is None or figures is None else figures(summary, label),
            "links": links(study_id),
        }
    )

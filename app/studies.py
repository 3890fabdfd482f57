"""Studies: a base scenario swept over one or two fields, fanned out as ordinary, cached solves.

Each point goes through `app.solves.submit`, the code path of POST /solves: cached, deduplicated, a failed point is
requeued on resubmission. A study is stored once under `sts:study:{id}` (its definition and point ids, JSON, no TTL);
its id is sha256 over the canonical definition (base scenario with the swept fields left out, sorted unique swept
values, model version, solver settings), so the same study always gets the same id. Per-point summaries of finished
points are cached in the hash `sts:study:{id}:summary` (solve id -> JSON), results never change under their id.

Warm start hook: `nearest_finished()` chooses, for a point, the finished point nearest in swept-field distance
(each field scaled by its allowed range). `submit_point()` receives it as `seed_id` and does not pass it on yet:
the worker task's `seed_id` argument and `app.solves.submit(..., seed_id=...)` are the two ends still to connect.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

from pydantic import ValidationError
from redis import Redis

from app import solves
from app.config import Settings
from app.errors import Problem
from app.schemas import ScenarioCreate
from app.study_schemas import STUDY_MAX_POINTS, StudyCreate
from solver.scenario import LABEL_MAX_CHARS, RANGES
from solver.version import MODEL_VERSION, SOLVER_SETTINGS
from worker import store

API_PREFIX = "/api/v1"


def study_key(study_id: str) -> str:
    return f"{store.PREFIX}:study:{study_id}"


def summary_key(study_id: str) -> str:
    return f"{store.PREFIX}:study:{study_id}:summary"


def links(study_id: str) -> dict[str, str]:
    base = f"{API_PREFIX}/studies/{study_id}"
    return {
        "self": base,
        "actuators": f"{base}/actuators",
        "actuators_csv": f"{base}/actuators.csv",
        "page": f"/study?id={study_id}",
    }


def _canon(field: str, v: float) -> float | int:
    return int(v) if field == "num_nodes" and float(v) == int(v) else float(f"{float(v):.12g}")


def _invalid(errors: list[dict[str, Any]]) -> Problem:
    return Problem(
        422,
        "Invalid study",
        "; ".join(e["message"] for e in errors),
        slug="validation",
        errors=errors,
    )


def axis_values(body: StudyCreate) -> list[tuple[str, list[Any]]]:
    """Each axis's values as sent or generated, in the order given (not yet checked against the ranges)."""
    out: list[tuple[str, list[Any]]] = []
    for ax in body.sweep:
        if ax.values is not None:
            vals = list(ax.values)
        else:
            n = int(ax.num)
            start, stop = float(ax.start), float(ax.stop)
            vals = [start + (stop - start) * k / (n - 1) for k in range(n)]
            if ax.field == "num_nodes":
                vals = [round(v) for v in vals]
        out.append((ax.field, vals))
    return out


@dataclass
class Plan:
    """A validated study: its id, canonical definition and one ScenarioCreate per point."""

    id: str
    label: str | None
    base: dict[str, Any]
    sweep: list[dict[str, Any]]
    points: list[dict[str, Any]]  # {index, values: {field: v}}
    scenarios: list[ScenarioCreate]


def _point_label(label: str | None, values: dict[str, Any]) -> str:
    text = ", ".join(f"{f}={v:g}" for f, v in values.items())
    out = f"{label}: {text}" if label else text
    return out if len(out) <= LABEL_MAX_CHARS else out[: LABEL_MAX_CHARS - 1] + "…"


def plan(body: StudyCreate) -> Plan:
    """Expand and validate every point with the Scenario model; 422 naming the field, value and range."""
    raw_axes = axis_values(body)
    errors: list[dict[str, Any]] = []
    base_data = body.base.model_dump()
    axes: list[tuple[str, list[Any]]] = []
    for i, (field, vals) in enumerate(raw_axes):
        ok: list[Any] = []
        for k, v in enumerate(vals):
            where = f"sweep.{i}.values.{k}" if body.sweep[i].values is not None else f"sweep.{i}"
            try:
                checked = ScenarioCreate.model_validate({**base_data, field: v})
            except ValidationError as exc:
                for err in exc.errors():
                    msg = str(err.get("msg", "invalid")).removeprefix("Value error, ")
                    if body.sweep[i].values is None:
                        msg += (
                            f" (value {k + 1} of the range {body.sweep[i].start:g} to {body.sweep[i].stop:g})"
                        )
                    errors.append({"field": where, "message": msg, "value": v if _jsonable(v) else repr(v)})
                continue
            if getattr(checked, field) is None:
                errors.append(
                    {
                        "field": where,
                        "message": f"{field}: a swept value must be a number, got null",
                        "value": None,
                    }
                )
                continue
            ok.append(_canon(field, getattr(checked, field)))
        axes.append((field, sorted(set(ok))))
    if errors:
        raise _invalid(errors)
    total = 1
    for _, vals in axes:
        total *= len(vals)
    if total > STUDY_MAX_POINTS:
        sizes = " x ".join(str(len(v)) for _, v in axes)
        raise _invalid(
            [
                {
                    "field": "sweep",
                    "message": f"the sweep makes {sizes} = {total} solves; at most {STUDY_MAX_POINTS} are allowed",
                    "value": total,
                }
            ]
        )
    swept = [f for f, _ in axes]
    label = body.label if body.label is not None else body.base.label
    points, scenarios = [], []
    for index, combo in enumerate(itertools.product(*(vals for _, vals in axes))):
        values = dict(zip(swept, combo, strict=True))
        try:
            sc = ScenarioCreate.model_validate({**base_data, **values, "label": _point_label(label, values)})
        except ValidationError as exc:  # combinations are checked too (fields are independent today)
            for err in exc.errors():
                msg = str(err.get("msg", "invalid")).removeprefix("Value error, ")
                errors.append({"field": "sweep", "message": msg, "value": values})
            continue
        points.append({"index": index, "values": values})
        scenarios.append(sc)
    if errors:
        raise _invalid(errors)
    base_canon = body.base.canonical()
    for f in swept:
        base_canon[f] = None  # the base's own value of a swept field does not matter
    sweep = [{"field": f, "values": vals} for f, vals in axes]
    payload = json.dumps(
        {"base": base_canon, "sweep": sweep, "model_version": MODEL_VERSION, "solver": SOLVER_SETTINGS},
        sort_keys=True,
        separators=(",", ":"),
    )
    sid = hashlib.sha256(payload.encode()).hexdigest()
    return Plan(sid, label, base_canon, sweep, points, scenarios)


def _jsonable(v: Any) -> bool:
    try:
        json.dumps(v, allow_nan=False)
        return True
    except (TypeError, ValueError):
        return False


# --- warm start: the nearest finished neighbour -----------------------------------------------------------------
def distance(a: dict[str, float], b: dict[str, float]) -> float:
    """Swept-field distance, each field scaled by its allowed range (so two fields weigh alike)."""
    total = 0.0
    for f, va in a.items():
        lo, hi, _, _ = RANGES[f]
        total += ((va - b[f]) / (hi - lo)) ** 2
    return total**0.5


def nearest_finished(points: list[dict[str, Any]], index: int, finished: set[str]) -> str | None:
    """The solve id of the finished point nearest to points[index] (not itself), or None."""
    me = points[index]
    best: tuple[float, int] | None = None
    for p in points:
        if p["index"] == index or p["solve_id"] not in finished or p["solve_id"] == me["solve_id"]:
            continue
        d = (distance(me["values"], p["values"]), p["index"])
        if best is None or d < best:
            best = d
    return None if best is None else points[best[1]]["solve_id"]


def submit_point(
    conn: Redis,
    scenario: ScenarioCreate,
    settings: Settings,
    seed_id: str | None = None,
    on_miss: Callable[[], None] | None = None,
) -> tuple[bool, solves.SolveState]:
    """Submit one point as an ordinary solve (POST /solves' code path, its rate limit as `on_miss`).

    `seed_id` is the warm-start hook: not passed on yet (see the module docstring)."""
    return solves.submit(conn, scenario, settings, on_miss=on_miss)


# --- storage and state ------------------------------------------------------------------------------------------
def create(
    conn: Redis, body: StudyCreate, settings: Settings, on_miss: Callable[[], None] | None = None
) -> dict[str, Any]:
    """Store the study (first definition wins; the same study again keeps its record) and submit every point."""
    p = plan(body)
    record: dict[str, Any] = {
        "id": p.id,
        "label": p.label,
        "base": p.base,
        "sweep": p.sweep,
        "points": [
            {**pt, "solve_id": sc.scenario_id(), "seed_id": None}
            for pt, sc in zip(p.points, p.scenarios, strict=True)
        ],
        "created_s": time.time(),
    }
    conn.set(study_key(p.id), store.dumps(record), nx=True)
    stored = load(conn, p.id) or record
    finished: set[str] = set()
    for pt, sc in zip(stored["points"], p.scenarios, strict=True):
        seed = nearest_finished(stored["points"], pt["index"], finished)
        hit, st = submit_point(conn, sc, settings, seed_id=seed, on_miss=on_miss)
        if st.status == "finished":
            finished.add(st.id)
    return stored


def load(conn: Redis, study_id: str) -> dict[str, Any] | None:
    raw = conn.get(study_key(study_id))
    return None if raw is None else cast("dict[str, Any]", json.loads(raw))


def point_summary(result: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    peaks = result["peaks"]
    seat_off = result["phases"]["seat_off"]
    solver = result.get("solver", {})
    return {
        "values": values,
        "solve_id": result["scenario_id"],
        "peak_torque_Nm": {j: peaks["joints"][j]["peak_abs_torque_Nm"] for j in result["joints"]},
        "peak_torque_Nm_per_kg": {
            j: peaks["joints"][j]["peak_abs_torque_Nm_per_kg"] for j in result["joints"]
        },
        "peak_grf_N": peaks["grf_vertical_max_N"],
        "peak_grf_bw": peaks["grf_vertical_max_bw"],
        "seat_off_pct": seat_off["pct"],
        "seat_off_s": seat_off["t_s"],
        "peak_trunk_flexion_deg": peaks["trunk_flexion_max_deg"],
        "objective": solver.get("objective"),
        "iterations": solver.get("iterations"),
        "wall_time_s": solver.get("wall_time_s"),
    }


def state(conn: Redis, study_id: str) -> dict[str, Any] | None:
    """The StudyPublic body without figures, or None for an unknown id."""
    record = load(conn, study_id)
    if record is None:
        return None
    cached = cast("dict[bytes, bytes]", conn.hgetall(summary_key(study_id)))
    points_out, summaries, new = [], [], {}
    n_fin = n_fail = n_started = 0
    for pt in record["points"]:
        sid = pt["solve_id"]
        out = {
            "index": pt["index"],
            "values": pt["values"],
            "solve_id": sid,
            "seed_id": pt.get("seed_id"),
            "error": None,
        }
        summary_raw = cached.get(sid.encode())
        if summary_raw is not None:
            out["status"] = "finished"
            s = json.loads(summary_raw)
            s["values"] = pt["values"]
            summaries.append(s)
            n_fin += 1
        else:
            st = solves.state(conn, sid)
            if st is None:
                out["status"] = "missing"
                out["error"] = {
                    "kind": "worker_error",
                    "message": "the solve is no longer known; POST the study again to resubmit it",
                    "solver_status": None,
                }
                n_fail += 1
            else:
                out["status"] = st.status
                out["error"] = st.error
                if st.status == "finished" and st.result_raw is not None:
                    s = point_summary(json.loads(st.result_raw), pt["values"])
                    summaries.append(s)
                    new[sid] = store.dumps(s)
                    n_fin += 1
                elif st.status == "failed":
                    n_fail += 1
                elif st.status == "started":
                    n_started += 1
        points_out.append(out)
    if new:
        conn.hset(summary_key(study_id), mapping=new)  # type: ignore[arg-type]
    total = len(record["points"])
    if n_fin == total:
        status = "finished"
    elif n_fin + n_fail == total:
        status = "failed"
    elif n_fin or n_fail or n_started:
        status = "running"
    else:
        status = "queued"
    fields = [ax["field"] for ax in record["sweep"]]
    done = status in ("finished", "failed") and summaries
    summaries.sort(key=lambda s: tuple(s["values"][f] for f in reversed(fields)))
    return {
        "id": study_id,
        "status": status,
        "label": record.get("label"),
        "base": record["base"],
        "sweep": record["sweep"],
        "progress": {
            "finished": n_fin,
            "failed": n_fail,
            "total": total,
            "fraction": (n_fin + n_fail) / total if total else 1.0,
        },
        "points": points_out,
        "summary": {"fields": fields, "points": summaries} if done else None,
        "figures": None,
        "links": links(study_id),
    }


def finished_results(conn: Redis, record: dict[str, Any]) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """(point, result) for every finished point."""
    out = []
    for pt in record["points"]:
        raw = store.read_result_raw(conn, pt["solve_id"])
        if raw is not None:
            out.append((pt, json.loads(raw)))
    return out

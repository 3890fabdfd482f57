"""Studies: a base scenario swept over one or two fields, fanned out as ordinary, cached solves.

Each point goes through `app.solves.submit`, the code path of POST /solves: cached, deduplicated, a failed point is
requeued on resubmission. A study is stored once under `sts:study:{id}` (its definition and point ids, JSON, no TTL);
its id is sha256 over the canonical definition (base scenario with the swept fields left out, sorted unique swept
values, model version, solver settings), so the same study always gets the same id. Per-point summaries of finished
points are cached in the hash `sts:study:{id}:summary` (solve id -> JSON), results never change under their id.

Warm starts (`warm_start`, on by default) where they help, that is along every swept field but those in
`FRESH_FIELDS`: the point at the middle of the sweep (the anchor) gets the full strategy under its plain scenario
id, shared with POST /solves; every other point is warm-started from its neighbour one step nearer the anchor
(along the last swept field that allows it), waits for it through an RQ dependency, and is cached under an id
naming that seed (`store.seeded_solve_id`). A point that can only step along a fresh field is an anchor itself.
The seed of each point is a function of the study alone, not of what happened to be finished, so a study always
gives the same answers; and a plain scenario id keeps meaning the full strategy's answer (a seeded optimum can lie
in another basin). Points are submitted parents first.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import time
from dataclasses import dataclass
from typing import Any, cast

from pydantic import ValidationError
from redis import Redis

from app import labels, solves
from app.config import Settings
from app.errors import Problem
from app.schemas import ScenarioCreate
from app.security import admit
from app.study_schemas import STUDY_MAX_POINTS, StudyCreate
from solver.scenario import LABEL_MAX_CHARS
from solver.version import MODEL_VERSION, SOLVER_SETTINGS
from worker import store

API_PREFIX = "/api/v1"
# Swept fields along which a warm start does not pay: a lower or higher seat moves the fixed start pose, and over
# 100 nodes 3 of 4 warm starts were abandoned, costing more than they saved (0.93 x the time of fresh solves; every
# other field 1.3-6 x faster; bench/study_warm.py, bench/RESULTS.md).
FRESH_FIELDS = frozenset({"seat_height_pct"})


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
    # + 0.0: -0.0 and 0.0 are one value (one point, one study id), as in Scenario.canonical()
    return int(v) if field == "num_nodes" and float(v) == int(v) else float(f"{float(v):.12g}") + 0.0


def _invalid(errors: list[dict[str, Any]]) -> Problem:
    return Problem(
        422,
        "Invalid study",
        # one message per distinct fault: 14 points that break one rule say it once (errors lists every point)
        "; ".join(dict.fromkeys(e["message"] for e in errors)),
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
    warm_start: bool
    parents: list[int | None]  # each point's seed (see seed_parents)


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
    definition: dict[str, Any] = {
        "base": base_canon,
        "sweep": sweep,
        "model_version": MODEL_VERSION,
        "solver": SOLVER_SETTINGS,
    }
    seeded = [body.warm_start and f not in FRESH_FIELDS for f in swept]
    if any(seeded):  # only then: a study of fresh solves keeps the id it had before warm starts existed
        definition["warm_start"] = [f for f, on in zip(swept, seeded, strict=True) if on]
    sid = hashlib.sha256(json.dumps(definition, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    parents = seed_parents([len(vals) for _, vals in axes], seeded)
    return Plan(sid, label, base_canon, sweep, points, scenarios, any(seeded), parents)


def _jsonable(v: Any) -> bool:
    try:
        json.dumps(v, allow_nan=False)
        return True
    except (TypeError, ValueError):
        return False


# --- warm start: each point's seed, from the study's shape alone ----------------------------------------------
def seed_parents(shape: list[int], seeded: list[bool] | None = None) -> list[int | None]:
    """For each point (row-major over the axes, as itertools.product), the index of its seed; None for an anchor.

    The anchor is the middle of every axis (the lower middle for an even count); a point steps one value toward
    it along the last axis that differs and may be seeded along (`seeded`, default all), so chains run outward
    from the anchor and finish in parallel. A point differing from the middle only along unseeded axes is an
    anchor too (a fresh solve)."""
    seeded = seeded if seeded is not None else [True] * len(shape)
    centre = [(n - 1) // 2 for n in shape]
    strides = [1] * len(shape)
    for a in range(len(shape) - 2, -1, -1):
        strides[a] = strides[a + 1] * shape[a + 1]
    parents: list[int | None] = []
    for idx in itertools.product(*(range(n) for n in shape)):
        parent: int | None = None
        for a in range(len(shape) - 1, -1, -1):
            if idx[a] != centre[a] and seeded[a]:
                step = 1 if idx[a] < centre[a] else -1
                moved = list(idx)
                moved[a] += step
                parent = sum(i * st for i, st in zip(moved, strides, strict=True))
                break
        parents.append(parent)
    return parents


def submission_order(parents: list[int | None]) -> list[int]:
    """Point indices with every seed before the points that start from it (by steps from the anchor)."""

    def depth(i: int) -> int:
        d = 0
        while (p := parents[i]) is not None:
            i, d = p, d + 1
        return d

    return sorted(range(len(parents)), key=lambda i: (depth(i), i))


# --- storage and state ------------------------------------------------------------------------------------------
def create(conn: Redis, body: StudyCreate, settings: Settings, client: str) -> dict[str, Any]:
    """Admit the study whole or refuse it whole, then store it and submit every point.

    Before anything is stored or queued, the points that would create jobs are admitted at once
    (`app.security.admit`: the global backlog cap, the client's rate counted per point, its cap on queued work);
    a refusal (429/503) leaves nothing behind. The record (first definition wins; the same study again keeps
    it) carries no label: the study's and its points' labels are the submitting client's (app.labels)."""
    p = plan(body)
    parents = p.parents
    ids = [""] * len(parents)
    for i in submission_order(parents):  # a seeded id names its seed's id: resolve them anchor-outward
        parent = parents[i]
        own = p.scenarios[i].scenario_id()
        ids[i] = own if parent is None else store.seeded_solve_id(own, ids[parent])
    record: dict[str, Any] = {
        "id": p.id,
        "label": None,
        "base": p.base,
        "sweep": p.sweep,
        "warm_start": p.warm_start,
        "points": [
            {**pt, "solve_id": ids[i], "seed_id": None if (parent := parents[i]) is None else ids[parent]}
            for i, pt in enumerate(p.points)
        ],
        "created_s": time.time(),
    }
    ttl = settings.result_ttl_s or None
    with admit(conn, client, settings, [sid for sid in ids if solves.needs_job(conn, sid)]):
        if not conn.set(study_key(p.id), store.dumps(record), nx=True, ex=ttl) and ttl:
            conn.expire(study_key(p.id), ttl)
        stored = load(conn, p.id) or record
        for i in submission_order(parents):
            pt = stored["points"][i]
            solves.submit(conn, p.scenarios[i], settings, seed_id=pt.get("seed_id"))
    labels.remember(conn, client, labels.STUDY, {p.id: p.label}, settings.result_ttl_s)
    labels.remember(
        conn,
        client,
        labels.SOLVE,
        {pt["solve_id"]: sc.label for pt, sc in zip(stored["points"], p.scenarios, strict=True)},
        settings.result_ttl_s,
        keep=True,
    )
    return stored


def load(conn: Redis, study_id: str) -> dict[str, Any] | None:
    raw = conn.get(study_key(study_id))
    return None if raw is None else cast("dict[str, Any]", json.loads(raw))


def point_summary(result: dict[str, Any], values: dict[str, Any], solve_id: str) -> dict[str, Any]:
    peaks = result["peaks"]
    seat_off = result["phases"]["seat_off"]
    solver = result.get("solver", {})
    warm = result.get("warm_start")
    return {
        "values": values,
        "solve_id": solve_id,
        "warm_started": None if warm is None else bool(warm["used"]),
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


def state(
    conn: Redis, study_id: str, label: str | None = None, summary_ttl_s: int = 0
) -> dict[str, Any] | None:
    """The StudyPublic body without figures, or None for an unknown id; `label` is the requester's (app.labels),
    never the one an older record may carry."""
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
                    s = point_summary(json.loads(st.result_raw), pt["values"], sid)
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
        if summary_ttl_s:
            conn.expire(summary_key(study_id), summary_ttl_s)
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
        "label": label,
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


def finished_results(
    conn: Redis, record: dict[str, Any], client: str | None = None
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """(point, result) for every finished point, each result with `client`'s label of it (none without one)."""
    ids = [pt["solve_id"] for pt in record["points"]]
    names = labels.recall(conn, client, labels.SOLVE, ids) if client is not None else [None] * len(ids)
    out = []
    for pt, name in zip(record["points"], names, strict=True):
        raw = store.read_result_raw(conn, pt["solve_id"])
        if raw is not None:
            out.append((pt, labels.labelled(json.loads(raw), name)))
    return out

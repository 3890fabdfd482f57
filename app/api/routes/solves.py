"""/solves: submit a scenario, read a solve's status, progress and result, follow it live, export it."""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import AsyncIterator
from typing import Annotated, Any

import redis.exceptions
from fastapi import APIRouter, Body
from starlette.concurrency import run_in_threadpool
from starlette.responses import Response, StreamingResponse

from app import labels, solves, streams
from app.api.responses import (
    INVALID,
    NOT_FINISHED,
    NOT_FOUND,
    RATE_LIMITED,
    RETRY_AFTER,
    TOO_LARGE,
    UNAVAILABLE,
)
from app.deps import ClientDep, RedisDep, SettingsDep, SolveIdPath
from app.errors import Problem
from app.export import result_csv
from app.schemas import ScenarioCreate, SolvePublic
from app.security import admit
from solver.result import Result

router = APIRouter(prefix="/solves", tags=["solves"])

_BODY_EXAMPLES: dict[str, Any] = {
    "default": {"summary": "the default scenario (all fields at their defaults)", "value": {}},
    "paper": {
        "summary": "a paper experiment: fast rise from a low seat with a weak knee",
        "value": {
            "duration_s": 1.3,
            "seat_height_pct": 80,
            "knee_effort_weight": 5,
            "label": "low seat, weak knee",
        },
    },
    "scaled_body": {
        "summary": "a scaled de Leva body, trunk flexed at the start",
        "value": {"body_mass_kg": 82, "body_height_m": 1.8, "trunk_flexion_deg": 30},
    },
    "out_of_range": {"summary": "rejected: 422, duration_s outside 0.8 to 4 s", "value": {"duration_s": 5}},
    "unknown_field": {"summary": "rejected: 422, unknown field", "value": {"speed": 2}},
    "boolean": {"summary": "rejected: 422, a boolean where a number is meant", "value": {"num_nodes": True}},
    "not_finite": {
        "summary": "rejected: 422, NaN / Infinity (sent as the JSON literal NaN)",
        "value": {"seat_height_pct": "NaN"},
    },
}

_SOLVE_HEADERS = {
    "Location": {"description": "the solve's URL", "schema": {"type": "string"}},
    **RETRY_AFTER,
}


def _json(body: bytes, status: int = 200, headers: dict[str, str] | None = None) -> Response:
    return Response(body, status_code=status, media_type="application/json", headers=headers)


def _unknown(sid: str) -> Problem:
    return Problem(404, "Unknown solve", f"no solve with id {sid}", slug="not-found")


@router.post(
    "",
    response_model=SolvePublic,
    summary="Submit a scenario",
    description="Validates and hashes the scenario. Cached: `200` with the finished result. Otherwise `202` with "
    "`Location` and `Retry-After`; identical scenarios get the same id and one solve. A failed id is re-solved. "
    "Submissions that are not cache hits are rate limited per client (`429` with `Retry-After`).",
    status_code=200,
    responses={
        200: {
            "description": "Cache hit: the finished result",
            "headers": {"Location": _SOLVE_HEADERS["Location"]},
        },
        202: {
            "description": "Accepted: queued (or already running)",
            "model": SolvePublic,
            "headers": _SOLVE_HEADERS,
        },
        413: TOO_LARGE,
        422: INVALID,
        429: RATE_LIMITED,
        503: UNAVAILABLE,
    },
)
def create_solve(
    scenario: Annotated[ScenarioCreate, Body(openapi_examples=_BODY_EXAMPLES)],
    client: ClientDep,
    conn: RedisDep,
    settings: SettingsDep,
) -> Response:
    hit, st = solves.submit(conn, scenario, settings, on_miss=lambda ids: admit(conn, client, settings, ids))
    # The label is this submission's: kept for this client, never in the shared result (app.labels)
    labels.remember(conn, client, labels.SOLVE, {st.id: scenario.label}, settings.result_ttl_s)
    location = solves.links(st.id)["self"]
    body = st.public_json(scenario.label)
    if hit:
        return _json(body, 200, {"Location": location})
    return _json(body, 202, {"Location": location, "Retry-After": str(settings.retry_after_s)})


@router.get(
    "/{solve_id}",
    response_model=SolvePublic,
    summary="A solve's status, progress and result",
    responses={404: NOT_FOUND, 503: UNAVAILABLE},
)
def read_solve(solve_id: SolveIdPath, client: ClientDep, conn: RedisDep, settings: SettingsDep) -> Response:
    st = solves.state(conn, solve_id)
    if st is None:
        raise _unknown(solve_id)
    headers = None if st.status in ("finished", "failed") else {"Retry-After": str(settings.retry_after_s)}
    return _json(st.public_json(labels.recall_one(conn, client, labels.SOLVE, solve_id)), 200, headers)


def _sse(event: str, data: dict[str, Any]) -> bytes:
    return f"event: {event}\ndata: {json.dumps(data, allow_nan=False, separators=(',', ':'))}\n\n".encode()


# About 60 lines, kept whole: the stream's loop with its heartbeat, limits and end states in one place, so that
# where the stream ends is seen at once.
@router.get(
    "/{solve_id}/events",
    summary="Progress as Server-Sent Events",
    description="`status` events when the status changes, `progress` events while IPOPT iterates (iteration, "
    "objective, constraint violation, elapsed seconds), and a final `status` event (finished or failed) that "
    "ends the stream. The result itself is at the solve's URL. Streams open at once are capped per client "
    "(STS_SSE_MAX_PER_CLIENT: 429) and in the whole service (STS_SSE_MAX_TOTAL: 503), both with `Retry-After`; "
    "a solve already finished or failed answers its final event at once and holds no place.",
    response_class=StreamingResponse,
    responses={
        200: {
            "content": {
                "text/event-stream": {
                    "schema": {"type": "string"},
                    "example": 'event: progress\ndata: {"iteration":12,"objective":25010.3,'
                    '"constraint_violation":0.002,"elapsed_s":0.4,"stage":1,"stages":6}\n\n'
                    'event: status\ndata: {"id":"64cc...","status":"finished"}\n\n',
                }
            },
            "description": "an event stream",
        },
        404: NOT_FOUND,
        429: RATE_LIMITED,
        503: UNAVAILABLE,
    },
)
async def read_solve_events(
    solve_id: SolveIdPath, client: ClientDep, conn: RedisDep, settings: SettingsDep
) -> StreamingResponse:
    first = await run_in_threadpool(solves.state, conn, solve_id)
    if first is None:
        raise _unknown(solve_id)
    lease = None
    if first.status not in ("finished", "failed"):  # a stream that ends at once holds no place
        lease = await run_in_threadpool(streams.open_stream, conn, client, settings)

    async def stream() -> AsyncIterator[bytes]:
        try:
            async for chunk in _events(first, solve_id, conn, settings, lease):
                yield chunk
        finally:
            if lease is not None:
                try:
                    lease.close()
                except redis.exceptions.RedisError:
                    pass  # the lease lapses by itself (streams.LEASE_S)

    return StreamingResponse(stream(), media_type=_EVENTS_MEDIA_TYPE, headers=_EVENTS_HEADERS)


async def _events(
    first: solves.SolveState,
    solve_id: str,
    conn: Any,
    settings: Any,
    lease: streams.StreamLease | None,
) -> AsyncIterator[bytes]:
    """The stream's events (read_solve_events): status and progress changes, keep-alives, the end."""
    st: solves.SolveState | None = first
    last_status: str | None = None
    last_progress: dict[str, Any] | None = None
    started = last_sent = renewed = time.monotonic()
    while True:
        if st is None:
            yield _sse(
                "status",
                {
                    "id": solve_id,
                    "status": "failed",
                    "error": {
                        "kind": "worker_error",
                        "message": "the job disappeared",
                        "solver_status": None,
                    },
                },
            )
            return
        if st.progress is not None and st.progress != last_progress:
            last_progress = st.progress
            yield _sse("progress", st.progress)
            last_sent = time.monotonic()
        if st.status != last_status:
            last_status = st.status
            yield _sse("status", st.public_events_status())
            last_sent = time.monotonic()
        if st.status in ("finished", "failed"):
            return
        now = time.monotonic()
        if now - started > settings.sse_max_duration_s:
            yield _sse("timeout", {"id": solve_id, "detail": "stream closed; reconnect to keep following"})
            return
        if now - last_sent > settings.sse_keepalive_s:
            yield b": keep-alive\n\n"
            last_sent = now
        await asyncio.sleep(settings.sse_poll_interval_s)
        try:
            st = await run_in_threadpool(solves.state, conn, solve_id)
            if lease is not None and time.monotonic() - renewed > streams.RENEW_S:
                renewed = time.monotonic()
                await run_in_threadpool(lease.renew)
        except (redis.exceptions.ConnectionError, redis.exceptions.TimeoutError):
            yield _sse(
                "error",
                {
                    "status": 503,
                    "detail": "the queue and cache (Redis) cannot be reached",
                    "retry_after_s": settings.unavailable_retry_after_s,
                },
            )
            return


_EVENTS_MEDIA_TYPE = "text/event-stream"
_EVENTS_HEADERS = {"Cache-Control": "no-cache", "X-Accel-Buffering": "no"}


@router.head("/{solve_id}/events", include_in_schema=False)
async def head_solve_events(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    """HEAD of the event stream: the GET's status and headers, no stream held open (HeadAsGetMiddleware runs
    other HEADs as GETs, but a GET here would stream until the solve ends). Left out of the OpenAPI document,
    as HEAD is on every other GET route."""
    if await run_in_threadpool(solves.state, conn, solve_id) is None:
        raise _unknown(solve_id)
    head = Response(media_type=_EVENTS_MEDIA_TYPE, headers=_EVENTS_HEADERS)
    del head.headers["content-length"]  # the GET's length is not known in advance (it streams, chunked)
    return head


@router.get(
    "/{solve_id}/result.csv",
    summary="The result as CSV",
    description="One row per time node; columns with units in their names (time_s, time_pct, knee_flexion_angle_deg, "
    "knee_torque_Nm, grf_y_bw, ...).",
    response_class=Response,
    responses={
        200: {"content": {"text/csv": {"schema": {"type": "string"}}}, "description": "CSV"},
        404: NOT_FOUND,
        409: NOT_FINISHED,
        503: UNAVAILABLE,
    },
)
def read_result_csv(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    st = solves.state(conn, solve_id)
    if st is None:
        raise _unknown(solve_id)
    if st.result_raw is None:
        raise Problem(
            409,
            "Solve not finished",
            f"solve {solve_id} is {st.status}",
            slug="not-finished",
            solve_status=st.status,
        )
    text = result_csv(Result.from_json(st.result_raw))
    return Response(
        text,
        media_type="text/csv; charset=utf-8",
        headers={"Content-Disposition": f'attachment; filename="sts-{solve_id[:12]}.csv"'},
    )

"""Sensitivities of a finished solve: how its peak torques, peak GRF and seat-off time change with each model
parameter (percent per percent), computed by a worker and shown as a ranked bar chart."""

from __future__ import annotations

import html
import json
from typing import Annotated, Any, Literal, get_args

import plotly.graph_objects as go
from fastapi import APIRouter, Query
from fastapi.responses import JSONResponse
from rq.exceptions import DuplicateJobError, NoSuchJobError
from rq.job import Job, JobStatus
from rq.serializers import JSONSerializer

from app import solves
from app.api.responses import NOT_FINISHED, NOT_FOUND, RATE_LIMITED, UNAVAILABLE
from app.deps import ClientDep, RedisDep, SettingsDep, SolveIdPath
from app.errors import Problem
from app.security import admit
from worker import store

router = APIRouter(prefix="/solves", tags=["sensitivity"])
Output = Literal[
    "peak_torque_Nm:ankle", "peak_torque_Nm:knee", "peak_torque_Nm:hip", "peak_grf_N", "seat_off_s"
]
OUTPUTS: tuple[str, ...] = get_args(Output)


def _finished_scenario(conn: Any, sid: str) -> tuple[dict[str, Any], str]:
    """The solve's scenario and the id its sensitivities are kept under: the plain scenario id (the task solves
    the scenario afresh), also for a study point warm-started under an id of its own."""
    result = json.loads(solves.finished_result_raw(conn, sid))
    return result["scenario"], str(result.get("scenario_id") or sid)


def ranked_figure(table: dict[str, Any], output: str) -> dict[str, Any]:
    """Horizontal bars, largest |sensitivity| on top, from the NLP method (the differences agree with it)."""
    rows = [r for r in table["ranking"].get(output, []) if r["sensitivity"] is not None][:15]
    rows.reverse()
    fig = go.Figure(
        go.Bar(
            x=[r["sensitivity"] for r in rows],
            y=[html.escape(r["parameter"]) for r in rows],
            orientation="h",
            marker_color=["#c0392b" if r["sensitivity"] > 0 else "#2e86c1" for r in rows],
        )
    )
    fig.update_layout(
        title=f"Sensitivity of {html.escape(output)} (% per % of the parameter)",
        xaxis_title="normalized sensitivity",
        height=120 + 24 * len(rows),
        margin={"l": 180},
    )
    return json.loads(fig.to_json())


def _status(conn: Any, sid: str) -> dict[str, Any]:
    raw = conn.get(store.sensitivity_key(sid))
    if raw is not None:
        return {"status": "finished", "sensitivity": json.loads(raw)}
    try:
        job = Job.fetch(store.sensitivity_job_id(sid), connection=conn, serializer=JSONSerializer)
    except NoSuchJobError:
        return {"status": "none"}
    status = job.get_status(refresh=False)
    if status in (JobStatus.FAILED, JobStatus.STOPPED, JobStatus.CANCELED):
        return {"status": "failed"}
    return {"status": "started" if status == JobStatus.STARTED else "queued"}


def _body(sid: str, st: dict[str, Any], output: str) -> dict[str, Any]:
    body = {
        "id": sid,
        "status": st["status"],
        "sensitivity": st.get("sensitivity"),
        "figure": None,
        "links": {"self": f"{solves.API_PREFIX}/solves/{sid}/sensitivity"},
    }
    if st.get("sensitivity") is not None:
        body["figure"] = ranked_figure(st["sensitivity"], output)
    return body


@router.post(
    "/{sid}/sensitivity",
    summary="Compute the sensitivities of a finished solve",
    status_code=202,
    responses={
        200: {"description": "already computed"},
        404: NOT_FOUND,
        409: NOT_FINISHED,
        429: RATE_LIMITED,
        503: UNAVAILABLE,
    },
)
def post_sensitivity(
    sid: SolveIdPath, client: ClientDep, conn: RedisDep, settings: SettingsDep
) -> JSONResponse:
    scenario, plain = _finished_scenario(conn, sid)
    st = _status(conn, plain)
    if st["status"] == "finished":
        return JSONResponse(_body(sid, st, OUTPUTS[1]), status_code=200)
    if st["status"] in ("none", "failed"):
        admit(conn, client, settings, [store.sensitivity_job_id(plain)])  # rate limit and caps: 429/503
        if st["status"] == "failed":
            Job.fetch(store.sensitivity_job_id(plain), connection=conn, serializer=JSONSerializer).delete()
        try:
            solves.queue_for(conn, settings).enqueue_call(
                store.SENSITIVITY_TASK,
                kwargs={"scenario": scenario, "time_limit_s": settings.solver_time_limit_s},
                timeout=settings.job_timeout_s,
                result_ttl=settings.job_result_ttl_s,
                failure_ttl=settings.job_failure_ttl_s,
                job_id=store.sensitivity_job_id(plain),
                unique=True,
            )
        except DuplicateJobError:
            pass  # another client asked first: one computation
        st = {"status": "queued"}
    location = f"{solves.API_PREFIX}/solves/{sid}/sensitivity"
    return JSONResponse(
        _body(sid, st, OUTPUTS[1]), status_code=202, headers={"Location": location, "Retry-After": "2"}
    )


@router.get(
    "/{sid}/sensitivity",
    summary="The sensitivities of a solve, with a ranked bar chart for one output",
    responses={404: NOT_FOUND, 503: UNAVAILABLE},
)
def get_sensitivity(
    sid: SolveIdPath,
    conn: RedisDep,
    output: Annotated[Output, Query(description="which output the bar chart ranks")] = "peak_torque_Nm:knee",
) -> JSONResponse:
    st = _status(conn, _finished_scenario(conn, sid)[1])
    if st["status"] == "none":
        raise Problem(
            404, "No sensitivity", f"no sensitivity was asked for solve {sid}; POST it", slug="not-found"
        )
    return JSONResponse(_body(sid, st, output))

"""Sensitivities of a finished solve: how its peak torques, peak GRF and seat-off time change with each model
parameter (percent per percent), computed by a worker and shown as a ranked bar chart."""

from __future__ import annotations

import html
import json
from typing import Annotated, Any, Literal, get_args

import plotly.graph_objects as go
from fastapi import APIRouter, Depends, Query
from fastapi.responses import JSONResponse
from rq.exceptions import DuplicateJobError, NoSuchJobError
from rq.job import Job, JobStatus
from rq.serializers import JSONSerializer

from app import solves
from app.api.responses import NOT_FINISHED, NOT_FOUND, RATE_LIMITED, UNAVAILABLE
from app.deps import ClientDep, RedisDep, SettingsDep, SolveIdPath
from app.errors import Problem
from app.limits import figure_slot
from app.names import friendly
from app.security import admit
from worker import store

router = APIRouter(prefix="/solves", tags=["sensitivity"])
Output = Literal[
    "peak_torque_Nm:ankle", "peak_torque_Nm:knee", "peak_torque_Nm:hip", "peak_grf_N", "seat_off_s"
]
OUTPUTS: tuple[str, ...] = get_args(Output)
# What a sensitivity costs, as admission charges it (issue 25): the solve itself and two warm-started re-solves
# (central differences) per model parameter, 28 of them (solver.sensitivity.parameters(); tests check the count).
SENSITIVITY_PARAMETERS = 28
SENSITIVITY_SOLVES = 1 + 2 * SENSITIVITY_PARAMETERS


def _finished_scenario(conn: Any, sid: str) -> tuple[dict[str, Any], str]:
    """The solve's scenario and the id its sensitivities are kept under: the plain scenario id (the task solves
    the scenario afresh), also for a study point warm-started under an id of its own."""
    # two facts of the stored result, read as JSON: this route needs no whole-result validation to queue a task
    result = json.loads(solves.result_raw_for(conn, sid))
    return result["scenario"], result["scenario_id"]


def _rows(table: dict[str, Any], output: str, most: int = 15) -> list[dict[str, Any]]:
    """The parameters ranked by the larger |sensitivity| of the two methods, each with its agreement mark."""
    marks = (table.get("agreement") or {}).get("marks") or {}
    rows = []
    for p in table.get(
        "parameters", []
    ):  # a table without its parts (stored by hand, or older) draws nothing
        name = p["name"]
        nlp = table.get("nlp", {}).get(name, {}).get(output)
        fd = table.get("differences", {}).get(name, {}).get(output)
        if nlp is None and fd is None:
            continue
        mark = marks.get(name, {}).get(output)
        rows.append({"parameter": name, "nlp": nlp, "differences": fd, "mark": mark})
    rows.sort(key=lambda r: -max(abs(r["nlp"] or 0.0), abs(r["differences"] or 0.0)))
    return rows[:most]


def ranked_figure(table: dict[str, Any], output: str) -> dict[str, Any]:
    """Both methods side by side per parameter, largest on top; a row where they disagree is hatched and its name
    flagged, its reason on hover (issue 12: the chart showed the NLP values only, agreement or not)."""
    rows = list(reversed(_rows(table, output)))
    flag = ["" if (r["mark"] or {}).get("agree", True) else "⚠ " for r in rows]
    names = [f + html.escape(friendly(r["parameter"])) for f, r in zip(flag, rows, strict=True)]
    why = [html.escape((r["mark"] or {}).get("reason") or "the methods agree") for r in rows]
    pattern = {"shape": ["/" if f else "" for f in flag]}
    fig = go.Figure(
        [
            go.Bar(
                x=[r[key] for r in rows],
                y=names,
                orientation="h",
                name=label,
                marker_color=color,
                marker_pattern=pattern,
                customdata=why,
                hovertemplate="%{y}: %{x:.3f} % per %<br>%{customdata}<extra>" + label + "</extra>",
            )
            for key, label, color in (
                ("nlp", "NLP sensitivity", "#1f5fbf"),
                ("differences", "re-solves", "#e67e22"),
            )
        ]
    )
    fig.update_layout(
        title=f"Sensitivity of the {html.escape(friendly(output).lower())} (% per % of the parameter)"
        "<br><sup>⚠ and hatched: the two methods disagree (hover for why)</sup>",
        xaxis_title="normalized sensitivity (% change of the output per % change of the parameter)",
        barmode="group",
        height=160 + 40 * len(rows),
        margin={"l": 240, "t": 90},
        font={"size": 14},
        legend={"orientation": "h", "y": -0.08, "yanchor": "top"},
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
        body["rows"] = [{**r, "name": friendly(r["parameter"])} for r in _rows(st["sensitivity"], output)]
        body["agreement"] = agreement_text(st["sensitivity"])
    return body


def agreement_text(table: dict[str, Any]) -> str:
    """What the page says about the two methods: agreement only over the rows that agree, the others counted."""
    ag = table.get("agreement")
    if not ag:
        return (
            "The two methods were not compared entry by entry for this table (computed by an older version)."
        )
    text = (
        f"The two methods agree within {100 * ag['max_relative_difference_agreeing']:.1f} % on {ag['agreeing']} "
        f"of {ag['entries']} entries"
    )
    if ag["disagreeing"]:
        return text + f"; {ag['disagreeing']} disagree and are marked ⚠ (the reason is beside each)."
    return text + "."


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
def create_sensitivity(
    sid: SolveIdPath, client: ClientDep, conn: RedisDep, settings: SettingsDep
) -> JSONResponse:
    scenario, plain = _finished_scenario(conn, sid)
    st = _status(conn, plain)
    if st["status"] == "finished":
        return JSONResponse(_body(sid, st, OUTPUTS[1]), status_code=200)
    if st["status"] in ("none", "failed"):
        job_id = store.sensitivity_job_id(plain)
        # rate limit and caps (429/503), charged the solves it makes (admit clips a weight to the limits)
        with admit(conn, client, settings, [job_id], weights={job_id: SENSITIVITY_SOLVES}):
            if st["status"] == "failed":
                Job.fetch(
                    store.sensitivity_job_id(plain), connection=conn, serializer=JSONSerializer
                ).delete()
            try:
                solves.queue_for(conn, settings).enqueue_call(
                    store.SENSITIVITY_TASK,
                    kwargs={"scenario": scenario, "time_limit_s": settings.solver_time_limit_s},
                    timeout=settings.job_timeout_s,
                    result_ttl=settings.job_result_ttl_s,
                    failure_ttl=settings.job_failure_ttl_s,
                    job_id=store.sensitivity_job_id(plain),
                    unique=True,
                    meta={store.JOB_CLIENT_META: client},  # a long job: workers share slots per client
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
    dependencies=[Depends(figure_slot)],  # the bar chart is built here (app/limits.py)
)
def read_sensitivity(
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

"""/studies: sweep a base scenario over one or two fields (each point an ordinary cached solve), follow the study,
read its summary curves and its actuator requirements (the envelope over its points)."""

from __future__ import annotations

import csv
import io
from typing import Annotated, Any

from fastapi import APIRouter, Body, Depends, Path
from fastapi.responses import JSONResponse
from starlette.responses import Response

from app import actuators, labels, study_state, study_store
from app.api.responses import (
    INVALID,
    NOT_FINISHED,
    RATE_LIMITED,
    RETRY_AFTER,
    TOO_LARGE,
    UNAVAILABLE,
    problem,
)
from app.deps import ClientDep, RedisDep, SettingsDep
from app.errors import Problem
from app.limits import figure_slot
from app.study_figures import study_figures, torque_velocity_figure
from app.study_schemas import STUDY_MAX_POINTS, StudyActuatorsPublic, StudyCreate, StudyPublic
from solver.result import Result

router = APIRouter(prefix="/studies", tags=["studies"])

StudyIdPath = Annotated[
    str, Path(description="the study id (sha256 of its canonical definition, 64 hex digits)")
]
STUDY_NOT_FOUND = problem(
    "No study with this id",
    example={
        "type": "https://sts-optimizer.example/problems/not-found",
        "title": "Unknown study",
        "status": 404,
        "detail": "no study with id 0000",
    },
)
_EXAMPLES: dict[str, Any] = {
    "seat_height": {
        "summary": "five seat heights (the paper's GRF trend)",
        "value": {
            "base": {"num_nodes": 50},
            "sweep": [{"field": "seat_height_pct", "values": [70, 85, 100, 115, 130]}],
            "label": "seat height",
        },
    },
    "two_fields": {
        "summary": "duration x knee effort weight, as a range and a list",
        "value": {
            "base": {"num_nodes": 50},
            "sweep": [
                {"field": "duration_s", "start": 1.0, "stop": 2.2, "num": 4},
                {"field": "knee_effort_weight", "values": [1, 5]},
            ],
        },
    },
}


def _unknown(study_id: str) -> Problem:
    return Problem(404, "Unknown study", f"no study with id {study_id}", slug="not-found")


def _public(conn: Any, study_id: str, client: str, settings: Any) -> dict[str, Any]:
    label = labels.recall_one(conn, client, labels.STUDY, study_id)
    public = study_state.state(
        conn, study_id, label, summary_ttl_s=settings.result_ttl_s, figures=study_figures
    )
    if public is None:
        raise _unknown(study_id)
    study_store.release_if_ended(conn, study_id, public.status, settings)  # held while its points ran
    return public.model_dump(mode="json")


@router.post(
    "",
    response_model=StudyPublic,
    status_code=200,
    summary="Start a study (a sweep over one or two fields)",
    description="Every generated scenario is validated (422 names the field, value and range: e.g. "
    "`seat_height_pct` swept over [60, 100] is refused, 60 being below 65); at most "
    f"{STUDY_MAX_POINTS} solves. Each point is submitted as an ordinary, cached solve. `200` when every "
    "point is already finished, else `202` with `Location`. The same study gets the same id; posting it again "
    "resubmits failed points.",
    responses={
        202: {
            "description": "Accepted: points queued or running",
            "model": StudyPublic,
            "headers": RETRY_AFTER,
        },
        413: TOO_LARGE,
        422: INVALID,
        429: RATE_LIMITED,
        503: UNAVAILABLE,
    },
    dependencies=[Depends(figure_slot)],  # a finished study's figures are built here (app/limits.py)
)
def create_study(
    body: Annotated[StudyCreate, Body(openapi_examples=_EXAMPLES)],
    client: ClientDep,
    conn: RedisDep,
    settings: SettingsDep,
) -> Response:
    record = study_store.create(conn, body, settings, client)
    public = _public(conn, record["id"], client, settings)
    location = study_state.links(record["id"])["self"]
    if public["status"] == "finished":
        return JSONResponse(public, 200, headers={"Location": location})
    return JSONResponse(
        public, 202, headers={"Location": location, "Retry-After": str(settings.retry_after_s)}
    )


@router.get(
    "/{study_id}",
    response_model=StudyPublic,
    summary="A study's status, progress and summary curves",
    responses={404: STUDY_NOT_FOUND, 503: UNAVAILABLE},
    dependencies=[Depends(figure_slot)],
)
def read_study(study_id: StudyIdPath, client: ClientDep, conn: RedisDep, settings: SettingsDep) -> Response:
    public = _public(conn, study_id, client, settings)
    headers = (
        None if public["status"] in ("finished", "failed") else {"Retry-After": str(settings.retry_after_s)}
    )
    return JSONResponse(public, 200, headers=headers)


def _tables(
    conn: Any, study_id: str, points: bool, client: str
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    record = study_store.load(conn, study_id)
    if record is None:
        raise _unknown(study_id)
    pairs = study_store.finished_results(conn, record, client)
    if not pairs:
        raise Problem(
            409, "Study not finished", f"study {study_id} has no finished point yet", slug="not-finished"
        )
    tables = []
    for pt, result in pairs:
        tab = actuators.actuator_table(Result.from_dict(result), points=points)
        tab["index"], tab["values"] = pt["index"], pt["values"]
        tables.append(tab)
    return record, tables


def study_actuators(conn: Any, study_id: str, client: str) -> dict[str, Any]:
    _, tables = _tables(conn, study_id, points=False, client=client)
    keys = [{"solve_id": t["solve_id"], "values": t["values"]} for t in tables]
    return {
        "study_id": study_id,
        "conventions": actuators.CONVENTION,
        "points_included": len(tables),
        "joints": actuators.envelope(tables, keys),
        "points": tables,
    }


@router.get(
    "/{study_id}/actuators",
    response_model=StudyActuatorsPublic,
    summary="Actuator requirements over a study (the worst case over its finished points)",
    responses={404: STUDY_NOT_FOUND, 409: NOT_FINISHED, 503: UNAVAILABLE},
)
def read_study_actuators(study_id: StudyIdPath, client: ClientDep, conn: RedisDep) -> StudyActuatorsPublic:
    return StudyActuatorsPublic.model_validate(study_actuators(conn, study_id, client))


@router.get(
    "/{study_id}/actuators.csv",
    summary="Actuator requirements over a study as CSV",
    description="One row per point and joint (swept values first), then one `envelope` row per joint.",
    response_class=Response,
    responses={
        200: {"content": {"text/csv": {"schema": {"type": "string"}}}, "description": "CSV"},
        404: STUDY_NOT_FOUND,
        409: NOT_FINISHED,
        503: UNAVAILABLE,
    },
)
def read_study_actuators_csv(study_id: StudyIdPath, client: ClientDep, conn: RedisDep) -> Response:
    body = study_actuators(conn, study_id, client)
    fields = list(body["points"][0]["values"])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["point", "solve_id", *fields, "joint", *actuators.METRICS])
    for tab in body["points"]:
        for row in actuators.table_csv_rows(tab):
            w.writerow([tab["index"], tab["solve_id"], *(tab["values"][f] for f in fields), *row])
    for j, env in body["joints"].items():
        w.writerow(["envelope", "", *([""] * len(fields)), j, *(env[m]["value"] for m in actuators.METRICS)])
    return Response(
        buf.getvalue(),
        media_type="text/csv; charset=utf-8",
        headers={"Content-Disposition": f'attachment; filename="sts-study-{study_id[:12]}-actuators.csv"'},
    )


@router.get(
    "/{study_id}/actuators/figure",
    summary="Torque-velocity points of every finished point, per joint (Plotly JSON)",
    responses={404: STUDY_NOT_FOUND, 409: NOT_FINISHED, 503: UNAVAILABLE},
    dependencies=[Depends(figure_slot)],
)
def read_study_actuators_figure(study_id: StudyIdPath, client: ClientDep, conn: RedisDep) -> dict[str, Any]:
    _, tables = _tables(conn, study_id, points=True, client=client)
    names = [", ".join(f"{f}={v:g}" for f, v in t["values"].items()) for t in tables]
    title = f"{labels.recall_one(conn, client, labels.STUDY, study_id) or 'Study'}: torque-velocity points"
    return torque_velocity_figure(tables, names, title)

"""/compare: Plotly figures overlaying several finished solves."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Depends, Query
from fastapi.responses import Response

from app.api.responses import INVALID, NOT_FINISHED, NOT_FOUND, UNAVAILABLE
from app.compare_cache import compare_body
from app.deps import ClientDep, RedisDep, SettingsDep
from app.errors import Problem
from app.figures import compare_figures
from app.limits import compare_slot
from app.schemas import ComparePublic
from app.summary import compare_summary
from solver.result import Result

IDS_PATTERN = r"^[^,]*[^,\s][^,]*(,[^,]*[^,\s][^,]*){0,11}$"
router = APIRouter(tags=["compare"])


@router.get(
    "/compare",
    response_model=ComparePublic,
    summary="Figures comparing finished solves",
    description="Plotly figure JSON for joint torques (N·m and N·m/kg), joint angles, angular velocities, GRF "
    "(N and BW), seat force, the centre of mass path and the centre of pressure; x axis % of the movement, phase "
    "events marked, literature ranges as grey bands, legend from the labels (HTML-escaped); and the result in plain "
    "words (`summary`). Built once per ordered set of ids and kept: results never change for an id.",
    responses={404: NOT_FOUND, 409: NOT_FINISHED, 422: INVALID, 503: UNAVAILABLE},
    dependencies=[
        Depends(compare_slot)
    ],  # bounded concurrency: /health and the rest stay fast (app/limits.py)
)
def read_compare(
    ids: Annotated[
        str,
        Query(
            # 1 to 12 comma-separated ids, each with something in it (the route also checks the count setting)
            pattern=IDS_PATTERN,
            description="comma-separated solve ids",
            examples=["a1b2...,c3d4..."],
        ),
    ],
    client: ClientDep,
    conn: RedisDep,
    settings: SettingsDep,
) -> Response:
    wanted = _wanted(ids, settings.compare_max_ids)
    # built once per ordered set of ids and this client's labels of them (results never change): app.compare_cache
    return Response(compare_body(conn, wanted, client, _answer), media_type="application/json")


def _answer(results: list[Result]) -> dict[str, Any]:
    return {**compare_figures(results), "summary": compare_summary(results)}


def _wanted(ids: str, most: int) -> list[str]:
    wanted = list(dict.fromkeys(i.strip() for i in ids.split(",") if i.strip()))
    if not wanted or len(wanted) > most:
        raise Problem(
            422,
            "Invalid request",
            f"ids must list 1 to {most} solve ids",
            slug="validation",
            errors=[
                {
                    "field": "ids",
                    "value": ids,
                    "message": f"ids must list 1 to {most} comma-separated solve ids, got {len(wanted)}",
                }
            ],
        )
    return wanted

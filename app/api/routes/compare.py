"""/compare: Plotly figures overlaying several finished solves."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app import solves
from app.api.responses import INVALID, NOT_FINISHED, NOT_FOUND, UNAVAILABLE
from app.deps import ClientDep, RedisDep, SettingsDep
from app.errors import Problem
from app.figures import compare_figures
from app.schemas import ComparePublic

IDS_PATTERN = r"^[^,]*[^,\s][^,]*(,[^,]*[^,\s][^,]*){0,11}$"
router = APIRouter(tags=["compare"])


@router.get(
    "/compare",
    response_model=ComparePublic,
    summary="Figures comparing finished solves",
    description="Plotly figure JSON for joint torques (N·m and N·m/kg), joint angles, angular velocities, GRF "
    "(N and BW), seat force and the centre of mass path; x axis % of the movement, phase events marked, legend "
    "from the labels (HTML-escaped).",
    responses={404: NOT_FOUND, 409: NOT_FINISHED, 422: INVALID, 503: UNAVAILABLE},
)
def compare(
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
) -> ComparePublic:
    wanted = list(dict.fromkeys(i.strip() for i in ids.split(",") if i.strip()))
    if not wanted or len(wanted) > settings.compare_max_ids:
        raise Problem(
            422,
            "Invalid request",
            f"ids must list 1 to {settings.compare_max_ids} solve ids",
            slug="validation",
            errors=[
                {
                    "field": "ids",
                    "value": ids,
                    "message": f"ids must list 1 to {settings.compare_max_ids} "
                    f"comma-separated solve ids, got {len(wanted)}",
                }
            ],
        )
    results = solves.finished_results(conn, wanted, client)  # each with this client's label (app.labels)
    return ComparePublic.model_validate(compare_figures(results))

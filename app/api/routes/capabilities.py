"""/capabilities: what can this person do? The lowest seat, the least assistance, the best duration, as a search
over ordinary cached solves (202 plus progress, like a study)."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Path
from fastapi.responses import JSONResponse
from starlette.responses import Response

from app import capabilities
from app.api.responses import INVALID, RATE_LIMITED, RETRY_AFTER, TOO_LARGE, UNAVAILABLE, problem
from app.capability_schemas import CapabilityCreate, CapabilityPublic
from app.deps import ClientDep, RedisDep, SettingsDep
from app.errors import Problem

router = APIRouter(prefix="/capabilities", tags=["capabilities"])
CapabilityIdPath = Annotated[
    str, Path(description="the question's id (sha256 of its definition, 64 hex digits)")
]
NOT_FOUND = problem(
    "No capability question with this id",
    example={
        "type": "https://sts-optimizer.example/problems/not-found",
        "title": "Unknown capability question",
        "status": 404,
        "detail": "no question with id 0000",
    },
)
_EXAMPLES: dict[str, Any] = {
    "lowest_seat": {
        "summary": "the lowest seat a weak person can rise from",
        "value": {"question": "lowest_seat", "base": {"num_nodes": 50, "knee_strength_pct": 40}},
    },
    "least_assistance": {
        "summary": "the least knee and hip share for a frail person",
        "value": {
            "question": "least_assistance",
            "joints": "both",
            "base": {
                "num_nodes": 50,
                "knee_extensor_torque_Nm": 10,
                "knee_measured_angle_deg": 60,
                "hip_extensor_torque_Nm": 10,
                "hip_measured_angle_deg": 70,
            },
        },
    },
    "best_duration": {
        "summary": "the fastest rise within the strength bounds",
        "value": {"question": "best_duration", "goal": "fastest", "base": {"num_nodes": 50}},
    },
}


def _answer(body: dict[str, Any], settings: Any, created: bool) -> Response:
    public = CapabilityPublic.model_validate(body).model_dump(mode="json")
    location = public["links"]["self"]
    if public["status"] in ("finished", "failed"):
        return JSONResponse(public, 200, headers={"Location": location})
    return JSONResponse(
        public,
        202 if created else 200,
        headers={"Location": location, "Retry-After": str(settings.retry_after_s)},
    )


@router.post(
    "",
    response_model=CapabilityPublic,
    summary="Ask a capability question (lowest seat, least assistance, best duration)",
    description="The base scenario is validated (422 names the field, value and range). `200` with the answer "
    "when it was asked before, else `202` with `Location`: GET it for the probes so far and, when finished, "
    "the answer (`lowest_seat_height_pct`, `least_assist_pct` or `best_duration_s`), the bracket, every probe "
    "with its verdict (can rise / cannot rise: proved infeasible by the solver / not found within the budget) "
    "and the evidence of the blocking bound. Each probe is an ordinary cached solve.",
    responses={
        202: {"description": "Accepted: the search is queued or running", "headers": RETRY_AFTER},
        413: TOO_LARGE,
        422: INVALID,
        429: RATE_LIMITED,
        503: UNAVAILABLE,
    },
)
def create_capability(
    body: Annotated[CapabilityCreate, Body(openapi_examples=_EXAMPLES)],
    client: ClientDep,
    conn: RedisDep,
    settings: SettingsDep,
) -> Response:
    return _answer(capabilities.submit(conn, body, settings, client), settings, created=True)


@router.get(
    "/{capability_id}",
    response_model=CapabilityPublic,
    summary="A capability question's status, probes so far and answer",
    responses={404: NOT_FOUND, 503: UNAVAILABLE},
)
def read_capability(capability_id: CapabilityIdPath, conn: RedisDep, settings: SettingsDep) -> Response:
    body = capabilities.state(conn, capability_id)
    if body is None:
        raise Problem(
            404, "Unknown capability question", f"no question with id {capability_id}", slug="not-found"
        )
    capabilities.release_if_ended(conn, capability_id, body["status"], settings)  # held while it ran
    return _answer(body, settings, created=False)

"""/solves/{id}/convergence: the same scenario at twice the nodes, and how much the answer moved
(the report itself: app/convergence.py)."""

from __future__ import annotations

import json
from typing import Any

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from starlette.responses import Response

from app import labels, solves
from app.api.responses import (
    INVALID,
    NOT_FINISHED,
    NOT_FOUND,
    RATE_LIMITED,
    RETRY_AFTER,
    UNAVAILABLE,
    problem,
)
from app.config import Settings
from app.convergence import convergence_report, fine_scenario
from app.deps import ClientDep, RedisDep, SettingsDep, SolveIdPath
from app.errors import Problem
from app.security import admit
from app.study_schemas import ConvergencePublic
from solver.result import Result

router = APIRouter(prefix="/solves", tags=["solves"])

_ACCEPTED = {
    "description": "the 2N solve is queued or running",
    "model": ConvergencePublic,
    "headers": RETRY_AFTER,
}
_RESPONSES: dict[int | str, dict[str, Any]] = {
    202: _ACCEPTED,
    404: NOT_FOUND,
    409: NOT_FINISHED,
    422: INVALID,
    429: RATE_LIMITED,
    503: UNAVAILABLE,
}


def _response(coarse: Result, st: solves.SolveState, settings: Settings) -> Response:
    fine = Result.from_json(st.result_raw) if st.result_raw is not None else None
    body = ConvergencePublic.model_validate(convergence_report(coarse, st.id, fine, st.status))
    if st.status in ("finished", "failed"):
        return JSONResponse(body.model_dump(mode="json"), 200)
    return JSONResponse(
        body.model_dump(mode="json"), 202, headers={"Retry-After": str(settings.retry_after_s)}
    )


@router.post(
    "/{solve_id}/convergence",
    response_model=ConvergencePublic,
    summary="Convergence report: submit the same scenario at 2N nodes",
    description="The solve must be finished and have N <= 200 nodes. Submits (or finds in the cache) the same "
    "scenario at 2N nodes as an ordinary solve; `200` with the relative changes in objective, per-joint peak "
    "torques, peak GRF and seat-off once it is finished, else `202` (poll GET on the same URL).",
    responses=_RESPONSES,
)
def create_convergence(
    solve_id: SolveIdPath, client: ClientDep, conn: RedisDep, settings: SettingsDep
) -> Response:
    raw = solves.result_raw_for(conn, solve_id, client)
    stored = json.loads(raw)
    fine_sc = fine_scenario(stored["scenario"], stored.get("label"))
    _, st = solves.submit(conn, fine_sc, settings, on_miss=lambda ids: admit(conn, client, settings, ids))
    labels.remember(conn, client, labels.SOLVE, {st.id: fine_sc.label}, settings.result_ttl_s)
    return _response(Result.from_json(raw), st, settings)


@router.get(
    "/{solve_id}/convergence",
    response_model=ConvergencePublic,
    summary="Convergence report (after POST on the same URL)",
    responses={
        **_RESPONSES,
        404: problem("No such solve, or no convergence report requested yet (POST first)"),
    },
)
def read_convergence(solve_id: SolveIdPath, conn: RedisDep, settings: SettingsDep) -> Response:
    coarse = solves.typed_result_for(conn, solve_id)
    st = solves.state(conn, fine_scenario(coarse.scenario, coarse.label).scenario_id())
    if st is None:
        raise Problem(
            404,
            "Convergence not requested",
            f"no 2N solve for {solve_id} yet; POST to this URL to start one",
            slug="not-found",
        )
    return _response(coarse, st, settings)

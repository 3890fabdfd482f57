"""/solves/{id}/actuators: a finished solve's actuator requirements per joint, as JSON, CSV and a figure."""

from __future__ import annotations

import csv
import io
from typing import Any

from fastapi import APIRouter, Depends
from starlette.responses import Response

from app import actuators, solves
from app.api.responses import FINISHED_ONLY, attachment, file_responses
from app.deps import ClientDep, RedisDep, SolveIdPath
from app.limits import figure_slot
from app.study_figures import torque_velocity_figure
from app.study_schemas import ActuatorsPublic

router = APIRouter(prefix="/solves", tags=["solves"])


@router.get(
    "/{solve_id}/actuators",
    response_model=ActuatorsPublic,
    summary="Actuator requirements per joint",
    description="Per joint: peak |torque| (N·m, N·m/kg), RMS torque, peak positive and negative mechanical power, "
    "positive and negative work, peak |angular velocity|, range of motion, and the torque-velocity points. "
    + actuators.CONVENTION
    + ".",
    responses=FINISHED_ONLY,
)
def read_solve_actuators(solve_id: SolveIdPath, client: ClientDep, conn: RedisDep) -> ActuatorsPublic:
    return ActuatorsPublic.model_validate(
        actuators.actuator_table(solves.typed_result_for(conn, solve_id, client))
    )


@router.get(
    "/{solve_id}/actuators.csv",
    summary="Actuator requirements as CSV (one row per joint)",
    response_class=Response,
    responses=file_responses("text/csv", "CSV"),
)
def read_solve_actuators_csv(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    table = actuators.actuator_table(solves.typed_result_for(conn, solve_id), points=False)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["joint", *actuators.METRICS])
    w.writerows(actuators.table_csv_rows(table))
    return attachment(buf.getvalue(), "text/csv; charset=utf-8", f"sts-{solve_id[:12]}-actuators.csv")


@router.get(
    "/{solve_id}/actuators/figure",
    summary="Torque-velocity points per joint (Plotly JSON)",
    responses=FINISHED_ONLY,
    dependencies=[Depends(figure_slot)],  # a Plotly figure per request (app/limits.py)
)
def read_solve_actuators_figure(solve_id: SolveIdPath, client: ClientDep, conn: RedisDep) -> dict[str, Any]:
    result = solves.typed_result_for(conn, solve_id, client)
    name = result.label or solve_id[:8]
    return torque_velocity_figure(
        [actuators.actuator_table(result)], [str(name)], f"{name}: torque-velocity points"
    )

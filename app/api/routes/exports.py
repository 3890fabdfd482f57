"""/solves/{id}/result.json and the OpenSim files (.sto, .mot): a finished solve's result as files to keep.
(The CSV, /solves/{id}/result.csv, is with the solve itself: app/api/routes/solves.py.)"""

from __future__ import annotations

from fastapi import APIRouter
from starlette.responses import Response

from app import opensim, solves
from app.api.responses import attachment, file_responses
from app.deps import ClientDep, RedisDep, SolveIdPath

router = APIRouter(prefix="/solves", tags=["solves"])
_TEXT = "text/plain; charset=utf-8"


@router.get(
    "/{solve_id}/result.json",
    summary="The result as a JSON file",
    response_class=Response,
    responses=file_responses(
        "application/json",
        "the result JSON (as in the solve's `result`), an object",
        {"type": "object", "additionalProperties": True},
    ),
)
def read_result_json(solve_id: SolveIdPath, client: ClientDep, conn: RedisDep) -> Response:
    return attachment(
        solves.result_raw_for(conn, solve_id, client), "application/json", f"sts-{solve_id[:12]}.json"
    )


@router.get(
    "/{solve_id}/states.sto",
    summary="Joint angles and speeds as an OpenSim storage file",
    description="OpenSim .sto (version=1, inDegrees=yes): time, one column per joint angle (deg, flexion +, "
    "ankle dorsiflexion +), then `<angle>_u` speeds (deg/s).",
    response_class=Response,
    responses=file_responses("text/plain", "OpenSim storage"),
)
def read_states_sto(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    text = opensim.states_sto(solves.result_for(conn, solve_id), name=f"sts_{solve_id[:12]}_states")
    return attachment(text, _TEXT, f"sts-{solve_id[:12]}-states.sto")


@router.get(
    "/{solve_id}/controls.sto",
    summary="Joint torques as an OpenSim storage file",
    description="OpenSim .sto (version=1, inDegrees=no): time, `<joint>_torque` in N·m (extensor +, ankle "
    "plantarflexor +).",
    response_class=Response,
    responses=file_responses("text/plain", "OpenSim storage"),
)
def read_controls_sto(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    text = opensim.controls_sto(solves.result_for(conn, solve_id), name=f"sts_{solve_id[:12]}_controls")
    return attachment(text, _TEXT, f"sts-{solve_id[:12]}-controls.sto")


@router.get(
    "/{solve_id}/forces.mot",
    summary="Ground reaction and seat force as OpenSim external loads (.mot)",
    description="OpenSim ExternalLoads columns: ground_force_vx/vy/vz (N), ground_force_px/py/pz (m, at the centre "
    "of pressure), ground_torque_x/y/z (N·m), and the same with the prefix seat_ (applied at the hip joint). "
    "x forward, y up, z lateral.",
    response_class=Response,
    responses=file_responses("text/plain", "OpenSim motion file"),
)
def read_forces_mot(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    text = opensim.forces_mot(solves.result_for(conn, solve_id), name=f"sts_{solve_id[:12]}_external_loads")
    return attachment(text, _TEXT, f"sts-{solve_id[:12]}-forces.mot")

"""/solves/{id}/result.json and the OpenSim files (.sto, .mot): a finished solve's result as files to keep.
(The CSV, /solves/{id}/result.csv, is with the solve itself: app/api/routes/solves.py.)"""

from __future__ import annotations

from collections.abc import Callable

from fastapi import APIRouter
from starlette.responses import Response

from app import opensim, solves
from app.api.responses import attachment, file_responses
from app.deps import ClientDep, RedisDep, SolveIdPath

router = APIRouter(prefix="/solves", tags=["solves"])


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
    raw = solves.result_raw_for(conn, solve_id, client)
    return attachment(raw, "application/json", f"sts-{solve_id[:12]}.json")


# The OpenSim files: (file, writer of app/opensim.py, the name inside it, summary, description, content)
_OPENSIM_FILES = (
    (
        "states.sto",
        opensim.states_sto,
        "states",
        "Joint angles and speeds as an OpenSim storage file",
        "OpenSim .sto (version=1, inDegrees=yes): time, one column per joint angle (deg, flexion +, ankle "
        "dorsiflexion +), then `<angle>_u` speeds (deg/s).",
        "OpenSim storage",
    ),
    (
        "controls.sto",
        opensim.controls_sto,
        "controls",
        "Joint torques as an OpenSim storage file",
        "OpenSim .sto (version=1, inDegrees=no): time, `<joint>_torque` in N·m (extensor +, ankle plantarflexor +).",
        "OpenSim storage",
    ),
    (
        "forces.mot",
        opensim.forces_mot,
        "external_loads",
        "Ground reaction and seat force as OpenSim external loads (.mot)",
        "OpenSim ExternalLoads columns: ground_force_vx/vy/vz (N), ground_force_px/py/pz (m, at the centre of "
        "pressure), ground_torque_x/y/z (N·m), and the same with the prefix seat_ (applied at the hip joint). x "
        "forward, y up, z lateral.",
        "OpenSim motion file",
    ),
)


def _opensim_route(
    file: str, writer: Callable[..., str], kind: str, summary: str, description: str, what: str
) -> None:
    """GET /solves/{id}/<file>, handled by read_<file> (read_states_sto, ...): the result as `writer` writes it,
    named sts_<id>_<kind> inside, saved as sts-<id>-<file>."""

    def handler(solve_id: SolveIdPath, conn: RedisDep) -> Response:
        text = writer(solves.typed_result_for(conn, solve_id), name=f"sts_{solve_id[:12]}_{kind}")
        return attachment(text, "text/plain; charset=utf-8", f"sts-{solve_id[:12]}-{file}")

    handler.__name__ = handler.__qualname__ = "read_" + file.replace(".", "_")
    router.get(
        f"/{{solve_id}}/{file}",
        summary=summary,
        description=description,
        response_class=Response,
        responses=file_responses("text/plain", what),
    )(handler)


for _spec in _OPENSIM_FILES:
    _opensim_route(*_spec)

"""More of a finished solve: actuator requirements (JSON, CSV, figure), exports (JSON, OpenSim .sto/.mot) and the
convergence report (the same scenario at twice the nodes)."""

from __future__ import annotations

import csv
import io
import json
from typing import Any

from fastapi import APIRouter, Depends
from fastapi.responses import JSONResponse
from starlette.responses import Response

from app import actuators, labels, opensim, solves
from app.api.responses import (
    INVALID,
    NOT_FINISHED,
    NOT_FOUND,
    RATE_LIMITED,
    RETRY_AFTER,
    UNAVAILABLE,
    problem,
)
from app.deps import ClientDep, RedisDep, SettingsDep, SolveIdPath
from app.errors import Problem
from app.limits import figure_slot
from app.schemas import ScenarioCreate
from app.security import admit
from app.study_figures import torque_velocity_figure
from app.study_schemas import ActuatorsPublic, ConvergencePublic

router = APIRouter(prefix="/solves", tags=["solves"])
CONVERGENCE_MAX_NODES = 200  # N <= 200 so that 2N stays within num_nodes' range


def _result(conn: Any, sid: str, client: str | None = None) -> dict[str, Any]:
    return json.loads(_result_raw(conn, sid, client))


def _result_raw(conn: Any, sid: str, client: str | None = None) -> bytes:
    """The finished result with the requesting client's label (app.labels); without a client, no label."""
    label = None if client is None else labels.recall_one(conn, client, labels.SOLVE, sid)
    return solves.finished_result_raw(conn, sid, label)


def _text(text: str, media: str, filename: str) -> Response:
    return Response(
        text, media_type=media, headers={"Content-Disposition": f'attachment; filename="{filename}"'}
    )


_FINISHED_ONLY: dict[int | str, dict[str, Any]] = {404: NOT_FOUND, 409: NOT_FINISHED, 503: UNAVAILABLE}


def _file(
    media: str, description: str, schema: dict[str, Any] | None = None
) -> dict[int | str, dict[str, Any]]:
    return {
        200: {"content": {media: {"schema": schema or {"type": "string"}}}, "description": description},
        **_FINISHED_ONLY,
    }


@router.get(
    "/{solve_id}/actuators",
    response_model=ActuatorsPublic,
    summary="Actuator requirements per joint",
    description="Per joint: peak |torque| (N·m, N·m/kg), RMS torque, peak positive and negative mechanical power, "
    "positive and negative work, peak |angular velocity|, range of motion, and the torque-velocity points. "
    + actuators.CONVENTION
    + ".",
    responses=_FINISHED_ONLY,
)
def solve_actuators(solve_id: SolveIdPath, client: ClientDep, conn: RedisDep) -> ActuatorsPublic:
    return ActuatorsPublic.model_validate(actuators.actuator_table(_result(conn, solve_id, client)))


@router.get(
    "/{solve_id}/actuators.csv",
    summary="Actuator requirements as CSV (one row per joint)",
    response_class=Response,
    responses=_file("text/csv", "CSV"),
)
def solve_actuators_csv(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    table = actuators.actuator_table(_result(conn, solve_id), points=False)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["joint", *actuators.METRICS])
    w.writerows(actuators.table_csv_rows(table))
    return _text(buf.getvalue(), "text/csv; charset=utf-8", f"sts-{solve_id[:12]}-actuators.csv")


@router.get(
    "/{solve_id}/actuators/figure",
    summary="Torque-velocity points per joint (Plotly JSON)",
    responses=_FINISHED_ONLY,
    dependencies=[Depends(figure_slot)],  # a Plotly figure per request (app/limits.py)
)
def solve_actuators_figure(solve_id: SolveIdPath, client: ClientDep, conn: RedisDep) -> dict[str, Any]:
    result = _result(conn, solve_id, client)
    name = result.get("label") or solve_id[:8]
    return torque_velocity_figure(
        [actuators.actuator_table(result)], [str(name)], f"{name}: torque-velocity points"
    )


@router.get(
    "/{solve_id}/result.json",
    summary="The result as a JSON file",
    response_class=Response,
    responses=_file(
        "application/json",
        "the result JSON (as in the solve's `result`), an object",
        {"type": "object", "additionalProperties": True},
    ),
)
def solve_json(solve_id: SolveIdPath, client: ClientDep, conn: RedisDep) -> Response:
    return Response(
        _result_raw(conn, solve_id, client),
        media_type="application/json",
        headers={"Content-Disposition": f'attachment; filename="sts-{solve_id[:12]}.json"'},
    )


@router.get(
    "/{solve_id}/states.sto",
    summary="Joint angles and speeds as an OpenSim storage file",
    description="OpenSim .sto (version=1, inDegrees=yes): time, one column per joint angle (deg, flexion +, "
    "ankle dorsiflexion +), then `<angle>_u` speeds (deg/s).",
    response_class=Response,
    responses=_file("text/plain", "OpenSim storage"),
)
def solve_states_sto(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    text = opensim.states_sto(_result(conn, solve_id), name=f"sts_{solve_id[:12]}_states")
    return _text(text, "text/plain; charset=utf-8", f"sts-{solve_id[:12]}-states.sto")


@router.get(
    "/{solve_id}/controls.sto",
    summary="Joint torques as an OpenSim storage file",
    description="OpenSim .sto (version=1, inDegrees=no): time, `<joint>_torque` in N·m (extensor +, ankle "
    "plantarflexor +).",
    response_class=Response,
    responses=_file("text/plain", "OpenSim storage"),
)
def solve_controls_sto(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    text = opensim.controls_sto(_result(conn, solve_id), name=f"sts_{solve_id[:12]}_controls")
    return _text(text, "text/plain; charset=utf-8", f"sts-{solve_id[:12]}-controls.sto")


@router.get(
    "/{solve_id}/forces.mot",
    summary="Ground reaction and seat force as OpenSim external loads (.mot)",
    description="OpenSim ExternalLoads columns: ground_force_vx/vy/vz (N), ground_force_px/py/pz (m, at the centre "
    "of pressure), ground_torque_x/y/z (N·m), and the same with the prefix seat_ (applied at the hip joint). "
    "x forward, y up, z lateral.",
    response_class=Response,
    responses=_file("text/plain", "OpenSim motion file"),
)
def solve_forces_mot(solve_id: SolveIdPath, conn: RedisDep) -> Response:
    text = opensim.forces_mot(_result(conn, solve_id), name=f"sts_{solve_id[:12]}_external_loads")
    return _text(text, "text/plain; charset=utf-8", f"sts-{solve_id[:12]}-forces.mot")


# --- convergence ------------------------------------------------------------------------------------------------
def _change(coarse: float | None, fine: float | None) -> dict[str, float | None]:
    if coarse is None or fine is None:
        return {"coarse": coarse, "fine": fine, "change": None, "relative_change": None}
    rel = (fine - coarse) / abs(coarse) if coarse else None
    return {"coarse": coarse, "fine": fine, "change": fine - coarse, "relative_change": rel}


def convergence_report(
    coarse: dict[str, Any], fine_id: str, fine: dict[str, Any] | None, status: str
) -> dict:
    n = int(coarse["scenario"]["num_nodes"])
    out: dict[str, Any] = {
        "coarse_id": coarse["scenario_id"],
        "fine_id": fine_id,
        "num_nodes": {"coarse": n, "fine": 2 * n},
        "status": status,
        "links": {
            "coarse": solves.links(coarse["scenario_id"])["self"],
            "fine": solves.links(fine_id)["self"],
        },
    }
    if fine is None:
        return out
    out["objective"] = _change(coarse["solver"]["objective"], fine["solver"]["objective"])
    out["peak_torque_Nm"] = {
        j: _change(
            coarse["peaks"]["joints"][j]["peak_abs_torque_Nm"],
            fine["peaks"]["joints"][j]["peak_abs_torque_Nm"],
        )
        for j in coarse["joints"]
    }
    out["peak_grf_N"] = _change(coarse["peaks"]["grf_vertical_max_N"], fine["peaks"]["grf_vertical_max_N"])
    out["seat_off_pct"] = _change(coarse["phases"]["seat_off"]["pct"], fine["phases"]["seat_off"]["pct"])
    rels = [out["objective"]["relative_change"], out["peak_grf_N"]["relative_change"]]
    rels += [c["relative_change"] for c in out["peak_torque_Nm"].values()]
    known = [abs(r) for r in rels if r is not None]
    out["max_abs_relative_change"] = max(known) if known else None
    return out


def _fine_scenario(coarse: dict[str, Any]) -> ScenarioCreate:
    n = int(coarse["scenario"]["num_nodes"])
    if n > CONVERGENCE_MAX_NODES:
        raise Problem(
            422,
            "Invalid request",
            f"num_nodes = {n}: a convergence report needs N <= {CONVERGENCE_MAX_NODES} (2N <= 400)",
            slug="validation",
            errors=[
                {
                    "field": "num_nodes",
                    "value": n,
                    "message": f"num_nodes = {n}: a convergence report needs N <= {CONVERGENCE_MAX_NODES} "
                    "(2N within num_nodes' range 20 to 400)",
                }
            ],
        )
    label = coarse.get("label")
    fine_label = f"{label} (2N)"[:80] if label else None
    return ScenarioCreate.model_validate({**coarse["scenario"], "num_nodes": 2 * n, "label": fine_label})


_CONVERGENCE_RESPONSES: dict[int | str, dict[str, Any]] = {
    404: NOT_FOUND,
    409: NOT_FINISHED,
    422: INVALID,
    429: RATE_LIMITED,
    503: UNAVAILABLE,
}


@router.post(
    "/{solve_id}/convergence",
    response_model=ConvergencePublic,
    summary="Convergence report: submit the same scenario at 2N nodes",
    description="The solve must be finished and have N <= 200 nodes. Submits (or finds in the cache) the same "
    "scenario at 2N nodes as an ordinary solve; `200` with the relative changes in objective, per-joint peak "
    "torques, peak GRF and seat-off once it is finished, else `202` (poll GET on the same URL).",
    responses={
        202: {
            "description": "the 2N solve is queued or running",
            "model": ConvergencePublic,
            "headers": RETRY_AFTER,
        },
        **_CONVERGENCE_RESPONSES,
    },
)
def create_convergence(
    solve_id: SolveIdPath, client: ClientDep, conn: RedisDep, settings: SettingsDep
) -> Response:
    coarse = _result(conn, solve_id, client)
    fine_sc = _fine_scenario(coarse)
    _, st = solves.submit(conn, fine_sc, settings, on_miss=lambda ids: admit(conn, client, settings, ids))
    labels.remember(conn, client, labels.SOLVE, {st.id: fine_sc.label}, settings.result_ttl_s)
    return _convergence_response(coarse, st, settings)


def _convergence_response(coarse: dict[str, Any], st: solves.SolveState, settings: Any) -> Response:
    fine = json.loads(st.result_raw) if st.result_raw is not None else None
    body = ConvergencePublic.model_validate(convergence_report(coarse, st.id, fine, st.status))
    if st.status in ("finished", "failed"):
        return JSONResponse(body.model_dump(mode="json"), 200)
    return JSONResponse(
        body.model_dump(mode="json"), 202, headers={"Retry-After": str(settings.retry_after_s)}
    )


@router.get(
    "/{solve_id}/convergence",
    response_model=ConvergencePublic,
    summary="Convergence report (after POST on the same URL)",
    responses={
        202: {
            "description": "the 2N solve is queued or running",
            "model": ConvergencePublic,
            "headers": RETRY_AFTER,
        },
        **_CONVERGENCE_RESPONSES,
        404: problem("No such solve, or no convergence report requested yet (POST first)"),
    },
)
def read_convergence(solve_id: SolveIdPath, conn: RedisDep, settings: SettingsDep) -> Response:
    coarse = _result(conn, solve_id)
    fine_sc = _fine_scenario(coarse)
    st = solves.state(conn, fine_sc.scenario_id())
    if st is None:
        raise Problem(
            404,
            "Convergence not requested",
            f"no 2N solve for {solve_id} yet; POST to this URL to start one",
            slug="not-found",
        )
    return _convergence_response(coarse, st, settings)

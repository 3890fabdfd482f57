"""The convergence report: the same scenario at twice the nodes, and how much the answer moved.

Reads the typed result (solver/result.py); no Redis, no routes (app/api/routes/convergence.py serves it)."""

from __future__ import annotations

from typing import Any

from app import solves
from app.errors import Problem
from app.schemas import ScenarioCreate
from solver.result import Result

CONVERGENCE_MAX_NODES = 200  # N <= 200 so that 2N stays within num_nodes' range


def _change(coarse: float | None, fine: float | None) -> dict[str, float | None]:
    if coarse is None or fine is None:
        return {"coarse": coarse, "fine": fine, "change": None, "relative_change": None}
    rel = (fine - coarse) / abs(coarse) if coarse else None
    return {"coarse": coarse, "fine": fine, "change": fine - coarse, "relative_change": rel}


def convergence_report(coarse: Result, fine_id: str, fine: Result | None, status: str) -> dict[str, Any]:
    """The ConvergencePublic body: the two ids and, once the 2N solve is finished, the changes."""
    n = int(coarse.scenario["num_nodes"])
    out: dict[str, Any] = {
        "coarse_id": coarse.scenario_id,
        "fine_id": fine_id,
        "num_nodes": {"coarse": n, "fine": 2 * n},
        "status": status,
        "links": {"coarse": solves.links(coarse.scenario_id)["self"], "fine": solves.links(fine_id)["self"]},
    }
    if fine is None:
        return out
    out["objective"] = _change(coarse.solver.objective, fine.solver.objective)
    out["peak_torque_Nm"] = {
        j: _change(coarse.peaks.joints[j].peak_abs_torque_Nm, fine.peaks.joints[j].peak_abs_torque_Nm)
        for j in coarse.joints
    }
    out["peak_grf_N"] = _change(coarse.peaks.grf_vertical_max_N, fine.peaks.grf_vertical_max_N)
    out["seat_off_pct"] = _change(coarse.phases.seat_off.pct, fine.phases.seat_off.pct)
    rels = [out["objective"]["relative_change"], out["peak_grf_N"]["relative_change"]]
    rels += [c["relative_change"] for c in out["peak_torque_Nm"].values()]
    known = [abs(r) for r in rels if r is not None]
    out["max_abs_relative_change"] = max(known) if known else None
    return out


def fine_scenario(scenario: dict[str, Any], label: str | None) -> ScenarioCreate:
    """The coarse solve's scenario (and label) at 2N nodes, labelled after it; 422 beyond CONVERGENCE_MAX_NODES.
    Takes the stored scenario, not the whole result: the request is admitted (or refused) before the result is
    read as a whole."""
    n = int(scenario["num_nodes"])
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
    fine_label = f"{label} (2N)"[:80] if label else None
    return ScenarioCreate.model_validate({**scenario, "num_nodes": 2 * n, "label": fine_label})

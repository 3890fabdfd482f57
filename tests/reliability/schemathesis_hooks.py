"""Schemathesis hooks for test_fuzz.py (loaded through SCHEMATHESIS_HOOKS).

JSON Schema cannot state two rules of a scenario: an assist profile's pct values rise strictly, and a joint has
either a share (assist_<joint>_pct > 0) or a profile, not both. A schema-valid body may break them, and the API
rightly answers 422 (tests/test_scenario.py checks those messages). So that positive_data_acceptance still guards
every other field of POST /solves, positive cases are made to obey the two rules here; negative cases are left
as drawn.
"""

from __future__ import annotations

from typing import Any

import schemathesis

from app.study_schemas import STUDY_MAX_POINTS
from solver.scenario import RANGES, fewest_nodes

SOLVES = "POST /api/v1/solves"
CAPABILITIES = "POST /api/v1/capabilities"
# A measured strength is a torque with its angle (solver/strength.py); a measured knee torque replaces
# knee_strength_pct (which then stays 100).
STRENGTH_PAIRS = (
    ("knee_extensor_torque_Nm", "knee_measured_angle_deg"),
    ("hip_extensor_torque_Nm", "hip_measured_angle_deg"),
)
STUDIES = "POST /api/v1/studies"
JOINTS = ("knee", "hip")


def _rising(points: list[Any]) -> list[Any]:
    """The same torques at strictly rising pct: the drawn pct values sorted, or evenly spaced if two are equal."""
    pcts = sorted(float(p[0]) for p in points)
    if any(b <= a for a, b in zip(pcts, pcts[1:], strict=False)):
        pcts = [100.0 * i / (len(points) - 1) for i in range(len(points))]
    return [[pct, p[1]] for pct, p in zip(pcts, points, strict=True)]


@schemathesis.hook
def map_case(ctx: Any, case: Any) -> Any:
    if ctx.operation is not None and ctx.operation.label == STUDIES:
        return _study_case(case)
    if ctx.operation is not None and ctx.operation.label == CAPABILITIES:
        return _capability_case(case)
    if ctx.operation is None or ctx.operation.label != SOLVES:
        return case
    meta = case.meta
    body = case.body
    if meta is None or not meta.generation.mode.is_positive or not isinstance(body, dict):
        return case
    _scenario_rules(body)
    return case


def _capability_case(case: Any) -> Any:
    """A question's rules the schema cannot state: a profile only for least_assistance, naming a joint, with
    rising pct; the base a valid scenario. Positive cases are made to obey them; negative cases are left as drawn."""
    meta, body = case.meta, case.body
    if meta is None or not meta.generation.mode.is_positive or not isinstance(body, dict):
        return case
    if isinstance(body.get("base"), dict):
        _scenario_rules(body["base"])
    profile = body.get("profile")
    if isinstance(profile, dict):
        if body.get("question") != "least_assistance" or not any(
            isinstance(profile.get(j), dict) for j in JOINTS
        ):
            body["profile"] = None
        else:
            for joint in JOINTS:
                own = profile.get(joint)
                if isinstance(own, dict) and isinstance(own.get("points"), list) and len(own["points"]) >= 2:
                    own["points"] = _rising(own["points"])
    return case


def _grid_rule(body: dict[str, Any]) -> None:
    """duration_s / num_nodes within the grid rule (solver.scenario.fewest_nodes): the node count raised to it."""
    duration, nodes = body.get("duration_s", 1.8), body.get("num_nodes", 100)
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in (duration, nodes))
    if numbers and 0.8 <= duration <= 4.0 and isinstance(nodes, int) and 20 <= nodes <= 400:
        body["num_nodes"] = max(nodes, fewest_nodes(float(duration)))


def _scenario_rules(body: dict[str, Any]) -> None:
    """Rising pct in each profile, a share or a profile per joint, not both, and a measured strength's torque
    with its angle (in place)."""
    for torque, angle in STRENGTH_PAIRS:
        if (body.get(torque) is None) != (body.get(angle) is None):
            body[torque] = body[angle] = None
    if body.get("knee_extensor_torque_Nm") is not None:
        body["knee_strength_pct"] = 100.0
    _grid_rule(body)
    profile = body.get("assist_profile")
    if not isinstance(profile, dict):
        return
    for joint in JOINTS:
        own = profile.get(joint)
        if not isinstance(own, dict) or not isinstance(own.get("points"), list) or len(own["points"]) < 2:
            continue
        own["points"] = _rising(own["points"])
        share = body.get(f"assist_{joint}_pct")
        if isinstance(share, int | float) and not isinstance(share, bool) and share > 0:
            body[f"assist_{joint}_pct"] = 0.0


def _clamp(field: Any, v: Any) -> Any:
    """A swept value inside its field's range; what is not a number is left as drawn."""
    if field not in RANGES or isinstance(v, bool) or not isinstance(v, int | float) or v != v:
        return v
    lo, hi = float(RANGES[field][0]), float(RANGES[field][1])
    out = min(max(float(v), lo), hi)
    return round(out) if field == "num_nodes" else out


def _swept_fields_own_their_rules(base: dict[str, Any], swept: set[Any]) -> None:
    """A swept field takes its values at every point, so the base must not hold what conflicts with it: a
    measured knee torque beside a swept knee_strength_pct, or a joint's profile beside its swept assistance share
    (in place)."""
    if "knee_strength_pct" in swept:
        base["knee_extensor_torque_Nm"] = base["knee_measured_angle_deg"] = None
    profile = base.get("assist_profile")
    for joint in JOINTS:
        if f"assist_{joint}_pct" in swept and isinstance(profile, dict):
            profile.pop(joint, None)
            if not any(isinstance(profile.get(j), dict) for j in JOINTS):
                base["assist_profile"] = None


def _study_case(case: Any) -> Any:
    """A study's rules the schema cannot state (one axis schema for every field): each swept value has its
    field's range, an axis gives values or start/stop/num, and the sweep has at most STUDY_MAX_POINTS points.
    Positive cases are made to obey them, so that positive_data_acceptance guards the rest of POST /studies (and
    `--checks all` can run without a per-operation exception); negative cases are left as drawn."""
    meta, body = case.meta, case.body
    if meta is None or not meta.generation.mode.is_positive or not isinstance(body, dict):
        return case
    sweep = body.get("sweep")
    if not isinstance(sweep, list):
        return case
    if isinstance(body.get("base"), dict):
        _scenario_rules(body["base"])
    if (
        len(sweep) == 2
        and all(isinstance(a, dict) for a in sweep)
        and sweep[0].get("field") == sweep[1].get("field")
    ):
        del sweep[1]  # the two swept fields must differ
    if isinstance(body.get("base"), dict):
        _swept_fields_own_their_rules(body["base"], {a.get("field") for a in sweep if isinstance(a, dict)})
    budget = STUDY_MAX_POINTS
    for axis in sweep:
        if not isinstance(axis, dict):
            continue
        field = axis.get("field")
        ranged = all(axis.get(k) is not None for k in ("start", "stop", "num"))
        if axis.get("values") is None and not ranged:
            axis["values"] = [RANGES[field][0] if field in RANGES else 1]  # values, or all of start/stop/num
        if isinstance(axis.get("values"), list):
            for key in ("start", "stop", "num"):
                axis.pop(key, None)
            values = [_clamp(field, v) for v in axis["values"]][: max(1, budget)]
            axis["values"] = values
            budget = max(1, budget // max(1, len(set(map(str, values)))))
        else:
            for key in ("start", "stop"):
                if key in axis:
                    axis[key] = _clamp(field, axis[key])
            num = axis.get("num")
            if isinstance(num, int) and not isinstance(num, bool):
                axis["num"] = min(max(num, 2), max(2, budget))
                budget = max(1, budget // axis["num"])
    return case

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

SOLVES = "POST /api/v1/solves"
JOINTS = ("knee", "hip")


def _rising(points: list[Any]) -> list[Any]:
    """The same torques at strictly rising pct: the drawn pct values sorted, or evenly spaced if two are equal."""
    pcts = sorted(float(p[0]) for p in points)
    if any(b <= a for a, b in zip(pcts, pcts[1:], strict=False)):
        pcts = [100.0 * i / (len(points) - 1) for i in range(len(points))]
    return [[pct, p[1]] for pct, p in zip(pcts, points, strict=True)]


@schemathesis.hook
def map_case(ctx: Any, case: Any) -> Any:
    if ctx.operation is None or ctx.operation.label != SOLVES:
        return case
    meta = case.meta
    body = case.body
    if meta is None or not meta.generation.mode.is_positive or not isinstance(body, dict):
        return case
    profile = body.get("assist_profile")
    if not isinstance(profile, dict):
        return case
    for joint in JOINTS:
        own = profile.get(joint)
        if not isinstance(own, dict) or not isinstance(own.get("points"), list) or len(own["points"]) < 2:
            continue
        own["points"] = _rising(own["points"])
        share = body.get(f"assist_{joint}_pct")
        if isinstance(share, int | float) and not isinstance(share, bool) and share > 0:
            body[f"assist_{joint}_pct"] = 0.0
    return case

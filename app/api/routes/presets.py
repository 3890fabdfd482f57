"""/presets: the paper's four experiments."""

from __future__ import annotations

from fastapi import APIRouter

from app.presets import presets
from app.schemas import PresetsPublic

router = APIRouter(tags=["presets"])


@router.get(
    "/presets",
    response_model=PresetsPublic,
    summary="The paper's four experiments as scenario lists",
    description="Duration (1.0, 1.3, 1.8, 2.3 s), knee effort weight (1, 5, 20), seat height (80, 100, "
    "120 % of knee height), initial trunk flexion (0, 30 deg); each a list of labelled scenarios, ready "
    "to POST to /solves.",
)
def read_presets() -> PresetsPublic:
    return PresetsPublic.model_validate({"presets": presets()})

"""The paper's four experiments as ready, labelled scenario lists (all other fields at their defaults)."""

from __future__ import annotations

from typing import Any

from app.schemas import ScenarioCreate

# name -> (title, field, values, label format)
EXPERIMENTS: dict[str, tuple[str, str, list[float], str]] = {
    "duration": ("Movement duration", "duration_s", [1.0, 1.3, 1.8, 2.3], "duration {:g} s"),
    "knee_effort": (
        "Knee effort weight (weak knee)",
        "knee_effort_weight",
        [1, 5, 20],
        "knee effort weight {:g}",
    ),
    "seat_height": ("Seat height", "seat_height_pct", [80, 100, 120], "seat height {:g} %"),
    "trunk_flexion": (
        "Initial trunk flexion",
        "trunk_flexion_deg",
        [0, 30],
        "initial trunk flexion {:g} deg",
    ),
}


def presets() -> list[dict[str, Any]]:
    out = []
    for name, (title, field, values, label) in EXPERIMENTS.items():
        scenarios = []
        for v in values:
            sc = ScenarioCreate.model_validate(
                {field: v, "label": label.format(v)}
            )  # validated like a request
            scenarios.append(sc.model_dump(mode="json", exclude_none=True))
        out.append(
            {
                "name": name,
                "title": title,
                "varies": field,
                "values": [float(v) for v in values],
                "scenarios": scenarios,
            }
        )
    return out

"""The scenario sets the benchmarks share: the paper's distinct scenarios and random valid ones (fixed seed)."""

from __future__ import annotations

from typing import Any

import numpy as np

from app.presets import EXPERIMENTS
from solver.scenario import RANGES, Scenario


def paper_scenarios() -> list[dict[str, Any]]:
    seen: dict[str, dict[str, Any]] = {}
    for _, field, values, _ in EXPERIMENTS.values():
        for v in values:
            sc = Scenario(**{field: v})
            seen.setdefault(sc.canonical_json(), {field: v})
    return list(seen.values())


def random_scenarios(count: int, seed: int) -> list[dict[str, Any]]:
    """Valid scenarios across the ranges (fixed seed): a quarter on the paper variant, half on de Leva bodies."""
    rng = np.random.default_rng(seed)

    def uniform(name: str) -> float:
        lo, hi, _, _ = RANGES[name]
        return float(rng.uniform(lo, hi))

    out = []
    for _ in range(count):
        fields: dict[str, Any] = {
            "duration_s": round(uniform("duration_s"), 2),
            "seat_height_pct": round(uniform("seat_height_pct"), 1),
            "knee_effort_weight": round(float(np.exp(rng.uniform(0, np.log(20)))), 2),
            "trunk_flexion_deg": round(uniform("trunk_flexion_deg") / 2, 1),
            "shank_angle_deg": round(uniform("shank_angle_deg"), 1),
            "model_variant": "paper" if rng.random() < 0.25 else "physical",
        }
        if rng.random() < 0.5:
            fields["body_mass_kg"] = round(float(rng.uniform(50, 100)), 1)
            fields["body_height_m"] = round(float(rng.uniform(1.55, 1.95)), 3)
        out.append(fields)
    return out

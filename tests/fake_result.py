"""A result-shaped dict without solving, for the figure and summary tests of the fast tier.

Shapes and keys as solver.solution.Solution.to_dict() makes them; the numbers are smooth made-up curves whose
peaks the tests choose. Never used where the physics matters (the slow tier solves for that)."""

from __future__ import annotations

import math
from typing import Any

JOINTS = ["ankle", "knee", "hip", "lumbar", "thoracic", "neck"]


def fake_result(
    sid: str = "a" * 64,
    label: str | None = "fake",
    n: int = 21,
    peaks_Nm: dict[str, float] | None = None,
    mass_kg: float = 67.08,
    seat_off_pct: float | None = 35.0,
    foot: bool = False,
) -> dict[str, Any]:
    peaks_Nm = peaks_Nm or {"ankle": -60.0, "knee": 150.0, "hip": 120.0, "lumbar": 20.0, "thoracic": 8.0, "neck": 1.0}
    pct = [100.0 * k / (n - 1) for k in range(n)]
    shape = [math.sin(math.pi * p / 100.0) for p in pct]  # 0 at the ends, 1 in the middle
    torque = {j: [peaks_Nm[j] * s for s in shape] for j in JOINTS}
    res: dict[str, Any] = {
        "scenario_id": sid,
        "label": label,
        "scenario": {"duration_s": 1.8, "seat_height_pct": 100.0, "knee_effort_weight": 1.0, "knee_strength_pct": 100.0,
                     "trunk_flexion_deg": 0.0, "num_nodes": n - 1},
        "body": {"name": "paper", "total_mass_kg": mass_kg},
        "body_weight_N": mass_kg * 9.81,
        "time_s": [1.8 * p / 100 for p in pct],
        "time_pct": pct,
        "joints": JOINTS,
        "torque_Nm": torque,
        "torque_Nm_per_kg": {j: [v / mass_kg for v in torque[j]] for j in JOINTS},
        "angle_deg": {j: [90 * (1 - p / 100) for p in pct] for j in JOINTS},
        "angular_velocity_deg_s": {j: [-50 * s for s in shape] for j in JOINTS},
        "grf_N": {"x": [0.0] * n, "y": [mass_kg * 9.81 * (0.5 + 0.8 * s) for s in shape]},
        "grf_bw": {"x": [0.0] * n, "y": [0.5 + 0.8 * s for s in shape]},
        "seat_force_N": {"x": [0.0] * n, "y": [300.0 * max(0.0, 1 - p / 35) for p in pct]},
        "com_m": {"x": [0.1 * p / 100 for p in pct], "y": [0.5 + 0.4 * p / 100 for p in pct]},
        "cop_x_m": [0.02 + 0.05 * s for s in shape],
        "phases": {
            "seat_off": {"pct": seat_off_pct, "t_s": None if seat_off_pct is None else 0.018 * seat_off_pct},
            "max_dorsiflexion": {"pct": 45.0, "t_s": 0.81},
            "end_of_extension": {"pct": 80.0, "t_s": 1.44},
        },
        "peaks": {
            "joints": {
                j: {
                    "max_extensor_torque_Nm": max(0.0, peaks_Nm[j]),
                    "max_flexor_torque_Nm": max(0.0, -peaks_Nm[j]),
                    "peak_abs_torque_Nm": abs(peaks_Nm[j]),
                    "peak_abs_torque_Nm_per_kg": abs(peaks_Nm[j]) / mass_kg,
                }
                for j in JOINTS
            },
            "grf_vertical_max_N": mass_kg * 9.81 * 1.3,
            "grf_vertical_max_bw": 1.3,
        },
        "solver": {"status": "Solve_Succeeded", "iterations": 10, "wall_time_s": 0.5, "model_version": "x"},
    }
    if foot:
        res["foot"] = {"heel_x_m": -0.05, "toe_x_m": 0.2, "length_m": 0.25}
        res["balance"] = {"cop_constrained": True, "cop_within_foot": True, "min_vertical_grf_bw": 0.4}
    return res

"""Whole typed results without solving, for the figure and summary tests of the fast tier.

`fake_result` makes a complete `solver.result.Result` (validated: a renamed or missing field fails here) from the
few things the tests vary; the numbers are smooth made-up curves whose peaks the tests choose. `as_result` fills a
hand-made part to a whole result, `with_fields` is a result with some fields replaced (validated again). Never used
where the physics matters (the slow tier solves for that)."""

from __future__ import annotations

import math
from typing import Any

from solver.result import JointPeaks, Result

JOINTS = ["ankle", "knee", "hip", "lumbar", "thoracic", "neck"]


def fake_result(
    sid: str = "a" * 64,
    label: str | None = "fake",
    n: int = 21,
    peaks_Nm: dict[str, float] | None = None,
    mass_kg: float = 67.08,
    seat_off_pct: float | None = 35.0,
    cop_within_foot: bool = True,
    heel_toe_m: tuple[float, float] = (-0.05, 0.2),
    torque_limits_Nm: dict[str, dict[str, float]] | None = None,
    scenario: dict[str, Any] | None = None,
) -> Result:
    peaks_Nm = peaks_Nm or {"ankle": -60.0, "knee": 150.0, "hip": 120.0, "lumbar": 20.0, "thoracic": 8.0, "neck": 1.0}
    pct = [100.0 * k / (n - 1) for k in range(n)]
    shape = [math.sin(math.pi * p / 100.0) for p in pct]  # 0 at the ends, 1 in the middle
    torque = {j: [peaks_Nm[j] * s for s in shape] for j in JOINTS}
    res: dict[str, Any] = {
        "scenario_id": sid,
        "label": label,
        "scenario": {"duration_s": 1.8, "seat_height_pct": 100.0, "knee_effort_weight": 1.0, "knee_strength_pct": 100.0,
                     "trunk_flexion_deg": 0.0, "num_nodes": n - 1, **(scenario or {})},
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
        "foot": {"length_m": heel_toe_m[1] - heel_toe_m[0], "ankle_height_m": 0.07, "heel_x_m": heel_toe_m[0],
                 "toe_x_m": heel_toe_m[1]},
        "balance": {"cop_constrained": True, "cop_within_foot": cop_within_foot, "min_vertical_grf_bw": 0.4},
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
                    "peak_abs_velocity_deg_s": 50.0,
                    "range_of_motion_deg": 90.0,
                }
                for j in JOINTS
            },
            "grf_vertical_max_N": mass_kg * 9.81 * 1.3,
            "grf_vertical_max_bw": 1.3,
        },
        "torque_limits_Nm": torque_limits_Nm or {},
        "solver": {"status": "Solve_Succeeded", "iterations": 10, "wall_time_s": 0.5, "model_version": "x"},
    }
    return as_result(res)


def with_fields(result: Result, **changes: Any) -> Result:
    """`result` with some top-level fields replaced, validated again (a frozen result is never changed in place)."""
    return Result.from_dict({**result.to_dict(), **changes})


def as_result(partial: dict[str, Any]) -> Result:
    """`partial` (a hand-made result: time_s and joints at least) as a whole typed result: every field it leaves
    out is filled with zeros of the right shape (for the tests of code that reads `solver.result.Result`)."""
    n, joints = len(partial["time_s"]), partial["joints"]
    zeros = [0.0] * n
    per_joint = {j: zeros for j in joints}
    xy = {"x": zeros, "y": zeros}
    peak = {k: 0.0 for k in JointPeaks.model_fields}
    filler: dict[str, Any] = {
        "scenario": {},
        "scenario_id": "0" * 64,
        "body": {
            "name": "fake", "links": [], "mass_kg": [], "length_m": [], "com_from_lower_joint_m": [],
            "inertia_kgm2": [], "joint_stiffness_Nm_rad": [], "joint_damping_Nms_rad": [], "feet_mass_kg": 0.0,
            "total_mass_kg": 1.0,
        },
        "time_pct": zeros,
        "angle_deg": per_joint,
        "angle_names": {j: f"{j}_angle" for j in joints},
        "angular_velocity_deg_s": per_joint,
        "torque_Nm": per_joint,
        "torque_Nm_per_kg": per_joint,
        "link_angle_deg": {},
        "trunk_flexion_deg": zeros,
        "joint_positions_m": {"x": [[0.0] * 7] * n, "y": [[0.0] * 7] * n, "points": [*JOINTS, "head_top"]},
        "com_m": xy, "seat_force_N": xy, "seat_force_bw": xy, "grf_N": xy, "grf_bw": xy,
        "seat_force_interval_N": {"time_s": zeros[1:], "x": zeros[1:], "y": zeros[1:]},
        "cop_x_m": [None] * n,
        "foot": {"length_m": 0.25, "ankle_height_m": 0.07, "heel_x_m": -0.05, "toe_x_m": 0.2},
        "balance": {
            "cop_constrained": True, "cop_within_foot": True, "cop_beyond_heel_max_m": 0.0, "cop_beyond_toe_max_m": 0.0,
            "min_vertical_grf_N": 0.0, "min_vertical_grf_bw": 0.0, "floor_friction_margin_min_N": 0.0,
            "seat_friction_coefficient": 0.0, "floor_friction_coefficient": 0.0,
        },
        "body_weight_N": 9.81,
        "phases": {e: {"t_s": None, "pct": None} for e in ("seat_off", "max_dorsiflexion", "end_of_extension")},
        "peaks": {
            "joints": {j: peak for j in joints}, "grf_vertical_max_N": 0.0, "grf_vertical_max_bw": 0.0,
            "seat_force_max_N": 0.0, "trunk_flexion_max_deg": 0.0,
        },
        "torque_limits_Nm": {},
        "solver": {
            "status": "Solve_Succeeded", "success": True, "iterations": 0, "iterations_chosen": 0,
            "iterations_all_starts": 0, "objective": 0.0, "max_dynamics_residual_Nm": 0.0, "wall_time_s": 0.0,
            "compiled": False, "stages": [], "package_version": "x", "casadi_version": "x", "ipopt_version": "x",
            "model_version": "x", "settings": {}, "ipopt_options": {},
            "strategy": {
                "starts": [], "chosen_start": "x", "chosen": {"start": "x", "num_nodes": n - 1, "iterations": 0},
                "contact_widths_m": [], "objectives": {}, "converged": {}, "objective_spread": 0.0, "basins": [],
                "path": "cold", "atlas_neighbours": [],
            },
        },
    }
    merged = {**filler, **partial}
    for k, v in filler.items():  # a block given in part keeps the rest of the filler's (body, peaks, solver)
        if isinstance(v, dict) and isinstance(partial.get(k), dict):
            merged[k] = {**v, **partial[k]}
    return Result.from_dict(merged)

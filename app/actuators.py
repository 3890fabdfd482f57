"""Actuator requirements from a finished result: what an exoskeleton designer sizes a motor and gearbox with.

Pure numerics over the typed result (numpy and solver/result.py only; no Redis, no solver).

Sign conventions (the result's): torque is extensor positive (ankle: plantarflexor positive); angles and angular
velocities are flexion positive (ankle: dorsiflexion positive). The torque and the angle are thus of opposite sense
at every joint, and the mechanical power the joint actuator delivers is

    P = -torque_Nm * angular_velocity_rad_s            (W; > 0 concentric/motoring, < 0 eccentric/braking)

e.g. the knee extending (flexion velocity < 0) under an extensor torque (> 0) gives P > 0. The torque-velocity points
use the velocity in the torque's own sense, `extension_velocity_rad_s = -angular_velocity_rad_s` (ankle:
plantarflexion positive), so that P = torque x velocity and quadrants I and III are motoring.

RMS torque and the work figures are time integrals by the trapezoidal rule (the nodes need not be uniform).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from solver.result import Result

DEG2RAD = math.pi / 180.0
CONVENTION = (
    "torque_Nm extensor positive (ankle: plantarflexor positive); angles and angular velocities flexion positive "
    "(ankle: dorsiflexion positive); power_W = -torque_Nm * angular_velocity_rad_s (> 0 motoring/concentric, "
    "< 0 braking/eccentric); torque-velocity points use extension_velocity_rad_s = -angular_velocity_rad_s "
    "(the torque's own sense, so power = torque x velocity); RMS and work are trapezoidal time integrals"
)
METRICS = (
    "peak_abs_torque_Nm",
    "peak_abs_torque_Nm_per_kg",
    "max_extensor_torque_Nm",
    "max_flexor_torque_Nm",
    "rms_torque_Nm",
    "peak_positive_power_W",
    "peak_negative_power_W",
    "positive_work_J",
    "negative_work_J",
    "peak_abs_angular_velocity_deg_s",
    "peak_abs_angular_velocity_rad_s",
    "range_of_motion_deg",
    "min_angle_deg",
    "max_angle_deg",
)
# How each metric combines over the points of a study: the designer's envelope.
_ENVELOPE = {m: "max" for m in METRICS} | {
    "peak_negative_power_W": "min",
    "negative_work_J": "min",
    "min_angle_deg": "min",
}


def _trapz(y: np.ndarray, t: np.ndarray) -> float:
    if len(t) < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def joint_power_W(torque_Nm: np.ndarray, angular_velocity_deg_s: np.ndarray) -> np.ndarray:
    """P = -torque (extensor +) x angular velocity (flexion +, rad/s)."""
    return -np.asarray(torque_Nm, float) * np.asarray(angular_velocity_deg_s, float) * DEG2RAD


def joint_requirements(
    t: np.ndarray,
    torque: np.ndarray,
    angle_deg: np.ndarray,
    velocity_deg_s: np.ndarray,
    peaks: dict[str, float],
) -> dict[str, float]:
    """A joint's requirements. The peaks are the result's own (`peaks.joints[joint]`, computed once, by
    solver/solution.py `Solution.peaks`); the time integrals, powers and angle extremes are computed here."""
    t, torque = np.asarray(t, float), np.asarray(torque, float)
    angle_deg, velocity_deg_s = np.asarray(angle_deg, float), np.asarray(velocity_deg_s, float)
    power = joint_power_W(torque, velocity_deg_s)
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    rms = math.sqrt(_trapz(torque**2, t) / span) if span > 0 else float(np.sqrt(np.mean(torque**2)))
    peak_vel = peaks["peak_abs_velocity_deg_s"]
    return {
        "peak_abs_torque_Nm": peaks["peak_abs_torque_Nm"],
        "peak_abs_torque_Nm_per_kg": peaks["peak_abs_torque_Nm_per_kg"],
        # the result's are the signed extremes; a designer's are at least 0 (a joint that never flexes needs none)
        "max_extensor_torque_Nm": max(peaks["max_extensor_torque_Nm"], 0.0),
        "max_flexor_torque_Nm": max(peaks["max_flexor_torque_Nm"], 0.0),
        "rms_torque_Nm": rms,
        "peak_positive_power_W": float(max(power.max(), 0.0)),
        "peak_negative_power_W": float(min(power.min(), 0.0)),
        "positive_work_J": _trapz(np.maximum(power, 0.0), t),
        "negative_work_J": _trapz(np.minimum(power, 0.0), t),
        "peak_abs_angular_velocity_deg_s": peak_vel,
        "peak_abs_angular_velocity_rad_s": peak_vel * DEG2RAD,
        "range_of_motion_deg": peaks["range_of_motion_deg"],
        "min_angle_deg": float(angle_deg.min()),
        "max_angle_deg": float(angle_deg.max()),
    }


def actuator_table(result: Result, points: bool = True) -> dict[str, Any]:
    """Per joint the requirements (and, with `points`, the torque-velocity-power samples)."""
    t = np.asarray(result.time_s, float)
    mass = result.body.total_mass_kg
    joints: dict[str, Any] = {}
    for j in result.joints:
        torque = np.asarray(result.torque_Nm[j], float)
        vel = np.asarray(result.angular_velocity_deg_s[j], float)
        peaks = result.peaks.joints[j].model_dump()
        row: dict[str, Any] = joint_requirements(t, torque, np.asarray(result.angle_deg[j]), vel, peaks)
        if points:
            row["torque_velocity"] = {
                "extension_velocity_rad_s": (-vel * DEG2RAD).tolist(),
                "torque_Nm": torque.tolist(),
                "power_W": joint_power_W(torque, vel).tolist(),
            }
        joints[j] = row
    return {
        "solve_id": result.scenario_id,
        "label": result.label,
        "body_mass_kg": mass,
        "conventions": CONVENTION,
        "joints": joints,
    }


def envelope(tables: list[dict[str, Any]], keys: list[Any]) -> dict[str, Any]:
    """Per joint and metric the worst case over several tables (max; min for the negative power/work and the
    smallest angle), and the key (e.g. the study point) where it occurs."""
    if not tables:
        return {}
    out: dict[str, Any] = {}
    for j in tables[0]["joints"]:
        row: dict[str, Any] = {}
        for m in METRICS:
            vals = [tab["joints"][j][m] for tab in tables]
            k = int(np.argmax(vals) if _ENVELOPE[m] == "max" else np.argmin(vals))
            row[m] = {"value": float(vals[k]), "at": keys[k]}
        out[j] = row
    return out


def table_csv_rows(table: dict[str, Any]) -> list[list[Any]]:
    """[joint, metric values...] rows in METRICS order."""
    return [[j, *(row[m] for m in METRICS)] for j, row in table["joints"].items()]

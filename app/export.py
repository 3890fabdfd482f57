"""Exports of a finished result: CSV, one row per time node, units in the column names."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

from solver.result import XY, Result

Column = tuple[str, Sequence[float | None]]


def csv_columns(result: Result) -> list[Column]:
    cols: list[Column] = [("time_s", result.time_s), ("time_pct", result.time_pct)]
    joints = result.joints
    for j in joints:
        cols.append((f"{result.angle_names.get(j, j)}_angle_deg", result.angle_deg[j]))
    for j in joints:
        cols.append((f"{j}_angular_velocity_deg_s", result.angular_velocity_deg_s[j]))
    for j in joints:
        cols.append((f"{j}_torque_Nm", result.torque_Nm[j]))
    for j in joints:
        cols.append((f"{j}_torque_Nm_per_kg", result.torque_Nm_per_kg[j]))
    for link, values in result.link_angle_deg.items():
        cols.append((f"{link}_link_angle_deg", values))
    cols.append(("trunk_flexion_deg", result.trunk_flexion_deg))
    cols += [("com_x_m", result.com_m.x), ("com_y_m", result.com_m.y)]
    forces: tuple[tuple[str, str, XY], ...] = (
        ("seat_force", "N", result.seat_force_N),
        ("seat_force", "bw", result.seat_force_bw),
        ("grf", "N", result.grf_N),
        ("grf", "bw", result.grf_bw),
    )
    for name, unit, block in forces:
        cols += [(f"{name}_x_{unit}", block.x), (f"{name}_y_{unit}", block.y)]
    cols.append(("cop_x_m", result.cop_x_m))
    return cols


def _cell(v: float | None) -> str:
    return "" if v is None else repr(float(v))


def result_csv(result: Result) -> str:
    cols = csv_columns(result)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([name for name, _ in cols])
    for k in range(len(result.time_s)):
        writer.writerow([_cell(values[k]) if k < len(values) else "" for _, values in cols])
    return buf.getvalue()

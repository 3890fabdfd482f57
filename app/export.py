"""Exports of a finished result: CSV, one row per time node, units in the column names."""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from typing import Any


def csv_columns(result: dict[str, Any]) -> list[tuple[str, list[Any]]]:
    cols: list[tuple[str, list[Any]]] = [("time_s", result["time_s"]), ("time_pct", result["time_pct"])]
    joints = result["joints"]
    names = result.get("angle_names", {})
    for j in joints:
        cols.append((f"{names.get(j, j)}_angle_deg", result["angle_deg"][j]))
    for j in joints:
        cols.append((f"{j}_angular_velocity_deg_s", result["angular_velocity_deg_s"][j]))
    for j in joints:
        cols.append((f"{j}_torque_Nm", result["torque_Nm"][j]))
    for j in joints:
        cols.append((f"{j}_torque_Nm_per_kg", result["torque_Nm_per_kg"][j]))
    for link, values in result["link_angle_deg"].items():
        cols.append((f"{link}_link_angle_deg", values))
    cols.append(("trunk_flexion_deg", result["trunk_flexion_deg"]))
    cols += [("com_x_m", result["com_m"]["x"]), ("com_y_m", result["com_m"]["y"])]
    for name, unit in (("seat_force", "N"), ("seat_force", "bw"), ("grf", "N"), ("grf", "bw")):
        block = result[f"{name}_{unit}"]
        cols += [(f"{name}_x_{unit}", block["x"]), (f"{name}_y_{unit}", block["y"])]
    cols.append(("cop_x_m", result["cop_x_m"]))
    return cols


def result_csv(result: dict[str, Any]) -> str:
    cols = csv_columns(result)
    n = len(result["time_s"])
    fmt: Callable[[Any], str] = lambda v: "" if v is None else repr(float(v))  # noqa: E731
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([name for name, _ in cols])
    for k in range(n):
        writer.writerow([fmt(values[k]) if k < len(values) else "" for _, values in cols])
    return buf.getvalue()

"""OpenSim exports of a finished result: storage (.sto) files for the states and the controls, and a motion (.mot)
file of the external loads (ground reaction and seat force), readable by OpenSim's Storage / STOFileAdapter.

The format (OpenSim's "Storage (.sto) Files" and "Motion (.mot) Files" pages): a header of lines

    <name>
    version=1
    nRows=<data rows>
    nColumns=<columns, time included>
    inDegrees=<yes|no>
    endheader

then one tab-separated row of column labels starting with `time`, then nRows tab-separated numeric rows.

Axes are the model's, which are OpenSim's too: x forward, y up, z lateral (0: the model is planar). External loads
follow OpenSim's ExternalLoads convention: for each force `<prefix>force_vx/vy/vz` (N), the point of application
`<prefix>force_px/py/pz` (m, ground frame) and the free torque `<prefix>torque_x/y/z` (N m). The ground reaction is
applied at the centre of pressure (so its free torque in the sagittal plane is zero); the seat force acts at the
hip joint, where the model applies it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from solver.result import Result

DEG2RAD = math.pi / 180.0


def _num(v: Any) -> str:
    if v is None:
        return "0"
    x = float(v)
    if not math.isfinite(x):
        return "0"
    return f"{x:.10g}"


def storage(name: str, columns: Sequence[tuple[str, Sequence[Any]]], in_degrees: bool) -> str:
    """An OpenSim version-1 storage text: `columns` is [(label, values)], the first must be time."""
    if not columns or columns[0][0] != "time":
        raise ValueError("the first column of a storage file is time")
    labels = [c for c, _ in columns]
    for label in labels:
        if not label or any(ch.isspace() for ch in label):
            raise ValueError(f"column label {label!r} must be non-empty and contain no whitespace")
    n = len(columns[0][1])
    if any(len(v) != n for _, v in columns):
        raise ValueError("all columns must have the same length")
    lines = [
        name,
        "version=1",
        f"nRows={n}",
        f"nColumns={len(columns)}",
        f"inDegrees={'yes' if in_degrees else 'no'}",
        "endheader",
        "\t".join(labels),
    ]
    for k in range(n):
        lines.append("\t".join(_num(values[k]) for _, values in columns))
    return "\n".join(lines) + "\n"


def states_sto(result: Result, name: str = "states") -> str:
    """Joint angles (deg) and their speeds (deg/s, labelled `<coordinate>_u`), inDegrees=yes."""
    coordinate = {j: result.angle_names.get(j, f"{j}_angle") for j in result.joints}
    cols: list[tuple[str, Sequence[Any]]] = [("time", result.time_s)]
    cols += [(coordinate[j], result.angle_deg[j]) for j in result.joints]
    cols += [(f"{coordinate[j]}_u", result.angular_velocity_deg_s[j]) for j in result.joints]
    return storage(name, cols, in_degrees=True)


def controls_sto(result: Result, name: str = "controls") -> str:
    """Joint torques (N m, extensor positive; ankle plantarflexor positive), one column `<joint>_torque` each."""
    cols: list[tuple[str, Sequence[Any]]] = [("time", result.time_s)]
    cols += [(f"{j}_torque", result.torque_Nm[j]) for j in result.joints]
    return storage(name, cols, in_degrees=False)


def _filled(values: Sequence[Any]) -> list[float]:
    """None (no centre of pressure: no load) replaced by the nearest defined value, else 0."""
    known = [i for i, v in enumerate(values) if v is not None]
    if not known:
        return [0.0] * len(values)
    out = []
    for i, v in enumerate(values):
        if v is None:
            v = values[min(known, key=lambda k: abs(k - i))]
        out.append(float(v))
    return out


def _load(
    prefix: str, fx: Sequence[Any], fy: Sequence[Any], px: Sequence[Any], py: Sequence[Any]
) -> list[tuple[str, Sequence[Any]]]:
    zero = [0.0] * len(fx)
    return [
        (f"{prefix}force_vx", fx),
        (f"{prefix}force_vy", fy),
        (f"{prefix}force_vz", zero),
        (f"{prefix}force_px", px),
        (f"{prefix}force_py", py),
        (f"{prefix}force_pz", zero),
        (f"{prefix}torque_x", zero),
        (f"{prefix}torque_y", zero),
        (f"{prefix}torque_z", zero),
    ]


def forces_mot(result: Result, name: str = "external_loads") -> str:
    """Ground reaction (`ground_` at the centre of pressure, on the floor: the ankle height below the ankle, as the
    model's foot balance puts it) and seat force (`seat_` at the hip joint), N and m, origin at the ankle."""
    n = len(result.time_s)
    cop = _filled(result.cop_x_m)
    floor_y = -result.foot.ankle_height_m
    pos = result.joint_positions_m
    hip = pos.points.index("hip")
    hip_x = [row[hip] for row in pos.x]
    hip_y = [row[hip] for row in pos.y]
    cols: list[tuple[str, Sequence[Any]]] = [("time", result.time_s)]
    cols += _load("ground_", result.grf_N.x, result.grf_N.y, cop, [floor_y] * n)
    cols += _load("seat_", result.seat_force_N.x, result.seat_force_N.y, hip_x, hip_y)
    return storage(name, cols, in_degrees=False)

"""Friendly names for what the pages show: one table, served to every page as /static/names.json.

The API keeps its field names and its messages stay as they are; the pages put these names beside them. Scenario
fields, sensitivity parameters ("kind:part") and outputs ("peak_torque_Nm:joint"), study summary keys.
"""

from __future__ import annotations

from typing import Any

FIELDS = {
    "duration_s": "Movement duration",
    "seat_height_pct": "Seat height",
    "knee_effort_weight": "Knee effort weight (higher = weaker knee)",
    "knee_strength_pct": "Knee strength",
    "strength_pct": "Whole-body strength",
    "sex": "Strength norm: sex",
    "age_group": "Strength norm: age group",
    "knee_extensor_torque_Nm": "Measured knee extensor strength (per leg)",
    "knee_measured_angle_deg": "Knee flexion at the measurement",
    "hip_extensor_torque_Nm": "Measured hip extensor strength (per leg)",
    "hip_measured_angle_deg": "Hip flexion at the measurement",
    "trunk_flexion_deg": "Initial trunk flexion",
    "body_mass_kg": "Body mass",
    "body_height_m": "Body height",
    "num_nodes": "Time steps (accuracy)",
    "shank_angle_deg": "Shank inclination (feet set back)",
    "model_variant": "Model",
    "assist_knee_pct": "Knee device: share of the knee torque",
    "assist_hip_pct": "Hip device: share of the hip torque",
    "assist_profile": "Device torque profile",
    "label": "Name",
}
PARTS = {
    "shank": "shank",
    "thigh": "thigh",
    "pelvis": "pelvis",
    "lower_torso": "lower trunk",
    "upper_torso": "upper trunk",
    "head_neck": "head and neck",
    "lumbar": "lumbar spine",
    "thoracic": "thoracic spine",
    "neck": "neck",
    "ankle": "ankle",
    "knee": "knee",
    "hip": "hip",
}
KINDS = {
    "mass": "{} mass",
    "length": "{} length",
    "inertia": "{} moment of inertia",
    "stiffness": "{} stiffness",
    "damping": "{} damping",
    "peak_torque_Nm": "peak {} torque",
}
WHOLE = {
    "seat_stiffness_exponent": "seat stiffness (exponent)",
    "seat_damping": "seat damping",
    "knee_effort_weight": "knee effort weight",
    "torque_rate_weight": "torque smoothness weight",
    "peak_grf_N": "peak vertical ground reaction force",
    "seat_off_s": "seat-off time",
}


def friendly(name: str) -> str:
    """'length:thigh' -> 'Thigh length'; 'peak_torque_Nm:knee' -> 'Peak knee torque'; unknown names as they are."""
    if name in FIELDS:
        return FIELDS[name]
    if name in WHOLE:
        text = WHOLE[name]
    elif ":" in name and name.split(":", 1)[0] in KINDS:
        kind, part = name.split(":", 1)
        text = KINDS[kind].format(PARTS.get(part, part.replace("_", " ")))
    else:
        return name
    return text[0].upper() + text[1:]


def table(names: list[str] | None = None) -> dict[str, Any]:
    """The table the pages load: every known name with its friendly form."""
    out = dict(FIELDS)
    for kind in KINDS:
        for part in PARTS:
            out[f"{kind}:{part}"] = friendly(f"{kind}:{part}")
    out.update({k: friendly(k) for k in WHOLE})
    for n in names or []:
        out.setdefault(n, friendly(n))
    return {"names": out}

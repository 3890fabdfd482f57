"""Strength as a clinician measures it: a peak isometric extensor torque per leg at one joint angle. The fields
and their ranges live here (cheap to import: solver/scenario.py validates with them); solver/person.py maps a
reading onto the strength norm's torque-angle relationship (solver/strength_norm.py, Anderson et al. 2007): the
joint's isometric peak at its best angle is the reading over the norm's angle factor at the measured angle, and
its flexors keep the norm's ratio to the extensors.

| field                      | unit | allowed    | meaning                                           |
|----------------------------|------|------------|---------------------------------------------------|
| knee_extensor_torque_Nm    | N m  | 10 to 350  | measured peak isometric knee extensor torque, per leg |
| knee_measured_angle_deg    | deg  | 0 to 120   | knee flexion at which it was measured             |
| hip_extensor_torque_Nm     | N m  | 10 to 400  | measured peak isometric hip extensor torque, per leg  |
| hip_measured_angle_deg     | deg  | 0 to 120   | hip flexion at which it was measured              |

A torque and its angle come together; the knee torque replaces knee_strength_pct (which must then stay 100).
"""

from __future__ import annotations

# field -> (low, high, unit); the single place these ranges live (scenario.py validates with them).
STRENGTH_RANGES: dict[str, tuple[float, float, str]] = {
    "knee_extensor_torque_Nm": (10.0, 350.0, "N m"),
    "knee_measured_angle_deg": (0.0, 120.0, "deg"),
    "hip_extensor_torque_Nm": (10.0, 400.0, "N m"),
    "hip_measured_angle_deg": (0.0, 120.0, "deg"),
}
# joint -> (torque field, angle field)
STRENGTH_FIELDS: dict[str, tuple[str, str]] = {
    "knee": ("knee_extensor_torque_Nm", "knee_measured_angle_deg"),
    "hip": ("hip_extensor_torque_Nm", "hip_measured_angle_deg"),
}

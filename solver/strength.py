"""Strength as a clinician measures it: a peak isometric extensor torque per leg at one joint angle -> the model's
torque bound (both legs, at the joint's best angle).

Importing this module must stay cheap (no numpy, no CasADi): solver/scenario.py imports it to validate requests.

A dynamometer reading is taken at one angle; the model bounds a joint's torque by one number over the whole
movement (solver/conditions.py). The reading is scaled up to the joint's peak over angle by a torque-angle
relationship of the cosine form of Anderson, Madigan and Nussbaum (2007, J Biomech 40:3105, "Maximum voluntary joint
torque as a function of joint angle and angular velocity"), at zero velocity:

    T(theta) = T_peak * cos(C2 * (theta - theta_opt))

with our reading of where the extensors are strongest and how fast they weaken away from it (docs/decisions.md,
"Capability questions"): the knee extensors at 60 deg of knee flexion, half as strong at 0 and 120 deg (C2 = 1.0);
the hip extensors at 70 deg of hip flexion, 0.66 of it at 0 deg (C2 = 0.7). Both legs are taken equally strong
(the model sums them), so the bound is twice the per-leg peak.

| field                      | unit | allowed    | meaning                                           |
|----------------------------|------|------------|---------------------------------------------------|
| knee_extensor_torque_Nm    | N m  | 10 to 350  | measured peak isometric knee extensor torque, per leg |
| knee_measured_angle_deg    | deg  | 0 to 120   | knee flexion at which it was measured             |
| hip_extensor_torque_Nm     | N m  | 10 to 400  | measured peak isometric hip extensor torque, per leg  |
| hip_measured_angle_deg     | deg  | 0 to 120   | hip flexion at which it was measured              |

A torque and its angle come together; the knee torque replaces knee_strength_pct (which must then stay 100).
"""

from __future__ import annotations

import math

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
# joint -> (theta_opt deg of flexion, C2): the cosine torque-angle relationship's optimum and width (see above).
TORQUE_ANGLE: dict[str, tuple[float, float]] = {
    "knee": (60.0, 1.0),
    "hip": (70.0, 0.7),
}
LEGS = 2  # the model sums both legs


def angle_factor(joint: str, angle_deg: float) -> float:
    """The share of the joint's peak isometric extensor torque available at `angle_deg` of flexion (1 at the
    optimum)."""
    theta_opt, c2 = TORQUE_ANGLE[joint]
    return math.cos(c2 * math.radians(angle_deg - theta_opt))


def peak_extensor_Nm(joint: str, measured_Nm: float, angle_deg: float) -> float:
    """The model's extensor bound, both legs summed, N m: the per-leg reading scaled to the joint's peak."""
    return LEGS * measured_Nm / angle_factor(joint, angle_deg)


def measured_bounds(values: dict[str, float | None]) -> dict[str, float]:
    """joint -> the extensor bound (both legs, N m) for each joint whose torque and angle are both given."""
    out = {}
    for joint, (torque, angle) in STRENGTH_FIELDS.items():
        t, a = values.get(torque), values.get(angle)
        if t is not None and a is not None:
            out[joint] = peak_extensor_Nm(joint, t, a)
    return out

"""A scenario's person: their strength per joint and direction, from the strength norm (solver/strength_norm.py)
scaled to the body, the norm's sex and age group, strength_pct (the whole body), knee_strength_pct (the knee) and
any measured torque (solver/strength.py), as the NLP's parameters and as bounds.

| symbol | meaning                                                                       | unit |
|--------|-------------------------------------------------------------------------------|------|
| P      | isometric peak at the best angle, both legs summed at the ankle, knee and hip | N m  |
| s      | the person's share of the norm: strength_pct, times knee_strength_pct at the knee | 1 |
| E      | the eccentric plateau over isometric: the most a joint ever gives             | 1    |

The NLP holds the person's torque within P times the available share at each interval's angle and speed
(solver/dynamics.py strength_rows); the box bounds on u are P E, the most the joint gives at any angle and speed.
"""

from __future__ import annotations

import numpy as np

from solver.body import JOINTS, body_for, body_height_m
from solver.dynamics import STRENGTH_FIELDS
from solver.scenario import Scenario
from solver.strength import STRENGTH_FIELDS as MEASURED_FIELDS
from solver.strength_norm import (
    DIRECTIONS,
    GRAVITY_M_S2,
    LEGS,
    angle_factor,
    available_share,
    coefficients,
    shortening_velocity,
)

DEG = np.pi / 180.0


def norm_coefficients(scenario: Scenario):  # type: ignore[no-untyped-def]
    """(joint, direction) -> the norm's coefficients for the scenario's sex and age group."""
    return {
        (j, d): coefficients(j, d, scenario.sex, scenario.age_group)  # type: ignore[arg-type]
        for j in JOINTS
        for d in DIRECTIONS
    }


def isometric_peaks_Nm(scenario: Scenario) -> dict[tuple[str, str], float]:
    """(joint, direction) -> P: the person's isometric peak at the best angle, N m (both legs where bilateral)."""
    body = body_for(scenario)
    mgh = body.total_mass_kg * GRAVITY_M_S2 * body_height_m(scenario)
    share = scenario.strength_pct / 100.0
    out = {}
    for (j, d), c in norm_coefficients(scenario).items():
        out[(j, d)] = (
            LEGS[j] * c.c1 * mgh * share * (scenario.knee_strength_pct / 100.0 if j == "knee" else 1.0)
        )
    # a measured extensor torque (per leg, at one angle) sets that joint's peak; its flexors keep their ratio
    measured = scenario.measured_strength()
    for joint, (torque_field, angle_field) in MEASURED_FIELDS.items():
        torque, angle = measured.get(torque_field), measured.get(angle_field)
        if torque is None or angle is None:
            continue
        c = norm_coefficients(scenario)[(joint, "extensor")]
        peak = LEGS[joint] * torque / float(angle_factor(c, angle * DEG))
        ratio = peak / out[(joint, "extensor")]
        out[(joint, "extensor")] = peak
        out[(joint, "flexor")] *= ratio
    return out


def strength_params(scenario: Scenario) -> np.ndarray:
    """The NLP's "strength" block: per joint, extensor then flexor, STRENGTH_FIELDS each."""
    peaks = isometric_peaks_Nm(scenario)
    coeffs = norm_coefficients(scenario)
    out = []
    for j in JOINTS:
        for d in DIRECTIONS:
            c = coeffs[(j, d)]
            values = {
                "peak_Nm": peaks[(j, d)],
                "c2": c.c2,
                "c3": c.c3,
                "c4": c.c4,
                "c5": c.c5,
                "eccentric_plateau": c.eccentric_plateau,
                "eccentric_scale_rad_s": c.eccentric_scale_rad_s,
            }
            out += [values[f] for f in STRENGTH_FIELDS]
    return np.array(out)


def extremes_Nm(scenario: Scenario) -> dict[tuple[str, str], float]:
    """(joint, direction) -> P E: the most the joint gives at any angle and speed, N m (the box bounds on u)."""
    coeffs = norm_coefficients(scenario)
    return {key: peak * coeffs[key].eccentric_plateau for key, peak in isometric_peaks_Nm(scenario).items()}


def available_Nm(
    scenario: Scenario, angle_rad: np.ndarray, rate_rad_s: np.ndarray
) -> dict[str, dict[str, np.ndarray]]:
    """joint -> side -> the person's strength at these anatomical angles and rates (rows: time points), N m, >= 0:
    what the NLP's strength rows hold the person's torque within (there at the intervals' midpoints)."""
    peaks, coeffs = isometric_peaks_Nm(scenario), norm_coefficients(scenario)
    out: dict[str, dict[str, np.ndarray]] = {}
    for i, j in enumerate(JOINTS):
        out[j] = {}
        for d in DIRECTIONS:
            shortening = shortening_velocity(d, rate_rad_s[:, i])
            out[j][d] = peaks[(j, d)] * available_share(coeffs[(j, d)], angle_rad[:, i], shortening)
    return out

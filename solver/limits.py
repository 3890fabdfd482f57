"""The person's joint torque limits of a scenario, as results state torques: extensor positive (ankle: plantarflexor).

The person's isometric peaks at each joint's best angle (solver/person.py), both legs summed at the ankle, knee and
hip: the strength a clinician measures; the paper variant's are its constant bounds (solver/conditions.py). The NLP
holds the torque within the strength available at each angle and speed: at most these while shortening, up to the
eccentric plateau above them while lengthening.
"""

from __future__ import annotations

from solver.body import JOINTS
from solver.conditions import EXTENSOR_SIGN, person_limits_Nm
from solver.person import isometric_peaks_Nm
from solver.scenario import Scenario


def person_torque_limits(scenario: Scenario) -> dict[str, dict[str, float]]:
    """Per joint {"max_Nm": the isometric extensor peak, "min_Nm": the isometric flexor peak (negative)}."""
    lower, upper = person_limits_Nm(scenario, isometric_peaks_Nm(scenario))
    out = {}
    for i, joint in enumerate(JOINTS):
        a, b = lower[i] * EXTENSOR_SIGN[i], upper[i] * EXTENSOR_SIGN[i]
        out[joint] = {"max_Nm": float(max(a, b)), "min_Nm": float(min(a, b))}
    return out

"""The person's joint torque limits of a scenario, as results state torques: extensor positive (ankle: plantarflexor).

The NLP bounds u (person plus device, solver.conditions.torque_bounds); the person's own limits are those bounds
times the person's share, the knee's scaled by knee_strength_pct. Results carry them so that a reader (the plain-words
summary) can say when a torque sits at its limit without importing the solver.
"""

from __future__ import annotations

from solver.body import JOINTS
from solver.conditions import EXTENSOR_SIGN, assist_shares, torque_bounds
from solver.scenario import Scenario


def person_torque_limits(scenario: Scenario) -> dict[str, dict[str, float]]:
    """Per joint {"max_Nm": the largest extensor torque, "min_Nm": the largest flexor torque (negative)}."""
    lower, upper = torque_bounds(scenario)
    person = 1.0 - assist_shares(scenario)
    out = {}
    for i, joint in enumerate(JOINTS):
        a, b = lower[i] * person[i] * EXTENSOR_SIGN[i], upper[i] * person[i] * EXTENSOR_SIGN[i]
        out[joint] = {"max_Nm": float(max(a, b)), "min_Nm": float(min(a, b))}
    return out

"""Capability questions against the real solver (30 nodes), in the slow tier.

The issue's searches over a heavy person with a weak hip (120 kg; a measured 80 N m per leg at 70 deg of hip
flexion), chosen so that the knee's strength decides whether they rise from the lowest allowed seat. The probes that
cost are those that cannot rise (every start run to its budget) and those near the threshold (the starts fail their
first rungs); the searches here therefore step 5 % of knee height and 5 points of share (the 1 % and 1 point of the
answers the service gives are the planted-threshold tests' job, tests/test_capability_search.py), and every probe
goes through one in-process cache for the module, as the service's probes go through its cache. The probe time
limit is generous so that no verdict depends on the machine's load."""

from __future__ import annotations

import pytest

from solver import capability
from solver.capability import Outcome
from solver.scenario import Scenario

pytestmark = pytest.mark.slow
NODES = 30
# A person who cannot rise: measured isometric extensor torques of 10 N m per leg at the knee and the hip.
FRAIL = {
    "knee_extensor_torque_Nm": 10.0,
    "knee_measured_angle_deg": 60.0,
    "hip_extensor_torque_Nm": 10.0,
    "hip_measured_angle_deg": 70.0,
}


# The person whose lowest seat rises as the knee weakens (the hip weak, the body heavy: docs/decisions.md).
WEAK_HIP_HEAVY = {"body_mass_kg": 120.0, "hip_extensor_torque_Nm": 80.0, "hip_measured_angle_deg": 70.0}
PROBE_TIME_LIMIT_S = 900.0
_SOLVED: dict[str, Outcome] = {}


def evaluate(scenario: Scenario, seed: object, *, unassisted_fails: bool = False) -> Outcome:
    """An ordinary in-process solve, kept for the module under its scenario id (as the worker's cache keeps it)."""
    sid = scenario.scenario_id()
    if sid not in _SOLVED:
        solve = capability.solve_in_process(time_limit_s=PROBE_TIME_LIMIT_S)
        _SOLVED[sid] = solve(scenario, seed, unassisted_fails=unassisted_fails)
    return _SOLVED[sid]


def test_a_strong_persons_lowest_seat_is_below_knee_height_and_above_the_ranges_floor():
    out = capability.lowest_seat(Scenario(num_nodes=NODES, knee_strength_pct=100), evaluate=evaluate)
    lowest = out["lowest_seat_height_pct"]
    assert 40.0 < lowest < 100.0, out["answer_text"]  # the person's strength runs out, not the range
    assert out["certain"] is True and out["bracket"][1] == lowest
    verdicts = {p["value"]: p["verdict"] for p in out["probes"]}
    assert verdicts[40.0] == "proved_infeasible" and verdicts[lowest] == "can_rise"
    # within the bounds: no joint beyond its limit (a few % for the strength at the nodes against the midpoints')
    assert max(out["strength_used_pct"].values()) <= 105.0


def test_proved_infeasible_and_not_found_in_budget_are_told_apart():
    frail = Scenario(num_nodes=NODES, seat_height_pct=100, **FRAIL)
    proved = capability.solve_in_process(time_limit_s=300)(frail, None)
    assert proved.verdict == "proved_infeasible", proved.failure
    assert proved.result is None and proved.failure["kind"] == "infeasible"
    budget = capability.solve_in_process(time_limit_s=0.3)(frail, None)
    assert budget.verdict == "not_found_in_budget", budget.failure
    assert budget.failure["kind"] in ("timed_out", "did_not_converge")
    assert capability.VERDICTS[proved.verdict] == "cannot rise: proved infeasible by the solver"
    assert capability.VERDICTS[budget.verdict] == "not found within the budget"


def test_weaker_knees_need_higher_seats_monotonically():
    base = Scenario(num_nodes=NODES, **WEAK_HIP_HEAVY)
    seats = {}
    for strength in (100, 60, 40, 25):
        out = capability.lowest_seat(
            base.with_changes(knee_strength_pct=strength), evaluate=evaluate, with_evidence=False, step_pct=5
        )
        seats[strength] = out["lowest_seat_height_pct"]
    values = [seats[s] for s in (100, 60, 40, 25)]
    assert all(v is not None for v in values), seats
    assert values == sorted(values), seats
    assert values[-1] > values[0], seats  # strength matters here: the test can fail


def test_least_assistance_makes_it_feasible_and_five_points_less_does_not():
    # a fifth of the knee's strength at a seat a little below knee height
    base = Scenario(num_nodes=NODES, knee_strength_pct=20, seat_height_pct=90, **WEAK_HIP_HEAVY)
    out = capability.least_assistance(base, joints="knee", evaluate=evaluate, with_evidence=False, step=5)
    share = out["least_assist_pct"]
    assert share is not None and share >= 5, out["answer_text"]
    assert out["probes"][0]["value"] == 0 and out["probes"][0]["verdict"] != "can_rise"
    spec = out["actuator"]
    assert set(spec) == {"knee"} and spec["knee"]["peak_torque_Nm"] > 0
    # the answer rises and 5 points less does not: on this grid both are the search's probes (the bracket), read
    # from the module's cache. A rise IPOPT converged to holds every bound however it was started (here from a
    # neighbour's optimum); a warm start that fails runs the full strategy, so "cannot" is the fresh solve's verdict.
    assert out["bracket"] == [share - 5, share]
    assert evaluate(base.with_changes(assist_knee_pct=share), None, unassisted_fails=True).verdict == "can_rise"
    assert evaluate(base.with_changes(assist_knee_pct=share - 5), None, unassisted_fails=True).verdict != "can_rise"

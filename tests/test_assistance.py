"""An assistive device at the knee or hip, of two kinds: a constant share of the joint torque, or a torque profile
over the movement with its own limit. It takes over its torque, and the person's load falls."""

import copy
import json

import numpy as np
import pytest
from pydantic import ValidationError

from solver.scenario import Scenario
from solver.settings import SETTINGS

# The example: nothing at the start, 40 N m of knee extension from 20 to 60 % of the movement, nothing at
# the end; the device's own limit of 30 N m clips the plateau.
KNEE_PROFILE = {"knee": {"points": [[0, 0], [20, 40], [60, 40], [100, 0]], "limit_Nm": 30}}


def test_assistance_fields_are_validated():
    with pytest.raises(ValidationError) as info:
        Scenario(assist_knee_pct=90)
    assert "assist_knee_pct = 90 is outside the allowed range 0 to 80 %" in str(info.value)
    assert Scenario(assist_hip_pct=30).assisted and not Scenario().assisted
    assert Scenario(assist_knee_pct=30).scenario_id() != Scenario().scenario_id()
    assert Scenario(assist_profile=KNEE_PROFILE).assisted


def test_profile_is_interpolated_held_at_its_ends_clipped_and_signed_for_u():
    from solver.conditions import device_torques, profile_at_nodes

    profile = {
        "knee": {"points": [[10, 50], [50, -50]], "limit_Nm": 40},
        "hip": {"points": [[0, 20], [100, 60]], "limit_Nm": 200},
    }
    s = Scenario(num_nodes=20, assist_profile=profile)  # nodes every 5 %
    asked, applied = profile_at_nodes(s)["knee"]
    assert asked[0] == asked[1] == asked[2] == 50.0  # held before the first point (0 and 5 %), then 10 %
    assert asked[6] == 0.0 and asked[4] == 25.0  # linear: 30 % and 20 %
    assert np.all(asked[10:] == -50.0)  # held after the last point
    assert np.array_equal(applied, np.clip(asked, -40, 40)) and applied[0] == 40.0 and applied[-1] == -40.0
    d = device_torques(s)
    assert d.shape == (21, 6)
    assert np.array_equal(d[:, 1], applied)  # knee extension is +u
    assert np.allclose(d[:, 2], -np.linspace(20, 60, 21))  # hip extension is -u
    assert not d[:, [0, 3, 4, 5]].any()
    assert not device_torques(Scenario(num_nodes=20)).any()


def test_person_bounds_move_with_the_device_except_at_the_fixed_ends():
    from solver.conditions import conditions_for, torque_bounds
    from solver.problem import ParameterViews

    s = Scenario(num_nodes=20, assist_profile=KNEE_PROFILE)
    cond, plain = conditions_for(s, 0.004), conditions_for(Scenario(num_nodes=20), 0.004)
    views = ParameterViews(20)
    d = cond.device()
    _, u_lo = _split(cond.lbx)
    _, u_hi = _split(cond.ubx)
    lo, hi = torque_bounds(s)
    assert np.allclose(u_lo[1:-1], lo + d[1:-1]) and np.allclose(u_hi[1:-1], hi + d[1:-1])
    assert d[1:-1, 1].max() == 30.0
    # the start and end keep the total static torques, as without a device
    assert np.array_equal(u_lo[[0, -1]], u_hi[[0, -1]])
    assert np.allclose(u_lo[[0, -1]], _split(plain.lbx)[1][[0, -1]])
    # the NLP's parameters: the point-wise params, then the device torques node by node
    p = cond.nlp_params(0.004)
    layout, device = views.split(p)
    assert np.array_equal(layout, cond.params(0.004)) and np.array_equal(device, d)
    assert np.array_equal(views.pack(layout, device), p)
    assert not views.split(plain.nlp_params(0.004))[1].any()
    with pytest.raises(ValueError):
        views.pack(layout, d[:-1])


def _split(x):
    from solver.problem import VariableViews

    return VariableViews(20).split(x)


def test_the_cli_takes_a_profile_as_json(capsys):
    from worker.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(["solve", "--assist-profile", json.dumps(KNEE_PROFILE), "--num-nodes", "50"])
    assert args.assist_profile == KNEE_PROFILE
    with pytest.raises(SystemExit):
        parser.parse_args(["solve", "--assist-profile", "{knee"])
    assert "not valid JSON" in capsys.readouterr().err


@pytest.mark.slow
def test_knee_assistance_takes_its_share_and_unloads_the_person(solved):
    from solver.api import solve

    sol = solve(Scenario(assist_knee_pct=50, num_nodes=50))
    d = sol.to_dict()
    a = d["assistance"]
    assert a["kind"] == "share" and a["kinds"] == {"knee": "share"} and "saturated_pct" not in a
    knee_total = np.array(d["torque_Nm"]["knee"])
    assert np.allclose(a["device_torque_Nm"]["knee"], 0.5 * knee_total)
    assert np.allclose(a["person_torque_Nm"]["knee"], 0.5 * knee_total)
    assert np.allclose(a["person_torque_Nm"]["hip"], d["torque_Nm"]["hip"])  # no device at the hip
    unassisted = solved(num_nodes=50).to_dict()
    assert a["unassisted"]["scenario_id"] == unassisted["scenario_id"]
    knee_alone = unassisted["peaks"]["joints"]["knee"]["peak_abs_torque_Nm"]
    assert a["person_peak_torque_Nm"]["knee"] < knee_alone
    assert a["reduction_pct"]["person_effort"] > 10.0
    assert a["reduction_pct"]["person_peak_torque"]["knee"] > 10.0
    assert unassisted["assistance"] is None


@pytest.mark.slow
def test_knee_profile_is_played_clipped_and_unloads_the_person(solved):
    sol = solved(num_nodes=50, assist_profile=KNEE_PROFILE)
    d = sol.to_dict()
    assert d["solver"]["success"] and d["scenario"]["assist_profile"]["knee"]["limit_Nm"] == 30.0
    a = d["assistance"]
    assert a["kind"] == "profile" and a["kinds"] == {"knee": "profile"} and a["limit_Nm"] == {"knee": 30.0}
    # the device plays the clipped profile at every node, the start and end included
    pct = np.array(d["time_pct"])
    asked = np.interp(pct, [0, 20, 60, 100], [0, 40, 40, 0])
    device = np.array(a["device_torque_Nm"]["knee"])
    # sampled at the optimum's own node times (they move with the seat-off; solver/solve.py)
    assert np.allclose(device, np.clip(asked, -30, 30), rtol=0, atol=SETTINGS.profile_tolerance_Nm)
    assert a["device_peak_torque_Nm"] == {"knee": 30.0}
    assert (
        a["saturated_pct"]["knee"] == pytest.approx(100 * np.mean(asked > 30))
        and a["saturated_pct"]["knee"] > 0
    )
    total = np.array(d["torque_Nm"]["knee"])
    assert np.allclose(a["person_torque_Nm"]["knee"], total - device, rtol=0, atol=1e-9)
    assert np.allclose(a["person_torque_Nm"]["hip"], d["torque_Nm"]["hip"])  # no device at the hip
    # the body feels the total torque: it satisfies the forced DEL at solver tolerance (as in the physics tests)...
    assert sol.dynamics_residual() < 1e-4
    # ...and the person's torque alone does not
    knee = 1
    person_only = copy.copy(sol)  # the shared solution stays as it is (its arrays are read-only)
    person_only.control_Nm = sol.control_Nm.copy()
    person_only.control_Nm[:, knee] -= sol.device_u[:, knee]
    assert person_only.dynamics_residual() > 1.0
    # against the same scenario without the device (the same id as the plain scenario's)
    plain = solved(num_nodes=50).to_dict()
    assert a["unassisted"]["scenario_id"] == plain["scenario_id"] == Scenario(num_nodes=50).scenario_id()
    knee_alone = plain["peaks"]["joints"]["knee"]["peak_abs_torque_Nm"]
    assert a["unassisted"]["person_peak_torque_Nm"]["knee"] == knee_alone
    assert a["person_peak_torque_Nm"]["knee"] < knee_alone - 15.0  # at least half the limit off the peak
    assert a["reduction_pct"]["person_peak_torque"]["knee"] > 10.0
    assert a["reduction_pct"]["person_effort_by_joint"]["knee"] > 15.0
    assert a["person_effort_by_joint_N2m2s"]["knee"] < a["unassisted"]["person_effort_by_joint_N2m2s"]["knee"]
    assert a["reduction_pct"]["person_effort"] > 5.0
    assert sum(a["person_effort_by_joint_N2m2s"].values()) == pytest.approx(a["person_effort_N2m2s"])

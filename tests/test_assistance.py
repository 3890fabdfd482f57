"""An assistive device at the knee or hip: it takes over its share of the torque, and the person's load falls."""

import numpy as np
import pytest
from pydantic import ValidationError

from solver.scenario import Scenario


def test_assistance_fields_are_validated():
    with pytest.raises(ValidationError) as info:
        Scenario(assist_knee_pct=90)
    assert "assist_knee_pct = 90 is outside the allowed range 0 to 80 %" in str(info.value)
    assert Scenario(assist_hip_pct=30).assisted and not Scenario().assisted
    assert Scenario(assist_knee_pct=30).scenario_id() != Scenario().scenario_id()


@pytest.mark.slow
def test_knee_assistance_takes_its_share_and_unloads_the_person(solved):
    from solver.api import solve

    sol = solve(Scenario(assist_knee_pct=50, num_nodes=50))
    d = sol.to_dict()
    a = d["assistance"]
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

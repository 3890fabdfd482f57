"""Measured strength -> the model's bound (solver/strength.py), its validation, and the CLI's capability command."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
from pydantic import ValidationError

from solver.conditions import HIP, KNEE, TORQUE_LOWER_NM, TORQUE_UPPER_NM, torque_bounds
from solver.limits import person_torque_limits
from solver.scenario import Scenario
from solver.strength import STRENGTH_RANGES, angle_factor, peak_extensor_Nm


def test_the_torque_angle_relationship():
    assert angle_factor("knee", 60) == pytest.approx(1.0)
    assert angle_factor("knee", 0) == pytest.approx(0.5)
    assert angle_factor("knee", 120) == pytest.approx(0.5)
    assert angle_factor("hip", 70) == pytest.approx(1.0)
    assert angle_factor("hip", 0) == pytest.approx(math.cos(0.7 * math.radians(70)))
    # a reading away from the optimum means a stronger peak; both legs summed
    assert peak_extensor_Nm("knee", 50, 60) == pytest.approx(100)
    assert peak_extensor_Nm("knee", 50, 0) == pytest.approx(200)


def test_measured_torques_set_the_bounds_and_the_flexion_keeps_its_ratio():
    s = Scenario(
        knee_extensor_torque_Nm=50,
        knee_measured_angle_deg=0,
        hip_extensor_torque_Nm=60,
        hip_measured_angle_deg=70,
    )
    lower, upper = torque_bounds(s)
    assert upper[KNEE] == pytest.approx(200.0)  # knee extension is +u
    assert lower[KNEE] == pytest.approx(TORQUE_LOWER_NM[KNEE] * 200 / TORQUE_UPPER_NM[KNEE])
    assert lower[HIP] == pytest.approx(-120.0)  # hip extension is -u
    assert upper[HIP] == pytest.approx(TORQUE_UPPER_NM[HIP] * 120 / -TORQUE_LOWER_NM[HIP])
    limits = person_torque_limits(s)
    assert limits["knee"]["max_Nm"] == pytest.approx(200.0) and limits["hip"]["max_Nm"] == pytest.approx(
        120.0
    )
    # the other joints keep a healthy adult's
    plain_lower, plain_upper = torque_bounds(Scenario())
    for i in (0, 3, 4, 5):
        assert (lower[i], upper[i]) == (plain_lower[i], plain_upper[i])


def test_unmeasured_scenarios_keep_their_ids():
    assert "knee_extensor_torque_Nm" not in Scenario().canonical()
    a = Scenario(knee_extensor_torque_Nm=50, knee_measured_angle_deg=60)
    assert a.canonical()["knee_extensor_torque_Nm"] == 50.0
    assert a.scenario_id() != Scenario().scenario_id()


@pytest.mark.parametrize(
    ("fields", "words"),
    [
        (
            {"knee_extensor_torque_Nm": 5, "knee_measured_angle_deg": 60},
            "knee_extensor_torque_Nm = 5 is outside the allowed range 10 to 350 N m",
        ),
        (
            {"hip_measured_angle_deg": 130, "hip_extensor_torque_Nm": 50},
            "hip_measured_angle_deg = 130 is outside the allowed range 0 to 120 deg",
        ),
        (
            {"knee_extensor_torque_Nm": "50", "knee_measured_angle_deg": 60},
            "knee_extensor_torque_Nm must be a number (10 to 350 N m)",
        ),
        ({"knee_extensor_torque_Nm": 50}, "needs knee_measured_angle_deg"),
        ({"hip_measured_angle_deg": 50}, "needs hip_extensor_torque_Nm"),
        (
            {"knee_extensor_torque_Nm": 50, "knee_measured_angle_deg": 60, "knee_strength_pct": 40},
            "both set the knee's strength",
        ),
    ],
)
def test_validation_names_the_field_value_and_range(fields, words):
    with pytest.raises(ValidationError) as info:
        Scenario(**fields)
    assert words in str(info.value)


def test_the_ranges_are_one_table():
    assert set(STRENGTH_RANGES) == {
        name
        for name in Scenario.model_fields
        if name.endswith(("_Nm", "_angle_deg")) and name != "shank_angle_deg"
    }


def _sts(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "worker.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_cli_capability_help_and_a_rejected_flag():
    out = _sts("capability", "--help")
    assert out.returncode == 0
    for word in (
        "lowest-seat",
        "least-assistance",
        "best-duration",
        "--knee-extensor-torque-Nm",
        "--output",
        "--joints",
    ):
        assert word in out.stdout
    bad = _sts(
        "capability", "lowest-seat", "--knee-extensor-torque-Nm", "500", "--knee-measured-angle-deg", "60"
    )
    assert bad.returncode == 2
    assert "knee_extensor_torque_Nm = 500 is outside the allowed range 10 to 350 N m" in bad.stderr

"""Measured strength -> the model's bound (solver/strength.py), its validation, and the CLI's capability command."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
from pydantic import ValidationError

from solver.limits import person_torque_limits
from solver.person import isometric_peaks_Nm
from solver.scenario import Scenario
from solver.strength import STRENGTH_RANGES
from solver.strength_norm import angle_factor, coefficients


def test_measured_torques_set_the_norm_peaks_and_the_flexion_keeps_its_ratio():
    """A reading at one angle is the norm's torque-angle relationship there (solver/person.py)."""
    s = Scenario(
        knee_extensor_torque_Nm=50,
        knee_measured_angle_deg=0,
        hip_extensor_torque_Nm=60,
        hip_measured_angle_deg=70,
    )
    plain = isometric_peaks_Nm(Scenario())
    peaks = isometric_peaks_Nm(s)
    for joint, torque, angle in (("knee", 50, 0), ("hip", 60, 70)):
        c = coefficients(joint, "extensor")
        assert peaks[(joint, "extensor")] == pytest.approx(2 * torque / angle_factor(c, math.radians(angle)))
        ratio = peaks[(joint, "extensor")] / plain[(joint, "extensor")]
        assert peaks[(joint, "flexor")] == pytest.approx(plain[(joint, "flexor")] * ratio)
    limits = person_torque_limits(s)
    assert limits["knee"]["max_Nm"] == pytest.approx(peaks[("knee", "extensor")])
    assert limits["hip"]["max_Nm"] == pytest.approx(peaks[("hip", "extensor")])
    # the other joints keep the norm's
    for joint in ("ankle", "lumbar", "thoracic", "neck"):
        assert peaks[(joint, "extensor")] == plain[(joint, "extensor")]
    # and the reading is not taken at face value: far from the best angle it means a stronger peak
    assert peaks[("knee", "extensor")] > 2 * 50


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

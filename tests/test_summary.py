"""The plain-words summary (app/summary.py): made from the numbers, every sentence from its one WORDING table."""

from __future__ import annotations

import math
import re

import pytest

from app.literature import PEAK_EXTENSOR_PER_LEG
from app.summary import WORDING, compare_summary, solve_summary, torque_at_limits
from solver.strength import peak_extensor_Nm
from tests.fake_result import fake_result


def _template_regex(template: str) -> re.Pattern[str]:
    parts = re.split(r"\{[^}]*\}", template)
    return re.compile(".+?".join(re.escape(p) for p in parts) + "$", re.S)


TEMPLATES = [_template_regex(t) for t in WORDING.values()]


def _worded(sentence: str) -> bool:
    return any(t.match(sentence) for t in TEMPLATES)


def test_the_hardest_joint_its_direction_per_leg_and_per_kg_come_from_the_curves():
    res = fake_result(peaks_Nm={"ankle": -90.0, "knee": 150.0, "hip": 170.0, "lumbar": 20.0, "thoracic": 5.0,
                                "neck": 1.0}, mass_kg=80.0)
    out = solve_summary(res)
    assert out["hardest_joint"] == "hip"
    first = out["sentences"][0]
    assert first.startswith("The hip works hardest: its peak is an extensor torque of ")
    assert f"{170 / 2 / 80:.2f} N·m/kg per leg" in first and "85 N·m per leg, 170 N·m for both legs" in first
    ankle = next(s for s in out["sentences"] if s.startswith("Peak ankle torque"))
    assert "dorsiflexor" in ankle and f"{90 / 2 / 80:.2f} N·m/kg per leg" in ankle
    assert all(_worded(s) for s in out["sentences"]), [s for s in out["sentences"] if not _worded(s)]


@pytest.mark.parametrize(("knee_Nm", "word"), [(0.8 * 2 * 70, "within"), (1.5 * 2 * 70, "above"), (0.3 * 2 * 70, "below")])
def test_the_knee_is_set_against_the_literature(knee_Nm, word):
    res = fake_result(peaks_Nm={"ankle": -50.0, "knee": knee_Nm, "hip": 10.0, "lumbar": 1, "thoracic": 1, "neck": 1},
                      mass_kg=70.0)
    band = PEAK_EXTENSOR_PER_LEG["knee"]
    knee = next(s for s in solve_summary(res)["sentences"] if s.startswith("The peak knee extensor torque"))
    assert f" is {word} the {band.text()}" in knee and band.source in knee


def test_a_torque_at_its_limit_is_named_with_its_share_of_the_movement():
    res = fake_result(n=21)
    res["torque_limits_Nm"] = {j: {"max_Nm": 400.0, "min_Nm": -400.0} for j in res["joints"]}
    res["torque_limits_Nm"]["knee"] = {"max_Nm": 80.0, "min_Nm": -40.0}
    res["torque_Nm"]["knee"] = [min(80.0, v) for v in res["torque_Nm"]["knee"]]  # clipped: 150 * sin -> 80
    hits = torque_at_limits(res)
    assert [(h["joint"], h["side"], h["limit"]) for h in hits] == [("knee", "extensor", 80.0)]
    at = sum(1 for v in res["torque_Nm"]["knee"] if v == 80.0)
    assert hits[0]["share"] == pytest.approx(100 * at / 21)
    text = " ".join(solve_summary(res)["sentences"])
    assert "The knee torque sits at its extensor limit of 80 N·m" in text
    assert WORDING["no_limit"] not in text
    res["torque_Nm"]["knee"] = [0.9 * v for v in res["torque_Nm"]["knee"]]
    assert WORDING["no_limit"] in solve_summary(res)["sentences"]


def test_without_recorded_limits_the_summary_says_so():
    assert WORDING["limits_unknown"] in solve_summary(fake_result())["sentences"]


def test_seat_off_and_balance():
    text = solve_summary(fake_result(seat_off_pct=35.0))["sentences"]
    assert any(s.startswith("The person leaves the seat at 35 % of the movement (0.63 s)") for s in text)
    assert WORDING["no_seat_off"] in solve_summary(fake_result(seat_off_pct=None))["sentences"]
    assert any("has no foot" in s for s in text)
    with_foot = solve_summary(fake_result(foot=True))["sentences"]
    assert any(s.startswith("The centre of pressure stays within the foot (heel -0.05 m to toe 0.20 m") for s in with_foot)


def test_a_comparison_says_how_the_solves_differ_with_their_labels():
    slow = fake_result(sid="b" * 64, label="slow <b>", seat_off_pct=30.0)
    fast = fake_result(sid="c" * 64, label="fast", seat_off_pct=44.0,
                       peaks_Nm={"ankle": -60.0, "knee": 200.0, "hip": 120.0, "lumbar": 1, "thoracic": 1, "neck": 1})
    out = compare_summary([slow, fast])
    assert out["across"][0] == "Seat-off ranges from 30 % of the movement (slow <b>) to 44 % of the movement (fast)."
    knee = next(s for s in out["across"] if s.startswith("The peak knee torque"))
    assert knee.endswith(f"to {200 / 2 / 67.08:.2f} N·m/kg per leg (fast).")
    assert [s["label"] for s in out["solves"]] == ["slow <b>", "fast"]
    assert all(_worded(s) for s in out["across"])
    assert compare_summary([slow])["across"] == []


def test_the_strength_used_is_named_measured_as_a_share_or_healthy():
    res = fake_result()
    res["torque_limits_Nm"] = {j: {"max_Nm": 300.0, "min_Nm": -100.0} for j in ("ankle", "knee", "hip")}
    healthy = next(s for s in solve_summary(res)["sentences"] if s.startswith("Strength used:"))
    assert healthy == (
        "Strength used: the knee at a healthy adult's strength, an extensor limit of 300 N·m for both legs; the hip "
        "at a healthy adult's strength, an extensor limit of 300 N·m for both legs."
    )
    res["scenario"].update(knee_strength_pct=40.0, hip_extensor_torque_Nm=60.0, hip_measured_angle_deg=30.0)
    text = next(s for s in solve_summary(res)["sentences"] if s.startswith("Strength used:"))
    assert "the knee at 40 % of a healthy adult's strength, an extensor limit of 300 N·m" in text
    # the hip's reading mapped as the solver maps it (solver/strength.py): 2 x 60 / cos(0.7 x 40 deg)
    peak = peak_extensor_Nm("hip", 60, 30)
    assert f"the hip as measured, 60 N·m per leg at 30 deg of flexion, which is {peak:.0f} N·m" in text
    assert f"{2 * 60 / math.cos(math.radians(0.7 * 40)):.0f} N·m for both legs at its strongest angle" in text
    assert _worded(text)

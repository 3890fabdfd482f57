"""The plain-words summary (app/summary.py): made from the numbers, every sentence from its one WORDING table."""

from __future__ import annotations

import json
import re

import pytest

from app.literature import PEAK_EXTENSOR_PER_LEG
from app.summary import WORDING, compare_summary, solve_summary, torque_at_limits
from solver.result import Result
from tests.fake_result import fake_result, with_fields


def _template_regex(template: str) -> re.Pattern[str]:
    parts = re.split(r"\{[^}]*\}", template)
    return re.compile(".+?".join(re.escape(p) for p in parts) + "$", re.S)


TEMPLATES = [_template_regex(t) for t in WORDING.values()]


def _worded(sentence: str) -> bool:
    return any(t.match(sentence) for t in TEMPLATES)


def test_the_hardest_joint_its_direction_per_leg_and_per_kg_come_from_the_curves():
    res = fake_result(
        peaks_Nm={"ankle": -90.0, "knee": 150.0, "hip": 170.0, "lumbar": 20.0, "thoracic": 5.0, "neck": 1.0},
        mass_kg=80.0,
    )
    out = solve_summary(res)
    assert out["hardest_joint"] == "hip"
    first = out["sentences"][0]
    assert first.startswith("The hip works hardest: its peak is an extensor torque of ")
    assert f"{170 / 2 / 80:.2f} N·m/kg per leg" in first and "85 N·m per leg, 170 N·m for both legs" in first
    ankle = next(s for s in out["sentences"] if s.startswith("Peak ankle torque"))
    assert "dorsiflexor" in ankle and f"{90 / 2 / 80:.2f} N·m/kg per leg" in ankle
    assert all(_worded(s) for s in out["sentences"]), [s for s in out["sentences"] if not _worded(s)]


@pytest.mark.parametrize(
    ("knee_Nm", "word"), [(0.8 * 2 * 70, "within"), (1.5 * 2 * 70, "above"), (0.3 * 2 * 70, "below")]
)
def test_the_knee_is_set_against_the_literature(knee_Nm, word):
    res = fake_result(
        peaks_Nm={"ankle": -50.0, "knee": knee_Nm, "hip": 10.0, "lumbar": 1, "thoracic": 1, "neck": 1},
        mass_kg=70.0,
    )
    band = PEAK_EXTENSOR_PER_LEG["knee"]
    knee = next(s for s in solve_summary(res)["sentences"] if s.startswith("The peak knee extensor torque"))
    assert f" is {word} the {band.text()}" in knee and band.source in knee


def _with_knee(res, knee: list[float]):
    return with_fields(res, torque_Nm={**res.torque_Nm, "knee": knee})


def test_a_torque_at_its_limit_is_named_with_its_share_of_the_movement():
    limits = {
        j: {"max_Nm": 400.0, "min_Nm": -400.0} for j in ("ankle", "knee", "hip", "lumbar", "thoracic", "neck")
    }
    res = fake_result(n=21, torque_limits_Nm={**limits, "knee": {"max_Nm": 80.0, "min_Nm": -40.0}})
    res = _with_knee(res, [min(80.0, v) for v in res.torque_Nm["knee"]])  # clipped: 150 * sin -> 80
    hits = torque_at_limits(res)
    assert [(h["joint"], h["side"], h["limit"]) for h in hits] == [("knee", "extensor", 80.0)]
    at = sum(1 for v in res.torque_Nm["knee"] if v == 80.0)
    assert hits[0]["share"] == pytest.approx(100 * at / 21)
    text = " ".join(solve_summary(res)["sentences"])
    assert "The knee torque sits at its extensor limit of 80 N·m" in text
    assert WORDING["no_limit"] not in text
    below = _with_knee(res, [0.9 * v for v in res.torque_Nm["knee"]])
    assert WORDING["no_limit"] in solve_summary(below)["sentences"]


def test_sts_solve_names_the_same_torque_at_its_limit_as_the_plain_words():
    from worker.cli import _limits_line

    limits = {
        j: {"max_Nm": 400.0, "min_Nm": -400.0} for j in ("ankle", "knee", "hip", "lumbar", "thoracic", "neck")
    }
    res = fake_result(n=21, torque_limits_Nm={**limits, "knee": {"max_Nm": 80.0, "min_Nm": -40.0}})
    res = _with_knee(res, [min(80.0, v) for v in res.torque_Nm["knee"]])
    (hit,) = torque_at_limits(res)  # one source: Result.torque_at_limits, read by the summary and the CLI
    line = _limits_line(res)
    assert line.startswith("at its limit: knee extensor 80 N m (both legs)"), line
    assert f"for {hit['share']:.0f} % of the movement ({hit['start']:.0f}-{hit['end']:.0f} %)" in line
    below = _with_knee(res, [0.9 * v for v in res.torque_Nm["knee"]])
    assert _limits_line(below) == "no joint torque at its limit"
    ankle = hit_of(joint="ankle", side="flexor")
    assert ankle.side_name == "dorsiflexor" and hit_of(joint="knee", side="flexor").side_name == "flexor"


def hit_of(joint: str, side: str):
    from solver.result import TorqueAtLimit

    return TorqueAtLimit(joint=joint, side=side, limit_Nm=1, share_pct=1, seconds=1, start_pct=1, end_pct=1)


def test_an_assisted_result_is_checked_on_the_persons_torque_and_names_the_reduction():
    limits = {
        j: {"max_Nm": 400.0, "min_Nm": -400.0} for j in ("ankle", "knee", "hip", "lumbar", "thoracic", "neck")
    }
    res = fake_result(torque_limits_Nm={**limits, "knee": {"max_Nm": 80.0, "min_Nm": -40.0}})
    person = {
        **res.torque_Nm,
        "knee": [min(80.0, v) for v in res.torque_Nm["knee"]],
    }  # the device gives the rest
    zeros = {j: 0.0 for j in res.joints}
    assistance = {
        "kind": "share",
        "kinds": {"knee": "share"},
        "share_pct": {"knee": 30.0},
        "device_torque_Nm": {
            "knee": [a - b for a, b in zip(res.torque_Nm["knee"], person["knee"], strict=True)]
        },
        "person_torque_Nm": person,
        "person_peak_torque_Nm": zeros,
        "device_peak_torque_Nm": {"knee": 70.0},
        "person_effort_N2m2s": 0.0,
        "person_effort_by_joint_N2m2s": zeros,
        "reduction_pct": {
            "person_peak_torque": {**zeros, "knee": 46.7},
            "person_effort": 20.0,
            "person_effort_by_joint": zeros,
        },
    }
    text = solve_summary(with_fields(res, assistance=assistance))["sentences"]
    assert "The device at the knee takes 47 % off the person's peak knee torque." in text
    assert any(s.startswith("The knee torque sits at its extensor limit of 80 N·m") for s in text)
    assert not any("takes" in s for s in solve_summary(res)["sentences"])  # unassisted: no reduction
    # unassisted, the check reads the whole knee torque, which passes 80 N·m without sitting at it
    assert WORDING["no_limit"] in solve_summary(res)["sentences"]


def test_without_recorded_limits_the_summary_says_so():
    assert WORDING["limits_unknown"] in solve_summary(fake_result())["sentences"]


def test_seat_off_and_balance():
    text = solve_summary(fake_result(seat_off_pct=35.0))["sentences"]
    assert any(s.startswith("The person leaves the seat at 35 % of the movement (0.63 s)") for s in text)
    assert WORDING["no_seat_off"] in solve_summary(fake_result(seat_off_pct=None))["sentences"]
    assert any(
        s.startswith("The centre of pressure stays within the foot (heel -0.05 m to toe 0.20 m") for s in text
    )
    outside = solve_summary(fake_result(cop_within_foot=False, heel_toe_m=(-0.06, 0.21)))["sentences"]
    assert any(
        s.startswith("The centre of pressure leaves the foot (heel -0.06 m to toe 0.21 m") for s in outside
    )


def test_a_comparison_says_how_the_solves_differ_with_their_labels():
    slow = fake_result(sid="b" * 64, label="slow <b>", seat_off_pct=30.0)
    fast = fake_result(
        sid="c" * 64,
        label="fast",
        seat_off_pct=44.0,
        peaks_Nm={"ankle": -60.0, "knee": 200.0, "hip": 120.0, "lumbar": 1, "thoracic": 1, "neck": 1},
    )
    out = compare_summary([slow, fast])
    assert (
        out["across"][0]
        == "Seat-off ranges from 30 % of the movement (slow <b>) to 44 % of the movement (fast)."
    )
    knee = next(s for s in out["across"] if s.startswith("The peak knee torque"))
    assert knee.endswith(f"to {200 / 2 / 67.08:.2f} N·m/kg per leg (fast).")
    assert [s["label"] for s in out["solves"]] == ["slow <b>", "fast"]
    assert all(_worded(s) for s in out["across"])
    assert compare_summary([slow])["across"] == []


def test_the_strength_used_is_named_measured_as_a_share_or_healthy():
    limits = {j: {"max_Nm": 300.0, "min_Nm": -100.0} for j in ("ankle", "knee", "hip")}
    res = fake_result(torque_limits_Nm=limits)
    healthy = next(s for s in solve_summary(res)["sentences"] if s.startswith("Strength used:"))
    assert healthy == (
        "Strength used: the knee at the norm's strength, an extensor limit of 300 N·m for both legs; the hip "
        "at the norm's strength, an extensor limit of 300 N·m for both legs (norm: a young man, Anderson et al. "
        "2007, scaled to the body)."
    )
    res = fake_result(
        torque_limits_Nm=limits,
        scenario={"knee_strength_pct": 40.0, "hip_extensor_torque_Nm": 60.0, "hip_measured_angle_deg": 30.0},
    )
    text = next(s for s in solve_summary(res)["sentences"] if s.startswith("Strength used:"))
    assert "the knee at 40 % of the norm's strength, an extensor limit of 300 N·m" in text
    # the hip's reading as the solver mapped it (solver/person.py): the result's own limit
    assert "the hip as measured, 60 N·m per leg at 30 deg of flexion, which is 300 N·m for both legs" in text
    assert _worded(text)
    older = fake_result(torque_limits_Nm=limits, scenario={"sex": "female", "age_group": "older"})
    text = next(s for s in solve_summary(older)["sentences"] if s.startswith("Strength used:"))
    assert "(norm: an older woman, Anderson et al. 2007" in text


@pytest.mark.slow
def test_a_solved_results_summary_agrees_with_its_own_peaks_phases_and_limits(solved):
    """A real solve's stored result (as the worker stores it, read back as the API reads it): the sentences' numbers
    are the solver's own peaks, seat-off and torque limits, derived here from the result's fields."""
    stored = json.dumps(
        solved(num_nodes=50, knee_strength_pct=20).result().to_dict(label=False), allow_nan=False
    )
    res = Result.from_json(stored)
    out = solve_summary(res)
    mass = res.body.total_mass_kg
    for j in ("ankle", "knee", "hip"):
        assert out["peaks"][j]["both"] == pytest.approx(res.peaks.joints[j].peak_abs_torque_Nm)
        assert out["peaks"][j]["per_kg_leg"] == pytest.approx(
            res.peaks.joints[j].peak_abs_torque_Nm / 2 / mass
        )
    hardest = max(("ankle", "knee", "hip"), key=lambda j: res.peaks.joints[j].peak_abs_torque_Nm)
    assert out["hardest_joint"] == hardest
    text = out["sentences"]
    assert res.phases.seat_off.pct is not None
    assert any(
        s.startswith(f"The person leaves the seat at {res.phases.seat_off.pct:.0f} % of the movement")
        for s in text
    )
    # 20 % strength: the knee cannot give what rising needs; its limit is the strength at that angle and speed
    (knee,) = [h for h in res.torque_at_limits() if (h.joint, h.side) == ("knee", "extensor")]
    assert knee.limit_Nm <= res.torque_limits_Nm["knee"].max_Nm
    assert any(s.startswith(f"The knee torque sits at its extensor limit of {knee.limit_Nm:.0f} N·m") for s in text)
    assert "the knee at 20 % of the norm's strength" in " ".join(text)
    assert all(_worded(s) for s in text), [s for s in text if not _worded(s)]

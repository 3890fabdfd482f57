"""Narrow unit tests: progress throttling, the time-limit rule, settings validation, CSV columns."""

from __future__ import annotations

import json

import pytest

from worker.progress import ProgressWriter
from worker.settings import WorkerSettings
from worker.tasks import effective_time_limit_s


class _FakeRedis:
    def __init__(self) -> None:
        self.sets: list[tuple[str, str]] = []

    def set(self, key, value, ex=None):
        self.sets.append((key, value))


def test_progress_writer_throttles_and_always_writes_the_last():
    now = [0.0]
    conn = _FakeRedis()
    w = ProgressWriter(conn, "abc", interval_s=0.2, clock=lambda: now[0])  # type: ignore[arg-type]
    for i in range(1, 101):  # 100 iterations over 1 s
        w({"iteration": i, "objective": float(i), "constraint_violation": 0.1, "elapsed_s": now[0]})
        now[0] += 0.01
    w.flush()
    iterations = [json.loads(v)["iteration"] for _, v in conn.sets]
    assert iterations[0] == 1 and iterations[-1] == 100
    assert 5 <= len(iterations) <= 7
    assert all(k == "sts:progress:abc" for k, _ in conn.sets)


def test_progress_writer_makes_non_finite_numbers_json_safe():
    conn = _FakeRedis()
    w = ProgressWriter(conn, "x", interval_s=0.0)  # type: ignore[arg-type]
    w({"iteration": 1, "objective": float("inf"), "constraint_violation": float("nan")})
    assert json.loads(conn.sets[0][1]) == {
        "iteration": 1, "objective": None, "constraint_violation": None, "text": "Solving", "fraction": 0.0
    }  # and the words and the fraction worker/progress.py adds


def test_time_limit_stays_below_the_job_timeout():
    s = WorkerSettings(solver_time_limit_s=300, timeout_margin_s=30)
    assert effective_time_limit_s(None, s, None) == 300
    assert effective_time_limit_s(10, s, 900) == 10
    assert effective_time_limit_s(None, s, 200) == 170  # the limit covers the whole solve: 170 + 30 = 200
    assert effective_time_limit_s(1000, s, 900) == 300


def test_api_settings_refuse_a_time_limit_above_the_job_timeout():
    from app.config import Settings

    with pytest.raises(ValueError, match="below RQ's job timeout"):
        Settings(solver_time_limit_s=880, job_timeout_s=900)
    assert Settings(solver_time_limit_s=300, job_timeout_s=900).job_timeout_s == 900


def test_field_errors_strip_the_pydantic_prefix_and_keep_non_finite_values_json_safe():
    from app.errors import field_errors

    errs = field_errors([{"loc": ("body", "duration_s"), "type": "value_error", "input": float("nan"),
                          "msg": "Value error, duration_s = nan is not a finite number; allowed 0.8 to 4 s"}])
    assert errs == [{"field": "duration_s", "value": "NaN",
                     "message": "duration_s = nan is not a finite number; allowed 0.8 to 4 s"}]
    json.dumps(errs, allow_nan=False)


def test_field_errors_name_the_finest_place_and_booleans_say_what_is_allowed():
    from app.errors import field_errors

    nested = "assist_profile.knee.points.1 = [100, 300]: torque_Nm 300 is outside the allowed range -200 to 200 N m"
    conflict = "assist_knee_pct = 30 and assist_profile.knee both assist the knee; set one of them"
    pair = "knee_extensor_torque_Nm = 100 needs knee_measured_angle_deg: ... (knee_measured_angle_deg: 0 to 120 deg)"
    errs = field_errors(
        [
            {"loc": ("body", "assist_profile"), "type": "value_error", "input": {}, "msg": f"Value error, {nested}"},
            {"loc": ("body",), "type": "value_error", "input": {}, "msg": f"Value error, {conflict}"},
            {"loc": ("body",), "type": "value_error", "input": {}, "msg": f"Value error, {pair}"},
            {"loc": ("body", "warm_start"), "type": "bool_type", "input": "yes", "msg": "Input should be ..."},
            {"loc": ("body", "sweep", 0), "type": "value_error", "input": {}, "msg": "Value error, duration_s: x"},
        ]
    )
    # a unit in the name (knee_extensor_torque_Nm) is still the field: the form shows the message at its input
    assert [e["field"] for e in errs] == ["assist_profile.knee.points.1", "assist_knee_pct", "knee_extensor_torque_Nm",
                                          "warm_start", "sweep.0"]
    assert errs[0]["message"] == nested and errs[1]["message"] == conflict
    assert errs[3]["message"] == 'warm_start must be true or false, got "yes"'

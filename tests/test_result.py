"""The typed result (solver/result.py) on solved scenarios (slow tier): it reads back what it writes, keeps the
shape the API has always served, and the worker's facts are typed fields."""

from __future__ import annotations

import json

import pytest

from solver.result import ABSENT_UNLESS_SET, Result, WarmStart

pytestmark = pytest.mark.slow
KNEE_PROFILE = {"knee": {"points": [[0, 0], [20, 40], [60, 40], [100, 0]], "limit_Nm": 30}}


@pytest.mark.parametrize(
    "fields",
    [{"num_nodes": 50}, {"num_nodes": 50, "model_variant": "paper"}, {"num_nodes": 50, "assist_knee_pct": 30}],
)
def test_the_result_reads_back_what_it_writes(solved, fields):
    d = solved(**fields).to_dict()
    text = json.dumps(d, allow_nan=False)
    assert Result.from_json(text).to_dict() == d
    assert json.dumps(Result.from_dict(json.loads(text)).to_dict(), allow_nan=False) == text


def test_an_assistance_block_leaves_out_what_its_device_lacks(solved):
    share = solved(num_nodes=50, assist_knee_pct=30).to_dict()["assistance"]
    profile = solved(num_nodes=50, assist_profile=KNEE_PROFILE).to_dict()["assistance"]
    assert share["kind"] == "share" and not {"limit_Nm", "saturated_pct"} & set(share)
    assert profile["kind"] == "profile" and {"limit_Nm", "saturated_pct"} <= set(profile)
    assert set(ABSENT_UNLESS_SET) - {"limit_Nm", "saturated_pct"} <= set(share)  # the unassisted solve is there
    assert solved(num_nodes=50).to_dict()["assistance"] is None


def test_the_workers_facts_are_fields_and_the_stored_form_has_no_label(solved):
    result = solved(num_nodes=50).result().model_copy(update={"label": "mine"})
    assert result.solve_id is None and result.solver.iterations_total is None
    seed = WarmStart(seed_id="b" * 64, used=True, reason=None)
    stored = result.attach(solve_id="a" * 64, warm_start=seed, iterations_total=7).to_dict(label=False)
    assert "label" not in stored and result.to_dict()["label"] == "mine"
    assert stored["solve_id"] == "a" * 64 and stored["warm_start"] == seed.model_dump()
    assert stored["solver"]["iterations_total"] == 7
    assert list(stored)[-2:] == ["solve_id", "warm_start"]  # where the worker has always put them
    assert result.solver.iterations_total is None  # attach makes a new result; this one is frozen
    with pytest.raises(ValueError):
        result.label = "other"  # type: ignore[misc]

"""Reliability 3 (issue 25): input that used to answer a plain-text 500 answers problem+json, and a refused request
leaves nothing behind. A real redis-server and the API as `sts serve` runs it (no worker: nothing here solves)."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest

from app.capabilities import capability_id
from app.capability_schemas import CapabilityCreate
from tests.support.processes import Procs
from worker import store

PROBLEM = "application/problem+json"


@pytest.fixture()
def api_only(procs: Procs) -> Iterator[httpx.Client]:
    r = procs.redis()
    with httpx.Client(base_url=procs.api(r.url), timeout=10) as client:
        yield client


def _post(client: httpx.Client, path: str, raw: str) -> httpx.Response:
    return client.post(path, content=raw.encode(), headers={"content-type": "application/json"})


SWEEP = '"sweep": [{"field": "seat_height_pct", "values": [70, 80]}]'


@pytest.mark.parametrize(
    ("path", "raw", "field"),
    [
        ("/api/v1/solves", '{"assist_profile": {"\\ud800": null}}', "assist_profile"),
        ("/api/v1/solves", '{"assist_profile": {"knee": {"\\udfff": 1}}}', "assist_profile.knee"),
        ("/api/v1/solves", '{"\\ud800": 1}', "body"),
        ("/api/v1/studies", '{"base": {"assist_profile": {"\\ud800": null}}, ' + SWEEP + "}", "base.assist_profile"),
        ("/api/v1/studies", '{"base": {"\\ud800": null}, ' + SWEEP + "}", "base"),
        ("/api/v1/capabilities", '{"question": "lowest_seat", "base": {"assist_profile": {"\\ud800": 1}}}',
         "base.assist_profile"),
        ("/api/v1/capabilities", '{"question": "least_assistance", "profile": {"\\ud800": null}}', "profile"),
    ],
)  # fmt: skip
def test_a_lone_surrogate_as_a_key_answers_422_naming_the_place(
    api_only: httpx.Client, path: str, raw: str, field: str
) -> None:
    resp = _post(api_only, path, raw)
    assert resp.status_code == 422, resp.text
    assert resp.headers["content-type"] == PROBLEM
    (err,) = resp.json()["errors"]
    assert err["field"] == field, err
    assert "lone surrogate" in err["message"] and "U+D" in err["message"], err


@pytest.mark.parametrize("name", ["a" * 256, "a" * 5000 + ".js", "a/" * 3000 + "x.css", "%ff" * 300])
def test_a_static_name_too_long_for_the_file_system_is_a_404(api_only: httpx.Client, name: str) -> None:
    resp = api_only.get(f"/static/{name}")
    assert resp.status_code == 404, resp.text[:300]
    assert resp.headers["content-type"] == PROBLEM
    assert len(resp.json()["detail"]) < 300  # the name is shortened in the message


def test_a_refused_capability_question_leaves_no_definition_behind(procs: Procs) -> None:
    r = procs.redis()
    conn = r.client()
    base = procs.api(r.url, STS_RATE_LIMIT_PER_MIN="1")
    first = {"question": "lowest_seat", "base": {"num_nodes": 20, "duration_s": 1.5, "knee_strength_pct": 40}}
    second = {
        "question": "lowest_seat",
        "base": {"num_nodes": 20, "duration_s": 1.5, "knee_strength_pct": 41},
    }
    refused_id = capability_id(CapabilityCreate.model_validate(second).definition())
    with httpx.Client(base_url=base, timeout=10) as client:
        assert client.post("/api/v1/capabilities", json=first).status_code == 202
        resp = client.post("/api/v1/capabilities", json=second)
        assert resp.status_code == 429, resp.text
        assert resp.headers["content-type"] == PROBLEM and int(resp.headers["Retry-After"]) >= 1
        assert not conn.exists(store.capability_key(refused_id))
        gone = client.get(f"/api/v1/capabilities/{refused_id}")
        assert gone.status_code == 404, gone.text  # never accepted: unknown, not "failed: lost"
        # the admitted one is there, and asking it again joins it (not charged: no 429 in this minute)
        again = client.post("/api/v1/capabilities", json=first)
        assert again.status_code == 202 and again.json()["status"] == "queued", again.text


# Each rule the OpenAPI document states across fields, broken by a body every field of which is schema-valid.
BROKEN_RULES = [
    ("/api/v1/solves", {"assist_knee_pct": 20, "assist_profile": {"knee": {"points": [[0, 5], [100, 5]],
                                                                            "limit_Nm": 10}}}, "assist_knee_pct"),
    ("/api/v1/solves", {"knee_extensor_torque_Nm": 80}, "knee_extensor_torque_Nm"),
    ("/api/v1/solves", {"knee_extensor_torque_Nm": 80, "knee_measured_angle_deg": 60, "knee_strength_pct": 50},
     "knee_strength_pct"),
    ("/api/v1/solves", {"assist_profile": {"knee": {"points": [[50, 5], [20, 5]], "limit_Nm": 10}}},
     "assist_profile.knee"),
    ("/api/v1/studies", {"sweep": [{"field": "seat_height_pct", "values": [80], "start": 70, "stop": 90, "num": 3}]},
     "sweep"),
    ("/api/v1/studies", {"sweep": [{"field": "seat_height_pct", "values": [80]},
                                   {"field": "seat_height_pct", "values": [90]}]}, "sweep"),
]  # fmt: skip


def test_the_rules_across_fields_are_stated_in_the_openapi_document_and_enforced(
    api_only: httpx.Client,
) -> None:
    schemas = api_only.get("/openapi.json").json()["components"]["schemas"]
    for name in ("ScenarioCreate", "StudyCreate", "SweepAxisCreate", "CapabilityCreate"):
        rules = schemas[name]["x-cross-field-rules"]
        assert rules and all(isinstance(r, str) for r in rules), name
        assert "Rules across fields" in schemas[name]["description"], name
    stated = " ".join(
        schemas["ScenarioCreate"]["x-cross-field-rules"] + schemas["StudyCreate"]["x-cross-field-rules"]
    )
    for path, body, field in BROKEN_RULES:
        assert field.split(".")[0] in stated, field
        resp = api_only.post(path, json=body)
        assert resp.status_code == 422, (body, resp.text)
        assert resp.headers["content-type"] == PROBLEM
        assert field in resp.json()["detail"], (field, resp.json()["detail"])

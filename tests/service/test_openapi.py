"""The OpenAPI document: problem+json errors, examples, and a snapshot that fails on unintended changes.

Refresh the snapshot after an intended API change with:

    STS_UPDATE_OPENAPI_SNAPSHOT=1 python -m pytest tests/service/test_openapi.py
"""

from __future__ import annotations

import json
import os
from pathlib import Path

SNAPSHOT = Path(__file__).with_name("openapi_snapshot.json")


def _doc() -> dict:
    from app.main import app

    app.openapi_schema = None
    return json.loads(json.dumps(app.openapi()))


def test_openapi_matches_the_snapshot():
    doc = _doc()
    text = json.dumps(doc, indent=1, sort_keys=True, ensure_ascii=False) + "\n"
    if os.environ.get("STS_UPDATE_OPENAPI_SNAPSHOT") == "1" or not SNAPSHOT.exists():
        SNAPSHOT.write_text(text)
    assert json.loads(SNAPSHOT.read_text()) == doc, (
        "the OpenAPI document changed; if intended, refresh: STS_UPDATE_OPENAPI_SNAPSHOT=1 "
        "python -m pytest tests/service/test_openapi.py"
    )


def test_errors_are_documented_as_problem_json():
    doc = _doc()
    for path, item in doc["paths"].items():
        for method, op in item.items():
            for code, resp in op["responses"].items():
                if int(code) >= 400:
                    assert list(resp["content"]) == ["application/problem+json"], (path, method, code)
    post = doc["paths"]["/api/v1/solves"]["post"]
    assert {"200", "202", "413", "422", "503"} <= set(post["responses"])
    assert "Retry-After" in post["responses"]["202"]["headers"]
    assert "HTTPValidationError" not in doc["components"]["schemas"]


def test_the_scenario_schema_shows_examples_units_and_ranges():
    doc = _doc()
    schema = doc["components"]["schemas"]["ScenarioCreate"]
    assert schema["additionalProperties"] is False
    for name in ("duration_s", "seat_height_pct", "knee_effort_weight", "knee_strength_pct", "trunk_flexion_deg",
                 "body_mass_kg", "body_height_m", "num_nodes"):
        prop = schema["properties"][name]
        assert "examples" in prop and "minimum" in prop and "maximum" in prop, name
    examples = doc["paths"]["/api/v1/solves"]["post"]["requestBody"]["content"]["application/json"]["examples"]
    assert {"default", "out_of_range", "unknown_field", "boolean"} <= set(examples)

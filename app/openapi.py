"""The OpenAPI document: errors as application/problem+json (RFC 9457), never FastAPI's default 422 shape."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from fastapi.routing import APIRoute
from fastapi.utils import generate_unique_id

from app.api.responses import INVALID, PROBLEM, UNAUTHORIZED
from app.config import get_settings
from app.schemas import FieldErrorPublic, ProblemPublic, ValidationProblemPublic
from app.security import SECURITY_SCHEME
from solver.scenario import (
    AGE_GROUPS,
    DEFAULT_MODEL_VARIANT,
    DEFAULT_SHANK_ANGLE_DEG,
    LABEL_MAX_CHARS,
    LABEL_PATTERN,
    MODEL_VARIANTS,
    RANGES,
    SEXES,
)
from solver.strength import STRENGTH_RANGES

# The handlers are named <verb>_<resource> (create_, read_; head_ for a HEAD): the operationIds published before
# they were (issue 14) are kept, so that generated clients keep their method names. A new route gets FastAPI's
# default id (handler name, path and method).
PUBLISHED_OPERATION_IDS = {
    "read_compare": "compare",
    "read_health": "health",
    "create_sensitivity": "post_sensitivity",
    "read_sensitivity": "get_sensitivity",
    "read_solve_events": "solve_events",
    "read_result_csv": "solve_csv",
    "read_result_json": "solve_json",
    "read_states_sto": "solve_states_sto",
    "read_controls_sto": "solve_controls_sto",
    "read_forces_mot": "solve_forces_mot",
    "read_solve_actuators": "solve_actuators",
    "read_solve_actuators_csv": "solve_actuators_csv",
    "read_solve_actuators_figure": "solve_actuators_figure",
    "read_study_actuators_csv": "study_actuators_csv",
    "read_study_actuators_figure": "study_actuators_figure",
}


def operation_id(route: APIRoute) -> str:
    """FastAPI's id (`<name><path>_<method>`), under the published name where the handler was renamed."""
    default = generate_unique_id(route)
    published = PUBLISHED_OPERATION_IDS.get(route.name)
    return default if published is None else published + default[len(route.name) :]


def _problem_schemas() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for model in (ProblemPublic, ValidationProblemPublic, FieldErrorPublic):
        schema = model.model_json_schema(ref_template="#/components/schemas/{model}")
        out.update(schema.pop("$defs", {}))
        out[model.__name__] = schema
    return out


# The scenario's documentation extras, here and not in the numerics: per field its range, unit (x-unit) and an
# example, from solver.scenario's RANGES and solver.strength's STRENGTH_RANGES (where the ranges live); the
# device profile's example.
PROFILE_EXAMPLE = {"knee": {"points": [[0, 0], [20, 40], [60, 40], [100, 0]], "limit_Nm": 30}}
_FIELD_EXAMPLES: dict[str, Any] = {"shank_angle_deg": DEFAULT_SHANK_ANGLE_DEG[DEFAULT_MODEL_VARIANT]}


def _scenario_extras(schemas: dict[str, Any]) -> None:
    props = schemas["ScenarioCreate"]["properties"]
    for name, (lo, hi, unit, default) in RANGES.items():
        example = _FIELD_EXAMPLES.get(name, default if default is not None else lo)
        props[name].update({"minimum": float(lo), "maximum": float(hi), "examples": [example]})
        if unit:
            props[name]["x-unit"] = unit
    for name, (lo, hi, unit) in STRENGTH_RANGES.items():
        props[name].update({"minimum": float(lo), "maximum": float(hi), "x-unit": unit})
    props["model_variant"].update({"enum": list(MODEL_VARIANTS), "examples": [DEFAULT_MODEL_VARIANT]})
    props["sex"].update({"enum": list(SEXES), "examples": [SEXES[0]]})
    props["age_group"].update({"enum": list(AGE_GROUPS), "examples": [AGE_GROUPS[0]]})
    props["label"].update({"maxLength": LABEL_MAX_CHARS, "pattern": LABEL_PATTERN})
    props["assist_profile"]["examples"] = [PROFILE_EXAMPLE]
    joint = schemas["JointProfile"]["properties"]
    joint["points"]["examples"] = [PROFILE_EXAMPLE["knee"]["points"]]
    joint["limit_Nm"]["examples"] = [30.0]


def build_openapi(app: FastAPI) -> dict[str, Any]:
    if app.openapi_schema:
        return app.openapi_schema
    doc = get_openapi(
        title=app.title,
        version=app.version,
        description=app.description,
        routes=app.routes,
        tags=app.openapi_tags,
    )
    keys_required = bool(get_settings().api_key_set)
    for path, path_item in doc.get("paths", {}).items():
        for op in path_item.values():
            responses = op.get("responses", {})
            if "422" in responses:
                responses["422"] = INVALID
            if path.startswith("/api/v1/") and path != "/api/v1/health":
                responses.setdefault("401", UNAUTHORIZED)
                if keys_required:
                    op["security"] = [{"ApiKey": []}]
            for code, resp in responses.items():
                if code.isdigit() and int(code) >= 400 and PROBLEM in resp.get("content", {}):
                    resp["content"].pop("application/json", None)
    schemas = doc.setdefault("components", {}).setdefault("schemas", {})
    for name in ("HTTPValidationError", "ValidationError"):
        schemas.pop(name, None)
    schemas.update(_problem_schemas())
    _scenario_extras(schemas)
    if keys_required:
        doc["components"]["securitySchemes"] = {"ApiKey": SECURITY_SCHEME}
    app.openapi_schema = doc
    return doc


def install_openapi(app: FastAPI) -> None:
    app.openapi = lambda: build_openapi(app)  # type: ignore[method-assign]

"""The OpenAPI document: errors as application/problem+json (RFC 9457), never FastAPI's default 422 shape."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi

from app.api.responses import INVALID, PROBLEM, UNAUTHORIZED
from app.config import get_settings
from app.schemas import FieldErrorPublic, ProblemPublic, ValidationProblemPublic
from app.security import SECURITY_SCHEME


def _problem_schemas() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for model in (ProblemPublic, ValidationProblemPublic, FieldErrorPublic):
        schema = model.model_json_schema(ref_template="#/components/schemas/{model}")
        out.update(schema.pop("$defs", {}))
        out[model.__name__] = schema
    return out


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
    if keys_required:
        doc["components"]["securitySchemes"] = {"ApiKey": SECURITY_SCHEME}
    app.openapi_schema = doc
    return doc


def install_openapi(app: FastAPI) -> None:
    app.openapi = lambda: build_openapi(app)  # type: ignore[method-assign]

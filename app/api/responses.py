"""OpenAPI response documentation shared by the routes (problem+json for every error)."""

from __future__ import annotations

from typing import Any

from starlette.responses import Response

from app.schemas import ProblemPublic, ValidationProblemPublic

PROBLEM = "application/problem+json"


def problem(
    description: str,
    model: type = ProblemPublic,
    example: dict[str, Any] | None = None,
    headers: dict[str, Any] | None = None,
) -> dict[str, Any]:
    content: dict[str, Any] = {"schema": {"$ref": f"#/components/schemas/{model.__name__}"}}
    if example is not None:
        content["example"] = example
    out: dict[str, Any] = {"description": description, "content": {PROBLEM: content}}
    if headers:
        out["headers"] = headers
    return out


RETRY_AFTER = {
    "Retry-After": {"description": "seconds to wait before asking again", "schema": {"type": "integer"}}
}

NOT_FOUND = problem(
    "No solve with this id",
    example={
        "type": "https://sts-optimizer.example/problems/not-found",
        "title": "Unknown solve",
        "status": 404,
        "detail": "no solve with id 0000",
        "instance": "/api/v1/solves/0000",
    },
)
UNAVAILABLE = problem(
    "Redis (queue and cache) unreachable or full, or (on requests that create work) the service's backlog at "
    "its cap (STS_MAX_QUEUED_JOBS); retry after Retry-After seconds",
    headers=RETRY_AFTER,
    example={
        "type": "https://sts-optimizer.example/problems/redis-unavailable",
        "title": "Service unavailable",
        "status": 503,
        "detail": "the queue and cache (Redis) cannot be reached",
    },
)
NOT_FINISHED = problem(
    "The solve has not finished (or failed)",
    example={
        "type": "https://sts-optimizer.example/problems/not-finished",
        "title": "Solve not finished",
        "status": 409,
        "detail": "solve 64cc... is started",
        "solve_status": "started",
    },
)
INVALID = problem(
    "Invalid input; `errors` names each field, value and allowed range",
    ValidationProblemPublic,
    example={
        "type": "https://sts-optimizer.example/problems/validation",
        "title": "Invalid scenario",
        "status": 422,
        "detail": "duration_s = 5 is outside the allowed range 0.8 to 4 s",
        "errors": [
            {
                "field": "duration_s",
                "message": "duration_s = 5 is outside the allowed range 0.8 to 4 s",
                "value": 5,
            }
        ],
    },
)
TOO_LARGE = problem(
    "The request body is too large",
    example={
        "type": "https://sts-optimizer.example/problems/too-large",
        "title": "Request body too large",
        "status": 413,
        "detail": "the body may have at most 16384 bytes",
    },
)
UNAUTHORIZED = problem(
    "No or an invalid X-API-Key (only when the service is configured with STS_API_KEYS)",
    example={
        "type": "https://sts-optimizer.example/problems/unauthorized",
        "title": "API key required",
        "status": 401,
        "detail": "send a valid key in the X-API-Key header",
    },
)
RATE_LIMITED = problem(
    "Too many new solves from this client (STS_RATE_LIMIT_PER_MIN; a study counts its new points) or too much of "
    "its work queued or running (STS_CLIENT_MAX_QUEUED_JOBS); retry after Retry-After seconds",
    headers=RETRY_AFTER,
    example={
        "type": "https://sts-optimizer.example/problems/rate-limited",
        "title": "Too many submissions",
        "status": 429,
        "detail": "at most 120 new solves per minute per client; this request needs 1; retry in 12 s ...",
    },
)

# The routes that read a finished solve's result
FINISHED_ONLY: dict[int | str, dict[str, Any]] = {404: NOT_FOUND, 409: NOT_FINISHED, 503: UNAVAILABLE}


def file_responses(
    media: str, description: str, schema: dict[str, Any] | None = None
) -> dict[int | str, dict[str, Any]]:
    """A route answering a file of a finished solve: its 200 content, and FINISHED_ONLY's errors."""
    return {
        200: {"content": {media: {"schema": schema or {"type": "string"}}}, "description": description},
        **FINISHED_ONLY,
    }


def attachment(text: str | bytes, media: str, filename: str) -> Response:
    """A download: `text` as `media`, saved as `filename`."""
    return Response(
        text, media_type=media, headers={"Content-Disposition": f'attachment; filename="{filename}"'}
    )

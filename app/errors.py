"""RFC 9457 problem details: the exceptions the routes raise, the handlers that render them, the body-size limit."""

from __future__ import annotations

import json
import logging
import math
import re
from typing import Any

import redis.exceptions
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.responses import Response
from starlette.routing import Match
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.config import get_settings

PROBLEM_JSON = "application/problem+json"
TYPE_BASE = "https://sts-optimizer.example/problems/"


class Problem(Exception):
    """Raise from a route to answer with a problem+json."""

    def __init__(
        self,
        status: int,
        title: str,
        detail: str | None = None,
        *,
        slug: str | None = None,
        headers: dict[str, str] | None = None,
        **extra: Any,
    ) -> None:
        super().__init__(detail or title)
        self.status, self.title, self.detail, self.slug = status, title, detail, slug
        self.headers = headers or {}
        self.extra = extra


def problem_response(
    status: int,
    title: str,
    detail: str | None = None,
    *,
    slug: str | None = None,
    instance: str | None = None,
    headers: dict[str, str] | None = None,
    **extra: Any,
) -> Response:
    body: dict[str, Any] = {
        "type": TYPE_BASE + slug if slug else "about:blank",
        "title": title,
        "status": status,
    }
    if detail is not None:
        body["detail"] = detail
    if instance is not None:
        body["instance"] = instance
    body.update(extra)
    return Response(
        json.dumps(body, allow_nan=False), status_code=status, media_type=PROBLEM_JSON, headers=headers
    )


def _json_safe(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return "NaN" if math.isnan(v) else ("Infinity" if v > 0 else "-Infinity")
    if isinstance(v, dict):
        return {str(k): _json_safe(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_json_safe(x) for x in v]
    if isinstance(v, str):
        # a lone surrogate has no UTF-8 form: shown as its escape (\\ud800), so the problem itself always encodes
        return v.encode("utf-8", "backslashreplace").decode("utf-8")
    if v is None or isinstance(v, bool | int | float):
        return v
    return repr(v)


# A validator message that opens with the dotted place it is about ("assist_profile.knee.points.2 = ...",
# "assist_knee_pct = 30 and ...", "sweep: ..."): that place is the error's field, finer than pydantic's loc.
_LEADING_FIELD = re.compile(r"([a-z_][A-Za-z0-9_]*(?:\.[A-Za-z0-9_]+)*)(?=:| =| is | must )")


def _finer_field(field: str, msg: str) -> str:
    m = _LEADING_FIELD.match(msg)
    if m is None:
        return field
    named = m.group(1)
    if field == "body" or named.startswith(field + "."):
        return named
    return field


def field_errors(errors: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """pydantic/FastAPI errors -> [{field, message, value}], messages reused from the Scenario validators."""
    out = []
    for err in errors:
        loc = [str(p) for p in err.get("loc", ())]
        if loc and loc[0] in ("body", "query", "path"):
            loc = loc[1:]
        field = ".".join(loc) or "body"
        msg = str(err.get("msg", "invalid")).removeprefix("Value error, ")
        value = err.get("input")
        kind = err.get("type")
        if kind == "extra_forbidden":
            shown = json.dumps(_json_safe(value))
            msg = f"{field} is not a scenario field (value {shown}); unknown fields are rejected"
        elif kind == "json_invalid":
            field = "body"
            msg = f"the body is not valid JSON: {err.get('ctx', {}).get('error', msg)}"
            value = None
        elif kind == "model_attributes_type" or (kind or "").endswith("_type") and field == "body":
            msg = f"the body must be a JSON object of scenario fields, got {type(value).__name__}"
        elif kind in ("bool_type", "bool_parsing"):
            msg = f"{field} must be true or false, got {json.dumps(_json_safe(value))}"
        elif not msg.startswith(field) and field != "body":
            msg = f"{field}: {msg}"
        field = _finer_field(field, msg)
        out.append({"field": field, "message": msg, "value": _json_safe(value)})
    return out


async def _validation_handler(request: Request, exc: RequestValidationError) -> Response:
    errs = field_errors(list(exc.errors()))
    detail = "; ".join(e["message"] for e in errs)
    return problem_response(
        422,
        "Invalid scenario" if request.method == "POST" else "Invalid request",
        detail,
        slug="validation",
        instance=request.url.path,
        errors=errs,
    )


async def _problem_handler(request: Request, exc: Problem) -> Response:
    return problem_response(
        exc.status,
        exc.title,
        exc.detail,
        slug=exc.slug,
        instance=request.url.path,
        headers=exc.headers,
        **exc.extra,
    )


async def _http_handler(request: Request, exc: StarletteHTTPException) -> Response:
    if exc.status_code == 400 and request.method in ("POST", "PUT", "PATCH"):
        # FastAPI's "error parsing the body" (e.g. bytes that are not UTF-8): an invalid body like any other, 422.
        msg = f"the body is not valid JSON: {exc.detail}"
        return problem_response(
            422,
            "Invalid scenario",
            msg,
            slug="validation",
            instance=request.url.path,
            errors=[{"field": "body", "message": msg, "value": None}],
        )
    titles = {404: "Not found", 405: "Method not allowed", 413: "Request body too large"}
    headers = getattr(exc, "headers", None)
    if exc.status_code == 405:
        headers = {**(headers or {}), "Allow": _allowed_methods(request)}
    return problem_response(
        exc.status_code,
        titles.get(exc.status_code, "HTTP error"),
        str(exc.detail),
        instance=request.url.path,
        headers=headers,
    )


_METHODS = ("GET", "POST", "PUT", "PATCH", "DELETE", "OPTIONS")


def _allowed_methods(request: Request) -> str:
    """Every method some route serves at this path, asked of the router itself (FastAPI nests included routers,
    whose routes a flat walk does not see); HEAD wherever GET is (HeadAsGetMiddleware)."""
    methods: set[str] = set()
    for method in _METHODS:
        probe = {**request.scope, "method": method}
        if any(route.matches(probe)[0] == Match.FULL for route in request.app.router.routes):
            methods.add(method)
    if "GET" in methods:  # HEAD runs as GET (HeadAsGetMiddleware), or has its own route (the event stream)
        methods.add("HEAD")
    return ", ".join(sorted(methods))


async def _redis_full_handler(request: Request, exc: Exception) -> Response:
    """Redis refused a write at its maxmemory (nothing evictable left: only the queue and jobs, never evicted)."""
    retry = get_settings().unavailable_retry_after_s
    return problem_response(
        503,
        "Service unavailable",
        "the queue and cache (Redis) are full; nothing was queued",
        slug="redis-full",
        instance=request.url.path,
        headers={"Retry-After": str(retry)},
    )


async def _redis_down_handler(request: Request, exc: Exception) -> Response:
    retry = get_settings().unavailable_retry_after_s
    # the error names Redis' host and port: logged, never answered (/health answers anyone)
    logging.getLogger("sts.api").warning("Redis cannot be reached (%s): %s", request.url.path, exc)
    return problem_response(
        503,
        "Service unavailable",
        "the queue and cache (Redis) cannot be reached",
        slug="redis-unavailable",
        instance=request.url.path,
        headers={"Retry-After": str(retry)},
    )


def install_error_handlers(app: FastAPI) -> None:
    app.add_exception_handler(RequestValidationError, _validation_handler)  # type: ignore[arg-type]
    app.add_exception_handler(Problem, _problem_handler)  # type: ignore[arg-type]
    app.add_exception_handler(StarletteHTTPException, _http_handler)  # type: ignore[arg-type]
    for exc_type in (redis.exceptions.ConnectionError, redis.exceptions.TimeoutError):
        app.add_exception_handler(exc_type, _redis_down_handler)
    app.add_exception_handler(redis.exceptions.OutOfMemoryError, _redis_full_handler)
    app.add_middleware(BodyLimitMiddleware, max_bytes=get_settings().max_body_bytes)


class BodyLimitMiddleware:
    """413 for bodies over max_bytes, by Content-Length or by counting a streamed body."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app, self.max_bytes = app, max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD", "OPTIONS"):
            await self.app(scope, receive, send)
            return
        too_large = problem_response(
            413,
            "Request body too large",
            f"the body may have at most {self.max_bytes} bytes",
            slug="too-large",
            instance=scope.get("path"),
        )
        for name, value in scope.get("headers", []):
            if name == b"content-length" and value.isdigit() and int(value) > self.max_bytes:
                await too_large(scope, receive, send)
                return
        # Read the (small) body up front, counting; replay it to the app.
        chunks: list[bytes] = []
        size = 0
        more = True
        while more:
            message = await receive()
            if message["type"] != "http.request":
                break
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                await too_large(scope, receive, send)
                return
            chunks.append(chunk)
            more = message.get("more_body", False)
        body = b"".join(chunks)
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

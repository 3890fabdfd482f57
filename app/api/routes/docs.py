"""/docs (Swagger UI) and /redoc (ReDoc) that work offline: their scripts and styles come from the fastapi-offline
package's files, served here, instead of FastAPI's default CDN (which left both pages blank without internet).

Only the package's files are used, not its app factory, so the app is made as before (docs_url=None) and these routes
render FastAPI's own page templates with local asset URLs; ReDoc without Google Fonts, its menu's logo (an image on
cdn.redoc.ly) pointed at our favicon, and Swagger UI without its online validator badge (validator.swagger.io).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import fastapi_offline
from fastapi import APIRouter, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse, Response

from app.api.routes.assets import _conditional
from app.errors import Problem

router = APIRouter(include_in_schema=False)
ASSETS = Path(fastapi_offline.__file__).resolve().parent / "static"
TYPES = {".js": "text/javascript; charset=utf-8", ".css": "text/css; charset=utf-8", ".png": "image/png"}
BASE = "/docs/assets"
# the one request ReDoc's bundle makes off the origin (an <img>); pointed at a file we serve
OFFLINE = {
    "redoc.standalone.js": [(b"https://cdn.redoc.ly/redoc/logo-mini.svg", f"{BASE}/favicon.png".encode())]
}
TITLE = "STS Optimizer API"


@router.get("/docs")
def swagger_ui() -> HTMLResponse:
    return get_swagger_ui_html(
        openapi_url="/openapi.json",
        title=f"{TITLE}: Swagger UI",
        swagger_js_url=f"{BASE}/swagger-ui-bundle.js",
        swagger_css_url=f"{BASE}/swagger-ui.css",
        swagger_favicon_url=f"{BASE}/favicon.png",
        oauth2_redirect_url="/docs/oauth2-redirect",
        swagger_ui_parameters={"validatorUrl": None},
    )


@router.get("/docs/oauth2-redirect")
def swagger_ui_redirect() -> HTMLResponse:
    return get_swagger_ui_oauth2_redirect_html()


@router.get("/redoc")
def redoc() -> HTMLResponse:
    return get_redoc_html(
        openapi_url="/openapi.json",
        title=f"{TITLE}: ReDoc",
        redoc_js_url=f"{BASE}/redoc.standalone.js",
        redoc_favicon_url=f"{BASE}/favicon.png",
        with_google_fonts=False,
    )


@router.api_route(BASE + "/{name}", methods=["GET", "HEAD"])
def docs_asset(name: str, request: Request) -> Response:
    path = (ASSETS / name).resolve()
    if path.parent != ASSETS or not path.is_file() or path.suffix not in TYPES:
        raise Problem(404, "Not found", f"no docs asset {name}", slug="not-found")
    return _conditional(request, _asset(name), TYPES[path.suffix], "public, max-age=86400")


@cache
def _asset(name: str) -> bytes:
    body = (ASSETS / name).read_bytes()
    for old, new in OFFLINE.get(name, []):
        body = body.replace(old, new)
    return body

"""The pages: the clinicians' form at `/` and the comparison dashboards at `/compare`; their assets under /static."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter, Request
from fastapi.responses import Response

from app.api.routes import assets

router = APIRouter(include_in_schema=False)
FRONTEND = Path(__file__).resolve().parents[3] / "frontend"
# The pages load only same-origin scripts and styles; Plotly needs inline styles and blob: for its PNG export.
CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; "
    "connect-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'"
)


def _page(name: str, request: Request) -> Response:
    body = (FRONTEND / name).read_bytes()
    resp = assets._conditional(request, body, "text/html; charset=utf-8", assets.OWN_CACHE)
    resp.headers["Content-Security-Policy"] = CSP
    resp.headers["Referrer-Policy"] = "same-origin"
    return resp


@router.api_route("/", methods=["GET", "HEAD"])
def index(request: Request) -> Response:
    return _page("index.html", request)


@router.api_route("/compare", methods=["GET", "HEAD"])
def compare_page(request: Request) -> Response:
    return _page("compare.html", request)


@router.api_route("/report", methods=["GET", "HEAD"])
def report_page(request: Request) -> Response:
    """One solve or a comparison laid out for A4, to print or save as PDF (frontend/report.html)."""
    return _page("report.html", request)


router.include_router(assets.router)

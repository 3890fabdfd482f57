"""The study page at `/study` (sweeps, progress, summary curves); its assets are under /static like the others."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response

from app.api.routes.pages import _page

router = APIRouter(include_in_schema=False)


@router.api_route("/study", methods=["GET", "HEAD"])
def study_page(request: Request) -> Response:
    return _page("study.html", request)


@router.api_route("/sensitivity", methods=["GET", "HEAD"])
def sensitivity_page(request: Request) -> Response:
    return _page("sensitivity.html", request)

"""The pages (a placeholder index for now; the clinicians' form and dashboards come with their issue)."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import HTMLResponse

router = APIRouter(include_in_schema=False)
FRONTEND = Path(__file__).resolve().parents[3] / "frontend"


@router.get("/", response_class=HTMLResponse)
def index() -> HTMLResponse:
    page = FRONTEND / "index.html"
    return HTMLResponse(page.read_text() if page.exists() else "<!doctype html><title>STS Optimizer</title>")

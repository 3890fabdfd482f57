"""Static assets of the pages: plotly.js, the frontend's CSS and JS, the field table.

Nothing is fetched from the internet. plotly.min.js is plotly.js's basic bundle vendored in frontend/vendor (scatter,
bar, pie: all the pages draw; a quarter of the full bundle's evaluation time) while its version is the one the
installed plotly package ships, else the package's full bundle. Our own files are revalidated on every load (ETag,
`no-cache`); plotly.js is cached for a day (its URL carries the version too).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from functools import cache
from pathlib import Path
from typing import Any

import plotly
from fastapi import APIRouter, Request
from fastapi.responses import Response

from app import names
from app.errors import Problem
from app.study_schemas import SweepField
from solver.scenario import (
    AGE_GROUPS,
    AGE_RANGES,
    DEFAULT_MODEL_VARIANT,
    LABEL_MAX_CHARS,
    MODEL_VARIANTS,
    PAPER_SUBJECT_HEIGHT_M,
    PAPER_SUBJECT_MASS_KG,
    RANGES,
    SEXES,
    Scenario,
)
from solver.strength import STRENGTH_RANGES

router = APIRouter(include_in_schema=False)
SWEEPABLE = set(SweepField.__args__)  # type: ignore[attr-defined]  # what a study may sweep (the study page offers these)
STATIC = Path(__file__).resolve().parents[3] / "frontend" / "static"
PLOTLY_JS = Path(os.path.dirname(plotly.__file__)) / "package_data" / "plotly.min.js"
PLOTLY_BASIC_JS = STATIC.parent / "vendor" / "plotly-basic.min.js"
TYPES = {
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".svg": "image/svg+xml",
    ".png": "image/png",
    ".json": "application/json",
}
OWN_CACHE = "no-cache"  # revalidate with the ETag: a deploy shows at once
PLOTLY_CACHE = "public, max-age=86400"


def _etag(body: bytes) -> str:
    return '"' + hashlib.sha256(body).hexdigest()[:32] + '"'


def _conditional(request: Request, body: bytes, media_type: str, cache_control: str) -> Response:
    tag = _etag(body)
    headers = {"ETag": tag, "Cache-Control": cache_control, "X-Content-Type-Options": "nosniff"}
    if tag in [t.strip() for t in request.headers.get("if-none-match", "").split(",")]:
        return Response(status_code=304, headers=headers)
    return Response(body, media_type=media_type, headers=headers)


def plotly_js_version(head: bytes) -> str | None:
    """The version in a plotly.js bundle's licence header: "plotly.js v4.1.1", "plotly.js (basic - minified) v4.1.1"."""
    found = re.search(rb"plotly\.js[^\n]*? v(\d+\.\d+\.\d+)", head[:400])
    return found.group(1).decode() if found else None


@cache
def _plotly_bytes() -> bytes:
    full = PLOTLY_JS.read_bytes()
    if PLOTLY_BASIC_JS.is_file():
        basic = PLOTLY_BASIC_JS.read_bytes()
        if plotly_js_version(basic) == plotly_js_version(full):
            return basic
    return full


@router.api_route("/static/plotly.min.js", methods=["GET", "HEAD"])
@router.api_route("/static/plotly-{version}.min.js", methods=["GET", "HEAD"])
def plotly_js(request: Request, version: str | None = None) -> Response:
    if version is not None and version != plotly.__version__:
        raise Problem(404, "Not found", f"this server ships plotly.py {plotly.__version__}", slug="not-found")
    return _conditional(request, _plotly_bytes(), TYPES[".js"], PLOTLY_CACHE)


# About 60 lines, kept whole: one table of every form field, read as a list.
def field_table() -> dict[str, Any]:
    """The scenario fields for the form, from solver.scenario's RANGES and solver.strength's STRENGTH_RANGES (the
    single places the ranges live)."""
    fields = []
    for name, (lo, hi, unit, default) in RANGES.items():
        info = Scenario.model_fields[name]
        fields.append(
            {
                "name": name,
                "minimum": lo,
                "maximum": hi,
                "unit": unit,
                "default": default,
                "integer": info.annotation is int,
                "nullable": default is None,
                "description": info.description,
                "sweepable": name in SWEEPABLE,
            }
        )
    # measured strength (solver/strength.py): optional, so null by default (null = not measured)
    for name, (lo, hi, unit) in STRENGTH_RANGES.items():
        fields.append(
            {
                "name": name,
                "minimum": lo,
                "maximum": hi,
                "unit": unit,
                "default": None,
                "integer": False,
                "nullable": True,
                "description": Scenario.model_fields[name].description,
                "sweepable": name in SWEEPABLE,
            }
        )
    variant = Scenario.model_fields["model_variant"]
    fields.append(
        {
            "name": "model_variant",
            "type": "choice",
            "choices": MODEL_VARIANTS,
            "default": DEFAULT_MODEL_VARIANT,
            "nullable": False,
            "description": variant.description,
        }
    )
    norms = (
        ("sex", {s: f"the norm of {'men' if s == 'male' else 'women'}" for s in SEXES}),
        ("age_group", {g: f"{AGE_RANGES[g]} years" for g in AGE_GROUPS}),
    )
    for name, choices in norms:
        info = Scenario.model_fields[name]
        fields.append(
            {
                "name": name,
                "type": "choice",
                "choices": choices,
                "default": info.default,
                "nullable": False,
                "description": info.description,
            }
        )
    label = Scenario.model_fields["label"]
    fields.append(
        {
            "name": "label",
            "type": "text",
            "max_length": LABEL_MAX_CHARS,
            "default": None,
            "nullable": True,
            "description": label.description,
        }
    )
    return {
        "fields": fields,
        "paper_subject": {"body_mass_kg": PAPER_SUBJECT_MASS_KG, "body_height_m": PAPER_SUBJECT_HEIGHT_M},
        "plotly_version": plotly.__version__,
    }


@router.api_route("/static/fields.json", methods=["GET", "HEAD"])
def fields_json(request: Request) -> Response:
    body = json.dumps(field_table(), separators=(",", ":")).encode()
    return _conditional(request, body, TYPES[".json"], OWN_CACHE)


@router.api_route("/static/names.json", methods=["GET", "HEAD"])
def names_json(request: Request) -> Response:
    """The friendly names every page shows beside the API's (app/names.py, the one table)."""
    body = json.dumps(names.table(list(RANGES)), separators=(",", ":")).encode()
    return _conditional(request, body, TYPES[".json"], OWN_CACHE)


@router.api_route("/static/{name:path}", methods=["GET", "HEAD"])
def static_file(name: str, request: Request) -> Response:
    if "\x00" in name:  # the OS refuses such a path (ValueError): it names no file
        raise Problem(404, "Not found", "no static file with a null byte in its name", slug="not-found")
    shown = name if len(name) <= 200 else name[:200] + "..."
    try:
        path = (STATIC / name).resolve()
        found = STATIC in path.parents and path.is_file() and path.suffix in TYPES
        body = path.read_bytes() if found else b""
    except (OSError, ValueError):  # a name too long for the file system (ENAMETOOLONG), or none it can hold
        found = False
    if not found:
        raise Problem(404, "Not found", f"no static file {shown}", slug="not-found")
    return _conditional(request, body, TYPES[path.suffix], OWN_CACHE)

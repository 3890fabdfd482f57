"""The /api/v1 router: every API route, assembled."""

from fastapi import APIRouter

from app.api.routes import compare, health, presets, solves

api_router = APIRouter(prefix="/api/v1")
api_router.include_router(solves.router)
api_router.include_router(compare.router)
api_router.include_router(presets.router)
api_router.include_router(health.router)

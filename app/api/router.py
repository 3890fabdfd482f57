"""The /api/v1 router: every API route, assembled. All but /health need an API key when STS_API_KEYS is set."""

from fastapi import APIRouter, Depends

from app.api.routes import (
    actuators,
    capabilities,
    compare,
    convergence,
    exports,
    health,
    literature,
    presets,
    sensitivity,
    solves,
    studies,
)
from app.security import require_api_key

api_router = APIRouter(prefix="/api/v1")
_protected = [Depends(require_api_key)]
api_router.include_router(solves.router, dependencies=_protected)
api_router.include_router(compare.router, dependencies=_protected)
api_router.include_router(presets.router, dependencies=_protected)
api_router.include_router(literature.router, dependencies=_protected)
# /solves/{id}/...: one router per resource of a solve
api_router.include_router(actuators.router, dependencies=_protected)
api_router.include_router(exports.router, dependencies=_protected)
api_router.include_router(convergence.router, dependencies=_protected)
api_router.include_router(studies.router, dependencies=_protected)
api_router.include_router(sensitivity.router, dependencies=_protected)
api_router.include_router(capabilities.router, dependencies=_protected)
# /health stays open: load balancers and compose's healthcheck probe it without a key; it shows no data.
api_router.include_router(health.router)

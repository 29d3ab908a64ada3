"""The routes: parse the request, hand the work to the pool, shape the answer. No algorithm here."""

from __future__ import annotations

import hmac
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Request
from fastapi.responses import JSONResponse, Response

from segmentation import DEFAULT_METHOD, METHODS

from . import jobs
from .errors import ComputeTimeoutError, ForbiddenError, UnauthorizedError
from .inputs import ACCEPTED_MEDIA_TYPES, read_job
from .openapi import map_route_extra
from .params import LOAD_PARAMS, OUTPUT_PARAMS
from .pool import WorkerPool
from .schemas import ErrorPublic, HealthPublic, MethodsPublic, ReadyPublic
from .settings import Settings

__all__ = ["AppState", "health_router", "v1_router"]


@dataclass
class AppState:
    """What the routes need, built by ``create_app``; ``pool`` exists while the app runs."""

    settings: Settings
    pool: WorkerPool | None = None


def get_state(request: Request) -> AppState:
    state: AppState = request.app.state.regionmap
    return state


def get_pool(state: Annotated[AppState, Depends(get_state)]) -> WorkerPool:
    if state.pool is None:
        raise ComputeTimeoutError("the service is starting or stopping: no worker processes; retry shortly")
    return state.pool


def require_token(request: Request, state: Annotated[AppState, Depends(get_state)]) -> None:
    """With REGIONMAP_API_TOKEN set: 401 without ``Authorization: Bearer <token>``, 403 with a wrong one."""
    token = state.settings.api_token
    if token is None:
        return
    scheme, _, given = request.headers.get("authorization", "").partition(" ")
    if scheme.lower() != "bearer" or not given.strip():
        raise UnauthorizedError("this server needs its API token: send 'Authorization: Bearer <token>'")
    if not hmac.compare_digest(given.strip().encode(), token.encode()):
        raise ForbiddenError("the API token is wrong")


StateDep = Annotated[AppState, Depends(get_state)]
PoolDep = Annotated[WorkerPool, Depends(get_pool)]

_ERRORS: dict[int | str, dict[str, Any]] = {
    status: {"model": ErrorPublic, "description": text}
    for status, text in (
        (400, "a multipart body that does not parse (no boundary, broken part headers)"),
        (401, "API token missing (only when the server has one)"),
        (403, "API token wrong"),
        (408, "the request body did not arrive within the body time limit"),
        (413, "body, map (pixels), quadtree (leaves) or worker memory larger than the server's limits"),
        (415, "unsupported Content-Type; the detail lists the accepted ones"),
        (422, "malformed map, unknown method or parameter, or a value out of its range"),
        (503, "time limit passed or worker died; retry later"),
    )
}

# the computing routes need the token (when one is set); reads stay open, as for /v1/maps
v1_router = APIRouter(prefix="/v1", tags=["regions"])
_COMPUTE = [Depends(require_token)]
health_router = APIRouter(tags=["health"])


@v1_router.post(
    "/segment",
    summary="Segment a map into regions (GeoJSON)",
    response_class=Response,
    responses={200: {"content": {"application/geo+json": {}},
                     "description": "RFC 7946 FeatureCollection, one Feature per region"}, **_ERRORS},
    openapi_extra=map_route_extra(),
    dependencies=_COMPUTE,
)
async def segment_map(request: Request, state: StateDep, pool: PoolDep) -> Response:
    """Segment an occupancy-grid map (ROS map_server YAML + PGM/PNG, a bare image, or a
    nav_msgs/OccupancyGrid as JSON) into regions, answered as a GeoJSON FeatureCollection."""
    job = await read_job(request, state.settings)
    body = await pool.run(jobs.geojson_bytes, job, timeout_s=state.settings.request_timeout_s,
                          gone=request.is_disconnected)
    return Response(body, media_type="application/geo+json")


@v1_router.post(
    "/render",
    summary="Segment a map and draw the regions (PNG)",
    response_class=Response,
    responses={200: {"content": {"image/png": {}}, "description": "the map with its regions coloured"},
               **_ERRORS},
    openapi_extra=map_route_extra(),
    dependencies=_COMPUTE,
)
async def render_map(request: Request, state: StateDep, pool: PoolDep) -> Response:
    """Same input and parameters as /v1/segment; answers a PNG picture of the regions."""
    job = await read_job(request, state.settings)
    body = await pool.run(jobs.png_bytes, job, timeout_s=state.settings.request_timeout_s,
                          gone=request.is_disconnected)
    return Response(body, media_type="image/png")


@v1_router.get("/methods", summary="Methods, parameters and limits", response_model=MethodsPublic,
               response_model_exclude_unset=True)  # a parameter without a unit has no "unit" key
def list_methods(state: StateDep) -> dict[str, Any]:
    """Every method with its parameters (default, unit, range), the output and load
    parameters, the accepted media types and this server's limits."""
    return {
        "default_method": DEFAULT_METHOD,
        "methods": [{"name": m.name, "description": m.description, "params": [p.describe() for p in m.params]}
                    for m in METHODS.values()],
        "output_params": [p.describe() for p in OUTPUT_PARAMS],
        "load_params": [p.describe() for p in LOAD_PARAMS],
        "media_types": list(ACCEPTED_MEDIA_TYPES),
        "limits": state.settings.limits(),
    }


@health_router.get("/healthz", summary="Alive", response_model=HealthPublic)
def healthz() -> dict[str, str]:
    """200 while the process answers at all."""
    return {"status": "ok"}


@health_router.get("/readyz", summary="Ready", response_model=ReadyPublic,
                   responses={503: {"model": ReadyPublic, "description": "worker processes still starting"}})
def readyz(state: StateDep) -> JSONResponse:
    """200 once the worker processes have started; 503 before."""
    pool = state.pool
    ready = pool is not None and pool.ready
    body = {"status": "ready" if ready else "starting", "workers": pool.size if pool else 0,
            "busy": pool.busy if pool else 0}
    return JSONResponse(body, status_code=200 if ready else 503)

"""The computing routes: POST /v1/segment (GeoJSON), POST /v1/render (PNG), GET /v1/methods."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import Response

from segmentation import DEFAULT_METHOD, METHODS

from .. import jobs
from ..errors import responses
from ..inputs import ACCEPTED_MEDIA_TYPES, read_job
from ..openapi import map_route_extra
from ..params import LOAD_PARAMS, OUTPUT_PARAMS
from ..schemas import MethodsPublic
from .deps import NEEDS_TOKEN, PoolDep, StateDep

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["regions"])
_ERRORS = responses(401, 403, 408, 413, 415, 422, 503)


@router.post(
    "/segment",
    summary="Segment a map into regions (GeoJSON)",
    response_class=Response,
    responses={200: {"content": {"application/geo+json": {}},
                     "description": "RFC 7946 FeatureCollection, one Feature per region"}, **_ERRORS},
    openapi_extra=map_route_extra(),
    dependencies=NEEDS_TOKEN,
)
async def segment_map(request: Request, state: StateDep, pool: PoolDep) -> Response:
    """Segment an occupancy-grid map (ROS map_server YAML + PGM/PNG, a bare image, or a
    nav_msgs/OccupancyGrid as JSON) into regions, answered as a GeoJSON FeatureCollection."""
    job = await read_job(request, state.settings)
    answer = await pool.run(jobs.geojson_bytes, job, timeout_s=state.settings.request_timeout_s,
                            gone=request.is_disconnected)
    state.metrics.observe_stages(answer.timings)
    return Response(answer.body, media_type="application/geo+json")


@router.post(
    "/render",
    summary="Segment a map and draw the regions (PNG)",
    response_class=Response,
    responses={200: {"content": {"image/png": {}}, "description": "the map with its regions coloured"},
               **_ERRORS},
    openapi_extra=map_route_extra(),
    dependencies=NEEDS_TOKEN,
)
async def render_map(request: Request, state: StateDep, pool: PoolDep) -> Response:
    """Same input and parameters as /v1/segment; answers a PNG picture of the regions."""
    job = await read_job(request, state.settings)
    answer = await pool.run(jobs.png_bytes, job, timeout_s=state.settings.request_timeout_s,
                            gone=request.is_disconnected)
    state.metrics.observe_stages(answer.timings)
    return Response(answer.body, media_type="image/png")


@router.get("/methods", summary="Methods, parameters and limits", response_model=MethodsPublic,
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

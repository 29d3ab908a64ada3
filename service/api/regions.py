"""A stored map's regions: read them, name one, re-segment, merge, split.

Resources::

    GET    /v1/maps/{id}/regions          GeoJSON with name and category (?frame=map|pixel)
    PATCH  /v1/maps/{id}/regions/{rid}    {"name": .., "category": ..}, If-Match required
    POST   /v1/maps/{id}/segmentation     {"method": .., "params": {..}, "dry_run": false}
    POST   /v1/maps/{id}/regions/merge    {"regions": [rid, rid, ..]}
    POST   /v1/maps/{id}/regions/split    {"region": rid} (weakest tree link), with "threshold", or with
                                          "line" (a GeoJSON LineString, "frame": "map" or "pixel")

Region ids are stable: a region keeps its id through a re-segmentation, merge or split
as long as it and its successor each hold more than half of the other's cells; other
regions get fresh ids (never reused). Names carry over by overlap: each name moves to
the new region that overlaps its old region most, if that overlap is more than half of
either; two names wanting one region: the larger overlap keeps it. Every structural
write answers ``names: {kept, moved, dropped}``.

The page's threshold slider calls ``POST .../segmentation`` with ``dry_run: true``: the
stored tree is re-cut, names are carried over and the regions come back (pixel frame),
nothing is stored; "Apply" sends the same without ``dry_run``.

Concurrency: ``PATCH .../regions/{id}`` must carry ``If-Match`` (428 without; ``*`` means
"whatever it is now"); a stale one answers 412. The structural writes honour
``If-Match`` when given; they also fail with 412 when another write lands while they
compute.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from fastapi import APIRouter, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse

from segmentation import ParameterError, edits, get_method, resegment

from ..errors import responses
from ..jobs import GridJob, segment_stored_grid
from ..labelling import apply_edit, labelling_fc
from ..maps_schemas import (
    EditPublic,
    MergeRequest,
    RegionUpdate,
    RegionUpdatedPublic,
    ResegmentRequest,
    SplitRequest,
)
from ..params import parse_output_options
from ..preconditions import etag, if_match
from ..store import Labelling
from .deps import NEEDS_TOKEN, MapId, PoolDep, RegionId, StateDep, StoreDep

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["maps"])
_WRITE_ERRORS = responses(401, 403, 404, 412, 422)


def _stored(lab: Labelling, region_id: int) -> int:
    """``region_id``, if the map's current segmentation has that region (404 otherwise)."""
    return lab.region(region_id).region_id


@router.get(
    "/maps/{map_id:int}/regions",
    summary="The regions with their names (GeoJSON)",
    response_class=JSONResponse,
    responses={200: {"content": {"application/geo+json": {}}}, **responses(404, 422)},
)
def get_regions(map_id: MapId, request: Request, store: StoreDep) -> JSONResponse:
    """The FeatureCollection of ``POST /v1/segment``, keyed by the map's stored region ids, with
    ``name`` and ``category`` in each region's properties. Query: ``frame`` (map | pixel),
    ``simplify_m``, ``convex_parts``. The ETag is the map's version (send it back as If-Match when
    naming)."""
    options = parse_output_options(request.query_params.multi_items())
    lab = store.labelling(map_id)
    return JSONResponse(
        labelling_fc(lab, options), media_type="application/geo+json", headers=etag(lab.map.version)
    )


@router.patch(
    "/maps/{map_id:int}/regions/{region_id:int}",
    summary="Name a region",
    response_model=RegionUpdatedPublic,
    dependencies=NEEDS_TOKEN,
    responses=responses(401, 403, 404, 412, 422, 428),
)
def update_region(
    map_id: MapId,
    region_id: RegionId,
    body: RegionUpdate,
    request: Request,
    store: StoreDep,
    response: Response,
) -> dict[str, Any]:
    """Set the region's ``name`` and/or ``category``. Needs ``If-Match: "<version>"`` (428 without,
    412 when the map changed since)."""
    expected = if_match(request, store.get_map(map_id), required=True)
    changes = {k: getattr(body, k) for k in body.model_fields_set}
    region, version = store.set_region(map_id, region_id, expected_version=expected, changes=changes)
    response.headers.update(etag(version))
    return {
        "region": {
            "region_id": region.region_id,
            "name": region.name,
            "category": region.category,
            "updated_at": region.updated_at,
        },
        "version": version,
    }


@router.post(
    "/maps/{map_id:int}/segmentation",
    summary="Re-segment, carrying names over",
    response_model=EditPublic,
    response_model_exclude_none=True,
    dependencies=NEEDS_TOKEN,
    responses=responses(401, 403, 404, 412, 422, 503),
)
async def resegment_map(
    map_id: MapId, body: ResegmentRequest, request: Request, state: StateDep, pool: PoolDep, store: StoreDep
) -> dict[str, Any]:
    """New method or parameters. Only a new ``threshold`` for the same tree method re-cuts the stored
    tree (fast: the page's slider); anything else segments the stored grid again. Each name moves to the
    new region that overlaps its old region most, if that overlap is more than half of either; the
    answer lists the names kept, moved and dropped. ``dry_run`` stores nothing and answers the regions
    too (query: ``frame``, ``simplify_m``, ``convex_parts``)."""
    options = parse_output_options(request.query_params.multi_items())
    lab = await run_in_threadpool(store.labelling, map_id)
    expected = if_match(request, lab.map, required=False) or lab.map.version  # what was computed on
    old = lab.segmentation
    spec = get_method(body.method or old.method)
    same_method = spec.name == get_method(old.method).name  # a stored map may carry a method's alias
    keep = {k: v for k, v in old.params.items() if k in {p.name for p in spec.params}} if same_method else {}
    params = spec.resolve({**keep, **body.params})
    if (
        same_method
        and old.tree is not None
        and {k for k in params if params[k] != keep.get(k)} <= {"threshold"}
    ):
        new = await run_in_threadpool(resegment, old, threshold=params["threshold"])
    else:
        job = GridJob(old.grid, spec.name, params, state.settings.max_leaves)
        new = await pool.run(segment_stored_grid, job, timeout_s=state.settings.request_timeout_s)
        state.metrics.observe_stages(new.timings)
    return await run_in_threadpool(
        apply_edit, store, lab, new, reason="resegment", expected=expected, dry_run=body.dry_run,
        options=options,
    )


@router.post(
    "/maps/{map_id:int}/regions/merge",
    summary="Merge regions",
    response_model=EditPublic,
    response_model_exclude_none=True,
    dependencies=NEEDS_TOKEN,
    responses=_WRITE_ERRORS,
)
def merge(map_id: MapId, body: MergeRequest, request: Request, store: StoreDep) -> dict[str, Any]:
    """Join two or more regions into one; of their names, the one of the largest region stays."""
    lab = store.labelling(map_id)
    expected = if_match(request, lab.map, required=False) or lab.map.version  # what was computed on
    new = edits.merge_regions(lab.segmentation, [_stored(lab, r) for r in body.regions])
    return apply_edit(store, lab, new, reason="merge", expected=expected)


def _line_in_map(lab: Labelling, body: SplitRequest) -> np.ndarray:
    """The request's line in map-frame metres (pixel coordinates: u right, v down from the top-left)."""
    assert body.line is not None
    xy = np.array([c[:2] for c in body.line.coordinates], dtype=np.float64)
    if body.frame == "pixel":
        grid = lab.segmentation.grid
        xy = grid.grid_to_map(np.stack([xy[:, 0], grid.height - xy[:, 1]], axis=1))
    return xy


@router.post(
    "/maps/{map_id:int}/regions/split",
    summary="Split a region",
    response_model=EditPublic,
    response_model_exclude_none=True,
    dependencies=NEEDS_TOKEN,
    responses=_WRITE_ERRORS,
)
def split(map_id: MapId, body: SplitRequest, request: Request, store: StoreDep) -> dict[str, Any]:
    """Split one region: along a drawn ``line`` (a GeoJSON LineString), or along the tree it was cut
    from, in two at its weakest link or at a given ``threshold``. Its name goes to the larger part."""
    lab = store.labelling(map_id)
    expected = if_match(request, lab.map, required=False) or lab.map.version  # what was computed on
    region = _stored(lab, body.region)
    if body.line is not None and body.threshold is not None:
        raise ParameterError("give either a line or a threshold to split along, not both")
    if body.line is not None:
        new = edits.split_along_line(lab.segmentation, region, line_xy_m=_line_in_map(lab, body),
                                     min_region_m2=body.min_region_m2)
    elif body.threshold is not None:
        new = resegment(lab.segmentation, threshold=body.threshold, region=region)
        if new.n_regions <= lab.segmentation.n_regions:
            raise ParameterError(f"threshold {body.threshold} does not split region {region}")
    else:
        new = edits.split_region(lab.segmentation, region, min_region_m2=body.min_region_m2)
    return apply_edit(store, lab, new, reason="split", expected=expected)

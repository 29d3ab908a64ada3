"""The /v1/maps resources (issue 6): stored maps, their regions, names that survive, and the page at ``/``.

Routes parse, call the store and the pure libraries (``segmentation``, ``polygons``,
:mod:`segmentation.edits`, :mod:`segmentation.carryover`) and shape the answer.

Resources::

    POST   /v1/maps?name=..&robot_id=..   upload (same bodies and query as /v1/segment), segment, store
    GET    /v1/maps[?robot_id=..]         list;  GET /v1/maps/{id}: one (ETag: its version)
    GET    /v1/maps/{id}/regions          GeoJSON with region_id, name, category (?frame=map|pixel)
    PATCH  /v1/maps/{id}/regions/{rid}    {"name": .., "category": ..}, If-Match required
    POST   /v1/maps/{id}/segmentation     {"method": .., "params": {..}, "dry_run": false}
    POST   /v1/maps/{id}/regions/merge    {"regions": [rid, rid, ..]}
    POST   /v1/maps/{id}/regions/split    {"region": rid} (weakest tree link) or with "threshold"
    GET    /v1/maps/{id}/image.png        regions coloured and named; ?regions=false: the plain grid
    DELETE /v1/maps/{id}
    GET    /v1/categories                 room, corridor, doorway, hall, kitchen, office, storage,
                                          stairs, elevator, bathroom, other

For example::

    curl -F yaml=@floor.yaml -F image=@floor.pgm 'http://127.0.0.1:8000/v1/maps?name=floor+2'
    curl -X PATCH -H 'If-Match: "1"' -H 'Content-Type: application/json' \
         -d '{"name": "kitchen 2.14", "category": "kitchen"}' http://127.0.0.1:8000/v1/maps/1/regions/4

Region ids are stable: a region keeps its id through a re-segmentation, merge or split
as long as it and its successor each hold more than half of the other's cells; other
regions get fresh ids (never reused). Names carry over by overlap (issue 6's rule):
each name moves to the new region that overlaps its old region most, if that overlap is
more than half of either; two names wanting one region: the larger overlap keeps it.
Every structural write answers ``names: {kept, moved, dropped}``.

The page's threshold slider calls ``POST .../segmentation`` with ``dry_run: true``: the
stored tree is re-cut, names are carried over and the regions come back (pixel frame),
nothing is stored; "Apply" sends the same without ``dry_run``.

Concurrency: every write bumps the map's ``version``, sent as ``ETag: "<version>"``.
``PATCH .../regions/{id}`` must carry ``If-Match`` (428 without; ``*`` means "whatever
it is now"); a stale one answers 412. The structural writes (re-segment, merge,
split, delete) honour ``If-Match`` when given; they also fail with 412 when another
write lands while they compute.

Authentication: with ``REGIONMAP_API_TOKEN`` set, every write (POST, PATCH, DELETE)
needs ``Authorization: Bearer <token>``: 401 without one, 403 with a wrong one.
Reads stay open.
"""

from __future__ import annotations

import hmac
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Annotated, Any, TypeVar, cast

from fastapi import APIRouter, Depends, FastAPI, Query, Request, Response
from fastapi import Path as FastApiPath
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles

import polygons
from segmentation import OccupancyGrid, ParameterError, Segmentation, edits, get_method, resegment, segment
from segmentation.carryover import Plan, Region, plan_regions

from .errors import ForbiddenError, PreconditionRequiredError, UnauthorizedError
from .inputs import media_type, read_job
from .jobs import run_segmentation
from .maps_schemas import (
    CategoriesPublic,
    EditPublic,
    MapListPublic,
    MapPublic,
    MergeRequest,
    RegionUpdate,
    RegionUpdatedPublic,
    ResegmentRequest,
    SplitRequest,
)
from .params import OUTPUT_PARAMS, from_text
from .routes import PoolDep, StateDep
from .schemas import ErrorPublic
from .settings import Settings
from .store import CATEGORIES, DEFAULT_DATABASE_URL, Labelling, MapInfo, Store, VersionMismatchError

__all__ = ["maps_router", "install_maps", "segment_grid"]

STATIC = Path(__file__).with_name("static")
T = TypeVar("T")
_MAP_QUERY = ("name", "robot_id")
_OUTPUT = {p.name: p for p in OUTPUT_PARAMS}


class _LazyStore:
    """Opens the database on first use, so an app that never serves /v1/maps creates no file."""

    def __init__(self, url: str) -> None:
        self.url = url
        self._store: Store | None = None
        self._lock = threading.Lock()

    def get(self) -> Store:
        with self._lock:
            if self._store is None:
                self._store = Store(self.url)
            return self._store

    def close(self) -> None:
        with self._lock:
            if self._store is not None:
                self._store.close()
                self._store = None


def get_store(request: Request) -> Store:
    lazy: _LazyStore = request.app.state.maps_store
    return lazy.get()


StoreDep = Annotated[Store, Depends(get_store)]
MAX_ID = 2**62  # ids are 64-bit integers in both databases; larger ones cannot exist
MapId = Annotated[int, FastApiPath(ge=1, le=MAX_ID, description="the map's id")]
RegionId = Annotated[int, FastApiPath(ge=1, le=MAX_ID, description="the region's stable id")]


def require_write_token(request: Request, state: StateDep) -> None:
    """With REGIONMAP_API_TOKEN set: 401 without a bearer token, 403 with a wrong one."""
    token = state.settings.api_token
    if token is None:
        return
    scheme, _, given = request.headers.get("authorization", "").partition(" ")
    if scheme.lower() != "bearer" or not given.strip():
        raise UnauthorizedError("writing needs the API token: send 'Authorization: Bearer <token>'")
    if not hmac.compare_digest(given.strip().encode(), token.encode()):
        raise ForbiddenError("the API token is wrong")


_WRITE = [Depends(require_write_token)]
_TEXT = {
    401: "API token missing (only when the server has one)",
    403: "API token wrong",
    404: "no such map, or no such region in its current segmentation",
    412: "If-Match names an older version of the map: fetch it again",
    413: "body, map (pixels) or quadtree (leaves) larger than the server's limits",
    415: "unsupported Content-Type; the detail lists the accepted ones",
    422: "malformed map, request or parameter; the detail says which and what is accepted",
    428: "If-Match missing (send the map's ETag, or *)",
    503: "time limit passed or worker died; retry later",
}


def _errors(*codes: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` for these error codes: every error body is ``{type, detail}``."""
    return {c: {"model": ErrorPublic, "description": _TEXT[c]} for c in codes}


_READ_ERRORS = _errors(404, 422)
_WRITE_ERRORS = _errors(401, 403, 404, 412, 422)
maps_router = APIRouter(prefix="/v1", tags=["maps"])


# ---- request helpers


def _if_match(request: Request, info: MapInfo, *, required: bool) -> int | None:
    """The version the client based its write on; None for ``If-Match: *`` or (when allowed) no header.

    A matching tag is returned, not just accepted: the store checks it again inside the
    write transaction, so a write landing in between still answers 412.
    """
    current = info.version
    header = request.headers.get("if-match")
    if header is None:
        if required:
            raise PreconditionRequiredError(
                f'send If-Match with the map\'s ETag (now "{current}", from GET /v1/maps/{{id}} or '
                "/regions), or If-Match: * to write whatever the version"
            )
        return None
    values = [v.strip() for v in header.split(",") if v.strip()]
    if "*" in values:
        return None
    for v in values:
        tag = v.removeprefix("W/").strip('"')
        if tag.isdigit() and int(tag) == current:
            return current
    first = values[0].removeprefix("W/").strip('"') if values else ""
    seen = int(first) if first.isdigit() else -1
    raise VersionMismatchError(info.id, seen, current)


def _output_options(items: Iterable[tuple[str, str]], allowed: Iterable[str] = ()) -> dict[str, Any]:
    """``frame``, ``simplify_m``, ``convex_parts`` from the query, by the service's own parameter table."""
    out = {p.name: p.default for p in OUTPUT_PARAMS}
    extra = set(allowed)
    for key, text in items:
        if key in _OUTPUT:
            out[key] = from_text(_OUTPUT[key], text)
        elif key not in extra:
            raise ParameterError(f"unknown query parameter {key!r}; accepted: {sorted([*_OUTPUT, *extra])}")
    return out


def _without_query(request: Request, keys: Iterable[str]) -> tuple[Request, dict[str, str]]:
    """The request minus some query keys (the map's own fields), so the /v1/segment parser reads the rest."""
    keys = set(keys)
    taken: dict[str, str] = {}
    rest = []
    for k, v in request.query_params.multi_items():
        if k in keys:
            if k in taken:
                raise ParameterError(f"parameter {k!r} is given more than once")
            taken[k] = v
        else:
            rest.append((k, v))
    from urllib.parse import urlencode

    scope = dict(request.scope)
    scope["query_string"] = urlencode(rest).encode()
    return Request(scope, request.receive), taken


def _text_field(value: str | None, what: str, *, required: bool) -> str | None:
    v = (value or "").strip()
    if not v:
        if required:
            raise ParameterError(f"{what} is required (a query parameter, e.g. ?{what}=floor+2)")
        return None
    if len(v) > 200 or any(not ch.isprintable() for ch in v):
        raise ParameterError(f"{what} must be printable text of at most 200 characters")
    return v


# ---- response helpers


def _public(info: MapInfo) -> dict[str, Any]:
    base = f"/v1/maps/{info.id}"
    return {
        "id": info.id,
        "name": info.name,
        "robot_id": info.robot_id,
        "created_at": info.created_at,
        "updated_at": info.updated_at,
        "version": info.version,
        "revision": info.revision,
        "width": info.width,
        "height": info.height,
        "resolution": info.resolution,
        "origin": list(info.origin),
        "source": info.source,
        "method": info.method,
        "params": info.params,
        "n_regions": info.n_regions,
        "n_named": info.n_named,
        "links": {"self": base, "regions": f"{base}/regions", "image": f"{base}/image.png"},
    }


class _Lru:
    """A small per-process cache of what is derived from stored rows that never change
    (a segmentation revision, a map's grid): ids are never reused, so entries never go stale."""

    def __init__(self, size: int) -> None:
        self._items: OrderedDict[tuple[Any, ...], Any] = OrderedDict()
        self._size = size
        self._lock = threading.Lock()

    def get(self, key: tuple[Any, ...], compute: Callable[[], T]) -> T:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return cast(T, self._items[key])
        value = compute()
        with self._lock:
            self._items[key] = value
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        return value


_SHAPES = _Lru(16)  # polygon FeatureCollections by (segmentation row, output options)
_PLAIN = _Lru(8)  # plain map pictures by (map id, scale)


def _shapes(seg: Segmentation, options: dict[str, Any]) -> dict[str, Any]:
    return polygons.to_feature_collection(
        seg, frame=options["frame"], simplify_m=options["simplify_m"], convex_parts=options["convex_parts"]
    )


def _named_fc(fc: dict[str, Any], regions: Iterable[Region], meta: dict[str, Any]) -> dict[str, Any]:
    """The polygons' FeatureCollection keyed by stored region ids, with names and categories."""
    by_label = {r.label: r for r in regions}
    pids = fc["regionmap"]["region_ids_by_label"]
    label_of = {pid: label for label, pid in enumerate(pids, start=1) if pid is not None}
    rid = {pid: by_label[label].region_id for pid, label in label_of.items()}
    features = []
    for f in fc["features"]:
        props = dict(f["properties"])
        if props.get("kind") == "region":
            r = by_label[label_of[props["id"]]]
            props.update(
                id=r.region_id,
                region_id=r.region_id,
                name=r.name,
                category=r.category,
                neighbours=sorted(rid[n] for n in props.get("neighbours", [])),
            )
            features.append({**f, "id": f"region-{r.region_id}", "properties": props})
        elif props.get("kind") == "passage":
            a, b = sorted(rid[p] for p in props["regions"])
            props["regions"] = [a, b]
            features.append({**f, "id": f"passage-{a}-{b}", "properties": props})
        else:
            features.append(f)
    info = dict(fc["regionmap"])
    info["region_ids_by_label"] = [
        by_label[lab].region_id if lab in by_label else None for lab in range(1, len(pids) + 1)
    ]
    info.update(meta, categories=list(CATEGORIES))
    return {**fc, "features": features, "regionmap": info}


def _labelling_fc(lab: Labelling, options: dict[str, Any]) -> dict[str, Any]:
    key = (lab.segmentation_id, options["frame"], options["simplify_m"], options["convex_parts"])
    fc = _SHAPES.get(key, lambda: _shapes(lab.segmentation, options))
    meta = {"map_id": lab.map.id, "version": lab.map.version, "revision": lab.map.revision}
    return _named_fc(fc, [r.as_region() for r in lab.regions], meta)


def _report(plan: Plan) -> dict[str, Any]:
    new_id = {r.label: r.region_id for r in plan.regions}
    return {
        "kept": [{"region_id": r.region_id, "name": r.name, "category": r.category} for r in plan.kept],
        "moved": [
            {
                "name": a.name,
                "category": a.category,
                "from_region": a.region_id,
                "to_region": b.region_id,
                "overlap_of_old": round(m.of_old, 4),
                "overlap_of_new": round(m.of_new, 4),
            }
            for a, b, m in plan.moved
        ],
        "dropped": [
            {
                "name": r.name,
                "category": r.category,
                "from_region": r.region_id,
                "reason": d.reason,
                "best_region": new_id.get(d.best) if d.best is not None else None,
                "overlap_of_old": round(d.of_old, 4),
                "overlap_of_new": round(d.of_new, 4),
            }
            for r, d in plan.dropped
        ],
    }


def _apply(
    store: Store,
    lab: Labelling,
    new: Segmentation,
    *,
    reason: str,
    expected: int,
    dry_run: bool = False,
    options: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Carry the names onto ``new``, store it (unless a dry run), and answer the report."""
    old_regions = [r.as_region() for r in lab.regions]
    plan = plan_regions(
        old_regions, lab.segmentation.label_raster, new.label_raster, next_region_id=lab.map.next_region_id
    )
    old_ids = {r.region_id for r in old_regions}
    created = [r.region_id for r in plan.regions if r.region_id not in old_ids]
    if dry_run:
        fc = _shapes(new, options or _output_options([]))
        meta = {
            "map_id": lab.map.id,
            "version": lab.map.version,
            "revision": lab.map.revision,
            "dry_run": True,
        }
        return {
            "map": None,
            "names": _report(plan),
            "created": created,
            "regions": _named_fc(fc, plan.regions, meta),
        }
    info = store.replace_segmentation(
        lab.map.id,
        expected_version=expected,
        reason=reason,
        segmentation=new,
        regions=plan.regions,
        next_region_id=plan.next_region_id,
    )
    return {"map": _public(info), "names": _report(plan), "created": created}


def _etag(version: int) -> dict[str, str]:
    return {"ETag": f'"{version}"'}


def _index(lab: Labelling, region_id: int) -> int:
    return lab.region(region_id).label - 1


def segment_grid(args: tuple[OccupancyGrid, str, dict[str, Any], int | None]) -> Segmentation:
    """``segment`` of a stored grid, for a worker process (module level, so it pickles by name)."""
    grid, method, params, max_leaves = args
    return segment(grid, method=method, max_leaves=max_leaves, **params)


# ---- routes


@maps_router.get("/categories", summary="The region categories", response_model=CategoriesPublic)
def list_categories() -> dict[str, Any]:
    """The vocabulary a region's ``category`` is chosen from."""
    return {"categories": list(CATEGORIES)}


@maps_router.post(
    "/maps",
    summary="Store a map and segment it",
    status_code=201,
    response_model=MapPublic,
    dependencies=_WRITE,
    responses={**_errors(401, 403, 413, 415, 422, 503)},
)
async def create_map(request: Request, state: StateDep, pool: PoolDep, store: StoreDep) -> JSONResponse:
    """Upload a map exactly as for ``POST /v1/segment`` (multipart YAML + image, a bare PNG/PGM, or
    nav_msgs/OccupancyGrid JSON, with the same query parameters), plus ``name`` (required) and
    ``robot_id`` (optional) in the query. It is segmented and stored; every region starts unnamed."""
    rest, fields = _without_query(request, _MAP_QUERY)
    name = _text_field(fields.get("name"), "name", required=True)
    robot_id = _text_field(fields.get("robot_id"), "robot_id", required=False)
    job = await read_job(rest, state.settings)
    seg = await pool.run(run_segmentation, job, timeout_s=state.settings.request_timeout_s)
    assert name is not None
    info = await run_in_threadpool(
        store.create_map,
        name=name,
        robot_id=robot_id,
        segmentation=seg,
        source=media_type(request.headers.get("content-type")),
    )
    body = MapPublic.model_validate(_public(info)).model_dump(mode="json")
    return JSONResponse(
        body, status_code=201, headers={**_etag(info.version), "Location": f"/v1/maps/{info.id}"}
    )


@maps_router.get("/maps", summary="List stored maps", response_model=MapListPublic, responses=_errors(422))
def list_maps(
    store: StoreDep,
    robot_id: str | None = None,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
    offset: Annotated[int, Query(ge=0, le=MAX_ID)] = 0,
) -> dict[str, Any]:
    """Maps by id, optionally only those of one robot/fleet."""
    maps = store.list_maps(robot_id=robot_id, limit=limit, offset=offset)
    return {"maps": [_public(m) for m in maps], "limit": limit, "offset": offset}


@maps_router.get(
    "/maps/{map_id:int}", summary="A stored map", response_model=MapPublic, responses=_READ_ERRORS
)
def get_map(map_id: MapId, store: StoreDep, response: Response) -> dict[str, Any]:
    info = store.get_map(map_id)
    response.headers.update(_etag(info.version))
    return _public(info)


@maps_router.get(
    "/maps/{map_id:int}/regions",
    summary="The regions with their names (GeoJSON)",
    response_class=JSONResponse,
    responses={200: {"content": {"application/geo+json": {}}}, **_READ_ERRORS},
)
def get_regions(map_id: MapId, request: Request, store: StoreDep) -> JSONResponse:
    """The FeatureCollection of ``POST /v1/segment`` with ``name``, ``category`` and the stored
    ``region_id`` in each region's properties. Query: ``frame`` (map | pixel), ``simplify_m``,
    ``convex_parts``. The ETag is the map's version (send it back as If-Match when naming)."""
    options = _output_options(request.query_params.multi_items())
    lab = store.labelling(map_id)
    return JSONResponse(
        _labelling_fc(lab, options), media_type="application/geo+json", headers=_etag(lab.map.version)
    )


@maps_router.patch(
    "/maps/{map_id:int}/regions/{region_id:int}",
    summary="Name a region",
    response_model=RegionUpdatedPublic,
    dependencies=_WRITE,
    responses={**_WRITE_ERRORS, **_errors(428)},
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
    expected = _if_match(request, store.get_map(map_id), required=True)
    changes = {k: getattr(body, k) for k in body.model_fields_set}
    region, version = store.set_region(map_id, region_id, expected_version=expected, changes=changes)
    response.headers.update(_etag(version))
    return {
        "region": {
            "region_id": region.region_id,
            "name": region.name,
            "category": region.category,
            "updated_at": region.updated_at,
        },
        "version": version,
    }


@maps_router.post(
    "/maps/{map_id:int}/segmentation",
    summary="Re-segment, carrying names over",
    response_model=EditPublic,
    response_model_exclude_none=True,
    dependencies=_WRITE,
    responses={**_WRITE_ERRORS, **_errors(503)},
)
async def resegment_map(
    map_id: MapId, body: ResegmentRequest, request: Request, state: StateDep, pool: PoolDep, store: StoreDep
) -> dict[str, Any]:
    """New method or parameters. Only a new ``threshold`` for the same tree method re-cuts the stored
    tree (fast: the page's slider); anything else segments the stored grid again. Each name moves to the
    new region that overlaps its old region most, if that overlap is more than half of either; the
    answer lists the names kept, moved and dropped. ``dry_run`` stores nothing and answers the regions
    too (query: ``frame``, ``simplify_m``, ``convex_parts``)."""
    options = _output_options(request.query_params.multi_items())
    lab = await run_in_threadpool(store.labelling, map_id)
    expected = _if_match(request, lab.map, required=False) or lab.map.version  # what was computed on
    old = lab.segmentation
    method = body.method or old.method
    spec = get_method(method)
    keep = (
        {k: v for k, v in old.params.items() if k in {p.name for p in spec.params}}
        if method == old.method
        else {}
    )
    params = spec.resolve({**keep, **body.params})
    if (
        method == old.method
        and old.tree is not None
        and {k for k in params if params[k] != keep.get(k)} <= {"threshold"}
    ):
        new = await run_in_threadpool(resegment, old, threshold=params["threshold"])
    else:
        args = (old.grid, method, params, state.settings.max_leaves)
        new = await pool.run(segment_grid, args, timeout_s=state.settings.request_timeout_s)
    return await run_in_threadpool(
        _apply, store, lab, new, reason="resegment", expected=expected, dry_run=body.dry_run, options=options
    )


@maps_router.post(
    "/maps/{map_id:int}/regions/merge",
    summary="Merge regions",
    response_model=EditPublic,
    response_model_exclude_none=True,
    dependencies=_WRITE,
    responses=_WRITE_ERRORS,
)
def merge(map_id: MapId, body: MergeRequest, request: Request, store: StoreDep) -> dict[str, Any]:
    """Join two or more regions into one; of their names, the one of the largest region stays."""
    lab = store.labelling(map_id)
    expected = _if_match(request, lab.map, required=False) or lab.map.version  # what was computed on
    new = edits.merge_regions(lab.segmentation, [_index(lab, r) for r in body.regions])
    return _apply(store, lab, new, reason="merge", expected=expected)


@maps_router.post(
    "/maps/{map_id:int}/regions/split",
    summary="Split a region",
    response_model=EditPublic,
    response_model_exclude_none=True,
    dependencies=_WRITE,
    responses=_WRITE_ERRORS,
)
def split(map_id: MapId, body: SplitRequest, request: Request, store: StoreDep) -> dict[str, Any]:
    """Split one region along the tree it was cut from: in two at its weakest link, or at a given
    ``threshold``. Its name goes to the larger part."""
    lab = store.labelling(map_id)
    expected = _if_match(request, lab.map, required=False) or lab.map.version  # what was computed on
    index = _index(lab, body.region)
    if body.threshold is not None:
        new = resegment(lab.segmentation, threshold=body.threshold, region=index)
        if new.n_regions <= lab.segmentation.n_regions:
            raise ParameterError(f"threshold {body.threshold} does not split region {body.region}")
    else:
        new = edits.split_region(lab.segmentation, index, min_region_m2=body.min_region_m2)
    return _apply(store, lab, new, reason="split", expected=expected)


@maps_router.get(
    "/maps/{map_id:int}/image.png",
    summary="The map picture",
    response_class=Response,
    responses={200: {"content": {"image/png": {}}}, **_READ_ERRORS},
)
def get_image(
    map_id: MapId,
    store: StoreDep,
    regions: bool = True,
    labels: bool = True,
    scale: Annotated[int | None, Query(ge=1, le=64)] = None,
) -> Response:
    """The map with its regions coloured and named (``regions=false``: the plain occupancy grid, one
    image pixel per cell unless ``scale`` is given, which the page draws its polygons over)."""
    lab = store.labelling(map_id)
    seg = lab.segmentation
    if regions:
        pixel = _output_options([("frame", "pixel")])
        fc = _SHAPES.get((lab.segmentation_id, "pixel", None, False), lambda: _shapes(seg, pixel))
        pids = fc["regionmap"]["region_ids_by_label"]
        # every label shows the stored region's name, or its stored id (not the picture's own numbering)
        names = {
            pids[r.label - 1]: r.name or f"#{r.region_id}"
            for r in lab.regions
            if pids[r.label - 1] is not None
        }
        png = polygons.render_png(seg, names=names, scale=scale, show_labels=labels)
        return Response(bytes(png), media_type="image/png", headers=_etag(lab.map.version))
    plain = _PLAIN.get(
        (map_id, scale),
        lambda: bytes(
            polygons.render_png(
                seg.label_raster * 0, seg.grid, scale=scale or 1, show_passages=False, show_labels=False
            )
        ),
    )
    # the grid of a map never changes and map ids are never reused
    return Response(
        plain, media_type="image/png", headers={"Cache-Control": "public, max-age=86400, immutable"}
    )


@maps_router.delete(
    "/maps/{map_id:int}",
    summary="Delete a map",
    status_code=204,
    dependencies=_WRITE,
    responses=_WRITE_ERRORS,
)
def delete_map(map_id: MapId, request: Request, store: StoreDep) -> Response:
    """The map, its segmentations and its names; honours If-Match."""
    store.delete_map(map_id, expected_version=_if_match(request, store.get_map(map_id), required=False))
    return Response(status_code=204)


def install_maps(app: FastAPI, settings: Settings) -> None:
    """Add the /v1/maps routes on the store at ``REGIONMAP_DATABASE_URL`` (default
    ``sqlite:///regionmap.db``, opened on first use; ``app.state.maps_store.close()`` closes it)
    and serve the labelling page at ``/``."""
    app.state.maps_store = _LazyStore(settings.database_url or DEFAULT_DATABASE_URL)
    app.include_router(maps_router)
    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/", include_in_schema=False)
    def page() -> FileResponse:
        return FileResponse(STATIC / "index.html", media_type="text/html")

"""A stored map's labelling as the API answers it, and an edit of it carried through to the store.

Between the routes and the store: the public form of a map, its regions as GeoJSON with
their names, and :func:`apply_edit`, which carries the names onto a new segmentation
(:mod:`segmentation.carryover`), stores it and reports what happened to every name.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from polygons.named import NamedMap, named_map
from segmentation import Segmentation
from segmentation.carryover import Plan, plan_regions
from segmentation.versions import VersionPlan

from .caches import SHAPES
from .formats import RegionNames, geojson, robot
from .params import parse_output_options
from .store import CATEGORIES, Labelling, MapInfo, Store

__all__ = ["map_public", "region_names", "named", "names_report", "labelling_fc", "apply_edit"]


def map_public(info: MapInfo) -> dict[str, Any]:
    """A stored map as ``MapPublic``: its metadata, the current method, and links."""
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
        "warnings": list(info.warnings),
        "map_version": info.map_version,
        "links": {"self": base, "regions": f"{base}/regions", "image": f"{base}/image.png",
                  "versions": f"{base}/versions"},
    }


def region_names(lab: Labelling) -> dict[int, RegionNames]:
    """What a person said each region of the map is, by region id."""
    return {r.region_id: RegionNames(r.name, r.category) for r in lab.regions}


def named(lab: Labelling) -> NamedMap:
    """The map's current regions as the robot queries and the exports read them (:mod:`polygons.named`)."""
    return named_map(lab.segmentation, region_names(lab), region_ids=robot.region_ids(lab.segmentation))


def _meta(fc: dict[str, Any], meta: dict[str, Any]) -> dict[str, Any]:
    return {**fc, "regionmap": {**fc["regionmap"], **meta, "categories": list(CATEGORIES)}}


def labelling_fc(lab: Labelling, options: dict[str, Any]) -> dict[str, Any]:
    """The map's regions with their stored ids, names and categories, as GeoJSON."""
    key = (*lab.cache_key, *(options[p.name] for p in geojson.PARAMS))
    fc = SHAPES.get(key, lambda: geojson.feature_collection(lab.segmentation, options))
    meta = {"map_id": lab.map.id, "version": lab.map.version, "revision": lab.map.revision,
            "map_version": lab.map.map_version}
    return _meta(geojson.with_names(fc, region_names(lab)), meta)


def names_report(plan: Plan | VersionPlan) -> dict[str, Any]:
    """What happened to every name: ``kept``, ``moved`` (with the overlaps), ``dropped`` (why)."""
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


def apply_edit(
    store: Store,
    lab: Labelling,
    new: Segmentation,
    *,
    reason: str,
    expected: int,
    dry_run: bool = False,
    options: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Carry the names onto ``new``, store it (unless a dry run), and answer the report (``EditPublic``)."""
    old_regions = [r.as_region() for r in lab.regions]
    plan = plan_regions(
        old_regions,
        lab.segmentation.label_raster,
        new.label_raster,
        n_regions=new.n_regions,
        next_region_id=lab.map.next_region_id,
    )
    # the store's ids: never reused, so fresh ones start at the map's next id, not at the largest id
    new = dataclasses.replace(new, region_ids=np.array([r.region_id for r in plan.regions], np.int64))
    old_ids = {r.region_id for r in old_regions}
    created = [r.region_id for r in plan.regions if r.region_id not in old_ids]
    if dry_run:
        fc = geojson.feature_collection(new, options or parse_output_options([]))
        names = {r.region_id: RegionNames(r.name, r.category) for r in plan.regions}
        meta = {
            "map_id": lab.map.id,
            "version": lab.map.version,
            "revision": lab.map.revision,
            "dry_run": True,
        }
        return {
            "map": None,
            "names": names_report(plan),
            "created": created,
            "regions": _meta(geojson.with_names(fc, names), meta),
        }
    info = store.replace_segmentation(
        lab.map.id,
        expected_version=expected,
        reason=reason,
        segmentation=new,
        regions=plan.regions,
        next_region_id=plan.next_region_id,
    )
    return {"map": map_public(info), "names": names_report(plan), "created": created}

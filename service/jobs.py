"""The CPU work of a request, as plain functions of picklable values.

The service runs these in its worker processes (:mod:`service.pool`) and the
command line runs them in-process. A job carries the map as the bytes the client
sent, not as a decoded grid: bytes are smaller to pass to a worker, and decoding
(and JSON parsing) then happens off the event loop too.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from segmentation import LoadParameters, OccupancyGrid, Segmentation, segment
from segmentation.bags import DEFAULT_TOPIC, grid_from_bag
from segmentation.carryover import Region
from segmentation.errors import MapFormatError
from segmentation.io import grid_from_image, grid_from_occupancy_json
from segmentation.versions import VersionPlan, new_version

from .formats import DEFAULT_FORMAT, get_format
from .params import Options

__all__ = [
    "MapSource",
    "Job",
    "Answer",
    "load_grid",
    "segment_grid",
    "GridJob",
    "segment_stored_grid",
    "run_segmentation",
    "export",
    "VersionJob",
    "VersionResult",
    "run_version",
    "warm_up",
]


@dataclass(frozen=True)
class MapSource:
    """A map as received: image bytes with their load parameters, OccupancyGrid JSON bytes, or a
    ROS bag's bytes with the topic to read the map from."""

    kind: Literal["image", "occupancy_json", "bag"]
    data: bytes
    load: LoadParameters | None = None
    topic: str | None = None


@dataclass(frozen=True)
class Job:
    """One request's work: the map, what to compute, the output format, and the service limits."""

    source: MapSource
    options: Options
    max_pixels: int
    max_leaves: int | None = None
    format: str = DEFAULT_FORMAT


@dataclass(frozen=True)
class Answer:
    """A job's answer, ready to send, and the seconds each stage took (for the service's metrics)."""

    body: bytes
    timings: dict[str, float] = field(default_factory=dict)


def load_grid(source: MapSource, *, max_pixels: int) -> OccupancyGrid:
    """Decode the map of ``source`` (pixel count checked from the header first)."""
    if source.kind == "image":
        return grid_from_image(source.data, source.load, max_pixels=max_pixels)
    if source.kind == "bag":
        return grid_from_bag(source.data, topic=source.topic or DEFAULT_TOPIC, max_pixels=max_pixels)
    try:
        doc = json.loads(source.data)
    except (ValueError, RecursionError) as err:  # UnicodeDecodeError is a ValueError
        raise MapFormatError(f"OccupancyGrid JSON does not parse: {err}") from err
    return grid_from_occupancy_json(doc, max_pixels=max_pixels)


def segment_grid(grid: OccupancyGrid, options: Options, *, max_leaves: int | None = None) -> Segmentation:
    """Segment ``grid`` with the method and parameters of ``options``."""
    return segment(grid, method=options.method, max_leaves=max_leaves, **options.params)


@dataclass(frozen=True, eq=False)
class GridJob:
    """A stored map's grid to segment again, with another method or other parameters."""

    grid: OccupancyGrid
    method: str
    params: dict[str, Any]
    max_leaves: int | None = None


def segment_stored_grid(job: GridJob) -> Segmentation:
    """Segment a stored map's grid again."""
    return segment(job.grid, method=job.method, max_leaves=job.max_leaves, **job.params)


def run_segmentation(job: Job) -> Segmentation:
    """Load the job's map and segment it; ``timings`` has the segmentation's stages and ``load``."""
    t0 = time.perf_counter()
    grid = load_grid(job.source, max_pixels=job.max_pixels)
    load_s = time.perf_counter() - t0
    seg = segment_grid(grid, job.options, max_leaves=job.max_leaves)
    return dataclasses.replace(seg, timings={"load": load_s, **seg.timings})


def export(job: Job) -> Answer:
    """The job's map segmented and exported in the job's format, ready to send, with the stage
    timings and the export's own (keyed by the format's name)."""
    seg = run_segmentation(job)
    t0 = time.perf_counter()
    body = get_format(job.format).export(seg, {}, job.options.output)
    return Answer(body, {**seg.timings, job.format: time.perf_counter() - t0})


def warm_up() -> bool:
    """Nothing; importing this module in a fresh worker loads numpy, OpenCV and shapely."""
    return True


@dataclass(frozen=True, eq=False)
class VersionJob:
    """A new scan of a stored map: the scan as received, how to segment it, and the current version."""

    job: Job
    current: Segmentation
    regions: tuple[Region, ...]
    next_region_id: int


@dataclass(frozen=True, eq=False)
class VersionResult:
    """The new version's segmentation (ids carried over) and the plan that says what happened."""

    segmentation: Segmentation
    plan: VersionPlan


def run_version(vjob: VersionJob) -> VersionResult:
    """Load and segment the scan, register it to the current version and carry the regions over
    (:func:`segmentation.versions.new_version`); the segmentation gets the plan's region ids."""
    seg = run_segmentation(vjob.job)
    t0 = time.perf_counter()
    plan, new = new_version(
        vjob.current.grid, vjob.regions, vjob.current.label_raster, seg, next_region_id=vjob.next_region_id
    )
    ids = np.array([r.region_id for r in sorted(plan.regions, key=lambda r: r.label)], np.int64)
    timings = {**seg.timings, "carry_over": time.perf_counter() - t0}
    return VersionResult(dataclasses.replace(new, region_ids=ids, timings=timings), plan)

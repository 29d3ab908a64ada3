"""nav2 costmap filter masks: keepout, speed and binary, as map_server YAML + PGM in the map's frame.

A costmap filter (nav2_costmap_2d ``KeepoutFilter``, ``SpeedFilter``, ``BinaryFilter``) reads a
mask, an OccupancyGrid that nav2's map_server publishes, and a ``CostmapFilterInfo`` message that
nav2's ``costmap_filter_info_server`` publishes: the filter ``type`` and ``filter_space_value =
base + multiplier * mask_value`` (nav2_map_server ``costmap_filter_info_server.cpp``,
nav2_costmap_2d ``filter_values.hpp``). Here ``base = 0`` and ``multiplier = 1``, so a mask value
is the filter value itself:

* keepout (type 0): 100 (lethal) in the chosen regions, 0 (no change) elsewhere; trinary mode.
* speed (type 1, percent of the robot's maximum speed): the region's limit 1..100, 0 (no limit)
  elsewhere; ``mode: scale`` with ``free_thresh: 0``, ``occupied_thresh: 1``, so that every
  value 0..100 survives the PGM (pixel ``round(255 (1 - v / 100))``); the speed filter treats -1
  (unknown) as an error, so no cell is unknown.
* binary (type 3): 100 in the chosen regions, 0 elsewhere; the filter flips its state where the
  value exceeds its ``flip_threshold`` (default 50).

The mask has the map's size, resolution and origin, so it lines up with the map cell for cell.
Each export is a ZIP of ``<stem>.yaml`` and ``<stem>.pgm`` (load with map_server) and
``<stem>_params.yaml``, the ROS 2 parameters of the mask's map_server and of its
costmap_filter_info_server.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from segmentation.errors import ParameterError
from segmentation.grid import OccupancyGrid, image_rows
from segmentation.result import Segmentation

from ..named import Named, NamedMap, named_map
from ._common import Export, check_number, chosen_regions, zip_archive

__all__ = ["MEDIA_TYPE", "FILTER_TYPES", "keepout_mask", "speed_mask", "binary_mask"]

MEDIA_TYPE = "application/zip"
FILTER_TYPES = {"keepout": 0, "speed": 1, "binary": 3}  # CostmapFilterInfo.type


def _pgm(values: NDArray[np.int64], *, scale: bool) -> bytes:
    """8-bit PGM (P5) of mask values 0..100 (grid rows, row 0 at the bottom), image row 0 on top."""
    pixels = np.rint(255.0 * (1.0 - values / 100.0)) if scale else np.where(values >= 50, 0.0, 255.0)
    img = image_rows(pixels.astype(np.uint8))
    h, w = img.shape
    return f"P5\n{w} {h}\n255\n".encode() + np.ascontiguousarray(img).tobytes()


def _map_yaml(grid: OccupancyGrid, image: str, *, scale: bool) -> bytes:
    doc = {
        "image": image,
        "mode": "scale" if scale else "trinary",
        "resolution": grid.resolution,
        "origin": list(grid.origin),
        "negate": 0,
        "occupied_thresh": 1.0 if scale else 0.65,
        "free_thresh": 0.0 if scale else 0.196,
    }
    return yaml.safe_dump(doc, sort_keys=False).encode()


def _params_yaml(kind: str, stem: str, *, frame_id: str, mask_topic: str, info_topic: str) -> bytes:
    doc = {
        f"{stem}_server": {
            "ros__parameters": {
                "frame_id": frame_id,
                "topic_name": mask_topic,
                "yaml_filename": f"{stem}.yaml",
            }
        },
        f"{stem}_info_server": {
            "ros__parameters": {
                "type": FILTER_TYPES[kind],
                "filter_info_topic": info_topic,
                "mask_topic": mask_topic,
                "base": 0.0,
                "multiplier": 1.0,
            }
        },
    }
    return yaml.safe_dump(doc, sort_keys=False).encode()


def _archive(
    named: NamedMap,
    values: NDArray[np.int64],
    kind: str,
    *,
    stem: str,
    frame_id: str,
    topics: tuple[str, str],
) -> Export:
    names = (("stem", stem), ("frame_id", frame_id), ("mask_topic", topics[0]), ("info_topic", topics[1]))
    for what, text in names:
        if not isinstance(text, str) or not text or any(c.isspace() for c in text):
            raise ParameterError(f"{what} must be a non-empty string without spaces, got {text!r}")
    if "/" in stem:
        raise ParameterError(f"stem is a file name stem, without '/', got {stem!r}")
    scale = kind == "speed"
    files = [
        (f"{stem}.yaml", _map_yaml(named.grid, f"{stem}.pgm", scale=scale)),
        (f"{stem}.pgm", _pgm(values, scale=scale)),
        (
            f"{stem}_params.yaml",
            _params_yaml(kind, stem, frame_id=frame_id, mask_topic=topics[0], info_topic=topics[1]),
        ),
    ]
    return Export(zip_archive(files), MEDIA_TYPE, f"{stem}.zip")


def _chosen(
    named: NamedMap, ids: Iterable[int] | None, categories: Iterable[str] | None
) -> NDArray[np.bool_]:
    """Cells of the regions chosen by id or category; at least one region must be chosen."""
    chosen = chosen_regions(named, ids, categories, all_when_unset=False)
    return np.isin(named.id_raster, chosen)


def keepout_mask(
    source: Segmentation | NDArray[np.integer],
    regions: Mapping[int, Named] | None = None,
    *,
    grid: OccupancyGrid | None = None,
    region_ids: Mapping[int, int] | None = None,
    ids: Iterable[int] | None = None,
    categories: Iterable[str] | None = None,
    stem: str = "keepout_mask",
    frame_id: str = "map",
    mask_topic: str = "/keepout_filter_mask",
    info_topic: str = "/keepout_filter_info",
) -> Export:
    """A keepout filter mask: the chosen regions (by id or category) lethal, the rest unchanged.

    Parameters
    ----------
    source, regions, grid, region_ids
        The named map (see :func:`polygons.named.named_map`).
    ids, categories : keyword-only
        The regions to keep out of: their union.
    stem : str, keyword-only
        File name stem of the archive's members (and the nodes in its parameters file).
    frame_id, mask_topic, info_topic : str, keyword-only
        The mask's frame and the topics of the mask and of its CostmapFilterInfo.

    Returns
    -------
    Export
        ZIP (``application/zip``) of ``<stem>.yaml``, ``<stem>.pgm``, ``<stem>_params.yaml``.

    Raises
    ------
    ParameterError
        No region chosen, or a bad name or topic. RegionNotFoundError: an unknown id.
    """
    named = named_map(source, regions, grid=grid, region_ids=region_ids)
    values = np.where(_chosen(named, ids, categories), 100, 0).astype(np.int64)
    return _archive(named, values, "keepout", stem=stem, frame_id=frame_id, topics=(mask_topic, info_topic))


def binary_mask(
    source: Segmentation | NDArray[np.integer],
    regions: Mapping[int, Named] | None = None,
    *,
    grid: OccupancyGrid | None = None,
    region_ids: Mapping[int, int] | None = None,
    ids: Iterable[int] | None = None,
    categories: Iterable[str] | None = None,
    stem: str = "binary_mask",
    frame_id: str = "map",
    mask_topic: str = "/binary_filter_mask",
    info_topic: str = "/binary_filter_info",
) -> Export:
    """A binary filter mask: 100 in the chosen regions, 0 elsewhere (the filter's state flips inside).

    Parameters and result as :func:`keepout_mask`.
    """
    named = named_map(source, regions, grid=grid, region_ids=region_ids)
    values = np.where(_chosen(named, ids, categories), 100, 0).astype(np.int64)
    return _archive(named, values, "binary", stem=stem, frame_id=frame_id, topics=(mask_topic, info_topic))


def _percent(value: Any, what: str) -> int:
    """A speed limit in whole percent 1..100 (a mask cell is an integer; 0 would mean no limit)."""
    v = check_number(value, what, 0.5, 100.0)
    return int(np.rint(v))


def speed_mask(
    source: Segmentation | NDArray[np.integer],
    regions: Mapping[int, Named] | None = None,
    *,
    grid: OccupancyGrid | None = None,
    region_ids: Mapping[int, int] | None = None,
    percent_by_id: Mapping[int, float] | None = None,
    percent_by_category: Mapping[str, float] | None = None,
    stem: str = "speed_mask",
    frame_id: str = "map",
    mask_topic: str = "/speed_filter_mask",
    info_topic: str = "/speed_filter_info",
) -> Export:
    """A speed filter mask: a speed limit, in percent of the robot's maximum, per region.

    Parameters
    ----------
    source, regions, grid, region_ids
        The named map (see :func:`polygons.named.named_map`).
    percent_by_id : mapping of int to float, keyword-only
        Region id -> limit in percent, rounded to a whole percent in 1..100.
    percent_by_category : mapping of str to float, keyword-only
        Category -> limit for its regions; a region's own entry in ``percent_by_id`` wins.
    stem, frame_id, mask_topic, info_topic
        As :func:`keepout_mask`.

    Returns
    -------
    Export
        As :func:`keepout_mask`; regions without a limit and cells outside regions are 0 (no limit).

    Raises
    ------
    ParameterError
        No limit given, a limit outside [0.5, 100] percent. RegionNotFoundError: an unknown id.
    """
    named = named_map(source, regions, grid=grid, region_ids=region_ids)
    by_id = {
        named.resolve(int(k)): _percent(v, f"speed of region {k}") for k, v in (percent_by_id or {}).items()
    }
    by_category = {
        str(k): _percent(v, f"speed of category {k!r}") for k, v in (percent_by_category or {}).items()
    }
    limits = {rid: by_category[n.category] for rid, n in named.names.items() if n.category in by_category}
    limits.update(by_id)
    if not limits:
        raise ParameterError(
            "no speed limit applies to any region; give percent_by_id or percent_by_category"
        )
    lut = np.zeros(int(named.ids.max(initial=0)) + 1, dtype=np.int64)
    for rid, pct in limits.items():
        lut[rid] = pct
    return _archive(
        named, lut[named.id_raster], "speed", stem=stem, frame_id=frame_id, topics=(mask_topic, info_topic)
    )

"""Helpers shared by the polygons modules: input checks, frame transforms, source unpacking."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from segmentation.errors import ParameterError
from segmentation.grid import OccupancyGrid
from segmentation.result import Segmentation

__all__ = [
    "check_raster",
    "to_frame",
    "resolve_source",
    "metres_per_unit",
    "inverse_affine",
    "apply_affine",
    "run_bounds",
    "check_names",
]


def resolve_source(
    source: Segmentation | NDArray[np.integer], grid: OccupancyGrid | None
) -> tuple[NDArray[np.integer], OccupancyGrid, Segmentation | None]:
    """(label raster, grid, segmentation or None) from a Segmentation or a raster plus its grid."""
    if isinstance(source, Segmentation):
        grid = source.grid if grid is None else grid
        return check_raster(source.label_raster, grid), grid, source
    if grid is None:
        raise ParameterError("a label raster needs its OccupancyGrid: pass grid=")
    return check_raster(source, grid), grid, None


def metres_per_unit(grid: OccupancyGrid, frame: str) -> float:
    """Length in metres of one coordinate unit of ``frame`` (both frames are similarities of the grid)."""
    grid.affine(frame)
    return 1.0 if frame == "map" else grid.resolution


def inverse_affine(grid: OccupancyGrid, frame: str) -> tuple[float, float, float, float, float, float]:
    """Coefficients of frame -> grid coordinates, the inverse of ``grid.affine(frame)``."""
    a, b, d, e, xoff, yoff = grid.affine(frame)
    det = a * e - b * d
    ia, ib, id_, ie = e / det, -b / det, -d / det, a / det
    return (ia, ib, id_, ie, -(ia * xoff + ib * yoff), -(id_ * xoff + ie * yoff))


def apply_affine(geoms: Any, coeffs: tuple[float, float, float, float, float, float]) -> Any:
    """``shapely.affinity.affine_transform`` for arrays of geometries (same coefficient order)."""
    a, b, d, e, xoff, yoff = coeffs

    def affine(coords: NDArray[np.float64]) -> NDArray[np.float64]:
        x, y = coords[:, 0], coords[:, 1]
        return np.stack([a * x + b * y + xoff, d * x + e * y + yoff], axis=1)

    return shapely.transform(geoms, affine)


def check_raster(label_raster: NDArray[np.integer], grid: OccupancyGrid) -> NDArray[np.integer]:
    """Validate a label raster against its grid and return it as an integer ndarray."""
    raster = np.asarray(label_raster)
    if raster.ndim != 2 or raster.shape != grid.shape:
        raise ParameterError(f"label raster must have the grid's shape {grid.shape}, got {raster.shape}")
    if not np.issubdtype(raster.dtype, np.integer):
        raise ParameterError(f"label raster must hold integers, got dtype {raster.dtype}")
    if raster.size and raster.min() < 0:
        raise ParameterError(f"label raster values must be >= 0, got {int(raster.min())}")
    return raster


def to_frame(geoms: NDArray[np.object_], grid: OccupancyGrid, frame: str) -> NDArray[np.object_]:
    """Transform grid-coordinate geometries to ``frame`` and orient polygons for RFC 7946.

    The vectorised equivalent of ``shapely.affinity.affine_transform(g, grid.affine(frame))``.
    The pixel frame flips y, which reverses ring orientation, hence ``orient_polygons``
    afterwards (exterior counter-clockwise, holes clockwise).
    """
    return shapely.orient_polygons(apply_affine(geoms, grid.affine(frame)), exterior_cw=False)


def run_bounds(
    along: NDArray[np.int64], *keys: NDArray[np.int64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """First and last index of each run of consecutive ``along`` values with equal ``keys``.

    The inputs must be sorted by ``(*keys, along)``.
    """
    new = np.ones(along.size, dtype=bool)
    new[1:] = along[1:] != along[:-1] + 1
    for key in keys:
        new[1:] |= key[1:] != key[:-1]
    first = np.flatnonzero(new)
    last = np.append(first[1:], along.size)[: first.size] - 1
    return first, last


def check_names(names: Mapping[int, str] | None, ids: NDArray[np.int64]) -> dict[int, str]:
    """Validate a region id -> name mapping against the ids present."""
    if names is None:
        return {}
    if not isinstance(names, Mapping):
        raise ParameterError(f"names must map region ids to strings, got {type(names).__name__}")
    unknown = sorted(set(names) - set(ids.tolist()), key=str)
    if unknown:
        known = sorted(ids.tolist())
        raise ParameterError(f"names given for unknown region ids {unknown}; the ids are {known}")
    bad = {k: v for k, v in names.items() if not isinstance(v, str)}
    if bad:
        raise ParameterError(f"region names must be strings, got {bad!r}")
    return dict(names)


def all_rings(geoms: NDArray[np.object_]) -> tuple[NDArray[np.object_], NDArray[np.int64]]:
    """Every ring of every (Multi)Polygon and the index of its geometry.

    ``shapely.get_rings`` alone returns nothing for a MultiPolygon.
    """
    parts, owner = shapely.get_parts(geoms, return_index=True)
    rings, part = shapely.get_rings(parts, return_index=True)
    return rings, owner[part]


def compact(raster: NDArray[np.integer]) -> NDArray[np.integer]:
    """The raster in the narrowest unsigned dtype that holds its labels (comparisons get cheaper)."""
    top = int(raster.max()) if raster.size else 0
    for dtype in (np.uint8, np.uint16, np.uint32):
        if top <= np.iinfo(dtype).max:
            return raster.astype(dtype, copy=False)
    return raster.astype(np.int64, copy=False)

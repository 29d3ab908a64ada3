"""Region polygons back onto the grid, by cell centres: what a user of the GeoJSON receives.

A cell gets a region's id when its centre lies inside the region's polygon (even-odd rule
over all rings, so holes and islands in holes are respected). A centre exactly on an edge
is decided half-open, ``[xmin, xmax)`` along a row and ``[ymin, ymax)`` across rows, so two
polygons sharing an edge never both claim a cell. Works in grid coordinates, where the
centre of cell ``[r, c]`` is ``(c + 0.5, r + 0.5)``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import shapely
import shapely.geometry
from numpy.typing import NDArray

from segmentation.errors import ParameterError
from segmentation.grid import OccupancyGrid

from ._common import all_rings, apply_affine, inverse_affine

__all__ = ["regions_to_label_raster"]

_FOREIGN_MEMBER = "regionmap"  # same as geojson.FOREIGN_MEMBER, not imported to keep modules apart


def _as_geometry(obj: Any) -> Any:
    if isinstance(obj, shapely.Geometry):
        return obj
    if isinstance(obj, Mapping):
        return shapely.geometry.shape(obj)
    raise ParameterError(f"expected a shapely geometry or a GeoJSON geometry dict, got {type(obj).__name__}")


def _unpack(source: Any, frame: str | None) -> tuple[list[Any], list[int], str]:
    """(geometries, values, frame) from a FeatureCollection or a sequence of geometries."""
    if isinstance(source, Mapping) and source.get("type") == "FeatureCollection":
        meta = source.get(_FOREIGN_MEMBER) or {}
        declared = meta.get("frame")
        if frame is not None and declared is not None and frame != declared:
            raise ParameterError(f"frame={frame!r} but the FeatureCollection is in frame {declared!r}")
        regions = [
            f
            for f in source.get("features", [])
            if (f.get("properties") or {}).get("kind", "region") == "region"
        ]
        regions = [f for f in regions if f.get("geometry")]
        try:
            values = [int(f["properties"]["id"]) for f in regions]
        except (KeyError, TypeError, ValueError) as err:
            raise ParameterError("every region feature needs an integer properties.id") from err
        return [_as_geometry(f["geometry"]) for f in regions], values, frame or declared or "map"
    if isinstance(source, Sequence | np.ndarray) and not isinstance(source, str | bytes | Mapping):
        geoms = [_as_geometry(g) for g in source]
        return geoms, list(range(1, len(geoms) + 1)), frame or "map"
    raise ParameterError(
        f"expected a FeatureCollection dict or a sequence of geometries, got {type(source).__name__}"
    )


def _crossings(geoms: NDArray[np.object_], values: NDArray[np.int64], height: int):
    """Row, x and value of every crossing of a polygon edge with a row of cell centres."""
    rings, owner = all_rings(geoms)
    coords, ring = shapely.get_coordinates(rings, return_index=True)
    seg = np.flatnonzero(ring[1:] == ring[:-1])
    p, q = coords[seg], coords[seg + 1]
    # Order each edge upwards so both polygons sharing it compute bit-identical crossings.
    up = p[:, 1] <= q[:, 1]
    lo, hi = np.where(up[:, None], p, q), np.where(up[:, None], q, p)
    r0 = np.clip(np.ceil(lo[:, 1] - 0.5), 0, height).astype(np.int64)
    r1 = np.clip(np.ceil(hi[:, 1] - 0.5), 0, height).astype(np.int64)
    count = np.maximum(r1 - r0, 0)
    edge = np.repeat(np.arange(seg.size), count)
    row = r0[edge] + (np.arange(edge.size) - np.repeat(np.cumsum(count) - count, count))
    t = (row + 0.5 - lo[edge, 1]) / (hi[edge, 1] - lo[edge, 1])
    x = lo[edge, 0] + t * (hi[edge, 0] - lo[edge, 0])
    return row, x, values[owner[ring[seg[edge]]]]


def _check_disjoint(row: NDArray[np.int64], c0: NDArray[np.int64], c1: NDArray[np.int64], width: int) -> None:
    """Raise if two filled runs ``[c0, c1)`` of one row share a cell."""
    order = np.lexsort((c0, row))
    row, c0, c1 = row[order], c0[order], c1[order]
    # Running max of c1 within each row: rows are offset so an earlier row never wins.
    base = row * (width + 1)
    reach = np.maximum.accumulate(base + c1) - base
    same_row = row[1:] == row[:-1]
    clash = np.maximum(0, np.minimum(reach[:-1], c1[1:]) - c0[1:]) * same_row
    if clash.any():
        raise ParameterError(f"region polygons overlap on at least {int(clash.sum())} cell centres")


def regions_to_label_raster(
    source: Mapping[str, Any] | Sequence[Any],
    grid: OccupancyGrid,
    *,
    frame: str | None = None,
) -> NDArray[np.int32]:
    """Rasterise region polygons onto the grid by cell centres.

    Parameters
    ----------
    source : dict or sequence
        A FeatureCollection from :func:`polygons.to_feature_collection` (region features
        only; value = ``properties.id``), or a sequence of shapely geometries or GeoJSON
        geometry dicts (value = position + 1).
    grid : OccupancyGrid
        The grid to rasterise onto.
    frame : {"map", "pixel"}, optional, keyword-only
        Frame of the coordinates; defaults to the collection's ``regionmap.frame``, else
        ``"map"``. A value contradicting the collection's frame is an error.

    Returns
    -------
    ndarray of int32, shape (height, width)
        Region value per cell, 0 where no centre is covered; row 0 at the bottom.

    Raises
    ------
    ParameterError
        Unreadable input, unknown frame, or polygons that overlap on some cell centre.

    Examples
    --------
    >>> import shapely
    >>> from segmentation.grid import OccupancyGrid
    >>> grid = OccupancyGrid(np.zeros((2, 3), np.int8), resolution=1.0)
    >>> regions_to_label_raster([shapely.box(0, 0, 2, 1)], grid).tolist()
    [[1, 1, 0], [0, 0, 0]]
    """
    geoms, values, frame = _unpack(source, frame)
    coeffs = inverse_affine(grid, frame)
    h, w = grid.shape
    out = np.zeros((h, w), dtype=np.int32)
    if not geoms:
        return out
    in_grid = apply_affine(np.asarray(geoms, dtype=object), coeffs)
    row, x, value = _crossings(in_grid, np.asarray(values, dtype=np.int64), h)
    order = np.lexsort((x, row, value))
    row, x, value = row[order], x[order], value[order]
    # Even-odd rule: crossings pair up per (value, row) since every ring is closed.
    r, val = row[0::2], value[0::2]
    c0 = np.clip(np.ceil(x[0::2] - 0.5), 0, w).astype(np.int64)
    c1 = np.clip(np.ceil(x[1::2] - 0.5), 0, w).astype(np.int64)
    keep = c1 > c0
    r, val, c0, c1 = r[keep], val[keep], c0[keep], c1[keep]
    _check_disjoint(r, c0, c1, w)
    diff = np.zeros(h * (w + 1), dtype=np.int64)
    np.add.at(diff, r * (w + 1) + c0, val)
    np.add.at(diff, r * (w + 1) + c1, -val)
    out[:] = np.cumsum(diff.reshape(h, w + 1), axis=1)[:, :w]
    return out

"""The occupancy grid value and every convention that goes with it, written once.

Conventions (the rest of regionmap relies on exactly these):

* ``cells`` is an ``int8`` array of shape ``(height, width)`` holding
  nav_msgs/OccupancyGrid values: ``UNKNOWN = -1``, ``FREE = 0``, ``OCCUPIED = 100``,
  and 1..99 for intermediate occupancy (the ``scale`` mode of map_server).
* **Row 0 is the bottom of the map** (nav_msgs/OccupancyGrid order). Image files
  have row 0 at the top; the loaders flip them, and :func:`image_rows` flips back.
* A cell is free when ``0 <= value <= FREE_MAX``; unknown is never free.
* The frame is bounded (:data:`MIN_RESOLUTION_M` .. :data:`MAX_RESOLUTION_M` per cell,
  ``|origin x|, |origin y| <= MAX_ORIGIN_M``, ``|yaw| <= MAX_YAW_RAD``, each side at
  most :data:`MAX_EXTENT_M`), so every coordinate written in the map frame is a finite
  float that still resolves a fraction of a cell.
* Grid coordinates ``(x, y)`` are in cells: ``x`` along columns, ``y`` along rows,
  ``(0, 0)`` the lower-left corner of cell ``(row 0, col 0)``, so the cell
  ``[r, c]`` covers ``[c, c + 1] x [r, r + 1]``.
* Map frame (metres): ``p = origin_xy + R(yaw) @ (resolution * (x, y))``, the
  nav_msgs definition of ``info.origin`` (the pose of the lower-left corner of cell
  (0, 0)).
* Pixel frame (image coordinates as labelling tools use them): ``u = x``,
  ``v = height - y``, so ``(0, 0)`` is the top-left corner of the image and ``v``
  grows downwards.
* Region labels: a region index is ``0..R-1``; a label *raster* stores
  ``index + 1`` and ``NO_REGION = 0`` where no region is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from .errors import MapFormatError, ParameterError

__all__ = [
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "FREE_MAX",
    "NO_REGION",
    "MIN_RESOLUTION_M",
    "MAX_RESOLUTION_M",
    "MAX_ORIGIN_M",
    "MAX_YAW_RAD",
    "MAX_EXTENT_M",
    "OccupancyGrid",
    "check_frame",
    "image_rows",
]

UNKNOWN = -1
FREE = 0
OCCUPIED = 100
FREE_MAX = 19  # a cell is free when 0 <= value <= FREE_MAX (free_thresh 0.196 of map_server)
NO_REGION = 0

# Far beyond any real map (robot maps are 1 cm..1 m a cell; UTM and ECEF coordinates stay below
# 1e7 m; a map's yaw is within one turn), and small enough that origin + extent stays a float
# with micrometre steps: the bounds refuse typing mistakes and hostile numbers, not maps.
MIN_RESOLUTION_M = 1e-6
MAX_RESOLUTION_M = 1e3
MAX_ORIGIN_M = 1e8
MAX_YAW_RAD = 100.0
MAX_EXTENT_M = 1e8


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """An occupancy grid in nav_msgs/OccupancyGrid conventions (see the module docstring).

    Parameters
    ----------
    cells : ndarray of int8, shape (height, width)
        Occupancy values, row 0 at the bottom.
    resolution : float
        Side of one cell in metres (> 0, finite).
    origin : tuple of float
        ``(x, y, yaw)`` of the lower-left corner of cell (0, 0) in the map frame,
        metres and radians.
    warnings : tuple of str
        What the loader noticed and the user should know (a map_saver image read
        differently from the literal thresholds, YAML keys ignored); shown with the result.
    """

    cells: NDArray[np.int8]
    resolution: float = 0.05
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    warnings: tuple[str, ...] = ()
    _free: NDArray[np.bool_] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cells = np.asarray(self.cells)
        if cells.ndim != 2:
            raise MapFormatError(f"occupancy grid must be 2-D, got shape {cells.shape}")
        if cells.dtype != np.int8:
            if cells.size and (cells.min() < -1 or cells.max() > 100):
                raise MapFormatError(
                    f"occupancy values must lie in -1..100, got {int(cells.min())}..{int(cells.max())}"
                )
            cells = cells.astype(np.int8)
        cells = np.ascontiguousarray(cells)
        cells.setflags(write=False)
        try:
            res = float(self.resolution)
            ox, oy, yaw = (float(v) for v in self.origin)
        except (TypeError, ValueError, OverflowError) as err:
            raise MapFormatError(
                f"resolution and origin (x, y, yaw) must be numbers, got {self.resolution!r}, {self.origin!r}"
            ) from err
        check_frame(res, (ox, oy, yaw), cells.shape)
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "resolution", res)
        object.__setattr__(self, "origin", (ox, oy, yaw))
        object.__setattr__(self, "warnings", tuple(str(w) for w in self.warnings))
        # -1 (unknown) is 255 as uint8, so one comparison tells 0..FREE_MAX apart
        free = cells.view(np.uint8) <= FREE_MAX
        free.setflags(write=False)
        object.__setattr__(self, "_free", free)

    @property
    def height(self) -> int:
        return int(self.cells.shape[0])

    @property
    def width(self) -> int:
        return int(self.cells.shape[1])

    @property
    def shape(self) -> tuple[int, int]:
        return (self.height, self.width)

    @property
    def free(self) -> NDArray[np.bool_]:
        """Boolean mask of free cells, shape (height, width), row 0 at the bottom."""
        return self._free

    def grid_to_map(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Grid coordinates (cells, ``(..., 2)``) to map-frame metres (``(..., 2)``), by :meth:`affine`."""
        a, b, d, e, xoff, yoff = self.affine("map")
        xy = np.asarray(xy, dtype=np.float64)
        x, y = xy[..., 0], xy[..., 1]
        return np.stack([a * x + b * y + xoff, d * x + e * y + yoff], axis=-1)

    def map_to_grid(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map-frame metres (``(..., 2)``) to grid coordinates in cells (inverse of :meth:`grid_to_map`)."""
        a, b, d, e, xoff, yoff = self.affine("map")
        inverse = np.linalg.inv(np.array([[a, b], [d, e]]))
        return (np.asarray(xy, dtype=np.float64) - (xoff, yoff)) @ inverse.T

    def affine(self, frame: str = "map") -> tuple[float, float, float, float, float, float]:
        """Coefficients ``(a, b, d, e, xoff, yoff)`` of grid -> frame (shapely.affinity.affine_transform)."""
        if frame == "pixel":
            return (1.0, 0.0, 0.0, -1.0, 0.0, float(self.height))
        if frame == "map":
            ox, oy, yaw = self.origin
            c, s = math.cos(yaw), math.sin(yaw)
            r = self.resolution
            return (c * r, -s * r, s * r, c * r, ox, oy)
        raise ParameterError(f"unknown frame {frame!r}; known frames: 'map', 'pixel'")


def check_frame(resolution: float, origin: tuple[float, float, float], shape: tuple[int, ...]) -> None:
    """Refuse a frame outside the bounds of the module docstring (``MapFormatError``)."""
    if not (math.isfinite(resolution) and MIN_RESOLUTION_M <= resolution <= MAX_RESOLUTION_M):
        raise MapFormatError(
            f"resolution must be a number in [{MIN_RESOLUTION_M:g}, {MAX_RESOLUTION_M:g}] m/cell, "
            f"got {resolution!r}"
        )
    for name, value, bound, unit in (("x", origin[0], MAX_ORIGIN_M, "m"), ("y", origin[1], MAX_ORIGIN_M, "m"),
                                     ("yaw", origin[2], MAX_YAW_RAD, "rad")):
        if not (math.isfinite(value) and abs(value) <= bound):
            raise MapFormatError(
                f"origin {name} must be a number in [-{bound:g}, {bound:g}] {unit}, got {value!r}"
            )
    side = max(shape, default=0) * resolution
    if side > MAX_EXTENT_M:
        raise MapFormatError(
            f"a map of {shape[1]}x{shape[0]} cells at {resolution:g} m/cell spans {side:g} m, more than "
            f"the {MAX_EXTENT_M:g} m accepted"
        )


_T = TypeVar("_T", bound=np.generic)


def image_rows(array: NDArray[_T]) -> NDArray[_T]:
    """Flip between grid rows (row 0 = bottom) and image rows (row 0 = top)."""
    return np.asarray(array)[::-1]

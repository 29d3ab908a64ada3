"""A new version of a map: region ids, names and categories carried over from the current one.

The current labelling is seen from the new grid through a :class:`~segmentation.registration.Registration`
(each new cell takes the current label under its centre, nearest neighbour), and the
carry-over rule of :mod:`service.carryover` decides on the two rasters of the new grid:
a new region that mutually overlaps a current one by more than half keeps its id, a name
moves to the new region that overlaps it most (more than half of either), conflicts go to
the larger overlap. A map that only grew (the current map is a crop of the new one) is
registered in the same frame, so every room it already had keeps its id.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from service.carryover import Drop, Move, Region, plan_regions

from .errors import ParameterError
from .grid import NO_REGION, OccupancyGrid
from .registration import Registration, register

__all__ = ["VersionPlan", "warp_labels", "carry_over_version", "new_version"]


@dataclass(frozen=True)
class VersionPlan:
    """The regions of a new version and what happened to each current region.

    Attributes
    ----------
    registration : Registration
        Where the new grid lies on the current one.
    regions : tuple of Region
        Every region of the new labelling, in label order, with its id and carried name.
    next_region_id : int
        The first region id not used after this version.
    kept : tuple of Region
        Named current regions whose id, name and category stay (the same room).
    moved : tuple of (Region, Region, Move)
        Names that went to another region: the current region, the new one, the overlap.
    dropped : tuple of (Region, Drop)
        Names no new region took, with the reason.
    new : tuple of Region
        New regions that no current region matches (a fresh id and no name).
    """

    registration: Registration
    regions: tuple[Region, ...]
    next_region_id: int
    kept: tuple[Region, ...]
    moved: tuple[tuple[Region, Region, Move], ...]
    dropped: tuple[tuple[Region, Drop], ...]
    new: tuple[Region, ...]


def warp_labels(
    labels: NDArray[np.integer], grid_affine: NDArray[np.float64], shape: tuple[int, int]
) -> NDArray[np.int32]:
    """The current label raster seen from the new grid (nearest neighbour).

    Parameters
    ----------
    labels : ndarray of int, shape (H, W)
        Label raster of the current grid (``index + 1``, ``NO_REGION = 0``), row 0 at the bottom.
    grid_affine : ndarray of float, shape (2, 3)
        New grid cells -> current grid cells (``Registration.grid_affine``).
    shape : tuple of int
        ``(height, width)`` of the new grid.

    Returns
    -------
    ndarray of int32, shape ``shape``
        The current label under the centre of each new cell; ``NO_REGION`` where the
        centre falls outside the current grid.

    Examples
    --------
    A grid of the same frame, one cell to the right of the current one:

    >>> warp_labels(np.array([[1, 2, 3]]), np.array([[1.0, 0, 1], [0, 1.0, 0]]), (1, 3)).tolist()
    [[2, 3, 0]]
    """
    labels = np.asarray(labels)
    if labels.ndim != 2:
        raise ParameterError(f"label raster must be 2-D, got shape {labels.shape}")
    h, w = (int(v) for v in shape)
    a = np.asarray(grid_affine, dtype=np.float64)
    if a.shape != (2, 3):
        raise ParameterError(f"grid_affine must be 2x3, got shape {a.shape}")
    x = np.arange(w, dtype=np.float64) + 0.5
    y = np.arange(h, dtype=np.float64) + 0.5
    # a ring of NO_REGION around the current raster: centres outside it clip onto the ring
    ring = np.pad(labels.astype(np.int32, copy=False), 1)
    col = _cell_index(a[0, 0] * x, a[0, 1] * y + a[0, 2], ring.shape[1])
    row = _cell_index(a[1, 0] * x, a[1, 1] * y + a[1, 2], ring.shape[0])
    row *= ring.shape[1]
    row += col
    return ring.ravel().take(row)


def _cell_index(along_x: NDArray[np.float64], along_y: NDArray[np.float64], size: int) -> NDArray[np.int32]:
    """``floor(along_y[:, None] + along_x[None, :]) + 1`` clipped to ``0..size - 1`` (the ring's index)."""
    v = np.add.outer(along_y, along_x)
    np.floor(v, out=v)
    v += 1.0
    np.clip(v, 0, size - 1, out=v)
    return v.astype(np.int32)


def carry_over_version(
    current_regions: Iterable[Region],
    current_labels: NDArray[np.integer],
    new_labels: NDArray[np.integer],
    registration: Registration,
    *,
    next_region_id: int,
) -> VersionPlan:
    """Ids, names and categories for the regions of a new version, by overlap under ``registration``.

    Parameters
    ----------
    current_regions : iterable of Region
        The stored regions of the current version (labels of ``current_labels``).
    current_labels : ndarray of int, shape (H, W)
        Label raster of the current grid.
    new_labels : ndarray of int, shape (H', W')
        Label raster of the new grid.
    registration : Registration
        Where the new grid lies on the current one.
    next_region_id : int, keyword-only
        The first unused region id of the map.

    Returns
    -------
    VersionPlan
    """
    new_labels = np.asarray(new_labels)
    if new_labels.ndim != 2:
        raise ParameterError(f"label raster must be 2-D, got shape {new_labels.shape}")
    seen = warp_labels(current_labels, registration.grid_affine, new_labels.shape)
    # the overlap rule counts cells per label pair and never uses cells unlabelled on both sides
    labelled = (seen != NO_REGION) | (new_labels != NO_REGION)
    plan = plan_regions(current_regions, seen[labelled], new_labels[labelled], next_region_id=next_region_id)
    # a name only ever reaches a fresh id by a move, so "fresh and unnamed" is "no current region matches"
    fresh = tuple(r for r in plan.regions if r.region_id >= next_region_id and not r.named)
    return VersionPlan(
        registration, plan.regions, plan.next_region_id, plan.kept, plan.moved, plan.dropped, fresh
    )


def new_version(
    current: OccupancyGrid,
    current_regions: Iterable[Region],
    current_labels: NDArray[np.integer],
    new: OccupancyGrid,
    new_labels: NDArray[np.integer],
    *,
    next_region_id: int,
    **register_params: float,
) -> VersionPlan:
    """Register a new scan to the current map and carry the regions over (:func:`register`, then
    :func:`carry_over_version`); ``register_params`` go to :func:`register`, which raises
    :class:`~segmentation.errors.RegistrationError` on a poor fit.
    """
    if np.asarray(new_labels).shape != new.shape:
        raise ParameterError(
            f"new label raster has shape {np.asarray(new_labels).shape}, the grid {new.shape}"
        )
    if np.asarray(current_labels).shape != current.shape:
        raise ParameterError(
            f"current label raster has shape {np.asarray(current_labels).shape}, the grid {current.shape}"
        )
    registration = register(current, new, **register_params)
    return carry_over_version(
        current_regions, current_labels, new_labels, registration, next_region_id=next_region_id
    )

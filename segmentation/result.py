"""Frozen result types shared by the segmentation methods and by ``polygons/``."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .grid import OccupancyGrid

__all__ = ["Leaves", "Tree", "Segmentation"]


@dataclass(frozen=True, eq=False)
class Leaves:
    """Free quadtree leaves ("cells"), as parallel arrays, in grid cells.

    ``row[i], col[i]`` is the lower-left grid cell of leaf ``i`` and ``size[i]`` its
    side, so leaf ``i`` covers rows ``row..row+size-1`` and columns
    ``col..col+size-1`` of the (unpadded) grid. Leaves are ordered by
    ``(row, col)``; this order is the node order of every graph built on them.
    """

    row: NDArray[np.int64]
    col: NDArray[np.int64]
    size: NDArray[np.int64]

    def __len__(self) -> int:
        return int(self.row.shape[0])


@dataclass(frozen=True, eq=False)
class Tree:
    """A maximum-weight spanning forest of the cell graph (the Chow-Liu tree, Alg. 2).

    ``edges`` is ``(m, 2)`` leaf indices with ``edges[:, 0] < edges[:, 1]``, sorted by
    decreasing ``weights`` (bits for MI, metres for clearance), ties by edge indices;
    ``m = n - c`` for n leaves in c connected components. ``node_weights`` holds a
    per-node value the cut needs (the peak clearance for ``mi_clearance``), or None.
    """

    edges: NDArray[np.int64]
    weights: NDArray[np.float64]
    n_nodes: int
    node_weights: NDArray[np.float64] | None = None


@dataclass(frozen=True, eq=False)
class Segmentation:
    """The result of :func:`segmentation.segment`.

    Attributes
    ----------
    grid : OccupancyGrid
        The input grid.
    leaves : Leaves
        The free quadtree leaves (graph nodes).
    leaf_labels : ndarray of int64, shape (n_leaves,)
        Region index ``0..R-1`` of each leaf, numbered in a deterministic order
        (by the lowest (row, col) leaf of each region); -1 for a leaf dropped as
        noise (part of an isolated speck of free space smaller than ``min_region_m2``).
    label_raster : ndarray of int32, shape (height, width)
        ``index + 1`` per grid cell, ``NO_REGION = 0`` where no region is; row 0 is the
        bottom. Covers the free leaves and the free cells of mixed finest cells
        (given the nearest region's label, see ``fill_free``).
    n_regions : int
        R.
    tree : Tree or None
        The spanning forest the regions were cut from (None for spectral).
    method : str
        Registry name of the method.
    params : dict
        Every parameter used, after defaults, JSON-serialisable.
    timings : dict of str to float
        Seconds per stage.
    """

    grid: OccupancyGrid
    leaves: Leaves
    leaf_labels: NDArray[np.int64]
    label_raster: NDArray[np.int32]
    n_regions: int
    tree: Tree | None
    method: str
    params: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

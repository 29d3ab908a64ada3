"""Label rasters: paint leaf labels onto the grid and give mixed cells' free pixels a region."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from .grid import NO_REGION
from .quadtree import Quadtree

__all__ = ["paint_leaves", "fill_free"]

_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def paint_leaves(qt: Quadtree, leaf_labels: NDArray[np.int64], shape: tuple[int, int]) -> NDArray[np.int32]:
    """Label raster (index + 1, 0 = none) of the leaves, shape ``shape``, row 0 at the bottom."""
    ids = qt.leaf_ids
    lut = np.concatenate([[NO_REGION], np.asarray(leaf_labels, np.int64) + 1]).astype(np.int32)
    coarse = lut[ids + 1]
    h = -(-shape[0] // qt.finest)
    w = -(-shape[1] // qt.finest)
    coarse = coarse[:h, :w]
    if qt.finest > 1:
        coarse = np.repeat(np.repeat(coarse, qt.finest, axis=0), qt.finest, axis=1)
    return np.ascontiguousarray(coarse[: shape[0], : shape[1]])


def fill_free(
    labels: NDArray[np.int32], free: NDArray[np.bool_], *, max_steps: int
) -> NDArray[np.int32]:
    """Give unlabelled free cells the label of a region they reach through free space.

    Grows the labels by 4-connected steps inside ``free`` (a geodesic, not a
    Euclidean, nearest region, so labels do not leak through thin walls), at most
    ``max_steps`` steps; where two regions reach a cell in the same step the larger
    label wins, deterministically. Cells not reached stay ``NO_REGION``.
    """
    out = labels.copy()
    todo = free & (out == NO_REGION)
    if not todo.any() or not (out != NO_REGION).any():
        return out
    rows = np.nonzero(free.any(axis=1))[0]
    cols = np.nonzero(free.any(axis=0))[0]
    r0, r1 = max(rows[0] - 1, 0), rows[-1] + 2
    c0, c1 = max(cols[0] - 1, 0), cols[-1] + 2
    win = out[r0:r1, c0:c1]
    todo_w = todo[r0:r1, c0:c1]
    big = int(win.max()) >= 65535
    cur = np.ascontiguousarray(win, dtype=np.float32 if big else np.uint16)
    todo_u8 = todo_w.astype(np.uint8)
    for _ in range(max_steps):
        grown = cv2.dilate(cur, _CROSS)
        reached = cv2.bitwise_and(todo_u8, (grown > 0).view(np.uint8))
        if not cv2.countNonZero(reached):
            break
        cv2.copyTo(grown, reached, cur)
        cv2.subtract(todo_u8, reached, dst=todo_u8)
    out[r0:r1, c0:c1] = cur.astype(np.int32)
    return out

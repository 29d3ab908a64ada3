"""Adjacency of quadtree leaves with the length of their common edge, l_co (eq. 1).

Built in O(n) from the finest-level leaf-id raster: every pair of differing ids
across a finest-node edge contributes one finest side to that pair's common edge.
Only edge-sharing neighbours are linked (corner contacts are not).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .quadtree import Quadtree

__all__ = ["common_edges", "edge_list"]


def _pairs(a: NDArray[np.int32], b: NDArray[np.int32]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    keep = (a >= 0) & (b >= 0) & (a != b)
    return a[keep].astype(np.int64), b[keep].astype(np.int64)


def common_edges(qt: Quadtree, resolution: float) -> sp.csr_array:
    """Symmetric sparse matrix of common-edge lengths ``l_co(i, j)`` in metres (eq. 1).

    Parameters
    ----------
    qt : Quadtree
        The decomposition; its ``leaf_ids`` raster indexes the matrix.
    resolution : float
        Metres per grid cell.

    Returns
    -------
    scipy.sparse.csr_array, shape (n, n)
        ``L[i, j] > 0`` iff leaves i and j share an edge; zero diagonal.

    Examples
    --------
    >>> from segmentation.quadtree import decompose
    >>> free = np.ones((2, 4), bool)
    >>> L = common_edges(decompose(free), 0.5)
    >>> L.toarray().tolist()
    [[0.0, 1.0], [1.0, 0.0]]
    """
    ids = qt.leaf_ids
    n = len(qt.leaves)
    h_a, h_b = _pairs(ids[:, :-1].ravel(), ids[:, 1:].ravel())
    v_a, v_b = _pairs(ids[:-1, :].ravel(), ids[1:, :].ravel())
    a = np.concatenate([h_a, v_a])
    b = np.concatenate([h_b, v_b])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    unit = qt.finest * resolution
    data = np.full(lo.shape, unit, dtype=np.float64)
    upper = sp.coo_array((data, (lo, hi)), shape=(n, n)).tocsr()
    upper.sum_duplicates()
    return (upper + upper.T).tocsr()


def edge_list(adj: sp.csr_array) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The ``i < j`` pairs of a symmetric sparse matrix, sorted by (i, j)."""
    upper = sp.triu(adj, k=1, format="coo")
    order = np.lexsort((upper.col, upper.row))
    return upper.row[order].astype(np.int64), upper.col[order].astype(np.int64)

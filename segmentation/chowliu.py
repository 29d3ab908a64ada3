"""Chow-Liu forest of the MI graph and its threshold cut (Sec. IV, Alg. 2), and noise removal.

The Chow-Liu tree of each connected sub-graph is its maximum-weight spanning tree.
Cutting the tree edges lighter than a threshold leaves the regions. A maximum
spanning forest is a single-linkage hierarchy: the regions of threshold ``th`` are
exactly the connected components of the tree edges with ``w >= th``, so every
threshold re-cuts the same tree in near-linear time without recomputing the graph.
Edges are cut when ``w < th - CUT_EPS``: MI values cluster on ``log2`` of neighbour
counts, and the tolerance keeps a threshold written as 1.585 from cutting edges
worth ``log2 3``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

from .errors import ParameterError
from .result import Tree

__all__ = ["CUT_EPS", "spanning_forest", "cut", "recut_region", "canonical_labels", "merge_small_regions"]

CUT_EPS = 1e-9


def spanning_forest(
    i: NDArray[np.int64],
    j: NDArray[np.int64],
    w: NDArray[np.float64],
    n: int,
    *,
    rank_by: NDArray[np.float64] | None = None,
) -> Tree:
    """Maximum-weight spanning forest (the Chow-Liu tree of every component).

    Ties are broken deterministically: edges are ranked by (weight descending, i, j)
    and scipy's minimum spanning tree runs on the distinct ranks, so the forest is
    the one Kruskal's algorithm builds in that order. With ``rank_by`` the forest is
    the maximum one for those values instead, while the tree keeps ``w`` as its
    weights (the values a cut compares), sorted from the largest, ties in rank order.

    Examples
    --------
    >>> t = spanning_forest(np.array([0, 0, 1]), np.array([1, 2, 2]), np.array([3.0, 1.0, 2.0]), 3)
    >>> t.edges.tolist(), t.weights.tolist()
    ([[0, 1], [1, 2]], [3.0, 2.0])
    """
    i = np.asarray(i, np.int64)
    j = np.asarray(j, np.int64)
    w = np.asarray(w, np.float64)
    if not np.all(np.isfinite(w)):
        raise ParameterError("link weights must be finite")
    key = w if rank_by is None else np.asarray(rank_by, np.float64)
    order = np.lexsort((j, i, -key))
    rank = np.empty(len(w), dtype=np.float64)
    rank[order] = np.arange(1, len(w) + 1, dtype=np.float64)
    g = sp.coo_array((rank, (i, j)), shape=(n, n)).tocsr()
    mst = minimum_spanning_tree(g).tocoo()
    chosen = mst.data.astype(np.int64) - 1  # rank - 1 indexes `order`
    idx = np.sort(chosen)
    if rank_by is not None:  # by weight for the cut, the rank breaking ties
        idx = idx[np.argsort(-w[order[idx]], kind="stable")]
    edges = order[idx]
    a, b = i[edges], j[edges]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    return Tree(edges=np.stack([lo, hi], axis=1).reshape(-1, 2), weights=w[edges], n_nodes=n)


def canonical_labels(labels: NDArray[np.int64]) -> NDArray[np.int64]:
    """Renumber labels 0..R-1 in order of each label's first (lowest-index) node."""
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    remap = np.empty_like(order)
    remap[order] = np.arange(len(order))
    return remap[inverse.ravel()].astype(np.int64)


def _components(n: int, a: NDArray[np.int64], b: NDArray[np.int64]) -> NDArray[np.int64]:
    g = sp.coo_array((np.ones(len(a)), (a, b)), shape=(n, n)).tocsr()
    _, lab = connected_components(g, directed=False)
    return canonical_labels(lab.astype(np.int64))


def cut(tree: Tree, threshold: float) -> NDArray[np.int64]:
    """Region index of every node after cutting tree edges with ``w < threshold - CUT_EPS``.

    Each connected component keeps at least one region (a component is never split
    into nothing, and isolated nodes are regions of their own).

    Examples
    --------
    >>> t = spanning_forest(np.array([0, 1]), np.array([1, 2]), np.array([2.5, 1.0]), 3)
    >>> cut(t, 2.0).tolist()
    [0, 0, 1]
    """
    if not np.isfinite(threshold):
        raise ParameterError(f"threshold must be a finite number of bits, got {threshold!r}")
    keep = tree.weights >= threshold - CUT_EPS
    e = tree.edges[keep]
    return _components(tree.n_nodes, e[:, 0], e[:, 1])


def recut_region(tree: Tree, labels: NDArray[np.int64], region: int, threshold: float) -> NDArray[np.int64]:
    """Split one region further at a higher ``threshold`` while the others stay (Fig. 7b)."""
    labels = np.asarray(labels, np.int64)
    if region not in set(np.unique(labels).tolist()):
        raise ParameterError(f"region {region} does not exist; regions are 0..{int(labels.max())}")
    a, b = tree.edges[:, 0], tree.edges[:, 1]
    inside = (labels[a] == region) & (labels[b] == region)
    keep = (labels[a] == labels[b]) & (~inside | (tree.weights >= threshold - CUT_EPS))
    return _components(tree.n_nodes, a[keep], b[keep])


def _drop_isolated(labels: NDArray[np.int64], small: NDArray[np.bool_]) -> NDArray[np.int64]:
    if not small.any():
        return labels
    keep = ~small[labels]
    out = np.full(labels.shape, -1, np.int64)
    if keep.any():
        out[keep] = canonical_labels(labels[keep])
    return out


def merge_small_regions(
    labels: NDArray[np.int64],
    area: NDArray[np.float64],
    adj: sp.csr_array,
    min_area: float,
    *,
    min_island: float = 0.0,
) -> NDArray[np.int64]:
    """Merge every region smaller than ``min_area`` into the neighbour it shares the longest boundary with.

    Parameters
    ----------
    labels : ndarray of int64, shape (n,)
        Region index per node.
    area : ndarray of float64, shape (n,)
        Area of each node (m^2).
    adj : scipy.sparse.csr_array, shape (n, n)
        Common-edge lengths between nodes (m).
    min_area : float
        Regions below this area (m^2) are merged into a neighbour.
    min_island : float, keyword-only
        A region with no neighbour (an isolated piece of free space) below this
        area (m^2) is noise and gets the label -1; larger ones stay, however small.

    Smallest regions go first; the loop ends when no small region has a neighbour.
    Returned labels are ``0..R-1``, or -1 for dropped nodes.
    """
    labels = canonical_labels(np.asarray(labels, np.int64))
    coo = sp.triu(adj, k=1, format="coo")
    na, nb, length = coo.row.astype(np.int64), coo.col.astype(np.int64), coo.data
    while True:
        r = int(labels.max()) + 1 if len(labels) else 0
        reg_area = np.bincount(labels, weights=area, minlength=r)
        la, lb = labels[na], labels[nb]
        cross = la != lb
        if not cross.any():
            return _drop_isolated(labels, reg_area < min_island)
        ra, rb, lw = la[cross], lb[cross], length[cross]
        shared = sp.coo_array(
            (np.concatenate([lw, lw]), (np.concatenate([ra, rb]), np.concatenate([rb, ra]))), shape=(r, r)
        ).tocsr()
        shared.sum_duplicates()
        has_nbr = np.diff(shared.indptr) > 0
        small = np.nonzero((reg_area < min_area) & has_nbr)[0]
        if len(small) == 0:
            return _drop_isolated(labels, reg_area < min_island)
        # merge only the smallest region of each neighbourhood per round, so that two
        # small neighbours do not both move away from each other
        small = small[np.argsort(reg_area[small], kind="stable")]
        target = np.arange(r)
        taken = np.zeros(r, bool)
        for s in small:
            lo, hi = shared.indptr[s], shared.indptr[s + 1]
            nbrs, lens = shared.indices[lo:hi], shared.data[lo:hi]
            best = nbrs[np.lexsort((nbrs, -lens))[0]]
            if taken[s] or taken[best]:
                continue
            target[s] = best
            taken[s] = taken[best] = True
        labels = canonical_labels(target[labels])

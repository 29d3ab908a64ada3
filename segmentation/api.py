"""One entry point, :func:`segment`, and the registry of methods chosen by name."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from . import chowliu, clearance, mi, quadtree, spectral
from .cellgraph import common_edges, edge_list
from .errors import ParameterError, UnknownMethodError
from .grid import OccupancyGrid
from .quadtree import Quadtree
from .raster import fill_free, paint_leaves
from .result import Leaves, Segmentation, Tree

__all__ = ["Param", "Method", "METHODS", "DEFAULT_METHOD", "get_method", "segment", "resegment"]


@dataclass(frozen=True)
class Param:
    """A method parameter: its default, unit, range and meaning (served by GET /v1/methods)."""

    name: str
    kind: type
    default: Any
    description: str
    unit: str | None = None
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] | None = None
    nullable: bool = False

    def check(self, value: Any) -> Any:
        if value is None:
            if self.nullable:
                return None
            raise ParameterError(f"{self.name} must not be null")
        if self.choices is not None:
            if value not in self.choices:
                raise ParameterError(f"{self.name} must be one of {list(self.choices)}, got {value!r}")
            return value
        if self.kind is int:
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                if isinstance(value, float) and value.is_integer():
                    value = int(value)
                else:
                    raise ParameterError(f"{self.name} must be an integer, got {value!r}")
            value = int(value)
        elif self.kind is float:
            if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
                raise ParameterError(f"{self.name} must be a number, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ParameterError(f"{self.name} must be finite, got {value!r}")
        if self.minimum is not None and value < self.minimum:
            raise ParameterError(f"{self.name} must be >= {self.minimum}{self._u()}, got {value!r}")
        if self.maximum is not None and value > self.maximum:
            raise ParameterError(f"{self.name} must be <= {self.maximum}{self._u()}, got {value!r}")
        return value

    def _u(self) -> str:
        return f" {self.unit}" if self.unit else ""

    def describe(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "name": self.name,
            "type": self.kind.__name__,
            "default": self.default,
            "description": self.description,
        }
        for key in ("unit", "minimum", "maximum", "choices"):
            v = getattr(self, key)
            if v is not None:
                d[key] = list(v) if key == "choices" else v
        d["nullable"] = self.nullable
        return d


@dataclass(frozen=True)
class Method:
    """A registered method: a labelling function over the cell graph and its parameters."""

    name: str
    description: str
    params: tuple[Param, ...]
    label: Callable[[Graph, dict[str, Any]], tuple[NDArray[np.int64], Tree | None]]
    recut: Callable[[Tree, dict[str, Any]], NDArray[np.int64]] | None = None

    def defaults(self) -> dict[str, Any]:
        return {p.name: p.default for p in self.params}

    def resolve(self, given: Mapping[str, Any]) -> dict[str, Any]:
        known = {p.name: p for p in self.params}
        unknown = sorted(set(given) - set(known))
        if unknown:
            raise ParameterError(
                f"unknown parameter(s) {unknown} for method {self.name!r}; accepted: {sorted(known)}"
            )
        out = self.defaults()
        for name, value in given.items():
            out[name] = known[name].check(value)
        return out


@dataclass(frozen=True, eq=False)
class Graph:
    """What every method labels: the quadtree, the cell graph and its links.

    The quadtree is anchored at the bounding box of the free space (plus a one-cell
    margin), not at the image corner: a map padded or cropped around its free space
    gives the same leaves, shifted. ``free`` is that window of the grid's free mask
    (clutter absorbed); ``offset`` is its lower-left grid cell (row, col).
    """

    grid: OccupancyGrid
    free: NDArray[np.bool_]
    offset: tuple[int, int]
    qt: Quadtree
    adj: sp.csr_array
    i: NDArray[np.int64]
    j: NDArray[np.int64]
    timings: dict[str, float] = field(default_factory=dict)


def _mi_weights(g: Graph, p: dict[str, Any]) -> NDArray[np.float64]:
    corners = mi.corner_contacts(g.qt, g.grid.resolution) if p["support"] == "corner" else None
    return mi.mutual_information(
        g.adj, g.i, g.j, support=p["support"], empty=p["empty"], symmetry=p["symmetry"], corners=corners
    )


def _label_mi(g: Graph, p: dict[str, Any]) -> tuple[NDArray[np.int64], Tree | None]:
    t0 = time.perf_counter()
    w = _mi_weights(g, p)
    t1 = time.perf_counter()
    tree = chowliu.spanning_forest(g.i, g.j, w, len(g.qt.leaves))
    t2 = time.perf_counter()
    labels = _cut_mi(tree, p)
    g.timings.update(mi=t1 - t0, tree=t2 - t1, cut=time.perf_counter() - t2)
    return labels, tree


def _cut_mi(tree: Tree, p: dict[str, Any]) -> NDArray[np.int64]:
    return chowliu.cut(tree, p["threshold"])


def _label_clearance(g: Graph, p: dict[str, Any]) -> tuple[NDArray[np.int64], Tree | None]:
    t0 = time.perf_counter()
    cmap = clearance.clearance(g.free, g.grid.resolution, finest=g.qt.finest)
    w = clearance.bottlenecks(g.qt, cmap, g.i, g.j)
    peak = clearance.peaks(g.qt, cmap)
    if p["mi_weight"] > 0:
        w = w + p["mi_weight"] * mi.mutual_information(g.adj, g.i, g.j)
    # among links of about the same clearance, the tree prefers the one towards the roomier cell, so
    # the thin cells along a wall join the room they face, not a chain along the wall to a door
    rank = w + p["peak_weight"] * np.maximum(peak[g.i], peak[g.j])
    t1 = time.perf_counter()
    forest = chowliu.spanning_forest(g.i, g.j, w, len(g.qt.leaves), rank_by=rank)
    tree = Tree(forest.edges, forest.weights, forest.n_nodes, node_weights=peak)
    t2 = time.perf_counter()
    labels = _cut_clearance(tree, p)
    g.timings.update(mi=t1 - t0, tree=t2 - t1, cut=time.perf_counter() - t2)
    return labels, tree


def _cut_clearance(tree: Tree, p: dict[str, Any]) -> NDArray[np.int64]:
    assert tree.node_weights is not None
    return clearance.persistence_cut(
        tree, tree.node_weights, threshold=p["threshold"], door_max_m=p["door_max_m"]
    )


def _label_spectral(g: Graph, p: dict[str, Any]) -> tuple[NDArray[np.int64], Tree | None]:
    t0 = time.perf_counter()
    clusters = spectral.spectral_labels(g.adj, k=p["k"], laplacian=p["laplacian"], rng=p["seed"])
    # a k-means cluster may be spatially disconnected; regions are its connected pieces
    a, b = g.i, g.j
    same = clusters[a] == clusters[b]
    n = len(g.qt.leaves)
    conn = sp.coo_array((np.ones(int(same.sum())), (a[same], b[same])), shape=(n, n)).tocsr()
    _, lab = sp.csgraph.connected_components(conn, directed=False)
    g.timings.update(spectral=time.perf_counter() - t0)
    return chowliu.canonical_labels(lab.astype(np.int64)), None


def _common(*, min_cell_m: float, clutter_m2: float) -> tuple[Param, ...]:
    return (
        Param(
            "min_cell_m",
            float,
            min_cell_m,
            "side of the finest quadtree cell; converted to the largest "
            "power-of-two number of map cells not above it",
            "m",
            0.0,
            1e6,
        ),
        Param(
            "max_depth",
            int,
            None,
            "maximum quadtree depth (root = 0); overrides min_cell_m",
            None,
            1,
            24,
            nullable=True,
        ),
        Param(
            "mixed",
            str,
            "strict",
            "rule for a mixed cell at the maximum depth: strict = only all-free "
            "cells count, majority = more than half free counts",
            choices=quadtree.MIXED_RULES,
        ),
        Param(
            "min_region_m2",
            float,
            4.0,
            "regions smaller than this merge into the neighbour with the "
            "longest shared boundary (noise removal)",
            "m^2",
            0.0,
            1e9,
        ),
        Param(
            "min_island_m2",
            float,
            1.0,
            "free areas with no connection to any other region and smaller than this are noise and dropped",
            "m^2",
            0.0,
            1e9,
        ),
        Param(
            "clutter_m2",
            float,
            clutter_m2,
            "obstacles smaller than this that do not touch the map border "
            "(furniture, clutter, noise specks) count as free space and belong to the region around "
            "them; 0 keeps every obstacle as a hole",
            "m^2",
            0.0,
            1e6,
        ),
    )


_MI = (
    Param("threshold", float, 2.0, "Chow-Liu tree edges with MI below this are cut", "bits", -64.0, 64.0),
    Param("support", str, "neighbours", "who supports a pair in P(N|x,y)", choices=mi.SUPPORT_RULES),
    Param("empty", str, "zero_entropy", "value of a pair with no common neighbour", choices=mi.EMPTY_RULES),
    Param("symmetry", str, "mean", "symmetrisation of I(x,y) and I(y,x)", choices=mi.SYMMETRY_RULES),
)
_CLEARANCE = (
    Param(
        "threshold",
        float,
        0.7,
        "door ratio: a passage is cut when its clearance is below threshold times "
        "the peak clearance of the smaller side",
        None,
        0.01,
        1.0,
    ),
    Param("door_max_m", float, 1.8, "passages wider than this are never cut", "m", 0.0, 1e3),
    Param(
        "mi_weight",
        float,
        0.0,
        "weight of the MI (bits) added to the clearance (m) of each link",
        "m/bit",
        0.0,
        10.0,
    ),
    Param(
        "peak_weight",
        float,
        0.02,
        "the Chow-Liu tree ranks each link by its clearance plus this times the larger peak clearance "
        "of its two cells (the cut still compares clearances alone)",
        "m/m",
        0.0,
        10.0,
    ),
)
_SPECTRAL = (
    Param("k", int, 8, "number of clusters (rooms)", None, 1, 100000),
    Param("laplacian", str, "sym", "normalised Laplacian", choices=spectral.LAPLACIANS),
    Param("seed", int, 0, "random seed of the eigensolver start vector and k-means", None, 0, 2**31 - 1),
)

METHODS: dict[str, Method] = {
    "mi_clearance": Method(
        "mi_clearance",
        "the default: quadtree cell graph whose links carry the free-space clearance at their "
        "common edge (fused with MI), Chow-Liu tree, cut at passages narrow relative to both sides; small "
        "clutter absorbed",
        _common(min_cell_m=0.2, clutter_m2=0.5) + _CLEARANCE,
        _label_clearance,
        _cut_clearance,
    ),
    "mi": Method(
        "mi",
        "the paper's method: MI graph over quadtree cells, Chow-Liu tree cut at a threshold "
        "(Liu, Colas & Siegwart 2011, Alg. 2)",
        _common(min_cell_m=0.4, clutter_m2=0.0) + _MI,
        _label_mi,
        _cut_mi,
    ),
    "spectral": Method(
        "spectral",
        "spectral clustering of the cell graph into k clusters (the paper's baseline, Alg. 1)",
        _common(min_cell_m=0.4, clutter_m2=0.0) + _SPECTRAL,
        _label_spectral,
    ),
}
DEFAULT_METHOD = "mi_clearance"


def get_method(name: str) -> Method:
    """The registered method called ``name``; an unknown name lists the known ones."""
    try:
        return METHODS[name]
    except (KeyError, TypeError) as err:
        raise UnknownMethodError(f"unknown method {name!r}; known methods: {sorted(METHODS)}") from err


def build_graph(grid: OccupancyGrid, p: Mapping[str, Any], *, max_leaves: int | None = None) -> Graph:
    """Quadtree (Sec. II) and cell graph (eq. 1) of a grid, with stage timings."""
    t0 = time.perf_counter()
    (r0, r1), (c0, c1) = _free_window(grid.free)
    free = clearance.absorb_clutter(grid.free[r0:r1, c0:c1], grid.resolution, p["clutter_m2"])
    finest = quadtree.finest_side(grid.resolution, p["min_cell_m"])
    qt = quadtree.decompose(
        free, finest=finest, max_depth=p["max_depth"], mixed=p["mixed"], max_leaves=max_leaves
    )
    t1 = time.perf_counter()
    adj = common_edges(qt, grid.resolution)
    i, j = edge_list(adj)
    return Graph(
        grid, free, (r0, c0), qt, adj, i, j, {"quadtree": t1 - t0, "graph": time.perf_counter() - t1}
    )


def _free_window(free: NDArray[np.bool_]) -> tuple[tuple[int, int], tuple[int, int]]:
    """Row and column ranges of the free cells' bounding box grown by one cell, clipped to the grid."""
    rows = np.flatnonzero(free.any(axis=1))
    cols = np.flatnonzero(free.any(axis=0))
    if len(rows) == 0:
        return (0, free.shape[0]), (0, free.shape[1])
    return (
        (max(int(rows[0]) - 1, 0), min(int(rows[-1]) + 2, free.shape[0])),
        (max(int(cols[0]) - 1, 0), min(int(cols[-1]) + 2, free.shape[1])),
    )


def _finish(
    g: Graph, method: Method, p: dict[str, Any], labels: NDArray[np.int64], tree: Tree | None
) -> Segmentation:
    t0 = time.perf_counter()
    area = (g.qt.leaves.size.astype(np.float64) * g.grid.resolution) ** 2
    labels = chowliu.merge_small_regions(
        labels, area, g.adj, p["min_region_m2"], min_island=p["min_island_m2"]
    )
    t1 = time.perf_counter()
    window = fill_free(paint_leaves(g.qt, labels, g.free.shape), g.free, max_steps=4 * g.qt.finest)
    raster = np.zeros(g.grid.shape, np.int32)
    r0, c0 = g.offset
    raster[r0 : r0 + window.shape[0], c0 : c0 + window.shape[1]] = window
    g.timings.update(merge=t1 - t0, raster=time.perf_counter() - t1)
    params = dict(p)
    params["finest_cells"] = g.qt.finest
    params["depth"] = g.qt.max_depth
    leaves = Leaves(row=g.qt.leaves.row + r0, col=g.qt.leaves.col + c0, size=g.qt.leaves.size)
    return Segmentation(
        grid=g.grid,
        leaves=leaves,
        leaf_labels=labels,
        label_raster=raster,
        n_regions=int(labels.max()) + 1 if len(labels) else 0,
        tree=tree,
        method=method.name,
        params=params,
        timings=dict(g.timings),
    )


def segment(
    grid: OccupancyGrid, *, method: str = DEFAULT_METHOD, max_leaves: int | None = None, **params: Any
) -> Segmentation:
    """Segment the free space of an occupancy grid into regions.

    Parameters
    ----------
    grid : OccupancyGrid
        The map.
    method : str, keyword-only
        A name from :data:`METHODS` (``get_method`` lists them).
    max_leaves : int, optional, keyword-only
        Refuse maps that decompose into more quadtree leaves (a service limit).
    **params
        The method's parameters (``METHODS[method].params``); unknown names raise.

    Returns
    -------
    Segmentation

    Examples
    --------
    Two 3 m x 3 m rooms joined by a 0.9 m door in a 0.2 m wall:

    >>> free = np.zeros((60, 124), bool); free[:, :60] = True; free[:, 64:] = True; free[20:38, 60:64] = True
    >>> g = OccupancyGrid(np.where(free, 0, 100).astype(np.int8), 0.05)
    >>> segment(g).n_regions
    2
    """
    m = get_method(method)
    p = m.resolve(params)
    g = build_graph(grid, p, max_leaves=max_leaves)
    labels, tree = m.label(g, p)
    return _finish(g, m, p, labels, tree)


def resegment(seg: Segmentation, *, threshold: float, region: int | None = None) -> Segmentation:
    """Re-cut a tree-based segmentation at another threshold without recomputing the tree.

    With ``region`` given, only that region is split further (the paper's Fig. 7b):
    the other regions keep their cells, and the region's cells take the labels of
    the new cut.
    """
    m = get_method(seg.method)
    if seg.tree is None or m.recut is None:
        raise ParameterError(f"method {seg.method!r} has no tree to re-cut; run segment() again instead")
    p = {k: v for k, v in seg.params.items() if k in {q.name for q in m.params}}
    p["threshold"] = next(q for q in m.params if q.name == "threshold").check(threshold)
    labels = m.recut(seg.tree, p)
    if region is not None:
        if not isinstance(region, int) or not 0 <= region < seg.n_regions:
            raise ParameterError(f"region {region!r} does not exist; regions are 0..{seg.n_regions - 1}")
        old = seg.leaf_labels
        # the region's cells, and the noise specks (-1), take the new cut; the specks are isolated,
        # so the noise removal in _finish drops them again
        recut = (old == region) | (old < 0)
        labels = chowliu.canonical_labels(np.where(recut, seg.n_regions + labels, old))
        p["min_region_m2"] = 0.0
    g = build_graph(seg.grid, p)
    return _finish(g, m, p, labels, seg.tree)

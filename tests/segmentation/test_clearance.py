"""Clearance links: bottleneck and peak clearance on a literal door."""

import numpy as np

from segmentation.cellgraph import common_edges, edge_list
from segmentation.clearance import bottlenecks, clearance, peaks
from segmentation.quadtree import decompose


def test_clearance_bottleneck_at_a_door():
    # two 16x16 rooms, a wall at column 16 with a 2-cell door at rows 7..8
    free = np.ones((16, 33), bool)
    free[:, 16] = False
    free[7:9, 16] = True
    qt = decompose(free, finest=1)
    adj = common_edges(qt, 0.05)
    i, j = edge_list(adj)
    d = clearance(free, 0.05, finest=qt.finest)
    b = bottlenecks(qt, d, i, j)
    crossing = (qt.leaves.col[i] < 16) & (qt.leaves.col[j] + qt.leaves.size[j] > 16) | (
        (qt.leaves.col[j] < 16) & (qt.leaves.col[i] + qt.leaves.size[i] > 16)
    )
    door_links = b[crossing]
    assert door_links.max() <= 0.05 * 1.5  # nowhere wider than the 2-cell door
    assert peaks(qt, d).max() >= 0.05 * 7

"""Label rasters: leaves painted exactly, free cells of mixed nodes filled through free space only."""

import numpy as np
import pytest

from segmentation.quadtree import decompose
from segmentation.raster import fill_free, paint_leaves


def test_fill_does_not_leak_through_a_thin_wall():
    free = np.ones((6, 9), bool)
    free[:, 4] = False  # a one-cell wall
    labels = np.zeros((6, 9), np.int32)
    labels[0, 0] = 1  # left room seeded at one corner
    labels[5, 8] = 2  # right room
    out = fill_free(labels, free, max_steps=20)
    assert (out[:, :4] == 1).all() and (out[:, 5:] == 2).all() and (out[:, 4] == 0).all()


def test_fill_stops_after_max_steps_and_ties_go_to_the_larger_label():
    free = np.ones((1, 7), bool)
    labels = np.array([[1, 0, 0, 0, 0, 0, 3]], np.int32)
    assert fill_free(labels, free, max_steps=1).tolist() == [[1, 1, 0, 0, 0, 3, 3]]
    assert fill_free(labels, free, max_steps=9).tolist() == [[1, 1, 1, 3, 3, 3, 3]]  # centre: a tie, 3 wins


@pytest.mark.parametrize("seed", range(4))
def test_tiles_give_the_same_result_as_one_pass(seed):
    rng = np.random.default_rng(seed)
    free = rng.random((150, 170)) > 0.25
    labels = np.where(rng.random(free.shape) > 0.97, rng.integers(1, 9, free.shape), 0).astype(np.int32)
    labels[~free] = 0
    whole = fill_free(labels, free, max_steps=12, tile=1024)
    for tile in (7, 16, 64):
        assert np.array_equal(fill_free(labels, free, max_steps=12, tile=tile), whole)


def test_paint_leaves_repeats_every_node_exactly():
    free = np.ones((10, 13), bool)
    free[3, 3] = False
    qt = decompose(free, finest=2)
    labels = np.arange(len(qt.leaves))
    raster = paint_leaves(qt, labels, free.shape)
    for k, (r, c, s) in enumerate(zip(qt.leaves.row, qt.leaves.col, qt.leaves.size, strict=True)):
        assert (raster[r : r + s, c : c + s] == k + 1).all()
    assert (raster > 0).sum() == int((qt.leaves.size**2).sum())

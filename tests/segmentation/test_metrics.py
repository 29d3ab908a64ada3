"""The benchmark metric (Bormann et al. 2016) on literal arrays."""

import numpy as np
import pytest

from segmentation.metrics import changed_fraction, gt_rooms, score


def test_score_worked_example():
    rooms = np.zeros((20, 40), int)
    rooms[:, :20] = 1
    rooms[:, 20:] = 2
    half = np.zeros((20, 40), int)
    half[:, :30] = 1  # one segment over room 1 and half of room 2
    half[:, 30:] = 2
    s = score(rooms, half, min_pixels=0)
    assert s.precision == pytest.approx(100 * (400 / 600 + 200 / 200) / 2)
    assert s.recall == pytest.approx(100 * (400 / 400 + 200 / 400) / 2)


def test_small_rooms_and_segments_are_dropped():
    rooms = np.zeros((30, 30), int)
    rooms[:20, :] = 1
    rooms[25:, :5] = 2  # 25 pixels: dropped at min_pixels=100
    labels = np.zeros((30, 30), int)
    labels[:20, :] = 7
    labels[0, 0] = 9  # a one-pixel segment: dropped
    s = score(rooms, labels)
    assert (s.n_rooms, s.n_segments) == (1, 1)
    assert s.recall == pytest.approx(100 * 599 / 600)


def test_gt_rooms_are_8_connected():
    free = np.zeros((30, 30), bool)
    free[:12, :12] = True
    free[12:24, 12:24] = True  # touches the first block only at a corner
    assert gt_rooms(free).max() == 1


def test_changed_fraction():
    a = np.zeros((10, 10), int)
    a[:, :5], a[:, 5:] = 1, 2
    b = a.copy()
    b[:, 4] = 2  # one column moves to the other region
    assert changed_fraction(a, b) == pytest.approx(0.1)
    assert changed_fraction(a, np.where(a > 0, 3 - a, 0)) == 0.0  # renumbering is no change

"""Cell graph (eq. 1), mutual information (eqs. 2-7) and clearance links, on literal inputs."""

import numpy as np
import pytest
import scipy.sparse as sp

from segmentation import ParameterError
from segmentation.cellgraph import common_edges, edge_list
from segmentation.clearance import bottlenecks, clearance, peaks
from segmentation.mi import conditional_entropy, corner_contacts, mutual_information
from segmentation.quadtree import decompose


def test_common_edges_of_a_big_cell_and_small_ones():
    free = np.ones((4, 4), bool)
    free[3, 3] = False  # top-right corner blocked: bottom-left 2x2 leaf, others 1x1
    qt = decompose(free)
    adj = common_edges(qt, 0.5)
    big = 0  # (0, 0, 2) sorts first
    assert (int(qt.leaves.size[big])) == 2
    # the 2x2 leaf touches two 1x1 leaves above (2 * 0.5 m) and two to the right
    assert adj[[big], :].sum() == pytest.approx(4 * 0.5)
    assert (adj != adj.T).nnz == 0 and adj.diagonal().sum() == 0


def test_corner_contacts_are_not_edges():
    free = np.zeros((2, 2), bool)
    free[0, 0] = free[1, 1] = True
    qt = decompose(free)
    assert common_edges(qt, 1.0).nnz == 0
    assert corner_contacts(qt, 1.0).nnz == 2


def test_entropy_in_bits():
    adj = sp.csr_array(np.array([[0, 1, 3], [1, 0, 0], [3, 0, 0]], float))
    h = conditional_entropy(adj)
    p = np.array([0.25, 0.75])
    assert h[0] == pytest.approx(-(p * np.log2(p)).sum())
    assert h[1] == 0.0


PLUS = sp.csr_array(np.array([[0, 1, 1, 1], [1, 0, 1, 1], [1, 1, 0, 0], [1, 1, 0, 0]], float))


@pytest.mark.parametrize(
    ("kwargs", "expected"),
    [
        # (0,1): supporters 2 and 3 -> H(N|0,1) = 1, H(N|0) = H(N|1) = log2 3
        ({}, [np.log2(3) - 1, (np.log2(3) + 1) / 2]),
        ({"symmetry": "min"}, [np.log2(3) - 1, 1.0]),  # (0,2): I(0,2)=log2 3, I(2,0)=1
        ({"symmetry": "max"}, [np.log2(3) - 1, np.log2(3)]),
    ],
)
def test_mi_worked_example(kwargs, expected):
    w = mutual_information(PLUS, np.array([0, 0]), np.array([1, 2]), **kwargs)
    assert w == pytest.approx(expected)


def test_mi_empty_support_rules():
    # two cells alone: no common neighbour
    adj = sp.csr_array(np.array([[0, 1], [1, 0]], float))
    i, j = np.array([0]), np.array([1])
    assert mutual_information(adj, i, j, empty="zero_entropy")[0] == 0.0  # H(N|x) = 0 for one neighbour
    three = sp.csr_array(np.array([[0, 1, 1], [1, 0, 0], [1, 0, 0]], float))
    assert mutual_information(three, np.array([0]), np.array([1]), empty="zero_entropy")[0] == pytest.approx(
        0.5
    )
    assert mutual_information(three, np.array([0]), np.array([1]), empty="zero_mi")[0] == 0.0
    # self support: x and y support the pair with weight l(x,y)^2 each -> H(N|x,y) = 1,
    # so I(0,1) = 1 - 1 and I(1,0) = 0 - 1: the mean is -0.5 (MI can go negative under this rule)
    assert mutual_information(three, np.array([0]), np.array([1]), support="self")[0] == pytest.approx(-0.5)


@pytest.mark.parametrize("name", ["support", "empty", "symmetry"])
def test_mi_unknown_rule(name):
    with pytest.raises(ParameterError, match=f"unknown {name} rule 'bogus'"):
        mutual_information(PLUS, np.array([0]), np.array([1]), **{name: "bogus"})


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

"""Map-version benchmark: simulated new scans of every map, registered and given the old names.

Run from the repository root::

    python -m service.versions_bench [IPA_DIR] [--cases N] [--seed S]

For every sample map and every plain benchmark map of ``IPA_DIR`` (default
``../shared/datasets/ipa``; read there, never copied), each case simulates a new scan
(:func:`simulate_scan`): new clutter drawn into the old map, the map turned by 0-180
degrees and shifted, its resolution changed in some cases, cropped to 80 % of its
extent on each side, noise specks added and the occupancy re-thresholded as map_server
does. Both versions are segmented with the default method; every old region is named;
the scan is registered and the names carried over. Per case and in a summary it prints:

* ``named``: the share of the new scan's free cells on a named old room (placed by the
  true transform) whose new region carries that room's name (target >= 95 %);
* ``err px`` / ``err deg``: the transform error, the largest displacement over the scan's
  free cells in current-map cells, and the rotation error (targets < 2 px, < 0.5 deg);
* the fit, the kept / moved / dropped / new counts, the time to register and carry over;
* that every scan of one map is refused against every other map (a different floor);
* the time of a full version (segment, register, carry over) on a 2000 x 2000 map.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from segmentation import FREE, OCCUPIED, UNKNOWN, OccupancyGrid, RegistrationError, load_map, segment
from segmentation.registration import register

from .benchmark import find_maps, load_benchmark_image

__all__ = ["Scan", "simulate_scan", "main"]

SAMPLES = Path(__file__).resolve().parent / "samples"
DEFAULT_IPA = Path("../shared/datasets/ipa")
FREE_THRESH, OCCUPIED_THRESH = 0.196, 0.65  # map_server's trinary thresholds
CROP = 0.8


@dataclass(frozen=True, eq=False)
class Scan:
    """A simulated new scan and the truth: ``truth`` maps its grid cells to the old grid's cells."""

    grid: OccupancyGrid
    truth: NDArray[np.float64]
    rotation_deg: float
    scale: float


def _rotation(deg: float) -> NDArray[np.float64]:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s], [s, c]])


def _add_clutter(occ: NDArray[np.float32], free: NDArray[np.bool_], resolution: float, rng: np.random.Generator) -> None:
    """Boxes of 0.2-0.6 m, one per 25 m2 of free space, each 0.3 m clear of walls."""
    n = max(3, int(free.sum() * resolution**2 / 25.0))
    margin = max(1, round(0.3 / resolution))
    rows, cols = np.nonzero(free)
    placed = 0
    for _ in range(50 * n):
        if placed == n or not len(rows):
            break
        w, h = (max(1, round(v / resolution)) for v in rng.uniform(0.2, 0.6, size=2))
        k = int(rng.integers(len(rows)))
        r, c = int(rows[k]), int(cols[k])
        box = free[r - margin : r + h + margin, c - margin : c + w + margin]
        if r >= margin and c >= margin and box.shape == (h + 2 * margin, w + 2 * margin) and box.all():
            occ[r : r + h, c : c + w] = 1.0
            placed += 1


def simulate_scan(
    old: OccupancyGrid, *, rotation_deg: float, scale: float = 1.0, crop: float = CROP, rng: np.random.Generator
) -> Scan:
    """A new scan of the floor of ``old``, in a frame of its own.

    Parameters
    ----------
    old : OccupancyGrid
        The current map.
    rotation_deg : float, keyword-only
        Counter-clockwise rotation of the scan's frame onto the old one, degrees.
    scale : float, keyword-only
        New resolution / old resolution.
    crop : float, keyword-only
        Share of the map's extent kept along each side of the scan's grid.
    rng : numpy.random.Generator, keyword-only
        Clutter, crop offset, sub-cell shift, origin and noise.

    Returns
    -------
    Scan
    """
    occ = np.where(old.cells == UNKNOWN, 0.5, np.clip(old.cells, 0, 100) / 100.0).astype(np.float32)
    known = (old.cells != UNKNOWN).astype(np.float32)
    _add_clutter(occ, old.free, old.resolution, rng)
    rows, cols = np.nonzero(known)
    corners = np.array([[cols.min(), rows.min()], [cols.max() + 1, rows.min()],
                        [cols.min(), rows.max() + 1], [cols.max() + 1, rows.max() + 1]], np.float64)
    linear = _rotation(rotation_deg) * scale  # new cells -> old cells
    in_new = corners @ np.linalg.inv(linear).T
    lo, hi = in_new.min(axis=0), in_new.max(axis=0)
    size = crop * (hi - lo)
    start = lo + rng.uniform(0.0, 1.0, 2) * (hi - lo - size)
    truth = np.column_stack([linear, linear @ start])
    shape = (math.ceil(size[1]), math.ceil(size[0]))
    if scale > 1.0:  # a coarser scan averages the cells it covers
        occ = cv2.GaussianBlur(occ, (0, 0), 0.5 * scale)
    m = truth.copy()
    m[:, 2] = m[:, :2] @ (0.5, 0.5) + m[:, 2] - 0.5  # OpenCV puts cell centres at integers
    flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    new_occ = cv2.warpAffine(occ, m, (shape[1], shape[0]), flags=flags, borderValue=0.5)
    new_known = cv2.warpAffine(known, m, (shape[1], shape[0]), flags=flags, borderValue=0.0) > 0.5
    new_occ = new_occ + rng.normal(0.0, 0.05, new_occ.shape).astype(np.float32)
    free = new_known & (new_occ <= FREE_THRESH)
    new_occ[free & (rng.random(free.shape) < 0.002)] = 1.0  # false hits
    new_known &= ~(free & (rng.random(free.shape) < 0.001))  # unknown specks
    cells = np.full(shape, UNKNOWN, np.int8)
    cells[new_known & (new_occ <= FREE_THRESH)] = FREE
    cells[new_known & (new_occ >= OCCUPIED_THRESH)] = OCCUPIED
    origin = (float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20)), 0.0)
    grid = OccupancyGrid(cells, old.resolution * scale, origin)
    return Scan(grid, truth, rotation_deg, scale)

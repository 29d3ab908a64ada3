"""ROS map_server's pixel-to-occupancy rules, applied through a lookup table.

The rules (nav2_map_server ``map_io.cpp``, Humble), for an image of ``C`` colour
channels (1 gray, 3 RGB) with samples ``0..maxval`` (255, 65535 or a PGM ``maxval``):

* ``shade = (sum of the samples averaged / n) / maxval``, the samples averaged being
  the colour channels (a gray pixel counts as three equal ones); in ``trinary`` mode
  only, an image with an alpha channel averages its opacity in as one more channel
  (nav2 keeps this for ROS 1 compatibility), so an opaque gray+alpha pixel ``g`` has
  ``shade = (3 g + maxval) / 4 / maxval``. The sum is an exact integer, so ``shade``
  depends on it alone.
* ``occ = 1 - shade``, or ``occ = shade`` when ``negate`` is set.
* ``trinary``: ``occ > occupied_thresh`` -> OCCUPIED (100); ``occ < free_thresh`` ->
  FREE (0); otherwise UNKNOWN (-1).
* ``scale``: a pixel that is not fully opaque -> UNKNOWN; then as trinary for the two
  thresholds, and in between ``rint(100 (occ - free_thresh) / (occupied_thresh -
  free_thresh))``.
* ``raw``: ``value = rint(255 shade)`` (``negate`` ignored); 0..100 kept, anything
  else UNKNOWN.

Occupancy is thus a function of one integer per pixel (the sum, at most
``4 * 65535``): it is computed once per possible sum (:func:`occupancy_lut`) and
looked up, one pass over the image.

map_saver's trinary images
    nav2's map_saver writes a trinary map as gray 0 (occupied), 205 (unknown) and
    254 (free), with ``free_thresh: 0.25`` by default, under which the literal rules
    read 205 as free (``occ = 0.196``); an opaque gray+alpha copy of such an image
    reads 205 as free even at the default thresholds (``occ = 0.147``). An 8-bit,
    gray, opaque image holding only those three values is taken for what it is: its
    205 stays unknown whatever the thresholds, with a warning whenever the literal
    rules would have read it otherwise (unless ``literal`` is set).
"""

from __future__ import annotations

import enum

import numpy as np
from numpy.typing import NDArray

from .grid import FREE, OCCUPIED, UNKNOWN
from .images import ImageSamples

__all__ = ["MapMode", "MAP_SAVER_TRINARY", "occupancy_lut", "apply_rules"]

MAP_SAVER_TRINARY = {"occupied": 0, "unknown": 205, "free": 254}  # the gray values map_saver writes


class MapMode(enum.Enum):
    """How pixel values become occupancy (map_server's ``mode``)."""

    TRINARY = "trinary"
    SCALE = "scale"
    RAW = "raw"


def occupancy_lut(
    *, mode: MapMode, negate: bool, occupied_thresh: float, free_thresh: float, maxval: int, n: int
) -> NDArray[np.int8]:
    """Occupancy of every sample sum ``0..n * maxval`` of ``n`` averaged channels (module docstring).

    Parameters
    ----------
    mode : MapMode, keyword-only
    negate : bool, keyword-only
        Ignored in ``raw`` mode, as by map_server.
    occupied_thresh, free_thresh : float, keyword-only
        Occupancy thresholds in [0, 1].
    maxval : int, keyword-only
        Sample value of white (and of full opacity).
    n : int, keyword-only
        Number of channels summed into one index (1 gray, 3 RGB, 4 with opacity).

    Returns
    -------
    ndarray of int8, shape (n * maxval + 1,)

    Examples
    --------
    >>> occupancy_lut(mode=MapMode.TRINARY, negate=False, occupied_thresh=0.65, free_thresh=0.196,
    ...               maxval=255, n=1)[[0, 205, 254, 255]].tolist()
    [100, -1, 0, 0]
    """
    shade = (np.arange(n * maxval + 1, dtype=np.float64) / n) / maxval
    out = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if mode is MapMode.RAW:
        value = np.rint(shade * 255.0)
        ok = (value >= 0) & (value <= 100)
        out[ok] = value[ok].astype(np.int8)
        return out
    occ = shade if negate else 1.0 - shade
    occupied = occ > occupied_thresh
    free = occ < free_thresh
    out[occupied] = OCCUPIED
    out[free] = FREE
    span = occupied_thresh - free_thresh
    if mode is MapMode.SCALE and span > 0:
        between = ~occupied & ~free
        out[between] = np.rint((occ[between] - free_thresh) / span * 100.0).astype(np.int8)
    return out


def _look_up(lut: NDArray[np.int8], index: NDArray[np.unsignedinteger]) -> NDArray[np.int8]:
    if index.dtype == np.uint8 and lut.size == 256:
        import cv2  # OpenCV's LUT is several times faster than numpy's take on 8-bit images

        return np.asarray(cv2.LUT(index, lut.view(np.uint8))).view(np.int8)
    return lut[index]


def _sum_index(samples: ImageSamples, *, with_alpha: bool) -> tuple[NDArray[np.unsignedinteger], int]:
    """The per-pixel sum of the averaged samples, and how many samples it sums."""
    px = samples.pixels
    if px.ndim == 2:
        return px, 1
    colour = px.shape[2] - samples.has_alpha
    if colour == 1:  # gray (+ alpha): the gray sample stands for three equal colour channels
        if not with_alpha:
            return np.ascontiguousarray(px[:, :, 0]), 1
        total = px[:, :, 0].astype(np.uint32) * 3
        total += px[:, :, 1]
        return total, 4
    wide = np.uint16 if samples.maxval <= 255 else np.uint32
    total = px[:, :, 0].astype(wide)
    for k in range(1, colour + with_alpha):
        total += px[:, :, k]
    return total, colour + with_alpha


def _opaque(samples: ImageSamples) -> bool:
    return not samples.has_alpha or bool(samples.pixels[:, :, -1].min() == samples.maxval)


def _map_saver_gray(samples: ImageSamples) -> tuple[NDArray[np.uint8], int] | None:
    """The gray channel and its count of 205 pixels, if ``samples`` is a map_saver trinary image."""
    if samples.maxval != 255 or samples.pixels.dtype != np.uint8 or not _opaque(samples):
        return None
    px = samples.pixels
    gray = px if px.ndim == 2 else np.ascontiguousarray(px[:, :, 0])
    kind = np.full(256, 2, dtype=np.int8)  # 0: occupied or free, 1: unknown, 2: no map_saver value
    kind[[MAP_SAVER_TRINARY["occupied"], MAP_SAVER_TRINARY["free"]]] = 0
    kind[MAP_SAVER_TRINARY["unknown"]] = 1
    kinds = _look_up(kind, gray)
    if kinds.max() != 1:
        return None
    if px.ndim == 3:
        colour = px.shape[2] - samples.has_alpha
        if any(not np.array_equal(px[:, :, 0], px[:, :, k]) for k in range(1, colour)):
            return None
    return gray, int(np.count_nonzero(kinds))


def _describe(value: int) -> str:
    return {OCCUPIED: "occupied", FREE: "free", UNKNOWN: "unknown"}.get(value, f"occupancy {value}")


def apply_rules(
    samples: ImageSamples,
    *,
    mode: MapMode,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
    literal: bool = False,
) -> tuple[NDArray[np.int8], tuple[str, ...]]:
    """Occupancy of every pixel of ``samples`` by the map_server rules (module docstring).

    Parameters
    ----------
    samples : ImageSamples
    mode, negate, occupied_thresh, free_thresh : keyword-only
        As for :func:`occupancy_lut`.
    literal : bool, keyword-only
        Apply the thresholds literally even to a map_saver trinary image.

    Returns
    -------
    occupancy : ndarray of int8, shape (height, width)
        **Image** row order (row 0 at the top).
    warnings : tuple of str
        Set when a map_saver trinary image's 205 gray was kept unknown against the
        literal rules.
    """
    with_alpha = mode is MapMode.TRINARY and samples.has_alpha
    index, n = _sum_index(samples, with_alpha=with_alpha)
    lut = occupancy_lut(mode=mode, negate=negate, occupied_thresh=occupied_thresh, free_thresh=free_thresh,
                        maxval=samples.maxval, n=n)
    if mode is MapMode.TRINARY and not literal:
        unknown = MAP_SAVER_TRINARY["unknown"]
        # the sum a 205 pixel has in this image: 205, 3 x 205, or 3 x 205 + 255 with opacity
        literal_value = int(lut[unknown * (1 if n == 1 else 3) + (samples.maxval if n == 4 else 0)])
        trinary = _map_saver_gray(samples) if literal_value != UNKNOWN and samples.maxval == 255 else None
        if trinary is not None:
            gray, count = trinary
            per_gray = lut[np.arange(256) * (1 if n == 1 else 3) + (255 if n == 4 else 0)]
            per_gray[unknown] = UNKNOWN
            opacity = ", opacity averaged in" if n == 4 else ""
            warning = (
                f"the map image holds only map_saver's trinary gray values "
                f"{sorted(MAP_SAVER_TRINARY.values())}: its {count} pixels of gray {unknown} are read as "
                f"unknown, where the literal map_server rules (free_thresh {free_thresh:g}, occupied_thresh "
                f"{occupied_thresh:g}, negate {int(negate)}{opacity}) would read them as "
                f"{_describe(literal_value)}; set literal_thresholds to apply the rules literally"
            )
            return _look_up(per_gray, gray), (warning,)
    out = _look_up(lut, index)
    if mode is MapMode.SCALE and samples.has_alpha:
        out = np.where(samples.pixels[:, :, -1] < samples.maxval, np.int8(UNKNOWN), out)
    return out, ()

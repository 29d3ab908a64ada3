"""Map loaders: ROS map_server / nav2 YAML + image, bare images, nav_msgs/OccupancyGrid JSON.

Every loader returns an :class:`~segmentation.grid.OccupancyGrid` with row 0 at the
bottom (the image is flipped once, here).

Pixel-to-occupancy rules (nav2_map_server ``map_io.cpp``, Humble), for an image of
``C`` colour channels (1 for gray, 3 for RGB) with values scaled to ``[0, 1]`` by the
image's maximum (255, 65535, or the PGM ``maxval``):

* ``shade`` = mean of the colour channels. In ``trinary`` mode only, an image with an
  alpha channel averages its *opacity* in as one more channel (nav2 keeps this for
  ROS 1 compatibility), so an opaque gray+alpha pixel ``g`` has ``shade = (3 g + 1) / 4``.
* ``occ = 1 - shade``, or ``occ = shade`` when ``negate`` is set.
* ``trinary`` (default): ``occ > occupied_thresh`` -> OCCUPIED (100);
  ``occ < free_thresh`` -> FREE (0); otherwise UNKNOWN (-1).
* ``scale``: a pixel that is not fully opaque -> UNKNOWN; then as trinary for the two
  thresholds, and in between ``rint(100 (occ - free_thresh) / (occupied_thresh -
  free_thresh))``.
* ``raw``: ``value = round(255 shade)`` (``negate`` ignored); 0..100 kept, anything
  else UNKNOWN.
* Image row 0 is the top of the map.

The YAML keys are those of map_server: ``image`` (required, relative to the YAML's
folder), ``resolution`` (required, m/pixel), ``origin`` (required, ``[x, y, yaw]``),
``negate`` (0), ``occupied_thresh`` (0.65), ``free_thresh`` (0.196), ``mode``
(``trinary``). Any other key is an error, so that a misspelt threshold is not
silently replaced by its default.

Pixel counts are checked against ``max_pixels`` from the image header, before the
image is decoded.
"""

from __future__ import annotations

import enum
import json
import math
import re
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml
from numpy.typing import NDArray

from .errors import MapFormatError, MapNotFoundError, MapTooLargeError
from .grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid

__all__ = [
    "MapMode",
    "LoadParameters",
    "DEFAULT_MAX_PIXELS",
    "parse_map_yaml",
    "image_size",
    "decode_image",
    "occupancy_from_image",
    "grid_from_image",
    "grid_from_occupancy_json",
    "load_yaml",
    "load_image",
    "load_occupancy_json",
    "load_map",
]

DEFAULT_MAX_PIXELS = 100_000_000  # 10000 x 10000 cells
_YAML_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
_REQUIRED_YAML_KEYS = ("image", "resolution", "origin")
_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


class MapMode(enum.Enum):
    """How pixel values become occupancy (map_server's ``mode``)."""

    TRINARY = "trinary"
    SCALE = "scale"
    RAW = "raw"


@dataclass(frozen=True)
class LoadParameters:
    """map_server load parameters; the defaults are map_server's."""

    resolution: float = 0.05
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    negate: bool = False
    occupied_thresh: float = 0.65
    free_thresh: float = 0.196
    mode: MapMode = MapMode.TRINARY
    image: str = ""

    def __post_init__(self) -> None:
        _check_resolution(self.resolution)
        for name in ("occupied_thresh", "free_thresh"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0.0 <= v <= 1.0:
                raise MapFormatError(f"{name} must be a number in [0, 1], got {v!r}")
        if self.free_thresh > self.occupied_thresh:
            raise MapFormatError(
                f"free_thresh ({self.free_thresh}) must not exceed occupied_thresh ({self.occupied_thresh})"
            )


def _check_resolution(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MapFormatError(f"resolution must be a number (m/pixel), got {value!r}")
    if not math.isfinite(value) or value <= 0:
        raise MapFormatError(f"resolution must be finite and > 0 m/pixel, got {value!r}")
    return float(value)


def _number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MapFormatError(f"{what} must be a finite number, got {value!r}")
    return float(value)


def parse_map_yaml(text: str | bytes) -> LoadParameters:
    """Parse a map_server / nav2 map YAML document into :class:`LoadParameters`.

    Raises
    ------
    MapFormatError
        Not YAML, not a mapping, a missing or unknown key, or a value of the wrong type.
    """
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise MapFormatError(f"map YAML does not parse: {err}") from err
    except RecursionError as err:
        raise MapFormatError("map YAML is nested too deeply; a map YAML is a flat mapping") from err
    if not isinstance(doc, dict):
        raise MapFormatError(
            f"map YAML must be a mapping of keys {list(_YAML_KEYS)}, got {type(doc).__name__}"
        )
    missing = [k for k in _REQUIRED_YAML_KEYS if k not in doc]
    if missing:
        raise MapFormatError(
            f"map YAML is missing required key(s) {missing}; required: {list(_REQUIRED_YAML_KEYS)}"
        )
    extra = sorted(str(k) for k in doc if k not in _YAML_KEYS)
    if extra:
        raise MapFormatError(f"map YAML has unknown key(s) {extra}; accepted keys: {list(_YAML_KEYS)}")
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise MapFormatError(f"'image' must be a file name, got {image!r}")
    origin = doc["origin"]
    if not isinstance(origin, list | tuple) or len(origin) != 3:
        raise MapFormatError(f"'origin' must be a list [x, y, yaw], got {origin!r}")
    ox, oy, yaw = (_number(v, "origin value") for v in origin)
    negate = doc.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float):
        raise MapFormatError(f"'negate' must be 0 or 1, got {negate!r}")
    mode_name = doc.get("mode", "trinary")
    try:
        mode = MapMode(mode_name)
    except ValueError as err:
        known = [m.value for m in MapMode]
        raise MapFormatError(f"unknown mode {mode_name!r}; known modes: {known}") from err
    return LoadParameters(
        resolution=_check_resolution(doc["resolution"]),
        origin=(ox, oy, yaw),
        negate=bool(negate),
        occupied_thresh=_number(doc.get("occupied_thresh", 0.65), "occupied_thresh"),
        free_thresh=_number(doc.get("free_thresh", 0.196), "free_thresh"),
        mode=mode,
        image=image,
    )


_PNM_TOKEN = re.compile(rb"(?:\s+|#[^\n]*(?:\n|\Z))*([0-9]+)")  # whitespace and comments, then a number


def _pnm_header(data: bytes) -> tuple[str, int, int, int, int]:
    """(magic, width, height, maxval, header length) of a PGM/PPM file."""
    tokens: list[bytes] = []
    pos = 2
    magic = data[:2].decode("ascii")
    need = 2 if magic in ("P1", "P4") else 3
    while len(tokens) < need:
        m = _PNM_TOKEN.match(data, pos)
        if m is None:
            raise MapFormatError(f"truncated or corrupt {magic} header")
        tokens.append(m.group(1))
        pos = m.end()
    if pos >= len(data) or not data[pos : pos + 1].isspace():
        raise MapFormatError(f"corrupt {magic} header: no whitespace after the header")
    w, h = int(tokens[0]), int(tokens[1])
    maxval = int(tokens[2]) if need == 3 else 1
    if not 0 < maxval < 65536:
        raise MapFormatError(f"PGM/PPM maxval must be 1..65535, got {maxval}")
    return magic, w, h, maxval, pos + 1


def image_size(data: bytes) -> tuple[int, int]:
    """``(width, height)`` from a PNG or PGM/PPM header, without decoding the pixels.

    Raises
    ------
    MapFormatError
        The bytes are neither PNG nor PGM/PPM, or the header is truncated.
    """
    if data[:8] == _PNG_MAGIC:
        if len(data) < 24 or data[12:16] != b"IHDR":
            raise MapFormatError("truncated PNG: no IHDR header")
        w, h = struct.unpack(">II", data[16:24])
        return int(w), int(h)
    if data[:1] == b"P" and data[1:2] in b"123456" and len(data) >= 2:
        _, w, h, _, _ = _pnm_header(data)
        return w, h
    raise MapFormatError(
        "image is neither PNG nor PGM/PPM (accepted: PNG gray/gray+alpha/RGB/RGBA, PGM, PPM)"
    )


def _decode_pnm(data: bytes) -> tuple[NDArray[np.float64], int]:
    magic, w, h, maxval, start = _pnm_header(data)
    channels = 3 if magic in ("P3", "P6") else 1
    n = w * h * channels
    if magic in ("P5", "P6"):
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        body = data[start : start + n * dtype.itemsize]
        if len(body) < n * dtype.itemsize:
            raise MapFormatError(f"truncated {magic} image: {len(body)} of {n * dtype.itemsize} pixel bytes")
        values = np.frombuffer(body, dtype=dtype).astype(np.float64)
    elif magic in ("P2", "P3"):
        try:
            values = np.array(data[start:].split()[:n], dtype=np.float64)
        except ValueError as err:
            raise MapFormatError(f"corrupt {magic} image: non-numeric pixel value") from err
        if values.size < n:
            raise MapFormatError(f"truncated {magic} image: {values.size} of {n} pixel values")
    else:
        raise MapFormatError(f"bitmap PBM ({magic}) maps are not supported; use PGM (P2/P5) or PNG")
    if values.size and values.max() > maxval:
        raise MapFormatError(f"{magic} image has pixel values above its maxval {maxval}")
    return values.reshape(h, w, channels) / maxval, 0


def decode_image(data: bytes, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> tuple[NDArray[np.float64], bool]:
    """Decode a PNG or PGM/PPM map image into values in ``[0, 1]``.

    Returns
    -------
    channels : ndarray of float64, shape (height, width, C)
        The colour channels (C = 1 or 3) followed by the opacity channel if the
        image has one; image row 0 is the top.
    has_alpha : bool
        Whether the last channel is opacity.
    """
    w, h = image_size(data)
    if w <= 0 or h <= 0:
        raise MapFormatError(f"image has no pixels ({w}x{h})")
    if w * h > max_pixels:
        raise MapTooLargeError(
            f"image of {w}x{h} = {w * h} pixels exceeds the maximum of {max_pixels} pixels"
        )
    if data[:1] == b"P":
        values, _ = _decode_pnm(data)
        return values, False
    buf = np.frombuffer(data, dtype=np.uint8)
    try:
        img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    except cv2.error as err:
        raise MapFormatError(f"PNG does not decode: {err}") from err
    if img is None:
        raise MapFormatError("PNG does not decode (truncated or corrupt data)")
    scale = 65535.0 if img.dtype == np.uint16 else 255.0
    if img.ndim == 2:
        return (img.astype(np.float64) / scale)[:, :, None], False
    n = img.shape[2]
    if n == 2:  # gray + alpha (cv2 usually expands it, but be safe)
        return img.astype(np.float64) / scale, True
    if n == 3:
        return img[:, :, ::-1].astype(np.float64) / scale, False
    if n == 4:
        rgba = img[:, :, [2, 1, 0, 3]].astype(np.float64) / scale
        return rgba, True
    raise MapFormatError(f"image has {n} channels; accepted: gray, gray+alpha, RGB, RGBA")


def occupancy_from_image(
    channels: NDArray[np.float64], has_alpha: bool, params: LoadParameters
) -> NDArray[np.int8]:
    """Apply the map_server pixel rules (module docstring) to decoded channels.

    Returns int8 occupancy of shape (height, width) with **image** row order (row 0 top).
    """
    colour = channels[:, :, :-1] if has_alpha else channels
    opacity = channels[:, :, -1] if has_alpha else None
    if params.mode is MapMode.TRINARY and opacity is not None:
        n_colour = 3  # nav2 averages alpha with R, G, B (gray is expanded to three channels)
        shade = (colour.mean(axis=2) * n_colour + opacity) / (n_colour + 1)
    else:
        shade = colour.mean(axis=2)
    out = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if params.mode is MapMode.RAW:
        value = np.rint(shade * 255.0)
        ok = (value >= 0) & (value <= 100)
        out[ok] = value[ok].astype(np.int8)
        return out
    occ = shade if params.negate else 1.0 - shade
    occupied = occ > params.occupied_thresh
    free = occ < params.free_thresh
    out[occupied] = OCCUPIED
    out[free] = FREE
    if params.mode is MapMode.SCALE:
        between = ~occupied & ~free
        span = params.occupied_thresh - params.free_thresh
        if span > 0:
            out[between] = np.rint((occ[between] - params.free_thresh) / span * 100.0).astype(np.int8)
        if opacity is not None:
            out[opacity < 1.0] = UNKNOWN
    return out


def grid_from_image(
    data: bytes, params: LoadParameters | None = None, *, max_pixels: int = DEFAULT_MAX_PIXELS
) -> OccupancyGrid:
    """An :class:`OccupancyGrid` from PNG/PGM bytes and map_server load parameters.

    Examples
    --------
    >>> pgm = b"P5 2 1 255\\n" + bytes([255, 0])
    >>> grid_from_image(pgm).cells.tolist()
    [[0, 100]]
    """
    params = params or LoadParameters()
    channels, has_alpha = decode_image(data, max_pixels=max_pixels)
    occ = occupancy_from_image(channels, has_alpha, params)
    return OccupancyGrid(occ[::-1], params.resolution, params.origin)


def _yaw_from_quaternion(q: Mapping[str, Any]) -> float:
    x, y, z, w = (_number(q.get(k, 1.0 if k == "w" else 0.0), f"orientation.{k}") for k in "xyzw")
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if norm == 0:
        raise MapFormatError("origin.orientation is a zero quaternion")
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _get(obj: Any, key: str, where: str) -> Any:
    if not isinstance(obj, Mapping):
        raise MapFormatError(f"{where} must be an object, got {type(obj).__name__}")
    if key not in obj:
        raise MapFormatError(
            f"OccupancyGrid JSON is missing '{where}.{key}'" if where else f"missing '{key}'"
        )
    return obj[key]


def grid_from_occupancy_json(doc: Any, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> OccupancyGrid:
    """An :class:`OccupancyGrid` from a decoded nav_msgs/OccupancyGrid JSON document.

    ``{"info": {"resolution", "width", "height", "origin": {"position": {x, y, z},
    "orientation": {x, y, z, w}}}, "data": [...]}`` with -1 unknown and 0..100,
    row-major from cell (0, 0) (the bottom row first); yaw from the quaternion.
    """
    if not isinstance(doc, Mapping):
        raise MapFormatError(
            f"OccupancyGrid JSON must be an object with 'info' and 'data', got {type(doc).__name__}"
        )
    info = _get(doc, "info", "")
    res = _check_resolution(_get(info, "resolution", "info"))
    dims = []
    for key in ("width", "height"):
        v = _get(info, key, "info")
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise MapFormatError(f"info.{key} must be a non-negative integer, got {v!r}")
        dims.append(v)
    width, height = dims
    if width * height > max_pixels:
        raise MapTooLargeError(
            f"grid of {width}x{height} = {width * height} cells exceeds the maximum of {max_pixels} cells"
        )
    origin = info.get("origin", {})
    if not isinstance(origin, Mapping):
        raise MapFormatError(f"info.origin must be an object, got {type(origin).__name__}")
    pos = origin.get("position", {})
    if not isinstance(pos, Mapping):
        raise MapFormatError("info.origin.position must be an object {x, y, z}")
    quat = origin.get("orientation", {})
    if not isinstance(quat, Mapping):
        raise MapFormatError("info.origin.orientation must be an object {x, y, z, w}")
    ox = _number(pos.get("x", 0.0), "origin.position.x")
    oy = _number(pos.get("y", 0.0), "origin.position.y")
    data = _get(doc, "data", "")
    if not isinstance(data, Sequence) or isinstance(data, str | bytes):
        raise MapFormatError(f"'data' must be a list of integers, got {type(data).__name__}")
    if len(data) != width * height:
        raise MapFormatError(
            f"len(data) = {len(data)} but info.width * info.height = {width} * {height} = {width * height}"
        )
    try:
        arr = np.array(data) if len(data) else np.zeros(0, np.int64)
    except (TypeError, ValueError, OverflowError) as err:
        raise MapFormatError("'data' must be a flat list of integers -1..100") from err
    if arr.ndim != 1 or arr.dtype.kind not in "iu" or any(v is True or v is False for v in data):
        raise MapFormatError(
            "'data' must be a flat list of integers -1..100 (no floats, booleans, strings or nested lists)"
        )
    if arr.size and (arr.min() < -1 or arr.max() > 100):
        raise MapFormatError(
            f"'data' values must lie in -1..100 (-1 unknown), got {int(arr.min())}..{int(arr.max())}"
        )
    if height == 0 or width == 0:
        raise MapFormatError(f"grid has no cells ({width}x{height})")
    return OccupancyGrid(
        arr.astype(np.int8).reshape(height, width), res, (ox, oy, _yaw_from_quaternion(quat))
    )


def _read(path: Path, what: str) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError as err:
        raise MapNotFoundError(f"{what} not found: {path}") from err
    except IsADirectoryError as err:
        raise MapNotFoundError(f"{what} is a directory, not a file: {path}") from err
    except OSError as err:
        raise MapNotFoundError(f"{what} cannot be read: {path}: {err.strerror}") from err


def load_yaml(path: str | Path, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> OccupancyGrid:
    """Load a ROS map_server / nav2 map (YAML + PGM/PNG) from disk."""
    path = Path(path)
    params = parse_map_yaml(_read(path, "map YAML"))
    image_path = Path(params.image)
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    return grid_from_image(_read(image_path, "map image"), params, max_pixels=max_pixels)


def load_image(
    path: str | Path, params: LoadParameters | None = None, *, max_pixels: int = DEFAULT_MAX_PIXELS
) -> OccupancyGrid:
    """Load a bare PNG/PGM map; resolution, origin and thresholds come from ``params``."""
    return grid_from_image(_read(Path(path), "map image"), params, max_pixels=max_pixels)


def load_occupancy_json(path: str | Path, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> OccupancyGrid:
    """Load a nav_msgs/OccupancyGrid serialised as JSON from disk."""
    raw = _read(Path(path), "OccupancyGrid JSON")
    try:
        doc = json.loads(raw)
    except (ValueError, RecursionError) as err:
        raise MapFormatError(f"OccupancyGrid JSON does not parse: {err}") from err
    return grid_from_occupancy_json(doc, max_pixels=max_pixels)


def load_map(
    path: str | Path, params: LoadParameters | None = None, *, max_pixels: int = DEFAULT_MAX_PIXELS
) -> OccupancyGrid:
    """Load a map by its extension: ``.yaml``/``.yml``, ``.png``/``.pgm``/``.ppm``, ``.json``.

    ``params`` applies to bare images only (a YAML carries its own).
    """
    suffix = Path(path).suffix.lower()
    if suffix in (".yaml", ".yml"):
        return load_yaml(path, max_pixels=max_pixels)
    if suffix in (".png", ".pgm", ".ppm"):
        return load_image(path, params, max_pixels=max_pixels)
    if suffix == ".json":
        return load_occupancy_json(path, max_pixels=max_pixels)
    raise MapFormatError(f"unknown map file type {suffix!r}; accepted: .yaml, .yml, .png, .pgm, .ppm, .json")

"""Byte builders for the corpus: PNG, PGM/PPM, GIF, lying headers of every format, OccupancyGrid JSON.

Hand-written so a case can say exactly what is wrong with its bytes (a header that
claims 100000 x 100000 pixels over a 20-byte IDAT, a CRC off by one, a cut at byte
57) without keeping binary files in the repository. Every builder is deterministic.
"""

from __future__ import annotations

import json
import struct
import zlib
from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "PNG_MAGIC",
    "chunk",
    "png",
    "png_header_only",
    "pgm",
    "ppm",
    "pgm_ascii",
    "gif",
    "header_only",
    "occupancy_json",
    "room",
    "streamed_json_array",
]

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_PNG_COLOR_TYPES = {1: 0, 2: 4, 3: 2, 4: 6}  # channels -> IHDR colour type (gray, gray+alpha, RGB, RGBA)


def chunk(kind: bytes, data: bytes, *, crc_delta: int = 0) -> bytes:
    """A PNG chunk: length, type, data, CRC-32 of type + data (``crc_delta`` corrupts it)."""
    crc = (zlib.crc32(kind + data) + crc_delta) & 0xFFFFFFFF
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def _ihdr(width: int, height: int, bit_depth: int, color_type: int, interlace: int = 0) -> bytes:
    return chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, bit_depth, color_type, 0, 0, interlace))


def png(image: NDArray[Any], *, bit_depth: int = 8, palette: bool = False) -> bytes:
    """A PNG of ``image`` (H x W gray, or H x W x C with C in 1..4), filter 0 on every row.

    ``bit_depth`` 8 or 16 (the array is written as is, big-endian for 16); with
    ``palette`` an 8-bit gray image is written as colour type 3 with a gray palette.
    """
    img = np.asarray(image)
    if img.ndim == 2:
        img = img[:, :, None]
    h, w, c = img.shape
    dtype = np.dtype(">u2") if bit_depth == 16 else np.dtype(np.uint8)
    color_type = 3 if palette else _PNG_COLOR_TYPES[c]
    rows = img.astype(dtype).reshape(h, w * c).tobytes()
    stride = w * c * dtype.itemsize
    raw = b"".join(b"\x00" + rows[i * stride : (i + 1) * stride] for i in range(h))
    extra = chunk(b"PLTE", bytes(v for g in range(256) for v in (g, g, g))) if palette else b""
    return (
        PNG_MAGIC
        + _ihdr(w, h, bit_depth, color_type)
        + extra
        + chunk(b"IDAT", zlib.compress(raw, 9))
        + chunk(b"IEND", b"")
    )


def png_header_only(width: int, height: int, *, idat: bytes | None = None) -> bytes:
    """A well-formed PNG whose IHDR claims ``width x height`` 8-bit gray pixels over a tiny IDAT.

    The decompression-bomb shape: a few dozen bytes that would decode to
    ``width * height`` bytes. A server must refuse it from the header.
    """
    body = zlib.compress(b"\x00" * 64, 9) if idat is None else idat
    return PNG_MAGIC + _ihdr(width, height, 8, 0) + chunk(b"IDAT", body) + chunk(b"IEND", b"")


def pgm(image: NDArray[Any], *, maxval: int = 255, comment: str | None = None) -> bytes:
    """A binary PGM (P5); 16-bit big-endian samples when ``maxval`` > 255."""
    img = np.asarray(image)
    h, w = img.shape
    dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
    head = b"P5\n" + (f"# {comment}\n".encode() if comment else b"") + f"{w} {h}\n{maxval}\n".encode()
    return head + img.astype(dtype).tobytes()


def ppm(image: NDArray[Any]) -> bytes:
    """A binary 8-bit PPM (P6) of an H x W x 3 RGB image."""
    img = np.asarray(image, dtype=np.uint8)
    h, w, _ = img.shape
    return f"P6\n{w} {h}\n255\n".encode() + img.tobytes()


def pgm_ascii(image: NDArray[Any], *, maxval: int = 255) -> bytes:
    """A plain (ASCII) PGM (P2)."""
    img = np.asarray(image)
    h, w = img.shape
    rows = "\n".join(" ".join(str(int(v)) for v in row) for row in img)
    return f"P2\n{w} {h}\n{maxval}\n{rows}\n".encode()


def gif(image: NDArray[Any]) -> bytes:
    """A GIF89a of an 8-bit gray image, exactly: a gray palette (index = value) and LZW that never compresses.

    Each pixel is written as its own 9-bit code and a clear code is sent every 250
    codes, so the code table never grows past 9 bits (the "uncompressed GIF" trick).
    """
    img = np.asarray(image, dtype=np.uint8)
    h, w = img.shape
    clear, end = 256, 257
    codes: list[int] = []
    for i, v in enumerate(img.ravel().tolist()):
        if i % 250 == 0:
            codes.append(clear)
        codes.append(v)
    codes.append(end)
    bits = sum(c << (9 * i) for i, c in enumerate(codes))
    lzw = bits.to_bytes((9 * len(codes) + 7) // 8, "little")
    blocks = b"".join(bytes([len(lzw[i : i + 255])]) + lzw[i : i + 255] for i in range(0, len(lzw), 255))
    screen = struct.pack("<HHBBB", w, h, 0xF7, 0, 0)  # global table of 256 colours, 8 bits each
    palette = bytes(v for g in range(256) for v in (g, g, g))
    frame = b"\x2c" + struct.pack("<HHHHB", 0, 0, w, h, 0)
    return b"GIF89a" + screen + palette + frame + b"\x08" + blocks + b"\x00\x3b"


def header_only(fmt: str, width: int, height: int) -> bytes:
    """A header of image format ``fmt`` claiming ``width x height`` pixels, over no (or a few) pixel bytes.

    ``fmt``: ``png``, ``jpeg`` (SOI, an APP0 segment, SOF0), ``bmp`` (BITMAPINFOHEADER),
    ``tiff`` (little-endian, one directory with ImageWidth and ImageLength as LONG),
    ``gif`` (logical screen), ``webp`` (VP8X canvas; sides up to 2^24).
    """
    if fmt == "png":
        return png_header_only(width, height)
    if fmt == "jpeg":
        app0 = b"\xff\xe0" + struct.pack(">H", 16) + b"JFIF\x00\x01\x01\x00\x00\x01\x00\x01\x00\x00"
        sof = b"\xff\xc0" + struct.pack(">HBHHB", 11, 8, height, width, 1) + b"\x01\x11\x00"
        return b"\xff\xd8" + app0 + sof + b"\xff\xd9"
    if fmt == "bmp":
        info = struct.pack("<IiiHHIIiiII", 40, width, height, 1, 8, 0, 0, 2835, 2835, 0, 0)
        return b"BM" + struct.pack("<IHHI", 14 + 40, 0, 0, 14 + 40) + info
    if fmt == "tiff":
        entries = [(256, 4, 1, width), (257, 4, 1, height), (258, 3, 1, 8), (277, 3, 1, 1)]
        table = b"".join(struct.pack("<HHII", *e) for e in entries)
        ifd = struct.pack("<H", len(entries)) + table + b"\0" * 4
        return b"II*\x00" + struct.pack("<I", 8) + ifd
    if fmt == "gif":
        return b"GIF89a" + struct.pack("<HHBBB", width, height, 0, 0, 0) + b"\x3b"
    if fmt == "webp":
        vp8x = b"VP8X" + struct.pack("<I", 10) + b"\x00\x00\x00\x00" + (width - 1).to_bytes(3, "little") + (
            height - 1
        ).to_bytes(3, "little")
        return b"RIFF" + struct.pack("<I", 4 + len(vp8x)) + b"WEBP" + vp8x
    raise ValueError(f"unknown format {fmt!r}")


def room(h: int = 40, w: int = 60, *, door: bool = True, free: int = 254, wall: int = 0) -> NDArray[np.uint8]:
    """Gray image (row 0 on top) of two rooms split by a wall, joined by a door if ``door``."""
    img = np.full((h, w), free, dtype=np.uint8)
    img[[0, -1], :] = wall
    img[:, [0, -1]] = wall
    img[:, w // 2] = wall
    if door:
        img[h // 2 - 4 : h // 2 + 4, w // 2] = free  # 8 pixels: 40 cm at 5 cm
    return img


def occupancy_json(
    cells: NDArray[Any] | list[Any],
    *,
    width: Any = None,
    height: Any = None,
    resolution: Any = 0.05,
    origin: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A nav_msgs/OccupancyGrid document (row 0 at the bottom); ``width``/``height`` may lie."""
    arr = np.asarray(cells)
    data = arr.ravel().tolist() if arr.ndim == 2 else list(cells)
    h, w = arr.shape if arr.ndim == 2 else (1, len(data))
    pose = (
        origin
        if origin is not None
        else {
            "position": {"x": 0.0, "y": 0.0, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        }
    )
    info = {
        "resolution": resolution,
        "width": w if width is None else width,
        "height": h if height is None else height,
        "origin": pose,
    }
    return {"header": {"frame_id": "map"}, "info": info, "data": data}


def streamed_json_array(total_bytes: int, *, piece: int = 1 << 20) -> Iterator[bytes]:
    """An OccupancyGrid JSON of about ``total_bytes``, yielded ``piece`` bytes at a time.

    Only one piece is ever held in memory, so a 200 MB body costs the test 1 MB.
    """
    head = json.dumps({"info": {"resolution": 0.05, "width": 1, "height": 1}})[:-1].encode() + b', "data": ['
    yield head
    block = b"0," * (piece // 2)
    sent = len(head)
    while sent + len(block) < total_bytes:
        yield block
        sent += len(block)
    yield b"0]}"

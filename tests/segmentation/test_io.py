"""Loaders: map_server YAML + image, bare images, nav_msgs/OccupancyGrid JSON, and their errors."""

import json
import struct
import zlib

import cv2
import numpy as np
import pytest

from segmentation import FREE, OCCUPIED, UNKNOWN, MapFormatError, MapNotFoundError, MapTooLargeError
from segmentation.io import (
    LoadParameters,
    MapMode,
    grid_from_image,
    grid_from_occupancy_json,
    image_size,
    load_map,
    parse_map_yaml,
)

YAML = (
    "image: m.pgm\nresolution: 0.1\norigin: [1.0, 2.0, 0.5]\nnegate: 0\n"
    "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
)


def pgm(rows, maxval=255):
    h, w = len(rows), len(rows[0])
    body = np.array(rows, dtype=">u2").tobytes() if maxval > 255 else bytes(v for r in rows for v in r)
    return f"P5\n# comment\n{w} {h}\n{maxval}\n".encode() + body


def png(arr):
    ok, buf = cv2.imencode(".png", arr)
    assert ok
    return buf.tobytes()


def test_yaml_and_pgm_rows_flip_and_trinary(tmp_path):
    # top row (image row 0): free, occupied; bottom row: unknown gray, free
    (tmp_path / "m.pgm").write_bytes(pgm([[254, 0], [205, 255]]))
    (tmp_path / "m.yaml").write_text(YAML)
    g = load_map(tmp_path / "m.yaml")
    assert g.resolution == 0.1 and g.origin == (1.0, 2.0, 0.5)
    # row 0 of the grid is the bottom of the image
    assert g.cells.tolist() == [[UNKNOWN, FREE], [FREE, OCCUPIED]]


@pytest.mark.parametrize(
    ("pixel", "negate", "mode", "expected"),
    [
        (255, False, MapMode.TRINARY, FREE),  # white is free
        (0, False, MapMode.TRINARY, OCCUPIED),  # black is occupied
        (205, False, MapMode.TRINARY, UNKNOWN),  # map_server's unknown gray
        (0, True, MapMode.TRINARY, FREE),  # negate swaps
        (128, False, MapMode.SCALE, 67),  # occ = 0.498 -> rint(100 (0.498 - 0.196) / (0.65 - 0.196)) = 67
        (50, False, MapMode.RAW, 50),  # raw keeps 0..100
        (200, False, MapMode.RAW, UNKNOWN),  # raw above 100 is unknown
    ],
)
def test_pixel_rules(pixel, negate, mode, expected):
    params = LoadParameters(negate=negate, mode=mode)
    cells = grid_from_image(pgm([[pixel]]), params).cells
    assert int(cells[0, 0]) == expected


def test_gray_alpha_is_averaged_in_trinary_and_unknown_in_scale():
    # gray 180 opaque: shade = (3*180 + 255) / 4 / 255 = 0.779 -> occ 0.221: unknown in trinary
    img = np.dstack([np.full((1, 1), 180, np.uint8)] * 3 + [np.full((1, 1), 255, np.uint8)])
    assert int(grid_from_image(png(img)).cells[0, 0]) == UNKNOWN
    # the same without alpha: shade 0.706 -> occ 0.294 -> unknown too; white transparent in scale -> unknown
    white_transparent = np.dstack([np.full((1, 1), 255, np.uint8)] * 3 + [np.zeros((1, 1), np.uint8)])
    assert (
        int(grid_from_image(png(white_transparent), LoadParameters(mode=MapMode.SCALE)).cells[0, 0])
        == UNKNOWN
    )
    # trinary: white transparent has shade 0.75 -> occ 0.25 -> unknown (alpha averaged in)
    assert int(grid_from_image(png(white_transparent)).cells[0, 0]) == UNKNOWN


@pytest.mark.parametrize("channels", [1, 3, 4])
def test_png_encodings(channels):
    gray = np.array([[255, 0]], np.uint8)
    img = gray if channels == 1 else np.dstack([gray] * channels)
    if channels == 4:
        img[:, :, 3] = 255
    assert grid_from_image(png(img)).cells.tolist() == [[FREE, OCCUPIED]]


def test_sixteen_bit_pgm_scales_by_maxval():
    g = grid_from_image(pgm([[65535, 0, 40000]], maxval=65535))
    assert g.cells.tolist() == [[FREE, OCCUPIED, UNKNOWN]]


def test_ascii_pgm():
    g = grid_from_image(b"P2\n3 1\n255\n255 0 205\n")
    assert g.cells.tolist() == [[FREE, OCCUPIED, UNKNOWN]]


def _png_header(w, h):
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    return b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + chunk + struct.pack(">I", zlib.crc32(chunk))


def test_size_is_read_from_the_header_before_decoding():
    bomb = _png_header(100000, 100000)
    assert image_size(bomb) == (100000, 100000)
    with pytest.raises(MapTooLargeError, match="100000x100000"):
        grid_from_image(bomb, max_pixels=10**6)


def test_occupancy_json_roundtrip_and_yaw():
    doc = {
        "info": {
            "resolution": 0.5,
            "width": 3,
            "height": 2,
            "origin": {
                "position": {"x": 1.0, "y": -1.0, "z": 0.0},
                "orientation": {"x": 0.0, "y": 0.0, "z": np.sin(0.25), "w": np.cos(0.25)},
            },
        },
        "data": [0, 100, -1, 0, 0, 50],
    }
    g = grid_from_occupancy_json(json.loads(json.dumps(doc)))
    assert g.cells.tolist() == [[0, 100, -1], [0, 0, 50]]  # row 0 first, as nav_msgs
    assert g.origin[2] == pytest.approx(0.5)
    assert g.free.tolist() == [[True, False, False], [True, True, False]]  # unknown is never free


BAD_YAML = [
    ("- a\n- b\n", "must be a mapping"),  # a list, not a mapping
    ("image: m.pgm\nresolution: 0.05\n", r"missing required key\(s\) \['origin'\]"),
    (YAML + "occupied_threshold: 0.6\n", r"unknown key\(s\) \['occupied_threshold'\]"),
    (YAML.replace("0.1", "-0.1"), "resolution must be finite and > 0"),
    (YAML.replace("0.1", "0"), "resolution must be finite and > 0"),
    (YAML.replace("0.1", ".nan"), "resolution must be finite and > 0"),
    (YAML.replace("0.1", ".inf"), "resolution must be finite and > 0"),
    (YAML.replace("resolution: 0.1", "resolution: fine"), "resolution must be a number"),
    (YAML.replace("[1.0, 2.0, 0.5]", "[1.0, 2.0]"), "origin"),
    (YAML + "mode: fancy\n", "unknown mode 'fancy'"),
    (YAML.replace("negate: 0", "negate: 2"), "'negate' must be 0 or 1"),
    (YAML.replace("free_thresh: 0.196", "free_thresh: 0.9"), "must not exceed occupied_thresh"),
    ("image: [\n", "does not parse"),
]


@pytest.mark.parametrize(("text", "match"), BAD_YAML)
def test_yaml_errors(text, match):
    with pytest.raises(MapFormatError, match=match):
        parse_map_yaml(text)


BAD_JSON = [
    ([], "must be an object"),
    ({"data": []}, "missing 'info'"),
    (
        {"info": {"resolution": 0.05, "width": 2, "height": 2}, "data": [0, 0, 0]},
        r"len\(data\) = 3 but info.width \* info.height = 2 \* 2 = 4",
    ),
    ({"info": {"resolution": 0.05, "width": 1, "height": 1}, "data": [101]}, "must lie in -1..100"),
    (
        {"info": {"resolution": 0.0, "width": 1, "height": 1}, "data": [0]},
        "resolution must be finite and > 0",
    ),
    ({"info": {"resolution": 0.05, "width": -1, "height": 1}, "data": []}, "non-negative integer"),
    ({"info": {"resolution": 0.05, "width": 1, "height": 1}, "data": ["x"]}, "integers"),
]


@pytest.mark.parametrize(("doc", "match"), BAD_JSON)
def test_occupancy_json_errors(doc, match):
    with pytest.raises(MapFormatError, match=match):
        grid_from_occupancy_json(doc)


def test_file_errors(tmp_path):
    (tmp_path / "m.yaml").write_text(YAML)
    with pytest.raises(MapNotFoundError, match="map image not found"):
        load_map(tmp_path / "m.yaml")
    with pytest.raises(MapNotFoundError, match="not found"):
        load_map(tmp_path / "none.png")
    (tmp_path / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 30)
    with pytest.raises(MapFormatError):
        load_map(tmp_path / "bad.png")
    (tmp_path / "t.pgm").write_bytes(pgm([[255, 255]])[:-1])
    with pytest.raises(MapFormatError, match="truncated"):
        load_map(tmp_path / "t.pgm")
    with pytest.raises(MapFormatError, match="unknown map file type"):
        load_map(tmp_path / "m.tiff")
    with pytest.raises(MapTooLargeError, match="exceeds the maximum of 1 pixels"):
        grid_from_image(pgm([[255, 255]]), max_pixels=1)


def test_map_frame_round_trip_with_yaw():
    from segmentation import OccupancyGrid

    g = OccupancyGrid(np.zeros((4, 6), np.int8), 0.5, (1.0, -2.0, np.pi / 2))
    # cell corner (x=2, y=0) is 1 m along the grid's x axis, which the yaw turns onto map +y
    assert g.grid_to_map(np.array([2.0, 0.0])).tolist() == pytest.approx([1.0, -1.0])
    pts = np.array([[0.0, 0.0], [6.0, 4.0], [2.5, 1.25]])
    assert np.allclose(g.map_to_grid(g.grid_to_map(pts)), pts)

"""Write regionmap's synthetic sample maps (ROS map_server YAML + PGM) and their ground truth.

Run from anywhere::

    python sample_maps/generate.py            # writes sample_maps/
    python sample_maps/generate.py --out DIR  # writes DIR only

Every map is drawn on integer pixels with numpy slicing (and one seeded
``numpy.random.Generator`` for the clutter), so a run gives the same bytes every
time. Each map ``NAME`` produces:

* ``NAME.yaml``: map_server metadata (``resolution: 0.05``, ``negate: 0``,
  ``occupied_thresh: 0.65``, ``free_thresh: 0.196``);
* ``NAME.pgm``: binary PGM (P5) as ``map_saver`` writes it: 254 free, 0 occupied,
  205 unknown;
* ``NAME_gt.png``: 8-bit ground-truth labels, one value per room (1, 2, ...), 0 on
  walls, clutter, door gaps and unknown space; same size and row order as the PGM;
* for ``floorplan`` also ``NAME.png`` (the map image as a PNG) and ``NAME.json`` (the map as a
  nav_msgs/OccupancyGrid message in JSON, rows bottom first as the message has them).

Drawing happens in grid order (row 0 = bottom of the map, as in
nav_msgs/OccupancyGrid); the images are flipped once, when written.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

RESOLUTION = 0.05  # m / pixel
FREE_PX, OCCUPIED_PX, UNKNOWN_PX = 254, 0, 205
WALL = 3  # px = 0.15 m
DOOR = 18  # px = 0.9 m
HERE = Path(__file__).resolve().parent


class Plan:
    """A map being drawn: pixel values and ground-truth labels, row 0 at the bottom."""

    def __init__(self, width: int, height: int) -> None:
        self.img = np.full((height, width), UNKNOWN_PX, np.uint8)
        self.gt = np.zeros((height, width), np.uint8)

    def solid(self, x0: int, y0: int, x1: int, y1: int) -> None:
        """Occupied rectangle ``[x0, x1) x [y0, y1)`` (the building shell before rooms are cut)."""
        self.img[y0:y1, x0:x1] = OCCUPIED_PX
        self.gt[y0:y1, x0:x1] = 0

    def room(self, x0: int, y0: int, x1: int, y1: int, label: int) -> None:
        """Free interior ``[x0, x1) x [y0, y1)`` of a room, labelled ``label`` in the ground truth."""
        self.img[y0:y1, x0:x1] = FREE_PX
        self.gt[y0:y1, x0:x1] = label

    def door(self, x0: int, y0: int, x1: int, y1: int) -> None:
        """A free gap through a wall; it belongs to no room."""
        self.img[y0:y1, x0:x1] = FREE_PX
        self.gt[y0:y1, x0:x1] = 0

    def hdoor(self, x: int, wall_y: int) -> None:
        """A door of width DOOR from column ``x`` through the horizontal wall starting at row ``wall_y``."""
        self.door(x, wall_y, x + DOOR, wall_y + WALL)

    def vdoor(self, wall_x: int, y: int) -> None:
        """A door of width DOOR from row ``y`` through the vertical wall starting at column ``wall_x``."""
        self.door(wall_x, y, wall_x + WALL, y + DOOR)


def floorplan() -> Plan:
    """25 m x 15 m: a 2 m corridor along the middle, four rooms below it, four above."""
    p = Plan(540, 340)
    p.solid(20, 20, 520, 320)
    p.room(23, 150, 517, 190, 1)  # corridor, 24.7 m x 2 m
    bottom = [(23, 143), (146, 266), (269, 389), (392, 517)]
    top = [(23, 183), (186, 346), (349, 430), (433, 517)]
    for k, (x0, x1) in enumerate(bottom):
        p.room(x0, 23, x1, 147, 2 + k)
        p.hdoor(x0 + 40, 147)
    for k, (x0, x1) in enumerate(top):
        p.room(x0, 193, x1, 317, 6 + k)
        p.hdoor(x0 + 30, 190)
    p.vdoor(143, 60)  # rooms 2 and 3 also connect directly
    p.vdoor(430, 260)  # and so do rooms 8 and 9
    return p


def _inside_rooms(p: Plan, x: int, y: int, w: int, h: int, margin: int) -> bool:
    """Whether the box and a margin around it lie in one room, away from walls and doors."""
    box = p.gt[y - margin : y + h + margin, x - margin : x + w + margin]
    return bool(box.size) and bool((box == box.flat[0]).all()) and int(box.flat[0]) > 1


def floorplan_clutter() -> Plan:
    """The floor plan with furniture (boxes, table legs, chairs) and laser noise."""
    p = floorplan()
    rng = np.random.default_rng(2011)
    height, width = p.img.shape
    placed = 0
    while placed < 40:  # boxes and cabinets: solid rectangles 0.3-1.0 m
        w, h = (int(v) for v in rng.integers(6, 21, size=2))
        x, y = int(rng.integers(0, width - w)), int(rng.integers(0, height - h))
        if _inside_rooms(p, x, y, w, h, margin=8):
            p.solid(x, y, x + w, y + h)
            placed += 1
    placed = 0
    while placed < 25:  # tables: four 0.1 m legs on a 1.4 m x 0.8 m footprint; chairs: two legs
        x, y = int(rng.integers(0, width - 28)), int(rng.integers(0, height - 16))
        if _inside_rooms(p, x, y, 28, 16, margin=8):
            for dx, dy in ((0, 0), (26, 0), (0, 14), (26, 14)):
                p.solid(x + dx, y + dy, x + dx + 2, y + dy + 2)
            if rng.random() < 0.6:
                p.solid(x + 8, y - 6, x + 10, y - 4)
                p.solid(x + 14, y - 6, x + 16, y - 4)
            placed += 1
    free = p.img == FREE_PX
    # laser noise: isolated false hits in free space, unknown specks, ragged wall surfaces
    specks = free & (rng.random(free.shape) < 0.002)
    p.img[specks] = OCCUPIED_PX
    holes = free & ~specks & (rng.random(free.shape) < 0.001)
    p.img[holes] = UNKNOWN_PX
    wall = p.img == OCCUPIED_PX
    near_wall = free & ~specks & ~holes & _dilate(wall) & (p.gt > 0)
    ragged = near_wall & (rng.random(free.shape) < 0.15)
    p.img[ragged] = OCCUPIED_PX
    p.gt[p.img != FREE_PX] = 0
    return p


def _dilate(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    return cv2.dilate(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)


def extreme() -> Plan:
    """The paper's extreme case: a 2 m x 15 m corridor opening into a round room of 12 m diameter."""
    p = Plan(600, 340)
    cx, cy, r = 440, 170, 120
    yy, xx = np.mgrid[0:340, 0:600]
    d2 = (xx + 0.5 - cx) ** 2 + (yy + 0.5 - cy) ** 2
    p.img[d2 <= (r + WALL) ** 2] = OCCUPIED_PX
    p.solid(20, 147, 330, 193)
    p.room(23, 150, 330, 190, 1)  # corridor; it ends where the circle begins
    disk = d2 <= r**2
    p.img[disk] = FREE_PX
    p.gt[disk] = 2
    return p


def island() -> Plan:
    """Two free areas that do not touch: a two-room building and a separate 3 m x 3 m shed."""
    p = Plan(420, 260)
    p.solid(20, 20, 226, 186)  # building, 10.3 m x 8.3 m
    p.room(23, 23, 120, 183, 1)
    p.room(123, 23, 223, 183, 2)
    p.vdoor(120, 90)
    p.solid(300, 60, 366, 126)  # shed, 3.3 m x 3.3 m, 3.7 m east of the building
    p.room(303, 63, 363, 123, 3)
    return p


def office_1000() -> Plan:
    """A 1000 x 1000 pixel (50 m x 50 m) office: two crossing corridors, offices in four wings."""
    p = Plan(1000, 1000)
    p.solid(20, 20, 980, 980)
    p.room(480, 23, 520, 977, 2)  # north-south corridor, 2 m wide
    p.room(23, 480, 977, 520, 1)  # east-west corridor; the crossing belongs to it
    label = 3
    # each wing: a row of offices along the east-west corridor and a row behind it,
    # reached from the north-south corridor or through the office in front
    for west in (True, False):
        x_lo, x_hi = (23, 477) if west else (523, 977)
        xs = [x_lo, x_lo + 150, x_lo + 300, x_hi] if west else [x_lo, x_lo + 154, x_lo + 304, x_hi]
        for north in (True, False):
            front = (523, 700) if north else (300, 477)
            back = (703, 977) if north else (23, 297)
            for k in range(3):
                x0, x1 = xs[k] + (WALL if k else 0), xs[k + 1]
                p.room(x0, front[0], x1, front[1], label)
                p.hdoor(x0 + 50, 520 if north else 477)
                label += 1
            if west and north:
                p.room(x_lo, back[0], x_hi, back[1], label)  # a large open-plan hall
                p.hdoor(x_lo + 60, 700)
                p.hdoor(x_lo + 360, 700)
                p.vdoor(477, back[0] + 100)
                label += 1
                continue
            for k in range(2):
                mid = (x_lo + x_hi) // 2
                x0, x1 = (x_lo, mid) if k == 0 else (mid + WALL, x_hi)
                p.room(x0, back[0], x1, back[1], label)
                wall_y = 700 if north else 297
                p.hdoor(x0 + 80, wall_y)
                label += 1
            corridor_side = 477 if west else 520
            p.vdoor(corridor_side, back[0] + 120)
    return p


MAPS: dict[str, tuple[Callable[[], Plan], tuple[float, float, float]]] = {
    # name: (drawing, origin [x, y, yaw] of the lower-left pixel in the map frame)
    "floorplan": (floorplan, (-1.0, -1.0, 0.0)),
    "floorplan_clutter": (floorplan_clutter, (-1.0, -1.0, 0.0)),
    "extreme": (extreme, (-1.0, -8.5, 0.0)),
    "island": (island, (-5.0, -3.0, 0.0)),
    "office_1000": (office_1000, (-25.0, -25.0, 0.0)),
}


def _yaml(name: str, origin: tuple[float, float, float]) -> bytes:
    ox, oy, yaw = origin
    return (
        f"image: {name}.pgm\n"
        f"mode: trinary\n"
        f"resolution: {RESOLUTION}\n"
        f"origin: [{ox}, {oy}, {yaw}]\n"
        f"negate: 0\n"
        f"occupied_thresh: 0.65\n"
        f"free_thresh: 0.196\n"
    ).encode()


def _pgm(img: NDArray[np.uint8]) -> bytes:
    rows = img[::-1]  # image row 0 is the top of the map
    header = f"P5\n# CREATOR: regionmap sample_maps/generate.py {RESOLUTION:.3f} m/pix\n"
    header += f"{rows.shape[1]} {rows.shape[0]}\n255\n"
    return header.encode() + np.ascontiguousarray(rows).tobytes()


def _png(labels: NDArray[np.uint8]) -> bytes:
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(labels[::-1]), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def _map_png(img: NDArray[np.uint8]) -> bytes:
    """The map image as map_saver's PNG: the same pixels as the PGM."""
    return _png(img)


def _occupancy_grid_json(name: str, img: NDArray[np.uint8], origin: tuple[float, float, float]) -> bytes:
    """The map as a nav_msgs/OccupancyGrid message in JSON (rosbridge's form): ``data`` row-major from
    cell (0, 0), row 0 at the bottom of the map (the grid order, not the image's), -1 unknown,
    0 free, 100 occupied; yaw as a quaternion about z."""
    cells = np.full(img.shape, -1, dtype=np.int64)
    cells[img == FREE_PX] = 0
    cells[img == OCCUPIED_PX] = 100
    ox, oy, yaw = origin
    doc = {
        "header": {"frame_id": "map"},
        "info": {
            "resolution": RESOLUTION,
            "width": int(img.shape[1]),
            "height": int(img.shape[0]),
            "origin": {"position": {"x": ox, "y": oy, "z": 0.0},
                       "orientation": {"x": 0.0, "y": 0.0, "z": float(np.sin(yaw / 2)),
                                       "w": float(np.cos(yaw / 2))}},
        },
        "data": cells.ravel().tolist(),
    }
    return (json.dumps(doc, separators=(",", ":")) + "\n").encode()


# the maps also written as a bare PNG and as an OccupancyGrid JSON message (the README's examples)
OTHER_FORMATS = ("floorplan",)


def render(name: str) -> dict[str, bytes]:
    """The files of one sample map, by file name."""
    draw, origin = MAPS[name]
    plan = draw()
    files = {
        f"{name}.yaml": _yaml(name, origin),
        f"{name}.pgm": _pgm(plan.img),
        f"{name}_gt.png": _png(plan.gt),
    }
    if name in OTHER_FORMATS:
        files[f"{name}.png"] = _map_png(plan.img)
        files[f"{name}.json"] = _occupancy_grid_json(name, plan.img, origin)
    return files


def write_all(out: Path) -> list[Path]:
    """Write every sample map into ``out``; returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name in MAPS:
        for file_name, data in render(name).items():
            path = out / file_name
            path.write_bytes(data)
            written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out", type=Path, default=None,
        help="output folder (default: sample_maps/, which the package ships as service/samples)",
    )
    args = parser.parse_args(argv)
    out = args.out or HERE
    written = write_all(out)
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())

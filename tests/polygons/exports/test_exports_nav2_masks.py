"""nav2 costmap filter masks, read back with the project's map_server loader, every region checked."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
import yaml
from _maps import NAMES, REGION_IDS, floor

from polygons.exports import binary_mask, keepout_mask, speed_mask
from polygons.named import named_map
from segmentation.errors import ParameterError, RegionNotFoundError
from segmentation.grid import OccupancyGrid
from segmentation.io import grid_from_image, parse_map_yaml


def read_mask(export):
    """(mask grid, params document) from the archive, by map_server's rules."""
    assert export.media_type == "application/zip"
    members = zipfile.ZipFile(io.BytesIO(export.content))
    stem = export.filename.removesuffix(".zip")
    assert sorted(members.namelist()) == sorted([f"{stem}.yaml", f"{stem}.pgm", f"{stem}_params.yaml"])
    params = parse_map_yaml(members.read(f"{stem}.yaml"))
    grid = grid_from_image(members.read(params.image), params)
    return grid, yaml.safe_load(members.read(f"{stem}_params.yaml"))


def expected_cells(values_by_id):
    """The mask each region's cells must hold (0 outside regions and in regions without a value)."""
    r, g = floor()
    ids = named_map(r, grid=g, region_ids=REGION_IDS).id_raster
    out = np.zeros(ids.shape, dtype=np.int64)
    for rid, v in values_by_id.items():
        out[ids == rid] = v
    return out


def assert_lines_up(mask: OccupancyGrid):
    _, g = floor()
    assert mask.shape == g.shape and mask.resolution == g.resolution and mask.origin == g.origin


@pytest.mark.parametrize(
    ("ids", "categories", "lethal"),
    [
        ([11], None, [11]),  # one room by id
        (None, ["storage"], [14]),  # both parts of the storage region
        ([12], ["corridor", "kitchen"], [12, 13]),  # a category no region has adds nothing
    ],
)
def test_keepout_mask_is_lethal_exactly_in_the_chosen_regions(ids, categories, lethal):
    r, g = floor()
    mask, params = read_mask(
        keepout_mask(r, NAMES, grid=g, region_ids=REGION_IDS, ids=ids, categories=categories)
    )
    assert_lines_up(mask)
    assert mask.cells.tolist() == expected_cells(dict.fromkeys(lethal, 100)).tolist()
    info = params["keepout_mask_info_server"]["ros__parameters"]
    assert (info["type"], info["base"], info["multiplier"]) == (0, 0.0, 1.0)
    server = params["keepout_mask_server"]["ros__parameters"]
    assert server == {
        "frame_id": "map",
        "topic_name": "/keepout_filter_mask",
        "yaml_filename": "keepout_mask.yaml",
    }
    assert info["mask_topic"] == server["topic_name"]


def test_binary_mask_marks_the_chosen_category():
    r, g = floor()
    export = binary_mask(r, NAMES, grid=g, region_ids=REGION_IDS, categories=["office"], stem="office_lights")
    mask, params = read_mask(export)
    assert_lines_up(mask)
    assert mask.cells.tolist() == expected_cells({12: 100}).tolist()
    assert params["office_lights_info_server"]["ros__parameters"]["type"] == 3


def test_speed_mask_holds_each_regions_percent():
    r, g = floor()
    export = speed_mask(
        r,
        NAMES,
        grid=g,
        region_ids=REGION_IDS,
        percent_by_id={11: 30, 13: 80},
        percent_by_category={"corridor": 50, "storage": 25.4},
    )
    mask, params = read_mask(export)
    assert_lines_up(mask)
    # the region's own limit wins over its category's; 25.4 % is a whole 25 %
    assert mask.cells.tolist() == expected_cells({11: 30, 13: 80, 14: 25}).tolist()
    assert (mask.cells >= 0).all()  # no unknown cell: the speed filter rejects -1
    assert params["speed_mask_info_server"]["ros__parameters"]["type"] == 1


def test_every_percent_survives_the_pgm():
    raster = np.arange(1, 101, dtype=np.int32).reshape(10, 10)
    g = OccupancyGrid(np.zeros((10, 10), np.int8), 0.05)
    mask, _ = read_mask(speed_mask(raster, grid=g, percent_by_id={k: k for k in range(1, 101)}))
    assert mask.cells.tolist() == raster.tolist()


def test_the_same_map_gives_the_same_bytes():
    r, g = floor()
    a = keepout_mask(r, NAMES, grid=g, region_ids=REGION_IDS, ids=[11])
    b = keepout_mask(r, NAMES, grid=g, region_ids=REGION_IDS, ids=[11])
    assert a.content == b.content


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (
            lambda r, g: keepout_mask(r, NAMES, grid=g, region_ids=REGION_IDS),
            ParameterError,
            "no region chosen",
        ),
        (
            lambda r, g: keepout_mask(r, NAMES, grid=g, region_ids=REGION_IDS, ids=[5]),
            RegionNotFoundError,
            "no region with id 5",
        ),
        (
            lambda r, g: speed_mask(r, NAMES, grid=g, region_ids=REGION_IDS),
            ParameterError,
            "no speed limit applies",
        ),
        (
            lambda r, g: speed_mask(r, NAMES, grid=g, region_ids=REGION_IDS, percent_by_id={11: 0.2}),
            ParameterError,
            r"speed of region 11 must lie in \[0.5, 100\]",
        ),
        (
            lambda r, g: speed_mask(r, NAMES, grid=g, region_ids=REGION_IDS, percent_by_id={11: 120}),
            ParameterError,
            r"must lie in \[0.5, 100\], got 120",
        ),
        (
            lambda r, g: binary_mask(r, NAMES, grid=g, region_ids=REGION_IDS, ids=[11], stem="a b"),
            ParameterError,
            "stem must be a non-empty string without spaces",
        ),
    ],
)
def test_bad_options_are_refused(call, error, match):
    r, g = floor()
    with pytest.raises(error, match=match):
        call(r, g)

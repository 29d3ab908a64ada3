"""What every export shares: one call shape, deterministic bytes, hole-free parts that tile exactly."""

from __future__ import annotations

import inspect
from datetime import UTC, datetime

import numpy as np
import pytest
import shapely
from _maps import NAMES, REGION_IDS, floor
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from polygons import exports
from polygons.exports._common import chosen_regions, hole_free_parts, region_polygons
from polygons.georef import GeoAnchor
from polygons.named import named_map
from segmentation.errors import ParameterError
from segmentation.grid import OccupancyGrid

OPTIONS = {
    "keepout_mask": {"ids": [11]},
    "speed_mask": {"percent_by_id": {11: 40}},
    "binary_mask": {"categories": ["room"]},
    "route_graph": {},
    "zone_set": {
        "zone_type": "BLOCKED",
        "map_id": "m",
        "zone_set_id": "z",
        "timestamp": datetime(2026, 1, 1, tzinfo=UTC),
    },
    "coverage_fields": {},
    "geojson_wgs84": {"anchor": GeoAnchor(10.0, 20.0)},
    "imdf_features": {"anchor": GeoAnchor(10.0, 20.0), "namespace": "n"},
}


def test_every_export_has_the_same_call_shape():
    assert sorted(OPTIONS) == sorted(name for name in exports.__all__ if name != "Export")
    for name in OPTIONS:
        params = list(inspect.signature(getattr(exports, name)).parameters.values())
        assert [p.name for p in params[:2]] == ["source", "regions"]
        keyword = {p.name for p in params[2:] if p.kind is p.KEYWORD_ONLY}
        assert {"grid", "region_ids"} <= keyword and len(keyword) == len(params) - 2


@pytest.mark.parametrize("name", sorted(OPTIONS))
def test_every_export_is_deterministic_and_keyed_by_public_ids(name):
    r, g = floor()
    fn = getattr(exports, name)
    a = fn(r, NAMES, grid=g, region_ids=REGION_IDS, **OPTIONS[name])
    b = fn(r, NAMES, grid=g, region_ids=REGION_IDS, **OPTIONS[name])
    assert isinstance(a, exports.Export) and a == b
    assert a.content and a.media_type and a.filename


@settings(max_examples=40, deadline=None)
@given(arrays(np.int32, (8, 10), elements=st.integers(0, 3)))
def test_hole_free_parts_tile_every_region_exactly(raster):
    g = OccupancyGrid(np.where(raster > 0, 0, 100).astype(np.int8), 0.5, (3.0, -1.0, 0.7))
    for geom in region_polygons(named_map(raster, grid=g)).values():
        parts = hole_free_parts(geom)
        assert all(p.is_valid and len(p.interiors) == 0 and shapely.is_ccw(p.exterior) for p in parts)
        assert sum(p.area for p in parts) == pytest.approx(geom.area, rel=1e-9)
        assert shapely.union_all(parts).symmetric_difference(geom).area < 1e-9


@pytest.mark.parametrize(
    ("ids", "categories", "all_when_unset", "chosen"),
    [
        (None, None, True, [11, 12, 13, 14]),  # the whole map
        ([13, 11], None, False, [11, 13]),  # ascending
        ([12], ["storage", "room"], False, [11, 12, 14]),  # the union of both choices
        (iter([12]), None, False, [12]),  # any iterable
    ],
)
def test_chosen_regions(ids, categories, all_when_unset, chosen):
    r, g = floor()
    named = named_map(r, NAMES, grid=g, region_ids=REGION_IDS)
    assert chosen_regions(named, ids, categories, all_when_unset=all_when_unset) == chosen


@pytest.mark.parametrize(
    ("ids", "categories", "all_when_unset"),
    [(None, None, False), ([], [], True), (None, ["kitchen"], True)],
)
def test_chosen_regions_refuses_an_empty_choice_naming_the_categories(ids, categories, all_when_unset):
    r, g = floor()
    named = named_map(r, NAMES, grid=g, region_ids=REGION_IDS)
    with pytest.raises(ParameterError, match=r"no region chosen .*'corridor', 'office', 'room', 'storage'"):
        chosen_regions(named, ids, categories, all_when_unset=all_when_unset)

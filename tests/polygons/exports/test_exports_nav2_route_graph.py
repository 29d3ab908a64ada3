"""The nav2 Route Server graph, read by the rules of nav2_route's GeoJsonGraphFileLoader."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from _maps import NAMES, REGION_IDS, floor

from polygons.exports import route_graph
from polygons.exports._common import region_polygons
from polygons.named import named_map
from polygons.navigation import goal_poses, openings
from segmentation.errors import ParameterError
from segmentation.grid import OccupancyGrid

SAMPLES = Path(__file__).parents[2] / "data" / "nav2_route"


def check_metadata(value, where):
    """Metadata the loader converts: numbers, bools, strings, arrays of those, objects of the same."""
    assert isinstance(value, dict), where
    for key, v in value.items():
        if isinstance(v, dict):
            check_metadata(v, f"{where}.{key}")
        elif isinstance(v, list):
            assert all(isinstance(e, bool | int | float | str) for e in v), f"{where}.{key}: {v!r}"
        else:
            assert isinstance(v, bool | int | float | str), f"{where}.{key}: {v!r}"


def read_graph(doc):
    """(nodes {id: (x, y, frame, metadata)}, edges [(id, start, end, cost, metadata)]) by the loader's rules.

    Point features are nodes, MultiLineString and LineString features edges; both must exist;
    ids are unsigned integers, unique over nodes and edges; an edge's startid and endid are nodes;
    operations have a type and a trigger.
    """
    assert doc["type"] == "FeatureCollection"
    nodes, edges, seen = {}, [], set()
    for f in doc["features"]:
        props, geom = f["properties"], f["geometry"]
        fid = props["id"]
        assert isinstance(fid, int) and not isinstance(fid, bool) and fid >= 0 and fid not in seen, fid
        seen.add(fid)
        check_metadata(props.get("metadata", {}), f"feature {fid} metadata")
        for op in (props.get("operations") or {}).values():
            assert isinstance(op["type"], str) and "trigger" in op
        if geom["type"] == "Point":
            x, y = geom["coordinates"][:2]
            nodes[fid] = (x, y, props.get("frame"), props.get("metadata", {}))
        elif geom["type"] in ("MultiLineString", "LineString"):
            edges.append(
                (fid, props["startid"], props["endid"], props.get("cost"), props.get("metadata", {}))
            )
    assert nodes and edges, "the loader refuses a graph without nodes or edges"
    for fid, s, t, _, _ in edges:
        assert s in nodes and t in nodes, f"edge {fid}: {s} -> {t}"
    return nodes, edges


@pytest.mark.parametrize(("name", "n_nodes"), [("sample_graph.geojson", 9), ("turtlebot3_graph.geojson", 20)])
def test_the_rules_accept_the_graphs_nav2_ships(name, n_nodes):
    nodes, edges = read_graph(json.loads((SAMPLES / name).read_text()))
    assert len(nodes) == n_nodes and edges


def test_the_rules_refuse_a_null_in_metadata():
    doc = json.loads((SAMPLES / "sample_graph.geojson").read_text())
    doc["features"][1]["properties"]["metadata"] = {"class": None}
    with pytest.raises(AssertionError):
        read_graph(doc)


def graph():
    r, g = floor()
    export = route_graph(r, NAMES, grid=g, region_ids=REGION_IDS)
    assert export.media_type == "application/geo+json"
    return read_graph(json.loads(export.content)), named_map(r, NAMES, grid=g, region_ids=REGION_IDS)


def test_region_nodes_sit_at_the_goals_with_their_class_and_polygon():
    (nodes, _), named = graph()
    goals = goal_poses(named)
    shapes = region_polygons(named)
    for rid in (11, 12, 13, 14):
        x, y, frame, meta = nodes[rid]  # node id = region id
        assert frame == "map" and meta["region_id"] == rid
        assert (x, y) == pytest.approx((goals[rid].x, goals[rid].y), abs=1e-4)
        assert meta.get("class") == NAMES[rid].category and meta.get("name") == NAMES[rid].name
        ring = shapely.Polygon(zip(meta["region"]["x_values"], meta["region"]["y_values"], strict=True))
        part = min(shapely.get_parts(shapes[rid]), key=lambda p: p.distance(shapely.Point(x, y)))
        # vertices are rounded to 0.1 mm
        assert ring.symmetric_difference(shapely.Polygon(part.exterior)).area < part.length * 1e-4


def test_opening_nodes_and_edges_follow_the_passages():
    (nodes, edges), named = graph()
    ops = openings(named)
    opening_nodes = {fid: n for fid, n in nodes.items() if fid > 14}
    assert len(opening_nodes) == len(ops) == 4
    for k, fid in enumerate(sorted(opening_nodes)):
        x, y, _, meta = opening_nodes[fid]
        assert meta["regions"] == ops.regions[k].tolist()
        assert (x, y) == pytest.approx(tuple(ops.midpoints[k]), abs=1e-4)
        assert meta["width_m"] == pytest.approx(ops.widths_m[k])
    pairs = {(s, t) for _, s, t, _, _ in edges}
    assert all((t, s) in pairs for s, t in pairs)  # every edge both ways
    for _, s, t, cost, meta in edges:
        (xs, ys, *_), (xt, yt, *_) = nodes[s], nodes[t]
        assert cost == pytest.approx(math.hypot(xt - xs, yt - ys), abs=1e-3)
        assert meta["region_id"] in (11, 12, 13, 14)
    # region 14's lower part has no opening, so region 14's node has edges only to its one door
    assert sorted(t for _, s, t, _, _ in edges if s == 14) == [
        fid for fid, n in opening_nodes.items() if 14 in n[3]["regions"]
    ]


def test_nodes_are_connected_as_the_regions_are():
    (nodes, edges), _ = graph()
    adjacent = {s: set() for s in nodes}
    for _, s, t, _, _ in edges:
        adjacent[s].add(t)
    reached, todo = {11}, [11]
    while todo:
        for t in adjacent[todo.pop()] - reached:
            reached.add(t)
            todo.append(t)
    assert reached == set(nodes)


def test_a_map_without_passages_is_refused():
    r = np.zeros((5, 5), dtype=np.int32)
    r[1:4, 1:4] = 1
    g = OccupancyGrid(np.where(r > 0, 0, 100).astype(np.int8), 0.1)
    with pytest.raises(ParameterError, match="share no passage"):
        route_graph(r, grid=g)

"""Map frame to WGS 84 by the local tangent plane, against PROJ's topocentric conversion and geodesics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod, Transformer

from polygons.georef import GeoAnchor, map_to_wgs84
from segmentation.errors import ParameterError

ANCHORS = [
    GeoAnchor(47.3769, 8.5417, 90.0),  # x east, y north
    GeoAnchor(-33.8688, 151.2093, 17.5, (12.0, -4.0)),  # southern hemisphere, anchored off the origin
    GeoAnchor(64.1466, -21.9426, -135.0),
    GeoAnchor(0.0, 179.9995, 0.0),  # across the antimeridian
    GeoAnchor(89.0, 0.0, 300.0),
]
POINTS = np.array([[0.0, 0.0], [150.0, 20.0], [-300.0, 250.0], [12.0, -4.0], [480.0, -480.0]])


def enu(anchor, xy):
    """(east, north) of map points: +x at the bearing, +y 90 degrees counter-clockwise of it."""
    b = math.radians(anchor.x_axis_bearing_deg)
    d = np.asarray(xy) - anchor.map_xy
    return d[:, 0] * math.sin(b) - d[:, 1] * math.cos(b), d[:, 0] * math.cos(b) + d[:, 1] * math.sin(b)


@pytest.mark.parametrize("anchor", ANCHORS)
def test_agrees_with_proj_topocentric(anchor):
    proj = Transformer.from_pipeline(
        "+proj=pipeline +step +inv +proj=topocentric +ellps=WGS84 "
        f"+lat_0={anchor.lat_deg} +lon_0={anchor.lon_deg} +h_0=0 +step +inv +proj=cart +ellps=WGS84"
    )
    e, n = enu(anchor, POINTS)
    lon, lat, _ = proj.transform(e, n, np.zeros_like(e))
    ours = map_to_wgs84(POINTS, anchor)
    dlon = (ours[:, 0] - lon + 180.0) % 360.0 - 180.0
    assert np.abs(dlon).max() < 1e-10 and np.abs(ours[:, 1] - lat).max() < 1e-10  # about 10 micrometres


@pytest.mark.parametrize("anchor", ANCHORS)
def test_within_a_millimetre_of_the_geodesic(anchor):
    # on a building's scale the tangent plane and the ellipsoid's geodesics agree to d^3 / R^2
    e, n = enu(anchor, POINTS)
    geod = Geod(ellps="WGS84")
    lon, lat, _ = geod.fwd(
        np.full(len(e), anchor.lon_deg),
        np.full(len(e), anchor.lat_deg),
        np.degrees(np.arctan2(e, n)),
        np.hypot(e, n),
    )
    ours = map_to_wgs84(POINTS, anchor)
    _, _, miss = geod.inv(ours[:, 0], ours[:, 1], lon, lat)
    assert np.max(miss) < 1e-3


@pytest.mark.parametrize(
    ("bearing", "xy", "east", "north"),
    [
        (90.0, (10.0, 0.0), 10.0, 0.0),  # x east
        (90.0, (0.0, 10.0), 0.0, 10.0),  # y north
        (0.0, (10.0, 0.0), 0.0, 10.0),  # x north
        (0.0, (0.0, 10.0), -10.0, 0.0),  # then y points west
        (180.0, (10.0, 0.0), 0.0, -10.0),
    ],
)
def test_bearing_of_the_x_axis(bearing, xy, east, north):
    lon, lat = map_to_wgs84(xy, GeoAnchor(45.0, 7.0, bearing))
    geod = Geod(ellps="WGS84")
    az, _, dist = geod.inv(7.0, 45.0, lon, lat)
    assert dist == pytest.approx(10.0, abs=1e-6)
    assert math.radians(az) == pytest.approx(math.atan2(east, north), abs=1e-6)


def test_the_anchor_point_is_the_anchor():
    a = GeoAnchor(-12.5, 130.8, 33.0, (5.0, 6.0))
    assert map_to_wgs84([5.0, 6.0], a) == pytest.approx([130.8, -12.5], abs=1e-12)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"lat_deg": 91.0, "lon_deg": 0.0}, r"lat_deg must be a number in \[-90, 90\]"),
        ({"lat_deg": 89.95, "lon_deg": 0.0}, "pole"),
        ({"lat_deg": 0.0, "lon_deg": 200.0}, r"lon_deg must be a number in \[-180, 180\]"),
        ({"lat_deg": 0.0, "lon_deg": 0.0, "x_axis_bearing_deg": "east"}, "x_axis_bearing_deg"),
        ({"lat_deg": 0.0, "lon_deg": 0.0, "map_xy": (1.0,)}, "map_xy must be"),
        ({"lat_deg": 0.0, "lon_deg": 0.0, "map_xy": (math.inf, 0.0)}, "finite"),
    ],
)
def test_bad_anchors_are_refused(kw, match):
    with pytest.raises(ParameterError, match=match):
        GeoAnchor(**kw)

"""Map frame to WGS 84 longitude and latitude, by the local tangent plane at a surveyed anchor.

A robot's map is a flat, metric picture of one floor: the laser measured straight horizontal
distances. Its georeferenced form is therefore the local East-North-Up tangent plane at the
anchor (the point whose WGS 84 position is known), and every map point goes

    map (x, y) -> ENU (e, n, 0) -> ECEF (X, Y, Z) -> geodetic (lon, lat)

with exact formulas (ENU -> ECEF is a rotation and a translation; ECEF -> geodetic is Bowring's
iteration, run to convergence). The height of a tangent-plane point above the ellipsoid (d^2 / 2R,
8 mm at 300 m from the anchor) is dropped: GeoJSON positions here are 2-D.

The map's orientation is the compass bearing of its +x axis (degrees clockwise from true north):
90 means x points east and y north (the ENU frame itself, REP 105's ``map`` when aligned), 0
means x north and y west.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from segmentation.errors import ParameterError

__all__ = ["WGS84_A", "WGS84_F", "GeoAnchor", "map_to_wgs84", "geometries_to_wgs84"]

WGS84_A = 6378137.0  # semi-major axis, metres
WGS84_F = 1.0 / 298.257223563  # flattening
_E2 = WGS84_F * (2.0 - WGS84_F)  # first eccentricity squared
_B = WGS84_A * (1.0 - WGS84_F)  # semi-minor axis
_EP2 = _E2 / (1.0 - _E2)  # second eccentricity squared
_BOWRING_STEPS = 4  # each step squares the error; 2 reach 1e-15 rad at ground level


@dataclass(frozen=True)
class GeoAnchor:
    """Where the map lies on the Earth.

    Parameters
    ----------
    lat_deg, lon_deg : float
        WGS 84 latitude (-90..90) and longitude (-180..180) of the anchor, degrees.
    x_axis_bearing_deg : float
        Compass bearing of the map's +x axis, degrees clockwise from true north (90 = east).
    map_xy : tuple of float
        The map-frame point (metres) that sits at the anchor; default the map frame's origin.
    """

    lat_deg: float
    lon_deg: float
    x_axis_bearing_deg: float = 90.0
    map_xy: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        checks = (
            ("lat_deg", self.lat_deg, -90.0, 90.0),
            ("lon_deg", self.lon_deg, -180.0, 180.0),
            ("x_axis_bearing_deg", self.x_axis_bearing_deg, -360.0, 360.0),
        )
        for name, value, lo, hi in checks:
            if isinstance(value, bool) or not isinstance(value, int | float) or not lo <= value <= hi:
                raise ParameterError(f"{name} must be a number in [{lo:g}, {hi:g}] degrees, got {value!r}")
        if abs(self.lat_deg) > 89.9:
            raise ParameterError(
                f"lat_deg = {self.lat_deg}: maps within 0.1 degree of a pole are not supported"
            )
        try:
            mx, my = (float(v) for v in self.map_xy)
        except (TypeError, ValueError) as err:
            raise ParameterError(f"map_xy must be (x, y) in metres, got {self.map_xy!r}") from err
        if not (math.isfinite(mx) and math.isfinite(my)):
            raise ParameterError(f"map_xy must be finite, got {self.map_xy!r}")
        object.__setattr__(self, "map_xy", (mx, my))


def _ecef(lat: float, lon: float) -> NDArray[np.float64]:
    """ECEF coordinates (metres) of a point on the ellipsoid."""
    n = WGS84_A / math.sqrt(1.0 - _E2 * math.sin(lat) ** 2)
    return np.array(
        [n * math.cos(lat) * math.cos(lon), n * math.cos(lat) * math.sin(lon), n * (1 - _E2) * math.sin(lat)]
    )


def _geodetic(xyz: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(lat, lon) in radians of ECEF points ``(N, 3)``: Bowring's iteration on the parametric latitude."""
    x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    p = np.hypot(x, y)
    lon = np.arctan2(y, x)
    beta = np.arctan2(z, (1.0 - WGS84_F) * p)
    for _ in range(_BOWRING_STEPS):
        lat = np.arctan2(z + _EP2 * _B * np.sin(beta) ** 3, p - _E2 * WGS84_A * np.cos(beta) ** 3)
        beta = np.arctan2((1.0 - WGS84_F) * np.sin(lat), np.cos(lat))
    return lat, lon


def map_to_wgs84(xy: ArrayLike, anchor: GeoAnchor) -> NDArray[np.float64]:
    """WGS 84 ``(lon, lat)`` in degrees of map-frame points ``(..., 2)`` in metres.

    Examples
    --------
    10 m north of a point on the equator (x east): 10 m over 110574.27 m per degree of latitude
    (the meridian's radius of curvature there, a (1 - e^2) = 6335439 m).

    >>> lon, lat = map_to_wgs84([0.0, 10.0], GeoAnchor(0.0, 0.0, 90.0))
    >>> abs(round(float(lon), 12)), round(float(lat) * 110574.2727, 6)
    (0.0, 10.0)
    """
    pts = np.asarray(xy, dtype=np.float64)
    shape = pts.shape
    flat = pts.reshape(-1, 2) - anchor.map_xy
    bearing = math.radians(anchor.x_axis_bearing_deg)
    sb, cb = math.sin(bearing), math.cos(bearing)
    # +x points at the bearing, +y 90 degrees counter-clockwise from it (right-handed, z up)
    east = flat[:, 0] * sb - flat[:, 1] * cb
    north = flat[:, 0] * cb + flat[:, 1] * sb
    lat0, lon0 = math.radians(anchor.lat_deg), math.radians(anchor.lon_deg)
    sl, cl, so, co = math.sin(lat0), math.cos(lat0), math.sin(lon0), math.cos(lon0)
    # ENU axes in ECEF (columns: east, north, up)
    rot = np.array([[-so, -sl * co, cl * co], [co, -sl * so, cl * so], [0.0, cl, sl]])
    enu = np.stack([east, north, np.zeros_like(east)], axis=1)
    lat, lon = _geodetic(_ecef(lat0, lon0) + enu @ rot.T)
    return np.stack([np.degrees(lon), np.degrees(lat)], axis=1).reshape(shape)


def geometries_to_wgs84(geoms: Any, anchor: GeoAnchor) -> Any:
    """Map-frame shapely geometries (one or an array) in WGS 84 ``(lon, lat)``, RFC 7946 winding.

    The map-to-ENU step is a rotation, so ring orientation survives; ``orient_polygons`` makes
    sure of it (exterior counter-clockwise, holes clockwise) as RFC 7946 section 3.1.6 asks.
    """
    out = shapely.transform(geoms, lambda xy: map_to_wgs84(xy, anchor))
    return shapely.orient_polygons(out, exterior_cw=False)

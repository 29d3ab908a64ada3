"""The output formats by name: a new export is one module with a ``FORMAT`` and one line below.

Each format with a ``route`` is served by its own ``POST /v1/<route>`` (same input and
parameters as every other); every format is offered by ``regionmap segment --format``, listed
by ``GET /v1/methods`` and in the OpenAPI document, and exported for a stored map, with its names, by
``GET /v1/maps/{id}/export/{format}``.
"""

from __future__ import annotations

from segmentation import Param
from segmentation.errors import ParameterError

from . import geojson, png, robot
from .base import OutputFormat, RegionNames

__all__ = ["FORMATS", "DEFAULT_FORMAT", "OUTPUT_PARAMS", "get_format", "OutputFormat", "RegionNames"]

FORMATS: dict[str, OutputFormat] = {f.name: f for f in (geojson.FORMAT, png.FORMAT, *robot.FORMATS)}
DEFAULT_FORMAT = "geojson"


def _distinct(params: list[Param]) -> tuple[Param, ...]:
    out: dict[str, Param] = {}
    for p in params:
        if out.setdefault(p.name, p) != p:
            raise ValueError(f"two formats declare the output parameter {p.name!r} differently")
    return tuple(out.values())


# every format's output options, each once: the service accepts all of them on every route
OUTPUT_PARAMS: tuple[Param, ...] = _distinct([p for f in FORMATS.values() for p in f.params])


def get_format(name: str) -> OutputFormat:
    """The registered format called ``name``; an unknown name lists the known ones."""
    try:
        return FORMATS[name]
    except (KeyError, TypeError) as err:
        raise ParameterError(f"unknown format {name!r}; known formats: {sorted(FORMATS)}") from err

"""What an output format is: a name, a media type, the options it reads, and its export function."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from segmentation import Param, Segmentation

__all__ = ["RegionNames", "Export", "OutputFormat"]


@dataclass(frozen=True)
class RegionNames:
    """What a person said a region is (a stored map's region; nothing for a fresh segmentation)."""

    name: str | None = None
    category: str | None = None


# (segmentation, names and categories by region id, output options) -> the file's bytes
Export = Callable[[Segmentation, Mapping[int, RegionNames], Mapping[str, Any]], bytes]


@dataclass(frozen=True)
class OutputFormat:
    """A registered export of a segmentation.

    Attributes
    ----------
    name : str
        Registry name, e.g. ``"geojson"``.
    media_type : str
        Content-Type of the bytes.
    suffix : str
        File name suffix the command line suggests, e.g. ``".geojson"``.
    route : str or None
        Path under ``/v1`` of the route that segments a posted map into this format; None for
        the formats that only make sense for a named, stored map (``GET /v1/maps/{id}/export/<name>``
        and the command line serve them).
    summary, description : str
        The route's OpenAPI summary and the format's one-line description.
    params : tuple of Param
        The output options the export reads (the service accepts every format's options
        on every route, so one query works everywhere).
    export : Export
        ``export(seg, names, options)``: the bytes; ``options`` holds every output parameter.
    """

    name: str
    media_type: str
    suffix: str
    route: str | None
    summary: str
    description: str
    params: tuple[Param, ...]
    export: Export

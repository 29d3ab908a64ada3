"""Read a request (body and query) into a :class:`~service.jobs.Job`; no map is decoded here.

Accepted bodies (:data:`ACCEPTED_MEDIA_TYPES`):

* ``multipart/form-data`` with an ``image`` part (PGM or PNG) and optionally a
  ``yaml`` part (the ROS map_server map YAML). The YAML's ``image`` value must be a
  plain file name: the uploaded ``image`` part is always what is read, and a path
  in it (``../../etc/passwd``) is refused rather than ignored. Without a ``yaml``
  part, the query's load parameters (``resolution``, ``origin``, ...) apply.
* ``image/png``, ``image/x-portable-graymap`` (also ``image/x-portable-anymap``), or
  ``application/octet-stream`` told apart by its first bytes: a bare image, with the
  query's load parameters.
* ``application/json``: a nav_msgs/OccupancyGrid message.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import PurePosixPath, PureWindowsPath

from starlette.datastructures import UploadFile
from starlette.requests import Request

from segmentation import LoadParameters
from segmentation.errors import MapFormatError, MapTooLargeError
from segmentation.io import image_size, parse_map_yaml

from .errors import UnsupportedMediaTypeError
from .jobs import Job, MapSource
from .params import Options, parse_load_parameters, parse_options
from .settings import Settings

__all__ = ["ACCEPTED_MEDIA_TYPES", "read_job", "media_type", "check_image_name", "sniff_image"]

IMAGE_MEDIA_TYPES = (
    "image/png", "image/x-portable-graymap", "image/x-portable-anymap", "application/octet-stream"
)
ACCEPTED_MEDIA_TYPES = ("multipart/form-data", *IMAGE_MEDIA_TYPES, "application/json")
FORM_PARTS = ("yaml", "image")
MAX_YAML_BYTES = 64 * 1024  # a map YAML is a few hundred bytes; PyYAML takes seconds per megabyte
_MAX_PARTS = 16
_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def media_type(content_type: str | None) -> str:
    """The media type of a Content-Type header, lower-case, without parameters."""
    return (content_type or "").split(";", 1)[0].strip().lower()


def sniff_image(data: bytes, *, declared: str) -> str:
    """``"png"`` or ``"pnm"`` by the first bytes; a body that is neither is refused.

    Raises
    ------
    MapFormatError
        ``declared`` is an image type but the bytes are another kind (or no image).
    UnsupportedMediaTypeError
        ``application/octet-stream`` whose bytes are no PNG or PGM/PPM.
    """
    if data.startswith(_PNG_MAGIC):
        kind = "png"
    elif len(data) >= 2 and data[:1] == b"P" and data[1:2] in b"2356":
        kind = "pnm"
    elif declared == "application/octet-stream":
        raise UnsupportedMediaTypeError(
            "the application/octet-stream body is neither a PNG nor a PGM/PPM image (judged by its first "
            f"bytes); accepted media types: {list(ACCEPTED_MEDIA_TYPES)}"
        )
    else:
        raise MapFormatError(f"the body is declared as {declared} but is neither a PNG nor a PGM/PPM image")
    if declared == "image/png" and kind != "png":
        raise MapFormatError("the body is declared as image/png but is a PGM/PPM image; send it as "
                             "image/x-portable-graymap")
    if declared in ("image/x-portable-graymap", "image/x-portable-anymap") and kind != "pnm":
        raise MapFormatError(f"the body is declared as {declared} but is a PNG image; send it as image/png")
    return kind


def check_image_name(name: str) -> None:
    """Refuse a YAML ``image`` value that is not a plain file name (a path, a URL, ``..``).

    Raises
    ------
    MapFormatError
        The name has a directory part, a drive or scheme, ``.``/``..``, or control characters.
    """
    plain = (
        PurePosixPath(name).name == name
        and PureWindowsPath(name).name == name
        and name not in (".", "..")
        and ":" not in name
        and all(ch.isprintable() for ch in name)
    )
    if not plain:
        raise MapFormatError(
            f"the map YAML's 'image' must be a plain file name such as map.pgm (the uploaded 'image' part "
            f"is what is read), got {name!r}"
        )


def _check_pixels(data: bytes, max_pixels: int) -> None:
    width, height = image_size(data)
    if width * height > max_pixels:
        raise MapTooLargeError(
            f"image of {width}x{height} = {width * height} pixels exceeds the maximum of {max_pixels} "
            "pixels (REGIONMAP_MAX_PIXELS)"
        )


async def _part(value: UploadFile | str) -> bytes:
    if isinstance(value, str):
        return value.encode()
    return await value.read()


async def _read_form(request: Request, settings: Settings) -> tuple[bytes, bytes | None]:
    """The ``image`` part and the ``yaml`` part (or None) of a multipart body."""
    # Starlette's own part limits answer 400 before we can list the accepted parts, so they
    # stay loose and the check below gives the 422
    async with request.form(max_files=_MAX_PARTS, max_fields=_MAX_PARTS,
                            max_part_size=settings.max_body_bytes) as form:
        unknown = sorted(set(form.keys()) - set(FORM_PARTS))
        if unknown:
            raise MapFormatError(f"unknown multipart part(s) {unknown}; accepted parts: {list(FORM_PARTS)} "
                                 "(image required)")
        for name in FORM_PARTS:
            if len(form.getlist(name)) > 1:
                raise MapFormatError(f"multipart part {name!r} is given more than once")
        if "image" not in form:
            raise MapFormatError(f"multipart body has no 'image' part (the PGM/PNG); parts given: "
                                 f"{sorted(form.keys())}")
        image = await _part(form["image"])
        yaml_text = await _part(form["yaml"]) if "yaml" in form else None
    if yaml_text is not None and len(yaml_text) > MAX_YAML_BYTES:
        raise MapTooLargeError(
            f"the map YAML part is {len(yaml_text)} bytes, more than the {MAX_YAML_BYTES} accepted; a "
            "map_server YAML holds only image, resolution, origin, negate, occupied_thresh, free_thresh "
            "and mode"
        )
    return image, yaml_text


def _yaml_load_parameters(text: bytes) -> LoadParameters:
    params = parse_map_yaml(text)
    check_image_name(params.image)
    return params


async def read_job(request: Request, settings: Settings) -> Job:
    """The :class:`Job` a segment or render request asks for.

    Query parameters are checked before the body is read whenever the media type
    already tells which of them are allowed.

    Raises
    ------
    UnsupportedMediaTypeError, MapFormatError, MapTooLargeError, ParameterError
        As :data:`service.errors.ERRORS` maps them.
    """
    media = media_type(request.headers.get("content-type"))
    query: Iterable[tuple[str, str]] = request.query_params.multi_items()
    if media not in ACCEPTED_MEDIA_TYPES:
        given = f"Content-Type {media!r}" if media else "no Content-Type"
        raise UnsupportedMediaTypeError(f"{given}; accepted media types: {list(ACCEPTED_MEDIA_TYPES)}")
    if media == "multipart/form-data":
        image, yaml_text = await _read_form(request, settings)
        load = _yaml_load_parameters(yaml_text) if yaml_text is not None else None
        options, load_texts = parse_options(query, load_keys_allowed=load is None)
        source = _image_source(image, load or parse_load_parameters(load_texts), settings)
    elif media == "application/json":
        options, _ = parse_options(query, load_keys_allowed=False)
        data = await request.body()
        if not data.strip():
            raise MapFormatError(
                "the application/json body is empty; send a nav_msgs/OccupancyGrid message as JSON"
            )
        source = MapSource("occupancy_json", data)
    else:
        options, load_texts = parse_options(query, load_keys_allowed=True)
        load = parse_load_parameters(load_texts)
        data = await request.body()
        _check_not_empty(data)
        sniff_image(data, declared=media)
        source = _image_source(data, load, settings)
    return _job(source, options, settings)


def _check_not_empty(data: bytes) -> None:
    if not data:
        raise MapFormatError("the map image is empty (0 bytes); send a PGM or PNG")


def _image_source(data: bytes, load: LoadParameters, settings: Settings) -> MapSource:
    _check_not_empty(data)
    _check_pixels(data, settings.max_pixels)
    return MapSource("image", data, load)


def _job(source: MapSource, options: Options, settings: Settings) -> Job:
    return Job(source=source, options=options, max_pixels=settings.max_pixels, max_leaves=settings.max_leaves)

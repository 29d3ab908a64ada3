"""The methods by name: :data:`METHODS`, :data:`DEFAULT_METHOD` and :func:`get_method`."""

from __future__ import annotations

from .errors import UnknownMethodError
from .methods import mi, mi_clearance, spectral
from .methods.base import Method

__all__ = ["METHODS", "DEFAULT_METHOD", "get_method"]

METHODS: dict[str, Method] = {m.name: m for m in (mi_clearance.METHOD, mi.METHOD, spectral.METHOD)}
DEFAULT_METHOD = "mi_clearance"


def get_method(name: str) -> Method:
    """The registered method called ``name``; an unknown name lists the known ones."""
    try:
        return METHODS[name]
    except (KeyError, TypeError) as err:
        raise UnknownMethodError(f"unknown method {name!r}; known methods: {sorted(METHODS)}") from err

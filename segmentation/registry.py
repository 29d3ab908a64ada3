"""The methods by name: :data:`METHODS`, :data:`ALIASES`, :data:`DEFAULT_METHOD` and :func:`get_method`."""

from __future__ import annotations

from .errors import UnknownMethodError
from .methods import clearance, clearance_walls, mi, spectral
from .methods.base import Method

__all__ = ["METHODS", "ALIASES", "DEFAULT_METHOD", "get_method"]

METHODS: dict[str, Method] = {
    m.name: m for m in (clearance_walls.METHOD, clearance.METHOD, mi.METHOD, spectral.METHOD)
}
# a former name -> the method's name: results stored under the old name still re-cut and re-segment
ALIASES: dict[str, str] = {alias: m.name for m in METHODS.values() for alias in m.aliases}
DEFAULT_METHOD = "clearance_walls"


def get_method(name: str) -> Method:
    """The registered method called ``name`` (or one of its aliases); an unknown name lists the known ones."""
    try:
        return METHODS[ALIASES.get(name, name)]
    except (KeyError, TypeError) as err:
        raise UnknownMethodError(f"unknown method {name!r}; known methods: {sorted(METHODS)}") from err

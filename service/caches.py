"""The per-process caches of what is derived from stored rows that never change.

Segmentation rows and map grids are never changed once written, and their ids are
never reused in their database, so an entry keyed by them and by the store
(``Labelling.cache_key``) never goes stale: the caches only bound memory.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Any, TypeVar, cast

__all__ = ["Lru", "SHAPES", "PLAIN_PICTURES"]

T = TypeVar("T")


class Lru:
    """A small thread-safe least-recently-used cache; ``get(key, compute)`` computes on a miss."""

    def __init__(self, size: int) -> None:
        self._items: OrderedDict[tuple[Any, ...], Any] = OrderedDict()
        self._size = size
        self._lock = threading.Lock()

    def get(self, key: tuple[Any, ...], compute: Callable[[], T]) -> T:
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return cast(T, self._items[key])
        value = compute()
        with self._lock:
            self._items[key] = value
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        return value


SHAPES = Lru(16)  # region FeatureCollections by (store, segmentation row, output options)
PLAIN_PICTURES = Lru(8)  # PNGs of a map's plain grid by (store, map id, scale)

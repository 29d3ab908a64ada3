"""Connections the server accepts: a time limit on request headers, a bound on open connections,
and at most one log line per interval about running out of file descriptors.

uvicorn's h11 protocol has no timer on a connection that is open but has not sent
complete request headers (``timeout_keep_alive`` only runs between requests), so a
client can hold any number of half-open sockets for ever. :func:`guarded_h11` makes a
protocol class that closes a connection whose headers are not complete within
``header_timeout_s`` of its opening or of the first byte of its next request (a
trickle does not re-arm it), and that, when more than ``max_connections`` are open,
closes the one that has waited longest for its headers: a client that has sent its
request keeps its connection, and a new one (a /healthz probe) gets a place.
"""

from __future__ import annotations

import asyncio
import logging
import time
from typing import Any

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol

__all__ = ["guarded_h11", "RateLimitFilter", "limit_accept_errors"]


def guarded_h11(*, header_timeout_s: float, max_connections: int) -> type[H11Protocol]:
    """An :class:`H11Protocol` subclass (uvicorn's ``http=``) with the header timeout and connection bound."""
    waiting: dict[H11Protocol, None] = {}  # connections without complete headers, oldest first

    class GuardedH11Protocol(H11Protocol):
        _header_timer: asyncio.TimerHandle | None = None

        def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
            super().connection_made(transport)
            self._await_headers()
            while len(self.connections) > max_connections and waiting:
                oldest = next(iter(waiting))
                if oldest is self:
                    break
                _drop(oldest)

        def data_received(self, data: bytes) -> None:
            super().data_received(data)
            if self.conn.their_state is h11.IDLE:
                self._await_headers()  # only arms a timer when none runs: a trickle cannot extend it
            else:
                _headers_done(self)

        def connection_lost(self, exc: Exception | None) -> None:
            _headers_done(self)
            super().connection_lost(exc)

        def _await_headers(self) -> None:
            if self._header_timer is None:
                waiting[self] = None
                self._header_timer = self.loop.call_later(header_timeout_s, _drop, self)

    def _headers_done(protocol: Any) -> None:
        timer = protocol._header_timer
        if timer is not None:
            timer.cancel()
            protocol._header_timer = None
        waiting.pop(protocol, None)

    def _drop(protocol: Any) -> None:
        _headers_done(protocol)
        if protocol.transport is not None and not protocol.transport.is_closing():
            protocol.transport.abort()  # nothing to flush: it never sent a whole request

    return GuardedH11Protocol


class RateLimitFilter(logging.Filter):
    """Pass at most one record per ``interval_s`` whose message starts with ``prefix``; the next one
    passed says how many were dropped in between. Other records pass."""

    def __init__(self, prefix: str, interval_s: float = 10.0) -> None:
        super().__init__()
        self.prefix = prefix
        self.interval_s = interval_s
        self._last = -float("inf")
        self._dropped = 0

    def filter(self, record: logging.LogRecord) -> bool:
        if not str(record.msg).startswith(self.prefix):
            return True
        now = time.monotonic()
        if now - self._last < self.interval_s:
            self._dropped += 1
            return False
        if self._dropped:
            record.msg = f"{record.msg} ({self._dropped} more like it in the last {self.interval_s:g} s)"
        self._last, self._dropped = now, 0
        return True


# asyncio logs this for every failed accept() (EMFILE: out of file descriptors), then retries
ACCEPT_ERROR = "socket.accept() out of system resource"


def limit_accept_errors(interval_s: float = 10.0) -> RateLimitFilter:
    """Install (on the ``asyncio`` logger) and return the filter that rate-limits accept errors."""
    f = RateLimitFilter(ACCEPT_ERROR, interval_s)
    logging.getLogger("asyncio").addFilter(f)
    return f

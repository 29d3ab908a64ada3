"""A pure ASGI middleware that bounds the request body, before and while it streams in."""

from __future__ import annotations

import asyncio
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .errors import BodyTimeoutError, BodyTooLargeError, error_response

__all__ = ["BodyLimitMiddleware"]


class BodyLimitMiddleware:
    """Answer 413 for a body longer than ``max_bytes``.

    A ``Content-Length`` above the limit is refused before any of the body is read.
    Otherwise (chunked uploads, or a lying header) the bytes are counted as they
    arrive and :class:`~service.errors.BodyTooLargeError` is raised from ``receive``
    as soon as the count passes the limit, so a route never holds more than
    ``max_bytes`` of one body; the error table turns it into the 413 answer.

    The whole body must also arrive within ``timeout_s`` of the request's start
    (:class:`~service.errors.BodyTimeoutError`, 408), so a client that trickles its
    upload cannot hold a connection for ever. Once the body is complete, ``receive``
    is passed through untouched (it then only reports a disconnect).
    """

    def __init__(self, app: ASGIApp, *, max_bytes: int, timeout_s: float | None = None) -> None:
        self.app = app
        self.max_bytes = max_bytes
        self.timeout_s = timeout_s

    def _too_large(self, size: str) -> BodyTooLargeError:
        return BodyTooLargeError(
            f"request body of {size} bytes exceeds the maximum of {self.max_bytes} bytes "
            "(REGIONMAP_MAX_BODY_BYTES)"
        )

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        length = _content_length(scope)
        if length is not None and length > self.max_bytes:
            await error_response(self._too_large(str(length)))(scope, receive, send)
            return
        received = 0
        started = False
        body_done = False
        loop = asyncio.get_running_loop()
        deadline = None if self.timeout_s is None else loop.time() + self.timeout_s

        async def limited_receive() -> Message:
            nonlocal received, body_done
            if body_done or deadline is None:
                message = await receive()
            else:
                try:
                    message = await asyncio.wait_for(receive(), max(deadline - loop.time(), 0.0))
                except TimeoutError:
                    raise BodyTimeoutError(
                        f"the request body did not arrive within {self.timeout_s:g} s "
                        f"({received} bytes came; REGIONMAP_BODY_TIMEOUT_S); send it in one go"
                    ) from None
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    raise self._too_large(f"more than {self.max_bytes}")
                body_done = not message.get("more_body", False)
            return message

        async def watched_send(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, limited_receive, watched_send)
        except (BodyTooLargeError, BodyTimeoutError) as err:
            # normally the app's error handler has answered already; this covers code
            # paths that let the exception escape
            if started:
                raise
            await error_response(err)(scope, receive, send)


def _content_length(scope: Scope) -> int | None:
    headers: Any = scope.get("headers", ())
    for key, value in headers:
        if key == b"content-length":
            try:
                return int(value)
            except ValueError:
                return None
    return None

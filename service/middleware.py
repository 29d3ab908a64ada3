"""A pure ASGI middleware that bounds the request body, before and while it streams in."""

from __future__ import annotations

from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .errors import BodyTooLargeError, error_response

__all__ = ["BodyLimitMiddleware"]


class BodyLimitMiddleware:
    """Answer 413 for a body longer than ``max_bytes``.

    A ``Content-Length`` above the limit is refused before any of the body is read.
    Otherwise (chunked uploads, or a lying header) the bytes are counted as they
    arrive and :class:`~service.errors.BodyTooLargeError` is raised from ``receive``
    as soon as the count passes the limit, so a route never holds more than
    ``max_bytes`` of one body; the error table turns it into the 413 answer.
    """

    def __init__(self, app: ASGIApp, *, max_bytes: int) -> None:
        self.app = app
        self.max_bytes = max_bytes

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

        async def limited_receive() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    raise self._too_large(f"more than {self.max_bytes}")
            return message

        async def watched_send(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, limited_receive, watched_send)
        except BodyTooLargeError as err:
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

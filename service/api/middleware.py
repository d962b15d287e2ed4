"""The one ASGI middleware around every request: request id, body size limit, metrics, access log.

- ``X-Request-Id``: the client's (when it is 1-128 characters of ``[A-Za-z0-9._:-]``) or a new
  one; in ``request.state.request_id``, in every answer's headers and in every problem body.
- Body limit per route: a ``Content-Length`` over it is answered 413 at once; a body streamed
  without one is cut off at the limit (413 from the route that reads it).
- One structured log line per request (``image2mesh.access``), with what the route added to
  ``request.state.log`` (category, model version...), and the request metrics.
"""
from __future__ import annotations

import json
import logging
import re
import time
import uuid
from collections.abc import Callable
from typing import Any

from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from service.api.problems import PROBLEM_JSON, TYPE_PREFIX
from service.observability import ServiceMetrics

access_log = logging.getLogger("image2mesh.access")
_REQUEST_ID = re.compile(r"[A-Za-z0-9._:-]{1,128}")


def _header(scope: Scope, name: bytes) -> str | None:
    for k, v in scope.get("headers", []):
        if k == name:
            return v.decode("latin-1")
    return None


class RequestContextMiddleware:
    """See the module docstring. ``body_limit(method, path)`` gives the byte limit of a request."""

    def __init__(self, app: ASGIApp, *, metrics: ServiceMetrics, body_limit: Callable[[str, str], int]) -> None:
        self.app = app
        self.metrics = metrics
        self.body_limit = body_limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        t0 = time.perf_counter()
        given = _header(scope, b"x-request-id")
        request_id = given if given and _REQUEST_ID.fullmatch(given) else uuid.uuid4().hex
        state = scope.setdefault("state", {})
        state["request_id"], state["log"] = request_id, {}
        method, path = scope["method"], scope["path"]
        limit = self.body_limit(method, path)
        status = [500]

        async def send_with_id(message: Message) -> None:
            if message["type"] == "http.response.start":
                status[0] = message["status"]
                message["headers"] = [*message.get("headers", []), (b"x-request-id", request_id.encode())]
            await send(message)

        received = [0]

        async def receive_limited() -> Message:
            message = await receive()
            if message["type"] == "http.request":
                received[0] += len(message.get("body", b""))
                if received[0] > limit:
                    raise HTTPException(413, f"the request body is larger than the limit of {limit} bytes")
            return message

        try:
            length = _header(scope, b"content-length")
            if length is not None and length.isdigit() and int(length) > limit:
                await self._too_large(scope, send_with_id, request_id, limit)
            else:
                await self.app(scope, receive_limited, send_with_id)
        finally:
            route = getattr(scope.get("route"), "path", None) or "unmatched"
            seconds = time.perf_counter() - t0
            self.metrics.observe_request(method, route, status[0], seconds)
            fields: dict[str, Any] = {"request_id": request_id, "method": method, "path": path, "route": route,
                                      "status": status[0], "duration_ms": round(seconds * 1e3, 3),
                                      **state.get("log", {})}
            access_log.info("%s %s %s", method, path, status[0], extra=fields)

    @staticmethod
    async def _too_large(scope: Scope, send: Send, request_id: str, limit: int) -> None:
        body = json.dumps({"type": TYPE_PREFIX + "payload-too-large", "title": "Content Too Large", "status": 413,
                           "detail": f"the request body is larger than the limit of {limit} bytes",
                           "instance": scope["path"], "request_id": request_id}).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", PROBLEM_JSON.encode()), (b"content-length", str(len(body)).encode()),
                                (b"connection", b"close")]})
        await send({"type": "http.response.body", "body": body})

"""Admission control of ``POST /reconstruct``: bounded work in flight, a bounded queue, a deadline.

Per worker process, at most ``max_inflight`` reconstructions run at once and at most ``max_queue``
wait for a slot. A request that finds the queue full is answered 503 with ``Retry-After`` at once,
before its body is read; one that waits longer than ``queue_timeout`` gets the same answer then.
Every admitted request carries a deadline (``request.state.deadline``, ``time.monotonic()`` plus
``request_timeout`` from its arrival), which the pipeline checks between its stages
(``service.inference.pipeline``): past it, the work stops and the client gets 503 with the reason.

The gate lives on the event loop (an ``asyncio.Semaphore`` and a counter, no lock needed); other
routes (``/healthz``, ``/readyz``, ``/metrics``, the registry) never wait on it, so they keep
answering while reconstructions saturate the worker.
"""
from __future__ import annotations

import asyncio
import json
import math
import time
from dataclasses import dataclass

from starlette.types import ASGIApp, Receive, Scope, Send

from service.api.problems import PROBLEM_JSON, TYPE_PREFIX
from service.observability import ServiceMetrics


@dataclass(frozen=True)
class AdmissionLimits:
    max_inflight: int
    max_queue: int
    queue_timeout: float  # seconds a request may wait for a slot
    request_timeout: float  # seconds from arrival to the end of the work
    retry_after: float  # seconds a refused client is told to wait


class Overloaded(Exception):
    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class Gate:
    """The slots and the queue of one worker (module docstring)."""

    def __init__(self, limits: AdmissionLimits) -> None:
        self.limits = limits
        self._slots = asyncio.Semaphore(limits.max_inflight)
        self.waiting = 0
        self.inflight = 0

    async def enter(self) -> None:
        """Take a slot, waiting in the queue if there is room; ``Overloaded`` otherwise."""
        if self._slots.locked():
            if self.waiting >= self.limits.max_queue:
                raise Overloaded(f"{self.inflight} reconstructions are running and {self.waiting} waiting, the most "
                                 "this worker takes")
            self.waiting += 1
            try:
                await asyncio.wait_for(self._slots.acquire(), self.limits.queue_timeout)
            except TimeoutError:
                raise Overloaded(f"no reconstruction slot came free within {self.limits.queue_timeout:g} s") from None
            finally:
                self.waiting -= 1
        else:
            await self._slots.acquire()
        self.inflight += 1

    def leave(self) -> None:
        self.inflight -= 1
        self._slots.release()


class AdmissionMiddleware:
    """Gates ``POST /reconstruct`` (module docstring); every other request passes straight through."""

    def __init__(self, app: ASGIApp, *, limits: AdmissionLimits, metrics: ServiceMetrics,
                 path: str = "/reconstruct") -> None:
        self.app = app
        self.limits = limits
        self.metrics = metrics
        self.path = path
        self._gate: Gate | None = None  # made on the event loop, at the first request

    @property
    def gate(self) -> Gate:
        if self._gate is None:
            self._gate = Gate(self.limits)
        return self._gate

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] != "POST" or scope["path"] != self.path:
            await self.app(scope, receive, send)
            return
        arrived = time.monotonic()
        gate = self.gate
        try:
            await gate.enter()
        except Overloaded as e:
            self.metrics.overloaded.inc()
            await self._refuse(scope, send, e.reason)
            return
        scope.setdefault("state", {})["deadline"] = arrived + self.limits.request_timeout
        self.metrics.inflight.inc()
        try:
            await self.app(scope, receive, send)
        finally:
            self.metrics.inflight.dec()
            gate.leave()

    async def _refuse(self, scope: Scope, send: Send, reason: str) -> None:
        request_id = scope.get("state", {}).get("request_id")
        retry = max(1, math.ceil(self.limits.retry_after))
        body = json.dumps({"type": TYPE_PREFIX + "overloaded", "title": "Service Unavailable", "status": 503,
                           "detail": f"the service is busy: {reason}; retry after {retry} s",
                           "instance": scope["path"], "request_id": request_id}).encode()
        await send({"type": "http.response.start", "status": 503,
                    "headers": [(b"content-type", PROBLEM_JSON.encode()), (b"content-length", str(len(body)).encode()),
                                (b"retry-after", str(retry).encode()), (b"connection", b"close")]})
        await send({"type": "http.response.body", "body": body})

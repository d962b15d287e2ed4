"""Prometheus metrics of one app and structured (JSON lines) logs.

Metrics live in a ``CollectorRegistry`` owned by the app (never the process-global one), so two
apps in one process (tests) do not collide. With ``--workers`` > 1 each worker has its own.
"""
from __future__ import annotations

import json
import logging
import sys
from collections.abc import Callable, Iterator
from datetime import UTC, datetime

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, generate_latest
from prometheus_client.core import GaugeMetricFamily, Metric
from prometheus_client.registry import Collector

_LATENCY_BUCKETS = (0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0)
_STAGE_BUCKETS = (0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0)


class _ActiveVersions(Collector):
    """``image2mesh_active_model_info{category, version}`` read from the pool at scrape time."""

    def __init__(self, loaded: Callable[[], dict[str, str]]) -> None:
        self._loaded = loaded

    def collect(self) -> Iterator[Metric]:
        info = GaugeMetricFamily("image2mesh_active_model_info", "The model version each category serves (1)",
                                 labels=["category", "version"])
        for category, version in sorted(self._loaded().items()):
            info.add_metric([category, version], 1.0)
        yield info


class ServiceMetrics:
    """The service's metrics: requests, latencies (per route and per stage), errors, versions."""

    def __init__(self) -> None:
        self.registry = CollectorRegistry(auto_describe=True)
        self.requests = Counter("image2mesh_requests_total", "HTTP requests", ["method", "route", "status"],
                                registry=self.registry)
        self.latency = Histogram("image2mesh_request_duration_seconds", "HTTP request latency", ["method", "route"],
                                 buckets=_LATENCY_BUCKETS, registry=self.registry)
        self.errors = Counter("image2mesh_errors_total", "HTTP responses with a status of 400 or more",
                              ["route", "status"], registry=self.registry)
        self.stages = Histogram("image2mesh_stage_duration_seconds", "Reconstruct pipeline stage latency",
                                ["stage"], buckets=_STAGE_BUCKETS, registry=self.registry)
        self.reconstructions = Counter("image2mesh_reconstructions_total", "Meshes served",
                                       ["category", "version", "format"], registry=self.registry)
        self.inflight = Gauge("image2mesh_reconstructions_in_flight", "Reconstructions admitted and not finished",
                              registry=self.registry)
        self.overloaded = Counter("image2mesh_overloaded_total", "Reconstructions refused with 503: queue full or "
                                  "no slot in time", registry=self.registry)
        self._loaded: Callable[[], dict[str, str]] = dict
        self.registry.register(_ActiveVersions(lambda: self._loaded()))

    def watch_pool(self, loaded: Callable[[], dict[str, str]]) -> None:
        """Report the versions ``loaded()`` returns (category -> version) as the active ones."""
        self._loaded = loaded

    def observe_request(self, method: str, route: str, status: int, seconds: float) -> None:
        self.requests.labels(method, route, str(status)).inc()
        self.latency.labels(method, route).observe(seconds)
        if status >= 400:
            self.errors.labels(route, str(status)).inc()

    def observe_stages(self, timings_ms: dict[str, float]) -> None:
        for stage, ms in timings_ms.items():
            self.stages.labels(stage).observe(ms / 1e3)

    def render(self) -> bytes:
        return generate_latest(self.registry)


_RESERVED = set(logging.makeLogRecord({}).__dict__) | {"message", "asctime", "color_message"}


class JsonFormatter(logging.Formatter):
    """One JSON object per line: time, level, logger, message, and every ``extra`` field."""

    def format(self, record: logging.LogRecord) -> str:
        doc = {"time": datetime.fromtimestamp(record.created, UTC).isoformat(timespec="milliseconds"),
               "level": record.levelname, "logger": record.name, "message": record.getMessage()}
        doc |= {k: v for k, v in record.__dict__.items() if k not in _RESERVED and not k.startswith("_")}
        if record.exc_info:
            doc["exception"] = self.formatException(record.exc_info)
        return json.dumps(doc, default=str)


def configure_logging(level: str = "INFO", json_lines: bool = True) -> None:
    """Send the process's logs to stderr, as JSON lines or as plain text (the serve command's)."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(JsonFormatter() if json_lines else logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    for h in list(root.handlers):
        root.removeHandler(h)
    root.addHandler(handler)
    root.setLevel(level.upper())
    logging.getLogger("alembic").setLevel(max(logging.WARNING, root.level))

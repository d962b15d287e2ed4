"""Changes of what is active, told to every replica at once (PostgreSQL's LISTEN / NOTIFY).

A change that makes another version active, or that deletes one, sends ``NOTIFY`` on ``CHANNEL``
inside its own transaction, so PostgreSQL delivers it when (and only if) the change commits.
``ChangeListener`` is a thread per worker holding one connection that ``LISTEN``s; each
notification calls ``on_change`` (the app wakes its sync loop, which loads what is active now).
The periodic sync stays as the fallback: a listener that lost its connection reconnects, and
what was changed meanwhile is found by the next poll. SQLite has no such channel: there the poll
(``IMAGE2MESH_REGISTRY_SYNC_SECONDS``) alone keeps the workers of one machine in step.
"""
from __future__ import annotations

import logging
import threading
from collections.abc import Callable

from sqlalchemy import text
from sqlalchemy.engine import URL
from sqlalchemy.orm import Session

log = logging.getLogger(__name__)

CHANNEL = "image2mesh_registry"


def notify_change(s: Session, category: str) -> None:
    """Queue a notification of ``category``'s change in ``s``'s transaction (PostgreSQL only)."""
    bind = s.get_bind()
    if bind.dialect.name == "postgresql":
        s.execute(text("SELECT pg_notify(:channel, :category)"), {"channel": CHANNEL, "category": category})


def conninfo(url: URL) -> str:
    """libpq's connection string for a SQLAlchemy PostgreSQL URL (any driver)."""
    return url.set(drivername="postgresql").render_as_string(hide_password=False)


class ChangeListener:
    """A daemon thread that LISTENs on ``CHANNEL`` and calls ``on_change(category)`` for each
    notification; reconnects after ``retry_seconds`` when the connection drops. ``stop()`` ends it
    within ``poll_seconds``."""

    def __init__(self, url: URL, on_change: Callable[[str], None], *, poll_seconds: float = 0.5,
                 retry_seconds: float = 2.0) -> None:
        self.url, self.on_change = url, on_change
        self.poll_seconds, self.retry_seconds = poll_seconds, retry_seconds
        self.listening = threading.Event()  # set while a connection is LISTENing
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="registry-listener", daemon=True)

    def start(self) -> ChangeListener:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=self.poll_seconds + 5)

    def _run(self) -> None:
        import psycopg

        while not self._stop.is_set():
            try:
                with psycopg.connect(conninfo(self.url), autocommit=True, connect_timeout=5) as conn:
                    conn.execute(f"LISTEN {CHANNEL}")
                    self.listening.set()
                    log.info("listening for registry changes")
                    while not self._stop.is_set():
                        for n in conn.notifies(timeout=self.poll_seconds):
                            self.on_change(n.payload)
            except Exception as e:  # a dropped connection, a server restarting: try again later
                log.warning("registry listener: %s; again in %.0f s", e, self.retry_seconds)
            finally:
                self.listening.clear()
            self._stop.wait(self.retry_seconds)

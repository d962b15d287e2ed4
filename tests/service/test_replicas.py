"""Replicas that agree: two ``image2mesh serve`` processes on one PostgreSQL registry and one shared
bundle store, and the workers of one ``serve --workers 2`` on SQLite. A version pushed and
activated through one is served by the other within 2 s, a rollback likewise, and no request
fails on either while they switch (a bounded load runs all along).

The measured propagation times are printed (``pytest -rP tests/service/test_replicas.py``)."""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import httpx
import pytest

from tests.service.helpers import ADMIN, drawn_gray, encode, relabel, ship, zip_folder
from tests.service.servers import Server, serving, serving_together

pytestmark = pytest.mark.slow
PROPAGATION_LIMIT = 2.0
IMAGE = encode(drawn_gray())


@dataclass
class Answer:
    target: str
    started: float
    done: float
    status: int
    version: str | None


@dataclass
class Load:
    """``clients`` threads per URL, each posting ``/reconstruct`` (car, no background removal) in a
    loop until stopped or ``limit`` seconds passed; ``fresh``: a new connection per request (so
    that the workers behind one port all get some)."""

    urls: list[str]
    clients: int = 2
    fresh: bool = False
    limit: float = 120.0
    answers: list[Answer] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._loop, args=(u,), daemon=True)
                         for u in self.urls for _ in range(self.clients)]

    def _loop(self, url: str) -> None:
        end = time.monotonic() + self.limit
        headers = {"Connection": "close"} if self.fresh else {}
        with httpx.Client(timeout=30, headers=headers) as c:
            while not self._stop.is_set() and time.monotonic() < end:
                t0 = time.monotonic()
                try:
                    r = c.post(f"{url}/reconstruct", files={"image": ("x.png", IMAGE, "image/png")},
                               data={"category": "car", "background": "none", "format": "json"})
                    status, version = r.status_code, r.headers.get("x-model-version")
                except httpx.HTTPError:
                    status, version = 0, None
                self.answers.append(Answer(url, t0, time.monotonic(), status, version))

    def __enter__(self) -> Load:
        for t in self._threads:
            t.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(60)

    def wait(self, n: int) -> None:
        target, deadline = len(self.answers) + n, time.monotonic() + 60
        while len(self.answers) < target and time.monotonic() < deadline:
            time.sleep(0.01)

    def propagation(self, url: str, version: str, since: float) -> float:
        """Seconds from ``since`` until ``url`` answered with ``version`` in every request it
        started from then on (waits up to 10 s for that to happen)."""
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            mine = [a for a in list(self.answers) if a.target == url and a.done > since and a.status == 200]
            others = [a.done for a in mine if a.version != version]
            after = [a for a in mine if not others or a.started > max(others)]
            if after and len([a for a in mine if a.started > after[0].started]) >= 5:
                return after[0].done - since
            time.sleep(0.05)
        raise AssertionError(f"{url} never answered with version {version} alone")


def switch(admin_url: str, method: str, path: str, **kw) -> float:
    """An admin call; the time it returned (the change is committed by then)."""
    r = httpx.request(method, f"{admin_url}{path}", headers=ADMIN, timeout=60, **kw)
    assert r.status_code in (200, 201, 204), r.text
    return time.monotonic()


@pytest.fixture
def shared_root(tmp_path, bundle_cache):
    return ship(bundle_cache, tmp_path)


def _push(url: str, bundle_cache, tmp_path, version: str) -> float:
    body = zip_folder(relabel(bundle_cache("car", version), tmp_path / f"v{version}", version))
    return switch(url, "POST", "/models/car/versions", files={"bundle": ("b.zip", body)}, data={"activate": "true"})


def test_two_replicas_on_postgresql_agree_within_2_s_with_no_failed_request(shared_root, bundle_cache, postgres):
    """Both started at once on an empty registry (one seeds, the other waits and finds it seeded);
    push + activate through A, seen by B; rollback through B, seen by A; activate again through
    A, seen by B; every answer of the load is a 200."""
    url = postgres.create_database("replicas")
    with serving_together(shared_root, ["a", "b"], database_url=url) as (a, b):
        for s in (a, b):
            assert httpx.get(f"{s.url}/models/car").json()["active_version"] == "1"
        times: dict[str, float] = {}
        with Load([a.url, b.url]) as load:
            load.wait(20)
            done = _push(a.url, bundle_cache, shared_root, "2")
            times["push+activate A -> B"] = load.propagation(b.url, "2", done)
            done = switch(b.url, "POST", "/models/car/rollback")
            times["rollback B -> A"] = load.propagation(a.url, "1", done)
            done = switch(a.url, "POST", "/models/car/versions/2/activate")
            times["activate A -> B"] = load.propagation(b.url, "2", done)
            load.wait(20)
        pushes = [e for e in httpx.get(f"{a.url}/models/car/audit", headers=ADMIN).json()["events"]
                  if e["action"] == "push"]
    failed = [x for x in load.answers if x.status != 200]
    print(f"replicas on PostgreSQL: {len(load.answers)} requests, {len(failed)} failed; propagation (s): "
          + ", ".join(f"{k} {v:.3f}" for k, v in times.items()))
    assert failed == []
    assert all(t <= PROPAGATION_LIMIT for t in times.values()), times
    assert sorted(e["version"] for e in pushes) == ["1", "2"]  # seeded once, not once per replica


@pytest.mark.parametrize("listen, poll", [("true", "0"), ("false", "1")], ids=["notified", "polled"])
def test_the_notification_alone_and_the_poll_alone_each_suffice(shared_root, bundle_cache, postgres, listen, poll):
    """With the poll off, the notification alone brings B in step; with notifications off, the 1 s
    poll does."""
    url = postgres.create_database("listen")
    with serving_together(shared_root, ["a", "b"], database_url=url, registry_listen=listen,
                          registry_sync_seconds=poll) as (a, b):
        with Load([b.url], clients=1) as load:
            load.wait(5)
            done = _push(a.url, bundle_cache, shared_root, "2")
            seconds = load.propagation(b.url, "2", done)
    print(f"listen={listen} poll={poll} s: propagation {seconds:.3f} s")
    assert seconds <= PROPAGATION_LIMIT


def test_workers_of_one_serve_on_sqlite_agree_within_2_s(shared_root, bundle_cache):
    """``serve --workers 2`` on SQLite: a push + activate and a rollback, each answered by one
    worker, are served by all of them within 2 s (the 1 s poll), every request a 200. The load
    opens a new connection per request, so that both workers answer."""
    with serving(shared_root, workers="2") as s:
        times = {}
        with Load([s["url"]], clients=3, fresh=True) as load:
            load.wait(20)
            done = _push(s["url"], bundle_cache, shared_root, "2")
            times["push+activate"] = load.propagation(s["url"], "2", done)
            done = switch(s["url"], "POST", "/models/car/rollback")
            times["rollback"] = load.propagation(s["url"], "1", done)
            load.wait(20)
        log = s["log"].read_text()
    assert "loaded car/2" in log and "loaded car/1" in log  # the other worker followed, by its poll
    failed = [x for x in load.answers if x.status != 200]
    print(f"workers on SQLite: {len(load.answers)} requests, {len(failed)} failed; propagation (s): "
          + ", ".join(f"{k} {v:.3f}" for k, v in times.items()))
    assert failed == []
    assert all(t <= PROPAGATION_LIMIT for t in times.values()), times


def test_a_replica_started_later_serves_what_is_active(shared_root, bundle_cache, postgres):
    url = postgres.create_database("later")
    with serving_together(shared_root, ["a"], database_url=url) as (a,):
        _push(a.url, bundle_cache, shared_root, "2")
        late = Server(shared_root, "late", database_url=url).wait_ready()
        try:
            r = httpx.post(f"{late.url}/reconstruct", files={"image": ("x.png", IMAGE, "image/png")},
                           data={"category": "car", "background": "none", "format": "json"}, timeout=30)
            assert r.status_code == 200 and r.headers["x-model-version"] == "2"
            ready = httpx.get(f"{late.url}/readyz").json()
            assert ready["providers"] == {"car": "CPUExecutionProvider", "chair": "CPUExecutionProvider"}
        finally:
            late.stop()

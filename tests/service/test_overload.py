"""A bounded load of large photos against a real server with small admission limits: no crash,
every client gets an answer (a mesh, or 503 with Retry-After at once), memory stays bounded,
/healthz keeps answering."""
from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest

from tests.service.helpers import relabel
from tests.service.servers import HealthProbe, phone_photo, rss_mb, serving

CLIENTS = 16


@pytest.mark.slow
def test_a_flood_of_phone_photos_is_answered_and_bounded(tmp_path, bundle_cache):
    relabel(bundle_cache("car", "1"), tmp_path / "models" / "car" / "1", "1")
    photo = phone_photo()
    with serving(tmp_path, max_inflight="1", max_queue="2", queue_timeout_seconds="30",
                 retry_after_seconds="2") as s:
        url, pid = s["url"], s["pid"]
        before = rss_mb(pid)
        def post(i: int) -> tuple[int, dict, float]:
            t0 = time.monotonic()
            with httpx.Client(timeout=60) as c:
                r = c.post(f"{url}/reconstruct", files={"image": (f"{i}.jpg", photo, "image/jpeg")},
                           data={"category": "car", "format": "json"})
            return r.status_code, dict(r.headers), time.monotonic() - t0

        with HealthProbe(url) as probe, ThreadPoolExecutor(CLIENTS) as pool:
            results = list(pool.map(post, range(CLIENTS)))
        after = rss_mb(pid)
        assert s["process"].poll() is None  # still up
        assert httpx.get(f"{url}/readyz").status_code == 200
    codes = [c for c, _, _ in results]
    assert set(codes) <= {200, 503} and codes.count(200) >= 3 and codes.count(503) >= 1, codes
    refused = [(h, t) for c, h, t in results if c == 503]
    assert all(h.get("retry-after") == "2" and h["content-type"].startswith("application/problem+json")
               for h, _ in refused)
    assert probe.seconds and probe.failures == 0
    assert max(probe.seconds) < 1.0, max(probe.seconds)  # generous: bench_overload.py measures the real figure
    assert after - before < 600, (before, after)

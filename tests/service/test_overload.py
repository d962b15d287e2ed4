"""A bounded load of large photos against a real server with small admission limits: no crash,
every client gets an answer (a mesh, or 503 with Retry-After at once), memory stays bounded,
/healthz keeps answering."""
from __future__ import annotations

import io
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import numpy as np
import pytest
from PIL import Image

from tests.service.helpers import relabel
from tests.service.servers import HealthProbe, serving

CLIENTS = 16


def phone_photo(seed: int = 0) -> bytes:
    """A 12 MP (3024 x 4032) JPEG: a dark car-like blob on a textured street, about 2 MB."""
    rng = np.random.default_rng(seed)
    small = rng.integers(60, 200, (63, 84, 3)).astype(np.uint8)
    small[25:45, 20:60] = (150, 20, 30)
    img = Image.fromarray(small).resize((3024, 4032), Image.Resampling.BICUBIC)
    buf = io.BytesIO()
    img.save(buf, format="JPEG", quality=92)
    return buf.getvalue()


def rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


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

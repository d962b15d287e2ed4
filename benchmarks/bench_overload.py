"""Saturation of one worker by large photos: what the clients get, how fast a refusal comes, whether
/healthz keeps answering, and the worker's memory.

With the project installed (``make venv``)::

    python benchmarks/bench_overload.py [--clients 32] [--inflight 2] [--queue 8]

Starts ``image2mesh serve`` on the shipped models (a fresh registry in a temporary folder) with
the given admission limits, sends ``--clients`` concurrent ``POST /reconstruct`` of a 12 MP
(3024 x 4032) JPEG, ``background=auto``, JSON, while a probe asks ``/healthz``, ``/readyz`` and
``/metrics`` in turn every 50 ms, and prints a table. Nothing here is a pass/fail test
(tests/service/test_overload.py is).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.service.servers import HealthProbe, phone_photo, rss_mb, serving  # noqa: E402


def pct(values: list[float], q: float) -> float:
    return float(statistics.quantiles(values, n=100)[q - 1]) if len(values) > 1 else (values[0] if values else 0.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clients", type=int, default=32)
    ap.add_argument("--inflight", type=int, default=2)
    ap.add_argument("--queue", type=int, default=8)
    args = ap.parse_args()
    photo = phone_photo()
    with tempfile.TemporaryDirectory() as tmp, serving(Path(tmp), models_dir=str(ROOT / "models"),
                                                       max_inflight=str(args.inflight),
                                                       max_queue=str(args.queue)) as s:
        url, pid = s["url"], s["pid"]
        before = rss_mb(pid)
        def post(i: int) -> tuple[int, float]:
            t0 = time.monotonic()
            with httpx.Client(timeout=120) as c:
                r = c.post(f"{url}/reconstruct", files={"image": (f"{i}.jpg", photo, "image/jpeg")},
                           data={"category": "car", "format": "json"})
            return r.status_code, (time.monotonic() - t0) * 1e3

        t0 = time.monotonic()
        with HealthProbe(url) as probe, ThreadPoolExecutor(args.clients) as pool:
            results = list(pool.map(post, range(args.clients)))
        wall = time.monotonic() - t0
        health = [1e3 * t for t in probe.seconds]
        after = rss_mb(pid)
        alive = s["process"].poll() is None
    ok = [t for c, t in results if c == 200]
    busy = [t for c, t in results if c == 503]
    other = [c for c, _ in results if c not in (200, 503)]
    print(f"# Overload: {args.clients} clients, 12 MP JPEG ({len(photo):,} bytes), inflight {args.inflight}, "
          f"queue {args.queue}\n")
    print("| what | value |\n|---|---|")
    print(f"| answered 200 | {len(ok)} (latency p50 {pct(ok, 50):.0f} ms, max {max(ok, default=0):.0f} ms) |")
    print(f"| answered 503 + Retry-After | {len(busy)} (latency p50 {pct(busy, 50):.0f} ms, "
          f"max {max(busy, default=0):.0f} ms) |")
    print(f"| other answers | {other or 'none'} |")
    print(f"| wall time of the flood | {wall:.2f} s |")
    print(f"| /healthz, /readyz, /metrics during it | {len(health)} probes, p50 {pct(health, 50):.1f} ms, "
          f"max {max(health):.1f} ms, "
          f"{probe.failures} not 200 |")
    print(f"| worker RSS | {before:.0f} MB before, {after:.0f} MB after |")
    print(f"| worker alive after | {alive} |")


if __name__ == "__main__":
    main()

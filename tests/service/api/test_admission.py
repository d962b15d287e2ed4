"""Admission control of POST /reconstruct: bounded in flight, bounded queue, 503 + Retry-After at once,
a time budget; the other routes keep answering."""
import asyncio
import threading
import time

import pytest

import service.api.routes.reconstruct as route
from service.api.admission import AdmissionLimits, Gate, Overloaded
from tests.service.helpers import drawn_gray, encode, make_settings, post_image


def limits(inflight=1, queue=1, queue_timeout=0.5):
    return AdmissionLimits(max_inflight=inflight, max_queue=queue, queue_timeout=queue_timeout, request_timeout=10,
                           retry_after=1)


def test_the_gate_queues_up_to_its_bound_then_refuses_at_once():
    async def scenario():
        gate = Gate(limits(inflight=1, queue=1))
        await gate.enter()  # the one slot
        waiter = asyncio.create_task(gate.enter())
        await asyncio.sleep(0.01)
        assert gate.waiting == 1 and not waiter.done()
        t0 = time.monotonic()
        with pytest.raises(Overloaded, match="1 waiting"):
            await gate.enter()  # the queue is full
        assert time.monotonic() - t0 < 0.1  # at once, not after the queue timeout
        gate.leave()
        await asyncio.wait_for(waiter, 1)
        assert gate.inflight == 1 and gate.waiting == 0
        gate.leave()

    asyncio.run(scenario())


def test_a_queued_request_gives_up_after_the_queue_timeout():
    async def scenario():
        gate = Gate(limits(inflight=1, queue=4, queue_timeout=0.05))
        await gate.enter()
        with pytest.raises(Overloaded, match="within 0.05 s"):
            await gate.enter()
        assert gate.waiting == 0 and gate.inflight == 1

    asyncio.run(scenario())


@pytest.fixture
def held(monkeypatch):
    """Make each reconstruction wait until the test lets it go (the gate and the app stay real)."""
    go, started = threading.Event(), threading.Event()
    real = route.reconstruct_image

    def slow(*args, **kwargs):
        started.set()
        assert go.wait(10)
        return real(*args, **kwargs)

    monkeypatch.setattr(route, "reconstruct_image", slow)
    return go, started


def test_past_the_queue_503_with_retry_after_and_health_still_answers(tmp_path, models_dir, client_for, held):
    go, started = held
    client = client_for(make_settings(tmp_path, models_dir, max_inflight=1, max_queue=0, retry_after_seconds=3))
    png = encode(drawn_gray())
    first: dict = {}
    t = threading.Thread(target=lambda: first.setdefault("r", post_image(client, png, category="car")))
    t.start()
    assert started.wait(10)
    t0 = time.monotonic()
    r = post_image(client, png, category="car")
    assert time.monotonic() - t0 < 2
    assert r.status_code == 503 and r.headers["retry-after"] == "3"
    assert r.headers["content-type"].startswith("application/problem+json")
    assert r.json()["type"].endswith("overloaded") and "busy" in r.json()["detail"]
    assert client.get("/healthz").status_code == 200 and client.get("/readyz").status_code == 200
    assert "image2mesh_overloaded_total 1.0" in client.get("/metrics").text
    go.set()
    t.join(10)
    assert first["r"].status_code == 200
    assert post_image(client, png, category="car").status_code == 200  # the slot came back


def test_a_reconstruction_past_its_time_budget_stops_with_503(tmp_path, models_dir, client_for):
    client = client_for(make_settings(tmp_path, models_dir, request_timeout_seconds=0.000001))
    r = post_image(client, encode(drawn_gray()), category="car")
    assert r.status_code == 503 and r.json()["type"].endswith("deadline-exceeded")
    assert "time budget" in r.json()["detail"] and r.headers["retry-after"]

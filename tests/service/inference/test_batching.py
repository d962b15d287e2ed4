"""Dynamic batching of the heads (``service.inference.batching``): requests that come together
share runs and each gets exactly its own answer; a lone request runs at once; an error reaches
every request of its batch."""
from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from service.inference.batching import HeadsBatcher
from service.inference.model import load_model
from service.inference.sessions import SessionConfig

MODELS = Path(__file__).resolve().parents[3] / "models"


@pytest.fixture(scope="module")
def car():
    return load_model(sorted((MODELS / "car").iterdir())[-1], SessionConfig(batching=True))


def test_concurrent_requests_share_runs_and_get_their_own_rows(car) -> None:
    rng = np.random.default_rng(0)
    latents = [rng.normal(0, 1, (2, 2048)).astype(np.float32) for _ in range(24)]
    alone = [(car.classify(z), car.regress(z), car.decoder.run(["reconstruction"], {"latent": z[:1]})[0])
             for z in latents]
    before = car.batcher.batches
    start = threading.Barrier(len(latents))

    def ask(z: np.ndarray):
        start.wait()
        return car.batcher.run(z)
    with ThreadPoolExecutor(len(latents)) as pool:
        answers = list(pool.map(ask, latents))
    runs = car.batcher.batches - before
    assert runs < len(latents)  # some requests shared a run
    assert max(a.requests for a in answers) > 1
    for (logits, kappa, rec), a in zip(alone, answers, strict=True):
        np.testing.assert_allclose(a.logits, logits, rtol=1e-4, atol=1e-4)
        np.testing.assert_allclose(a.kappa, kappa, rtol=1e-4, atol=1e-5)
        np.testing.assert_allclose(a.reconstruction, rec, rtol=1e-4, atol=1e-5)
        assert set(a.timings_ms) == {"novelty", "classifier", "regressor"}


def test_a_lone_request_runs_at_once(car) -> None:
    z = np.zeros((2, 2048), np.float32)
    before = car.batcher.batches
    a = car.batcher.run(z)
    assert car.batcher.batches == before + 1 and a.requests == 1 and a.rows == 2


def test_rows_per_run_are_bounded_and_errors_reach_the_whole_batch() -> None:
    seen: list[int] = []
    gate = threading.Event()

    def heads(latent: np.ndarray, first_rows: list[int]):
        seen.append(len(latent))
        gate.wait(5)
        if (latent == -1).any():
            raise ValueError("bad row")
        return latent[:, :3], latent[:, :5], None, {"classifier": 0.0}
    batcher = HeadsBatcher(heads, max_rows=4)
    with ThreadPoolExecutor(8) as pool:
        first = pool.submit(batcher.run, np.ones((2, 8), np.float32))
        time.sleep(0.05)  # the first run is going: the next ones queue
        rest = [pool.submit(batcher.run, np.full((2, 8), i, np.float32)) for i in range(2, 7)]
        time.sleep(0.05)
        gate.set()
        assert first.result().logits.shape == (2, 3)
        for i, f in zip(range(2, 7), rest, strict=True):
            assert (f.result().kappa == i).all()
    assert max(seen) <= 4 and sum(seen) == 12
    failing = HeadsBatcher(heads)
    with pytest.raises(ValueError, match="bad row"):
        failing.run(np.full((1, 8), -1, np.float32))
    assert failing.run(np.ones((1, 8), np.float32)).rows == 1  # the batcher goes on after an error

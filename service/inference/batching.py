"""Dynamic batching of the heads: concurrent requests of one model version share one run of the
decoder, classifier and regressor, as Triton's dynamic batcher does, without a timer.

At batch 1-2 the heads are bound by reading their weights (8.6 and 12.3 MB of float32): a run of
16 rows costs about twice a run of 2 (BENCHMARKS.md), so requests that arrive together should
share it. A request that finds the heads idle runs them at once on its own rows, so a lone request
waits for nothing; requests that arrive while a run is going queue, and the first of them leads
the next run with all the queued rows (at most ``max_rows``), then hands the lead to the next
request still queued. Every request gets its own rows back, and each session's time in its batch.
An error in a run reaches every request of that batch.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import onnxruntime as ort

#: one run of the heads on the rows of a batch: latents (n, 2048) and, per request, the row of its
#: novelty image -> (logits (n, K), kappa (n, 96 + K), reconstructions (m, 1, H, W) or None,
#: {session: milliseconds})
HeadsRun = Callable[[np.ndarray, list[int]], tuple[np.ndarray, np.ndarray, np.ndarray | None, dict[str, float]]]


@dataclass
class HeadsAnswer:
    """One request's share of a batch: its rows of logits and kappa, its decoder output (1, 1, H,
    W) or None, the sessions' milliseconds, and how many requests and rows the batch held."""

    logits: np.ndarray
    kappa: np.ndarray
    reconstruction: np.ndarray | None
    timings_ms: dict[str, float]
    requests: int
    rows: int


@dataclass
class _Item:
    latent: np.ndarray
    done: threading.Event = field(default_factory=threading.Event)
    answer: HeadsAnswer | None = None
    error: BaseException | None = None
    lead: bool = False  # set with ``done`` when this request is to lead the next run


class HeadsBatcher:
    """See the module docstring; ``run(latent)`` is safe to call from any number of threads."""

    def __init__(self, run_heads: HeadsRun, max_rows: int = 32) -> None:
        self._run_heads = run_heads
        self.max_rows = max_rows
        self._lock = threading.Lock()
        self._pending: list[_Item] = []
        self._running = False
        self.batches = 0  # runs made, for the tests and the benchmarks
        self.batched_requests = 0

    def run(self, latent: np.ndarray) -> HeadsAnswer:
        """The heads' answer to this request's latent rows (r, 2048), the first row's decoder output."""
        item = _Item(np.asarray(latent, np.float32))
        with self._lock:
            self._pending.append(item)
            lead = not self._running
            self._running = True
        if not lead:
            item.done.wait()
            if not item.lead:
                if item.error is not None:
                    raise item.error
                assert item.answer is not None
                return item.answer
        self._lead()
        if item.error is not None:
            raise item.error
        assert item.answer is not None
        return item.answer

    def _take(self) -> list[_Item]:
        batch: list[_Item] = []
        rows = 0
        while self._pending and (not batch or rows + len(self._pending[0].latent) <= self.max_rows):
            rows += len(self._pending[0].latent)
            batch.append(self._pending.pop(0))
        return batch

    def _lead(self) -> None:
        with self._lock:
            batch = self._take()  # the leader's own request is the first pending one
        try:
            starts = np.cumsum([0] + [len(i.latent) for i in batch])
            logits, kappa, rec, ms = self._run_heads(np.concatenate([i.latent for i in batch]),
                                                     [int(s) for s in starts[:-1]])
            for j, it in enumerate(batch):
                lo, hi = starts[j], starts[j + 1]
                it.answer = HeadsAnswer(logits=logits[lo:hi], kappa=kappa[lo:hi],
                                        reconstruction=None if rec is None else rec[j:j + 1], timings_ms=ms,
                                        requests=len(batch), rows=int(starts[-1]))
        except BaseException as e:  # every request of the batch hears of it
            for it in batch:
                it.error = e
        with self._lock:
            self.batches += 1
            self.batched_requests += len(batch)
            if self._pending:
                nxt = self._pending[0]
                nxt.lead = True
                nxt.done.set()
            else:
                self._running = False
        for it in batch[1:]:
            it.done.set()


def timed_run(decoder: ort.InferenceSession | None, classifier: ort.InferenceSession,
              regressor: ort.InferenceSession) -> HeadsRun:
    """The ``HeadsRun`` of three onnxruntime sessions (the decoder may be None)."""
    def run(latent: np.ndarray, first_rows: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray | None,
                                                                 dict[str, float]]:
        t0 = time.perf_counter()
        rec = None
        if decoder is not None:
            rec = decoder.run(["reconstruction"], {"latent": latent[first_rows]})[0]
        t1 = time.perf_counter()
        logits = classifier.run(["logits"], {"latent": latent})[0]
        t2 = time.perf_counter()
        kappa = regressor.run(["kappa"], {"latent": latent})[0]
        t3 = time.perf_counter()
        ms = {"novelty": (t1 - t0) * 1e3, "classifier": (t2 - t1) * 1e3, "regressor": (t3 - t2) * 1e3}
        return logits, kappa, rec, ms
    return run

"""Images per second and peak memory of writing a synthetic data set.

usage: python benchmarks/bench_data.py GRAPH_NPZ [--count 5000] [--workers 2]
"""
from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

from training.data.write import DataSettings, write_dataset


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("graph", type=Path)
    ap.add_argument("--count", type=int, default=5000)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        m = write_dataset(args.graph, Path(tmp), DataSettings(count=args.count), workers=args.workers)
        dt = time.perf_counter() - t0
        size = sum(p.stat().st_size for p in Path(tmp).iterdir())
    self_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    child_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"{m['count']} samples of {m['category']} (K={m['nodes']}) in {dt:.1f} s: {m['count'] / dt:.1f} images/s "
          f"with {args.workers} workers; {size / 2**20:.1f} MiB on disk; peak RSS {self_mb:.0f} MB (parent), "
          f"{child_mb:.0f} MB (largest worker)")


if __name__ == "__main__":
    main()

"""Seconds per epoch of the three networks, to size the training presets.

usage: python benchmarks/bench_train.py [--samples 3500] [--nodes 30] [--threads 1 2] [--cae-batch 32]
       [--head-batch 64] [--epochs 2]

Random images and targets of the real shapes (the cost does not depend on the values). Prints,
per thread count, the seconds of one autoencoder epoch (training plus the test-split loss), of
one classifier and one regressor epoch, and what the presets' epochs would cost at that rate.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from training.learn.engine import autoencoder_loss, train_autoencoder_epoch, train_head_epoch
from training.learn.nets import build_cae, build_classifier, build_classifier_loss, build_regressor
from training.learn.train import PRESETS


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=3500, help="training samples (the test split is 3/7 of it)")
    ap.add_argument("--nodes", type=int, default=30)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--cae-batch", type=int, default=32)
    ap.add_argument("--head-batch", type=int, default=64)
    ap.add_argument("--epochs", type=int, default=2, help="epochs timed per network (the median is printed)")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    images = rng.integers(0, 256, (args.samples, 220, 220), dtype=np.uint8)
    test_images = images[: args.samples * 3 // 7]
    z = torch.rand((args.samples, 2048))
    label = torch.from_numpy(rng.integers(0, args.nodes, args.samples))
    kappa = torch.rand((args.samples, 96 + args.nodes))
    for threads in args.threads:
        torch.set_num_threads(threads)
        torch.manual_seed(0)
        cae, cls, reg = build_cae(), build_classifier(args.nodes), build_regressor(args.nodes)
        opts = [torch.optim.Adam(m.parameters(), lr=1e-3) for m in (cae, cls, reg)]
        times: dict[str, list[float]] = {"cae": [], "classifier": [], "regressor": []}
        for epoch in range(args.epochs):
            g = torch.Generator().manual_seed(epoch)
            t0 = time.perf_counter()
            train_autoencoder_epoch(cae, images, opts[0], args.cae_batch, g)
            autoencoder_loss(cae, test_images)
            t1 = time.perf_counter()
            train_head_epoch(cls, build_classifier_loss(), z, label, opts[1], args.head_batch, g)
            t2 = time.perf_counter()
            train_head_epoch(reg, torch.nn.MSELoss(), z, kappa, opts[2], args.head_batch, g)
            t3 = time.perf_counter()
            for k, dt in zip(times, (t1 - t0, t2 - t1, t3 - t2), strict=True):
                times[k].append(dt)
        per = {k: float(np.median(v)) for k, v in times.items()}
        print(f"threads {threads}: {args.samples} samples, cae {per['cae']:.2f} s/epoch (batch {args.cae_batch}), "
              f"classifier {per['classifier']:.2f} s, regressor {per['regressor']:.2f} s (batch {args.head_batch})")
        for name, p in PRESETS.items():
            total = (per["cae"] * p.cae_epochs + per["classifier"] * p.classifier_epochs
                     + per["regressor"] * p.regressor_epochs)
            print(f"  preset {name}: {p.cae_epochs}/{p.classifier_epochs}/{p.regressor_epochs} epochs ~ "
                  f"{total / 60:.1f} min")


if __name__ == "__main__":
    main()

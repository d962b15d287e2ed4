"""One epoch of training or evaluation, for the autoencoder and for a head on frozen latents.

Images stay uint8 (N, 220, 220) in memory (a quarter of float32) and become the network input
of ``service.imaging.preprocess.to_network_input`` one batch at a time. Shuffling draws from a
``torch.Generator`` the caller seeds per (stage, epoch), so a resumed run sees the same batches
as an uninterrupted one. Losses returned are means over samples (batch means weighted by size).

Mirror augmentation (``mirror=True``, beyond the paper): each training image is replaced by its
left-right mirror image with probability 1/2, drawn from the same generator. Every model of a
category is mirror-symmetric, so the mirror image of a view is a view of the same object: the same
node and kappa (``service.inference.model``).
"""
from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import torch
from torch import nn

from service.imaging.preprocess import to_network_input

Progress = Callable[[int], None]


def batches(n: int, batch_size: int, generator: torch.Generator | None = None) -> Iterator[torch.Tensor]:
    """Index tensors (b,) int64 covering 0..n-1 once: shuffled with ``generator``, else in order."""
    if batch_size < 1:
        raise ValueError(f"batch size must be at least 1, got {batch_size}")
    order = torch.randperm(n, generator=generator) if generator is not None else torch.arange(n)
    for start in range(0, n, batch_size):
        yield order[start:start + batch_size]


def image_batch(images: np.ndarray, idx: torch.Tensor, flip: torch.Tensor | None = None) -> torch.Tensor:
    """float32 (b, 1, 220, 220) in [-1, 1] from uint8 images (N, 220, 220) at indices idx (b,);
    the images where ``flip`` (b,) bool is true left-right mirrored."""
    batch = images[idx.numpy()]
    if flip is not None and bool(flip.any()):
        batch = batch.copy()
        rows = flip.numpy()
        batch[rows] = mirrored(batch[rows])
    return torch.from_numpy(to_network_input(batch))


def _flips(idx: torch.Tensor, generator: torch.Generator, mirror: bool) -> torch.Tensor | None:
    """(b,) bool, each true with probability 1/2, drawn from ``generator``; None without ``mirror``."""
    return torch.rand(len(idx), generator=generator) < 0.5 if mirror else None


def mirrored(images: np.ndarray) -> np.ndarray:
    """uint8 (N, 220, 220): the left-right mirror images of ``images`` (a view, no copy)."""
    return images[:, :, ::-1]


def _optimise(n: int, batch_size: int, generator: torch.Generator, optimizer: torch.optim.Optimizer,
              batch_loss: Callable[[torch.Tensor], torch.Tensor], progress: Progress | None = None,
              clip: float | None = None) -> float:
    """One epoch of optimizer steps on ``batch_loss(idx)`` over shuffled batches; mean loss.
    ``clip``: rescale the gradients to at most this global norm before each step."""
    total, seen = 0.0, 0
    params = [p for group in optimizer.param_groups for p in group["params"]]
    for idx in batches(n, batch_size, generator):
        loss = batch_loss(idx)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if clip is not None:
            nn.utils.clip_grad_norm_(params, clip)
        optimizer.step()
        total += loss.item() * len(idx)
        seen += len(idx)
        if progress:
            progress(len(idx))
    return total / max(seen, 1)


def train_autoencoder_epoch(cae: nn.Module, images: np.ndarray, optimizer: torch.optim.Optimizer, batch_size: int,
                            generator: torch.Generator, progress: Progress | None = None,
                            mirror: bool = False, targets: np.ndarray | None = None) -> float:
    """One epoch of MSE reconstruction training; images uint8 (N, 220, 220), and ``targets`` the
    pictures to draw from them (the same shape; None: the images themselves). Mean loss."""
    cae.train()

    def batch_loss(idx: torch.Tensor) -> torch.Tensor:
        flips = _flips(idx, generator, mirror)
        x = image_batch(images, idx, flips)
        return nn.functional.mse_loss(cae(x), x if targets is None else image_batch(targets, idx, flips))

    return _optimise(len(images), batch_size, generator, optimizer, batch_loss, progress)


@torch.no_grad()
def autoencoder_loss(cae: nn.Module, images: np.ndarray, batch_size: int = 128,
                     targets: np.ndarray | None = None) -> float:
    """Mean squared reconstruction error over images uint8 (N, 220, 220) (all pixels), against
    ``targets`` where given."""
    cae.eval()
    total = 0.0
    for idx in batches(len(images), batch_size):
        x = image_batch(images, idx)
        y = x if targets is None else image_batch(targets, idx)
        total += float(nn.functional.mse_loss(cae(x), y, reduction="sum"))
    return total / max(images.size, 1)


@torch.no_grad()
def encode(encoder: nn.Module, images: np.ndarray, batch_size: int = 128) -> torch.Tensor:
    """Latents (N, 2048) float32 of images uint8 (N, 220, 220), encoder in eval mode."""
    encoder.eval()
    out = [encoder(image_batch(images, idx)) for idx in batches(len(images), batch_size)]
    return torch.cat(out) if out else torch.zeros((0, 2048))


def train_head_epoch(head: nn.Module, loss_fn: nn.Module, latents: torch.Tensor, targets: torch.Tensor,
                     optimizer: torch.optim.Optimizer, batch_size: int, generator: torch.Generator) -> float:
    """One epoch of a head on fixed latents (N, 2048) and targets (N, ...); mean loss."""
    head.train()
    return _optimise(len(latents), batch_size, generator, optimizer,
                     lambda idx: loss_fn(head(latents[idx]), targets[idx]))


@torch.no_grad()
def head_outputs(head: nn.Module, latents: torch.Tensor, batch_size: int = 512) -> torch.Tensor:
    """The head's outputs on latents (N, 2048), in eval mode, in order."""
    head.eval()
    out = [head(latents[idx]) for idx in batches(len(latents), batch_size)]
    return torch.cat(out)


@torch.no_grad()
def head_loss(head: nn.Module, loss_fn: nn.Module, latents: torch.Tensor, targets: torch.Tensor,
              batch_size: int = 512) -> tuple[float, torch.Tensor]:
    """(mean loss, outputs) of a head on latents (N, 2048) against targets (N, ...)."""
    if len(latents) == 0:
        return float("nan"), torch.zeros((0,))
    outputs = head_outputs(head, latents, batch_size)
    return float(loss_fn(outputs, targets)), outputs


def joint_losses(models: dict[str, nn.Module], losses: dict[str, nn.Module], x: torch.Tensor, label: torch.Tensor,
                 kappa: torch.Tensor, y: torch.Tensor | None = None, heads: torch.Tensor | None = None,
                 align: bool = False) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """(reconstruction MSE against ``y`` (default x), classifier loss, regressor MSE, logits,
    alignment) of one batch through the shared encoder: the objectives of the joint fine-tuning
    stage. ``heads`` (b,) bool: the rows the heads' losses are taken on (default all; none: 0).
    ``align``: the alignment term, the MSE of each latent from the latent of its clean render ``y``
    (held fixed), so that a photo-like picture lands where its clean render does; else 0."""
    z = models["cae"].encoder(x)
    logits = models["classifier"](z)
    rec = nn.functional.mse_loss(models["cae"].decoder(z), x if y is None else y)
    zero = rec.new_zeros(())
    rows = slice(None) if heads is None else heads
    if heads is not None and not bool(heads.any()):
        cls = reg = zero
    else:
        cls = losses["classifier"](logits[rows], label[rows])
        reg = losses["regressor"](models["regressor"](z[rows]), kappa[rows])
    alignment = zero
    if align and y is not None:
        with torch.no_grad():
            anchor = models["cae"].encoder(y)
        alignment = nn.functional.mse_loss(z, anchor)
    return rec, cls, reg, logits, alignment


def train_joint_epoch(models: dict[str, nn.Module], losses: dict[str, nn.Module], images: np.ndarray,
                      labels: torch.Tensor, kappa: torch.Tensor, optimizer: torch.optim.Optimizer, batch_size: int,
                      generator: torch.Generator, weights: tuple[float, float, float],
                      clip: float | None = None, mirror: bool = False, targets: np.ndarray | None = None,
                      heads: np.ndarray | None = None, align_weight: float = 0.0) -> float:
    """One epoch of ``w_rec L_rec + w_cls L_cls + w_reg L_reg (+ align_weight L_align)``, encoder,
    decoder and both heads trained together (gradient norm clipped to ``clip``; the reconstruction
    drawn against ``targets`` where given; the heads' losses on the rows ``heads`` (n,) bool only,
    where given; ``joint_losses``); mean weighted loss."""
    for m in models.values():
        m.train()

    def batch_loss(idx: torch.Tensor) -> torch.Tensor:
        flips = _flips(idx, generator, mirror)
        x = image_batch(images, idx, flips)
        y = None if targets is None else image_batch(targets, idx, flips)
        rows = None if heads is None else torch.from_numpy(heads)[idx]
        rec, cls, reg, _, alignment = joint_losses(models, losses, x, labels[idx], kappa[idx], y, rows,
                                                   align=align_weight > 0)
        return weights[0] * rec + weights[1] * cls + weights[2] * reg + align_weight * alignment

    return _optimise(len(images), batch_size, generator, optimizer, batch_loss, clip=clip)


@torch.no_grad()
def joint_test(models: dict[str, nn.Module], losses: dict[str, nn.Module], images: np.ndarray, labels: torch.Tensor,
               kappa: torch.Tensor, batch_size: int = 128, targets: np.ndarray | None = None) -> dict[str, float]:
    """Mean reconstruction (against ``targets`` where given), classifier and regressor losses and
    the index accuracy on a split."""
    for m in models.values():
        m.eval()
    sums = np.zeros(4)
    for idx in batches(len(images), batch_size):
        y = None if targets is None else image_batch(targets, idx)
        rec, cls, reg, logits, _ = joint_losses(models, losses, image_batch(images, idx), labels[idx], kappa[idx], y)
        sums += np.array([float(rec), float(cls), float(reg), float((logits.argmax(1) == labels[idx]).sum())
                          / len(idx)]) * len(idx)
    rec, cls, reg, acc = (float(v) for v in sums / max(len(images), 1))
    return {"reconstruction": rec, "classifier": cls, "regressor": reg, "accuracy": acc}

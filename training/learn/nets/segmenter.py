"""The learned cut-out's network (``service.imaging.segment``): a small U-Net.

Four levels of two 3x3 convolutions (batch norm, ReLU) of ``channels`` each, max pooling between
them, bilinear upsampling and the skip connection on the way up, and a 1x1 convolution to one logit
a pixel. RGB in [-0.5, 0.5], (N, 3, 96, 128) -> (N, 1, 96, 128); 8/16/32/64 channels are 122 k
weights, about 0.5 MB of ONNX.
"""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

CHANNELS = (8, 16, 32, 64)


def _block(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out),
                         nn.ReLU(inplace=True), nn.Conv2d(c_out, c_out, 3, padding=1, bias=False),
                         nn.BatchNorm2d(c_out), nn.ReLU(inplace=True))


class SegmenterNet(nn.Module):
    def __init__(self, channels: tuple[int, ...] = CHANNELS) -> None:
        super().__init__()
        self.channels = tuple(channels)
        ins = (3, *channels[:-1])
        self.downs = nn.ModuleList(_block(c_in, c_out) for c_in, c_out in zip(ins, channels, strict=True))
        self.ups = nn.ModuleList(_block(channels[i + 1] + channels[i], channels[i]) for i in range(len(channels) - 1))
        self.head = nn.Conv2d(channels[0], 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        skips = []
        for i, down in enumerate(self.downs):
            x = down(x if i == 0 else F.max_pool2d(x, 2))
            skips.append(x)
        for i in reversed(range(len(self.ups))):
            x = F.interpolate(x, size=skips[i].shape[-2:], mode="bilinear", align_corners=False)
            x = self.ups[i](torch.cat([x, skips[i]], 1))
        return self.head(x)

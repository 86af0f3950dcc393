"""Stage 1's colour augmentation: each training image in a random channel order and tint.

f1 is four 3x3 convolutions without downsampling, so each map value sees a 9x9 px patch
plus the 7x7 attention kernel: it tells the bowl from the table by local colour and
texture. Trained only on frames of brown (granular) food, it misplaces the centroid on blue
liquid and red semi-solid food. Permuting the RGB channels per image turns the brown food
into blue and red foods (and every bowl into other colours) while the pile's texture and
the bowl's shape stay; random per-channel gains and a brightness offset cover the tints in
between. The masks are unchanged: colour moves no pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass(frozen=True)
class ColourJitter:
    """Per-image random channel order, per-channel gain and brightness offset."""

    gain_range: tuple[float, float] = (0.7, 1.3)  # multiplies each channel of an image
    brightness: float = 0.1  # ± offset added to all channels, on the [0, 1] scale

    def __call__(self, images: torch.Tensor) -> torch.Tensor:
        """Jittered copy of float images (batch, 3, H, W) in [0, 1], drawn from torch's
        global RNG (saved in every checkpoint, so a resumed run draws what it would have)."""
        batch = images.shape[0]
        order = torch.rand(batch, 3).argsort(dim=1).to(images.device)
        low, high = self.gain_range
        gain = torch.empty(batch, 3, 1, 1).uniform_(low, high).to(images.device)
        offset = torch.empty(batch, 1, 1, 1).uniform_(-self.brightness, self.brightness)
        shuffled = images.gather(1, order[:, :, None, None].expand_as(images))
        return (shuffled * gain + offset.to(images.device)).clamp_(0.0, 1.0)

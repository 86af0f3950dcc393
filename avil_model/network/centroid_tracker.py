"""f1's centroid followed across a rollout: a jump away from the last frame's is a prop.

f1 looks at every frame afresh, and the centroid is the plateau joined to the map's peak
(`attention_centroid`). While the arm hides most of the bowl in the scoop, a prop on the
table (a white bottle, a knife's blade, a red apple) can light up more than what is left
of the bowl; the peak, and with it the centroid, then jumps 0.4 of the image to the prop
and the head steers the spoon there. The bowl itself stands still (a free bowl the spoon
pushes moves millimetres per frame), so a tracker keeps f1's own centroid while it stays
within `radius` of the last frame's, and when it jumps further, looks for the frame's peak
within `radius` of the last centroid instead; the plateau joined to that peak is taken
whole, inside the radius or not, so a bowl wider than the radius is averaged whole.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch

from avil_model.network.avil_network import attention_centroid, pixel_centres_xy

# How far (normalized image coordinates: x / width, y / height) f1's centroid may move
# between frames before the tracker steps in. Above how far f1's own centroid flickers on
# one bowl (up to 0.15, between the near and far sides of the 18 cm bowl half hidden by the
# arm), below how far it jumps to a prop in the paper's distractor test (0.36-0.48). A prop
# can stand as near as 0.11 (beside a bowl at P3): a jump to it is not caught.
TRACK_RADIUS = 0.2


@dataclass
class CentroidTracker:
    """The centroid of one rollout's frames, each kept near the one before; `reset` at
    the start of every rollout."""

    tolerance: float  # the argmax plateau's, as `attention_centroid`'s
    radius: float = TRACK_RADIUS
    _last_xy: torch.Tensor | None = field(default=None, init=False, repr=False)

    @property
    def last_centroid_xy(self) -> torch.Tensor | None:
        """(2,) the last frame's centroid; None before the first frame after a reset."""
        return self._last_xy

    def reset(self) -> None:
        """Forget the last centroid: the next frame is searched whole."""
        self._last_xy = None

    def __call__(self, logits: torch.Tensor) -> torch.Tensor:
        """(1, 2) centroid of attention logits (1, 1, H, W): f1's own where it lies within
        `radius` of the last call's, else that of the peak within `radius` of the last
        call's; it becomes the next call's."""
        if logits.shape[0] != 1:
            raise ValueError(
                f"a tracker follows one image stream, got a batch of {logits.shape[0]}"
            )
        centroid = attention_centroid(logits, self.tolerance)
        last_xy = self._last_xy
        if last_xy is not None and float((centroid[0] - last_xy).norm()) > self.radius:
            xs, ys = pixel_centres_xy(*logits.shape[-2:], logits.device)
            distance = ((xs[None, :] - last_xy[0]) ** 2 + (ys[:, None] - last_xy[1]) ** 2).sqrt()
            centroid = attention_centroid(logits, self.tolerance, distance <= self.radius)
        self._last_xy = centroid[0].detach().clone()
        return centroid

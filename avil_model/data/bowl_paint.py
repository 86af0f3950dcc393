"""Stage 1's bowl augmentation: the bowl in some images painted a random colour, bar its opening.

Every demonstration shows the glass bowl, through whose near wall the food shows. On an
opaque plastic bowl, an f1 trained on those frames alone lights the rim and the inside of
the far wall, not the solid near wall nor the food, so its centroid sits above the bowl's
centre (towards the robot on the table) and the scoop runs into the near wall. So in half
the images the ellipse inscribed in the mask's box is blended towards a random colour,
shaded by the image's own brightness so the texture stays, except for a random middle
ellipse (none to 0.7 of its size) left as it was: a bowl of any colour and opacity, its
food showing through the opening. The rest of the image and the mask are unchanged.

The blend goes up to full paint: blended at most 0.9 over the light glass, a painted bowl
keeps at least a tenth of the glass's light grey in every channel, so almost none is as
saturated as a plastic bowl, and an f1 that never saw a saturated bowl lights only the rim
of the cyan 18 cm one and leaves the food inside it dark.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from avil_model.network.avil_network import pixel_centres_xy, weighted_mean_xy


@dataclass(frozen=True)
class BowlPaint:
    """Per-image random paint over the ellipse inscribed in the mask's box."""

    probability: float = 0.5  # share of images painted
    # Blend weight of the paint; up to 1 so that painted bowls come as saturated as the
    # plastic ones (the 18 cm bowl's cyan has a channel near 0).
    opacity_range: tuple[float, float] = (0.5, 1.0)
    # Radius of the unpainted middle (where an opaque bowl shows its food) over the
    # ellipse's; 0 paints it all.
    opening_range: tuple[float, float] = (0.0, 0.7)

    def __call__(self, images: torch.Tensor, masks: torch.Tensor) -> torch.Tensor:
        """Painted copy of float images (batch, 3, H, W) in [0, 1] with box masks (batch,
        1, H, W); draws from torch's global RNG (saved in every checkpoint)."""
        batch = images.shape[0]
        painted = (torch.rand(batch) < self.probability).float()
        opacity = torch.empty(batch).uniform_(*self.opacity_range) * painted
        colour = torch.rand(batch, 3, 1, 1).to(images.device)
        opening = torch.empty(batch).uniform_(*self.opening_range).to(images.device)
        radius = elliptic_radius(masks)
        ring = ((radius <= 1.0) & (radius > opening[:, None, None, None])).to(images.dtype)
        weight = ring * opacity.to(images.device)[:, None, None, None]
        brightness = images.mean(dim=1, keepdim=True)
        paint = colour * (0.6 + 0.8 * brightness)
        return (images * (1.0 - weight) + paint * weight).clamp_(0.0, 1.0)


def elliptic_radius(masks: torch.Tensor) -> torch.Tensor:
    """(batch, 1, H, W) each pixel's radius in the ellipse inscribed in its mask's bounding
    box: 0 at the centre, 1 on the ellipse; inf for an empty mask."""
    height_px, width_px = masks.shape[-2:]
    rows = masks.amax(dim=3)[:, 0]  # (batch, H): a mask pixel in the row
    columns = masks.amax(dim=2)[:, 0]  # (batch, W)
    centre = weighted_mean_xy((rows[:, :, None] * columns[:, None, :])[:, None])  # box's
    half_width = columns.sum(dim=1) / (2 * width_px)
    half_height = rows.sum(dim=1) / (2 * height_px)
    xs, ys = pixel_centres_xy(height_px, width_px, masks.device)
    dx = (xs[None, None, :] - centre[:, 0, None, None]) / half_width.clamp_min(1e-6)[:, None, None]
    dy = (ys[None, :, None] - centre[:, 1, None, None]) / half_height.clamp_min(1e-6)[:, None, None]
    radius = torch.where((half_width > 0)[:, None, None], (dx**2 + dy**2).sqrt(), torch.inf)
    return radius[:, None]

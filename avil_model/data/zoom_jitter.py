"""Stage 1's scale augmentation: each image and its mask zoomed about the bowl by one factor.

All demonstrations show one bowl, so without this f1 learns the glass bowl at one apparent
size (about 10 px across at 96x72), and on the 18 cm plastic bowl, 1.2 times as wide, its
map lights the far rim instead of the bowl. Zooming each training image about its mask's
centre by a random factor shows f1 bowls from the 12 cm one's size to beyond the 18 cm
one's.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F

from avil_model.network.avil_network import weighted_mean_xy


@dataclass(frozen=True)
class ZoomJitter:
    """Per-image random zoom about the mask's centre, applied to the image and its mask."""

    scale_range: tuple[float, float] = (0.75, 1.35)  # apparent size factor; >1 zooms in

    def __call__(
        self, images: torch.Tensor, masks: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Zoomed copies of float images (batch, 3, H, W) and masks (batch, 1, H, W) in
        [0, 1]; the factors come from torch's global RNG (saved in every checkpoint)."""
        batch, _, height_px, width_px = images.shape
        scale = torch.empty(batch).uniform_(*self.scale_range).to(images.device)
        centre = mask_centre(masks)
        theta = torch.zeros(batch, 2, 3, device=images.device)
        theta[:, 0, 0] = theta[:, 1, 1] = 1.0 / scale
        theta[:, :, 2] = centre * (1.0 - 1.0 / scale[:, None])
        grid = F.affine_grid(theta, [batch, 1, height_px, width_px], align_corners=False)
        zoomed = F.grid_sample(images, grid, padding_mode="border", align_corners=False)
        zoomed_masks = F.grid_sample(masks, grid, padding_mode="zeros", align_corners=False)
        return zoomed, (zoomed_masks > 0.5).to(masks.dtype)


def mask_centre(masks: torch.Tensor) -> torch.Tensor:
    """(batch, 2) mean (x, y) of each mask (batch, 1, H, W) in grid_sample's [-1, 1]
    coordinates; the image centre for an empty mask."""
    empty = masks.flatten(1).sum(dim=1, keepdim=True) == 0
    return torch.where(empty, 0.0, weighted_mean_xy(masks) * 2 - 1)

"""Where f1 would put its centroid for a retargeted episode's virtual bowl.

f1's centroid is the middle of the part of the bowl it lights, not the bowl's projected
centre, and its offset from that centre changes over the table (for the TG bowl, 1-4 px
of a 320 x 240 image between P1, P2 and P3, up to 3 cm on the table). Moved by the
projected shift alone, a retargeted episode would pair f1's view of a bowl with a scoop a
few centimetres beside it, against the recorded episodes at the same place.

So each retargeted episode's centroids are its source's, moved by the difference of two
anchors: anchor(p) = p + offset(p) for a projected bowl centre p, where offset(p) is the
inverse-distance-weighted mean of the recorded episodes' offsets (f1's centroid on their
first frame, before the arm moves, minus their projected bowl centre). At a recorded
episode's own bowl the anchor is where f1 put its centroid; between them it blends their
offsets.
"""

from __future__ import annotations

import numpy as np
import torch

from avil_model.data.samples import SplitSamples

SMOOTHING_NORM = 0.01  # distance (normalized image units) below which weights stop growing


def anchored_offsets(image_centroids: torch.Tensor, split: SplitSamples) -> torch.Tensor:
    """(frames, 2) what to add to each joint frame's image centroid (`image_centroids`,
    (images, 2), f1's on the split's images): 0 on recorded frames, on a retargeted
    episode's frames anchor(its virtual bowl) - anchor(its source's bowl)."""
    device = image_centroids.device
    offsets = torch.zeros((len(split.centroid_frames), 2), device=device)
    if not split.retargeted:
        return offsets
    source_points = {
        virtual.source_index: virtual.source_image_norm for virtual in split.retargeted
    }
    sources = sorted(source_points)
    recorded_norm = _points([source_points[index] for index in sources], device)
    first_images = split.first_images.to(device)[torch.tensor(sources, device=device)]
    recorded_offsets = image_centroids[first_images].float() - recorded_norm

    def anchor(points_norm: torch.Tensor) -> torch.Tensor:
        distances = torch.cdist(points_norm, recorded_norm)
        weights = 1.0 / (distances.square() + SMOOTHING_NORM**2)
        return points_norm + weights @ recorded_offsets / weights.sum(dim=1, keepdim=True)

    virtual_norm = _points([virtual.bowl_image_norm for virtual in split.retargeted], device)
    source_norm = _points([virtual.source_image_norm for virtual in split.retargeted], device)
    per_episode = anchor(virtual_norm) - anchor(source_norm)
    rows = split.retarget_rows.to(device)
    retargeted = rows >= 0
    offsets[retargeted] = per_episode[rows[retargeted]]
    return offsets


def _points(points_norm: list[np.ndarray], device: torch.device) -> torch.Tensor:
    return torch.as_tensor(np.stack(points_norm), dtype=torch.float32, device=device)

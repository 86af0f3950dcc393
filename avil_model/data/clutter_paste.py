"""Stage 1's clutter augmentation: random solid shapes pasted on the image, clear of the bowl.

Every demonstration shows the bowl alone on the table, so f1 learns "the one object on the
table" rather than "the bowl": with kitchen props beside the bowl its map lights them too
(most of all a white bottle and a knife's blade, whose grey-white shading is the glass
bowl's) and the centroid, the mean of the map's plateau, leaves the bowl. So in some images
a few shapes of random size, elongation and angle (ellipses and rectangles, half of them in
two colours split across the length like a knife's handle and blade or a jar's lid) are
pasted where they do not touch the bowl's box, and the mask stays as it was: negatives f1
must leave dark. Their colours run from grey and white to saturated ones, and they are
shaded like a lit cylinder (darker to the sides, a highlight along the length) or along
their length, with a one-pixel soft edge like a downscaled render. Ellipses that lie level
and are shaped like a bowl seen from the camera are left out (`bowl_like`): they are what
the bowl paint (`BowlPaint`) makes of a bowl painted whole, and as negatives they would
teach f1 to leave painted bowls dark.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from avil_model.network.avil_network import pixel_centres_xy


@dataclass(frozen=True)
class ClutterPaste:
    """Per-image random shapes pasted outside the mask's bounding box."""

    probability: float = 0.7  # share of images that get clutter
    slots: int = 6  # shapes tried per image
    slot_probability: float = 0.6  # each slot's chance of a shape
    # Half the shape's long axis over the image width: from a knife's handle's width to
    # past a bottle's height at the camera's distance.
    half_length_range: tuple[float, float] = (0.015, 0.09)
    aspect_range: tuple[float, float] = (0.15, 1.0)  # short axis over long axis
    margin_px: float = 1.0  # kept free around the bowl's box

    def __call__(self, images: torch.Tensor, masks: torch.Tensor) -> torch.Tensor:
        """Copy of float images (batch, 3, H, W) in [0, 1] with shapes pasted clear of the
        box masks (batch, 1, H, W); draws from torch's global RNG (saved in every
        checkpoint). The masks are unchanged, so they are not returned."""
        batch, _, height_px, width_px = images.shape
        device = images.device
        shape = (batch, self.slots)
        present = (torch.rand(batch, 1) < self.probability) & (
            torch.rand(shape) < self.slot_probability
        )
        centre_x_px = torch.rand(shape) * width_px
        centre_y_px = torch.rand(shape) * height_px
        half_long_px = torch.empty(shape).uniform_(*self.half_length_range) * width_px
        half_short_px = half_long_px * torch.empty(shape).uniform_(*self.aspect_range)
        angle_rad = torch.rand(shape) * torch.pi
        rectangle = torch.rand(shape) < 0.5
        colour = random_colours(shape)
        second_colour = random_colours(shape)
        # Where along the length the second colour starts; past the end: one colour.
        split = torch.where(torch.rand(shape) < 0.5, torch.empty(shape).uniform_(-0.6, 0.6), 2.0)
        cylinder = torch.rand(shape) < 0.5  # shaded across (a lit cylinder), else along
        shade_depth = torch.empty(shape).uniform_(0.0, 0.6)
        highlight = torch.empty(shape).uniform_(0.0, 0.5) * cylinder
        highlight_at = torch.empty(shape).uniform_(-0.6, 0.6)

        # A rectangle's corners reach hypot(long, short) from its centre; the soft edge
        # half a pixel more.
        reach_px = torch.hypot(half_long_px, half_short_px) + 0.5 + self.margin_px
        present &= clear_of_box(masks.cpu(), centre_x_px, centre_y_px, reach_px)
        present &= ~bowl_like(rectangle, half_short_px / half_long_px, angle_rad)
        # Only the shapes drawn are rendered, as (N, H, W) maps, then pasted slot by slot.
        image_index, slot_index = present.nonzero(as_tuple=True)

        def drawn(values: torch.Tensor) -> torch.Tensor:
            return values[image_index, slot_index][:, None, None]

        xs, ys = pixel_centres_xy(height_px, width_px, torch.device("cpu"))
        dx = xs[None, None, :] * width_px - drawn(centre_x_px)
        dy = ys[None, :, None] * height_px - drawn(centre_y_px)
        angle = drawn(angle_rad)
        cos, sin = angle.cos(), angle.sin()
        long_px, short_px = drawn(half_long_px), drawn(half_short_px)
        along = (dx * cos + dy * sin) / long_px  # -1..1 inside
        across = (-dx * sin + dy * cos) / short_px
        ellipse_cover = ((1 - (along**2 + across**2).sqrt()) * short_px + 0.5).clamp(0, 1)
        rectangle_cover = ((1 - along.abs()) * long_px + 0.5).clamp(0, 1) * (
            (1 - across.abs()) * short_px + 0.5
        ).clamp(0, 1)
        cover = torch.where(drawn(rectangle), rectangle_cover, ellipse_cover)
        depth, at = drawn(shade_depth), drawn(highlight_at)
        across_in = across.clamp(-1, 1)
        shade = torch.where(
            drawn(cylinder),
            1.0
            - depth * across_in**2
            + drawn(highlight) * (-(((across_in - at) / 0.25) ** 2)).exp(),
            1.0 - depth * (along.clamp(-1, 1) + 1) / 2,
        )
        second = (along > drawn(split))[:, None]
        first_rgb = colour[image_index, slot_index][..., None, None]
        second_rgb = second_colour[image_index, slot_index][..., None, None]
        paint = torch.where(second, second_rgb, first_rgb) * shade[:, None]  # (N, 3, H, W)

        pasted = images.clone()
        for slot in range(self.slots):
            this = slot_index == slot
            images_with = image_index[this].to(device)
            weight = cover[this][:, None].to(device)
            pasted[images_with] = (
                pasted[images_with] * (1.0 - weight) + paint[this].to(device) * weight
            )
        return pasted.clamp_(0.0, 1.0)


BOWL_ASPECT_RANGE = (0.4, 0.85)  # short over long axis of a bowl's outline in the camera
BOWL_LEVEL_SIN = 0.6  # a bowl's long axis lies within asin(0.6) = 37° of the horizontal


def bowl_like(
    rectangle: torch.Tensor, aspect: torch.Tensor, angle_rad: torch.Tensor
) -> torch.Tensor:
    """Which shapes are ellipses shaped and turned like a bowl seen from the camera: not
    rectangles, short over long axis within `BOWL_ASPECT_RANGE`, the long axis within
    `BOWL_LEVEL_SIN` of level (angle from the image's x axis)."""
    low, high = BOWL_ASPECT_RANGE
    level = angle_rad.sin().abs() < BOWL_LEVEL_SIN
    return ~rectangle & level & (aspect > low) & (aspect < high)


def random_colours(shape: tuple[int, ...]) -> torch.Tensor:
    """(*shape, 3) RGB colours in [0, 1]: a random grey blended towards a random colour by a
    uniform saturation, so greys and whites come as often as bright colours."""
    grey = torch.rand(*shape, 1)
    saturation = torch.rand(*shape, 1)
    return grey + saturation * (torch.rand(*shape, 3) - grey)


def clear_of_box(
    masks: torch.Tensor,
    centre_x_px: torch.Tensor,
    centre_y_px: torch.Tensor,
    radius_px: torch.Tensor,
) -> torch.Tensor:
    """(batch, slots) whether each circle lies wholly outside its image's mask bounding box
    (pixel units, box edges at pixel borders); True everywhere for an empty mask."""
    height_px, width_px = masks.shape[-2:]
    rows = masks.amax(dim=3)[:, 0] > 0  # (batch, H)
    columns = masks.amax(dim=2)[:, 0] > 0  # (batch, W)
    empty = ~rows.any(dim=1)
    top = rows.float().argmax(dim=1)
    bottom = height_px - rows.flip(1).float().argmax(dim=1)
    left = columns.float().argmax(dim=1)
    right = width_px - columns.flip(1).float().argmax(dim=1)
    gap_x = (left[:, None] - centre_x_px).clamp_min(0) + (centre_x_px - right[:, None]).clamp_min(0)
    gap_y = (top[:, None] - centre_y_px).clamp_min(0) + (centre_y_px - bottom[:, None]).clamp_min(0)
    return ((gap_x**2 + gap_y**2).sqrt() > radius_px) | empty[:, None]

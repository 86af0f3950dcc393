"""Stage 1's augmentation: channels reordered and tinted per image with no pixel moved;
image and mask zoomed together about the bowl; shapes pasted clear of the bowl's box; the
bowl's ellipse painted."""

from __future__ import annotations

import itertools

import torch

from avil_model.data.bowl_paint import BowlPaint, elliptic_radius
from avil_model.data.clutter_paste import (
    ClutterPaste,
    bowl_like,
    clear_of_box,
    random_colours,
)
from avil_model.data.colour_jitter import ColourJitter
from avil_model.data.zoom_jitter import ZoomJitter, mask_centre


def three_channel_images(batch: int) -> torch.Tensor:
    """Images whose channels are differently ordered ramps in 0.1-0.7 (no jitter below
    clips them): each channel is identifiable in the output."""
    ramp = torch.linspace(0.0, 0.2, 12 * 16)
    patterns = (ramp, ramp.flip(0), ramp.reshape(16, 12).T.flatten())
    channels = torch.stack([0.1 + 0.2 * c + p for c, p in enumerate(patterns)]).reshape(3, 12, 16)
    return channels.expand(batch, 3, 12, 16).clone()


def source_channel(output: torch.Tensor, image: torch.Tensor) -> int:
    """The input channel `output` (H, W) is an affine copy of (correlation 1)."""
    correlations = [
        torch.corrcoef(torch.stack([output.flatten(), channel.flatten()]))[0, 1]
        for channel in image
    ]
    matches = [index for index, value in enumerate(correlations) if value > 0.9999]
    assert len(matches) == 1, correlations
    return matches[0]


def test_each_image_gets_a_channel_order_and_gains_but_keeps_its_pixels() -> None:
    torch.manual_seed(0)
    images = three_channel_images(48)
    jittered = ColourJitter(gain_range=(0.8, 1.2), brightness=0.05)(images)
    assert jittered.shape == images.shape and jittered.min() >= 0 and jittered.max() <= 1
    orders = set()
    for output, image in zip(jittered, images, strict=True):
        order = tuple(source_channel(channel, image) for channel in output)
        assert sorted(order) == [0, 1, 2]
        orders.add(order)
        gains = [
            (output[c].max() - output[c].min()) / (image[s].max() - image[s].min())
            for c, s in enumerate(order)
        ]
        assert all(0.8 - 1e-4 <= float(gain) <= 1.2 + 1e-4 for gain in gains)
    assert orders == set(itertools.permutations(range(3)))


def test_the_draw_follows_torch_s_rng_so_a_resumed_run_repeats_it() -> None:
    images = three_channel_images(4)
    torch.manual_seed(7)
    first = ColourJitter()(images)
    torch.manual_seed(7)
    assert torch.equal(ColourJitter()(images), first)
    assert not torch.equal(ColourJitter()(images), first)


def test_zoom_scales_image_and_mask_together_about_the_bowl() -> None:
    images = torch.zeros(2, 3, 72, 96)
    masks = torch.zeros(2, 1, 72, 96)
    masks[:, :, 20:34, 30:50] = 1.0
    images[:, 1:2] = masks  # the bowl is green, the rest black
    torch.manual_seed(0)

    zoomed, zoomed_masks = ZoomJitter(scale_range=(1.3, 1.3))(images, masks)

    area = zoomed_masks.sum(dim=(1, 2, 3))
    torch.testing.assert_close(area, torch.full((2,), 14 * 20 * 1.3**2), rtol=0.03, atol=0)
    torch.testing.assert_close(mask_centre(zoomed_masks), mask_centre(masks), atol=0.01, rtol=0)
    green = zoomed[:, 1:2] > 0.5
    assert torch.equal(green, zoomed_masks.bool())


def test_bowl_paint_paints_only_the_ellipse_inside_the_box_and_leaves_the_mask() -> None:
    images = torch.rand(3, 3, 72, 96)
    masks = torch.zeros(3, 1, 72, 96)
    masks[:2, :, 20:34, 30:50] = 1.0  # the third image has no labeled bowl
    torch.manual_seed(0)

    paint = BowlPaint(probability=1.0, opacity_range=(1.0, 1.0), opening_range=(0.0, 0.0))
    painted = paint(images, masks)

    ellipse = elliptic_radius(masks) <= 1.0
    assert ellipse[0, 0, 27, 40] and not ellipse[0, 0, 20, 30]  # centre in, corner out
    area = ellipse[0].sum().float()
    torch.testing.assert_close(area, torch.tensor(torch.pi * 7 * 10), rtol=0.03, atol=0)
    assert ellipse[2].sum() == 0
    outside = ~ellipse.expand_as(images)
    assert torch.equal(painted[outside], images[outside])
    inside = painted[0][:, ellipse[0, 0]]
    colour = inside / (0.6 + 0.8 * images[0].mean(dim=0)[ellipse[0, 0]])  # shaded by the image
    unclipped = (inside < 1.0).all(dim=0)
    assert torch.allclose(colour[:, unclipped], colour[:, unclipped][:, :1], atol=1e-5)


def test_bowl_paint_keeps_the_opening_where_an_opaque_bowl_shows_its_food() -> None:
    images = torch.rand(2, 3, 72, 96)
    masks = torch.zeros(2, 1, 72, 96)
    masks[:, :, 20:34, 30:50] = 1.0
    torch.manual_seed(0)

    paint = BowlPaint(probability=1.0, opacity_range=(1.0, 1.0), opening_range=(0.5, 0.5))
    painted = paint(images, masks)

    radius = elliptic_radius(masks).expand_as(images)
    changed = painted != images
    assert not changed[radius <= 0.5].any()
    ring = (radius > 0.5) & (radius <= 1.0)
    assert changed[ring].float().mean() > 0.95  # all but pixels whose paint equals them


def test_bowl_paint_makes_bowls_as_saturated_as_the_cyan_plastic_one() -> None:
    # The 18 cm bowl renders cyan with its red channel near 0.1 and green and blue over 0.6;
    # painted over light glass, bowls of that saturation must come up, not only pastels.
    images = torch.full((2000, 3, 8, 8), 0.8)
    masks = torch.zeros(2000, 1, 8, 8)
    masks[:, :, 1:7, 1:7] = 1.0
    torch.manual_seed(0)

    centre = BowlPaint(probability=1.0, opening_range=(0.0, 0.0))(images, masks)[:, :, 4, 4]

    saturated = (centre.amin(dim=1) <= 0.15) & (centre.amax(dim=1) >= 0.6)
    assert float(saturated.float().mean()) > 0.03


def test_bowl_paint_leaves_images_it_does_not_draw_and_repeats_on_resume() -> None:
    images = torch.rand(64, 3, 24, 32)
    masks = torch.zeros(64, 1, 24, 32)
    masks[:, :, 6:18, 8:24] = 1.0
    assert torch.equal(BowlPaint(probability=0.0)(images, masks), images)
    torch.manual_seed(5)
    first = BowlPaint()(images, masks)
    changed = (first != images).flatten(1).any(dim=1).float().mean()
    assert 0.3 < float(changed) < 0.7  # about half the images painted
    torch.manual_seed(5)
    assert torch.equal(BowlPaint()(images, masks), first)


def test_clutter_covers_the_table_but_never_the_bowl_s_box() -> None:
    images = torch.rand(32, 3, 72, 96)
    masks = torch.zeros(32, 1, 72, 96)
    masks[:, :, 20:34, 30:50] = 1.0
    masks[-1] = 0.0  # no labeled bowl: shapes may go anywhere
    torch.manual_seed(0)

    clutter = ClutterPaste(probability=1.0, slot_probability=1.0, margin_px=0.0)
    pasted = clutter(images, masks)

    changed = (pasted != images).any(dim=1)  # (batch, H, W)
    assert not changed[:-1, 20:34, 30:50].any()
    share = changed[:-1].float().mean(dim=(1, 2))
    assert (share > 0.005).float().mean() > 0.9  # nearly every image got a visible shape
    assert changed[-1, 20:34, 30:50].any() or changed[-1].float().mean() > 0.005
    assert pasted.min() >= 0 and pasted.max() <= 1


def test_clutter_is_solid_shapes_of_their_own_colour_not_noise() -> None:
    images = torch.zeros(8, 3, 72, 96)
    masks = torch.zeros(8, 1, 72, 96)
    torch.manual_seed(3)
    clutter = ClutterPaste(probability=1.0, slot_probability=1.0, slots=1)
    pasted = clutter(images, masks)
    drawn = [image for image in pasted if image.amax() > 0]  # bowl-like shapes are left out
    assert len(drawn) >= 4
    for image in drawn:
        covered = image.amax(dim=0) > 0
        rows, columns = covered.nonzero(as_tuple=True)
        extent_px = max(int(rows.max() - rows.min()), int(columns.max() - columns.min())) + 1
        assert 2 <= extent_px <= 2 * 0.09 * 96 + 2  # one shape, no longer than its range


def test_clutter_leaves_out_level_ellipses_shaped_like_a_bowl() -> None:
    rectangle = torch.tensor([False, True, False, False, False])
    aspect = torch.tensor([0.6, 0.6, 0.2, 0.95, 0.6])  # a bowl, a slab, a knife, a disc, a bowl
    angle_rad = torch.tensor([0.1, 0.1, 0.1, 0.1, 1.4])  # the last one stands upright
    assert bowl_like(rectangle, aspect, angle_rad).tolist() == [True, False, False, False, False]
    images = torch.zeros(4000, 3, 12, 16)
    clutter = ClutterPaste(
        probability=1.0, slot_probability=1.0, slots=1, half_length_range=(0.2, 0.2)
    )
    torch.manual_seed(4)
    drawn = clutter(images, torch.zeros(4000, 1, 12, 16)).amax(dim=(1, 2, 3)) > 0
    # With aspect uniform in 0.15-1 and angle in 0-pi, a bowl-like ellipse is about 0.5 x
    # 0.53 x 0.41 = 11 % of the shapes.
    assert 0.85 < drawn.float().mean() < 0.93


def test_clutter_colours_reach_from_greys_to_saturated_ones() -> None:
    torch.manual_seed(0)
    colours = random_colours((4000,))
    spread = colours.amax(dim=1) - colours.amin(dim=1)  # 0 for a grey
    assert colours.min() >= 0 and colours.max() <= 1
    assert (spread < 0.1).float().mean() > 0.15  # greys and whites, as a bottle or a blade
    assert (spread > 0.5).float().mean() > 0.1  # and strong colours, as an apple


def test_clear_of_box_measures_from_the_box_s_edge() -> None:
    masks = torch.zeros(1, 1, 10, 10)
    masks[:, :, 2:4, 2:4] = 1.0  # box x 2..4, y 2..4 in pixel-border units
    centres_x = torch.tensor([[7.0, 7.0, 3.0]])
    centres_y = torch.tensor([[3.0, 3.0, 3.0]])
    radii = torch.tensor([[2.9, 3.1, 0.1]])
    assert clear_of_box(masks, centres_x, centres_y, radii).tolist() == [[True, False, False]]


def test_clutter_leaves_images_it_does_not_draw_and_repeats_on_resume() -> None:
    images = torch.rand(64, 3, 24, 32)
    masks = torch.zeros(64, 1, 24, 32)
    masks[:, :, 10:14, 12:18] = 1.0
    assert torch.equal(ClutterPaste(probability=0.0)(images, masks), images)
    clutter = ClutterPaste(probability=0.5)
    torch.manual_seed(5)
    first = clutter(images, masks)
    changed = (first != images).flatten(1).any(dim=1).float().mean()
    assert 0.3 < float(changed) < 0.6  # about half the images, less those whose shapes missed
    torch.manual_seed(5)
    assert torch.equal(clutter(images, masks), first)

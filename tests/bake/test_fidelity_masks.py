"""bake/fidelity.py judged_masks: a reference that differs from the viewer's frame only by a
pixel filter (Cycles filters each pixel over 1.5 px, the viewer does not) must show no bias.

Independent computation: a scene whose left half is sunlit (radiance 1, all of it the sun's)
and right half is shadowed (0.05), with a bright sky strip above; the "Cycles" frame is the
same image filtered by a normalized 3x3 Blackman-Harris kernel of 1.5 px. Inside each region
the filter changes nothing, so the bias over the judged pixels must be 0 to rounding; counting
the border pixels too (the masks before erosion) the viewer reads clearly darker there."""

from __future__ import annotations

import numpy as np
from scipy.ndimage import convolve

from seacabin.bake import fidelity


def _frames() -> tuple[dict, np.ndarray]:
    h, w = 40, 60
    hdr = np.full((h, w, 3), 0.05, np.float32)
    no_sun = hdr.copy()
    hdr[:, : w // 2] = 1.0  # sunlit: the sun gives all of it
    no_sun[:, : w // 2] = 0.0
    hdr[:8] = no_sun[:8] = 20.0  # the sky (not a surface)
    surfaces = np.ones((h, w), bool)
    surfaces[:8] = False
    x = np.array([-0.5, 0.0, 0.5]) / 0.75  # Blackman-Harris over 1.5 px, taps at -1, 0, 1
    bh = 0.35875 + 0.48829 * np.cos(np.pi * x) + 0.14128 * np.cos(2 * np.pi * x)
    bh += 0.01168 * np.cos(3 * np.pi * x)
    kernel = np.outer(bh, bh) / np.outer(bh, bh).sum()
    ref = np.stack([convolve(hdr[..., c], kernel, mode="nearest") for c in range(3)], -1)
    return {"hdr": hdr, "no_sun": no_sun, "surfaces": surfaces}, ref


def test_a_pixel_filter_alone_shows_no_bias():
    frames, ref = _frames()
    lit, shadow = fidelity.judged_masks(frames)
    assert lit.sum() > 500 and shadow.sum() > 500
    assert abs(fidelity.bias_ev(frames["hdr"], ref, lit)) < 1e-5
    assert abs(fidelity.bias_ev(frames["hdr"], ref, shadow)) < 1e-5


def test_border_pixels_would_bias_the_shadow(monkeypatch):
    frames, ref = _frames()
    monkeypatch.setattr(fidelity, "binary_erosion", lambda mask, *a, **k: mask)
    _, shadow = fidelity.judged_masks(frames)
    assert fidelity.bias_ev(frames["hdr"], ref, shadow) < -0.1  # the viewer reads darker

"""Sun shadow depth bounds (runtime/shadow_map.py depth_bounds) against brute force: for random
points and kernel radii, every texel a tap within the radius (plus its 2x2 gather, the map
clamped at its edges) can read lies within the bounds of the point's tile, so the shader's
early answers equal the taps'. And the bounds are not trivially loose: flat regions far from
an edge get their own depth as both bounds."""

from __future__ import annotations

import numpy as np

from seacabin.runtime.shadow_map import depth_bounds

RNG = np.random.default_rng(16)
TILE = 8


def _footprint(depth: np.ndarray, x: float, y: float, r: float) -> np.ndarray:
    """Texels whose centres lie within r + 1 texels of (x, y) per axis (the taps' 2x2
    gathers), clamped to the map as GL's clamp-to-edge does."""
    h, w = depth.shape
    xs = np.clip(np.arange(int(np.floor(x - r - 1.5)), int(np.ceil(x + r + 1.5)) + 1), 0, w - 1)
    ys = np.clip(np.arange(int(np.floor(y - r - 1.5)), int(np.ceil(y + r + 1.5)) + 1), 0, h - 1)
    return depth[np.ix_(ys, xs)]


def test_bounds_hold_every_texel_a_kernel_reads():
    h, w = 96, 128
    depth = RNG.random((h, w)).astype(np.float32)
    depth[:, :40] = 0.25  # a flat region
    reach = [7.0, 16.0]  # just under whole tiles: the gather margin adds a tile
    bounds = depth_bounds(depth, TILE, reach)
    assert bounds.shape == (h // TILE, w // TILE, 4)
    for _ in range(3000):
        x, y = RNG.uniform(0, w), RNG.uniform(0, h)
        tile = bounds[min(int(y) // TILE, h // TILE - 1), min(int(x) // TILE, w // TILE - 1)]
        for i, r in enumerate(reach):
            seen = _footprint(depth, x, y, r)
            lo, hi = tile[2 * i], tile[2 * i + 1]
            assert lo <= seen.min() and seen.max() <= hi, (x, y, r)
    assert bounds[0, 0, 0] == bounds[0, 0, 1] == np.float32(0.25)  # tight where flat


def test_maps_not_made_of_whole_tiles_have_no_bounds():
    assert depth_bounds(np.zeros((10, 16), np.float32), TILE, [2.0]) is None

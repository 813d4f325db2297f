"""Sun shadow depth planes (runtime/shadow_planes.py plane_bounds) against brute force: for
random points of maps made of slanted planes, steps and noise, every texel a tap within the
reach (plus its 2x2 gather) can read lies at or above the point's tile plane plus its bound,
so sun_shadow's "lit on a plane" answer is the taps' own. And the bound is not trivially
loose: on one slanted plane it proves lit a receiver on that plane, which the depth bounds
cannot."""

from __future__ import annotations

import numpy as np

from seacabin.runtime.shadow_planes import NO_BOUND, plane_bounds

RNG = np.random.default_rng(27)
TILE = 8


def _slanted(h: int, w: int, gx: float, gy: float, c: float = 0.4) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w] + 0.5
    return (c + gx * x + gy * y).astype(np.float32)


def _scene(h: int, w: int) -> np.ndarray:
    depth = _slanted(h, w, 3e-4, -2e-4)
    depth[:, 70:] = _slanted(h, w - 70, -1e-4, 5e-4, 0.3)  # a second slanted surface
    depth[30:50, 20:45] -= 0.05  # a blocker over the first
    depth[60:, :30] += RNG.normal(0.0, 1e-4, (h - 60, 30)).astype(np.float32)  # rough
    depth[:12, 90:110] = 1.0  # nothing there
    return depth


def test_planes_bound_every_texel_a_kernel_reads():
    h, w = 96, 128
    depth = _scene(h, w)
    reach = [7.0, 15.0]  # just under whole tiles: the gather margin adds a tile
    planes = plane_bounds(depth, TILE, reach)
    th, tw = h // TILE, w // TILE
    assert planes.shape == (th, 2 * tw, 4)
    proven = 0
    for _ in range(4000):
        x, y = RNG.uniform(0, w), RNG.uniform(0, h)
        ty, tx = min(int(y) // TILE, th - 1), min(int(x) // TILE, tw - 1)
        for side, r in enumerate(reach):
            c, gx, gy, bound = planes[ty, side * tw + tx].astype(np.float64)
            if bound <= NO_BOUND:
                continue
            proven += 1
            # Texel centres within r + 1.5 texels of (x, y) per axis, as the taps gather.
            xs = np.arange(int(np.floor(x - r - 1.5)), int(np.ceil(x + r + 1.5)) + 1)
            ys = np.arange(int(np.floor(y - r - 1.5)), int(np.ceil(y + r + 1.5)) + 1)
            assert xs.min() >= 0 and ys.min() >= 0 and xs.max() < w and ys.max() < h
            seen = depth[np.ix_(ys, xs)].astype(np.float64)
            cx, cy = (tx + 0.5) * TILE, (ty + 0.5) * TILE
            plane = c + gx * (xs[None, :] + 0.5 - cx) + gy * (ys[:, None] + 0.5 - cy)
            assert np.all(seen >= plane + bound), (x, y, r, float((seen - plane).min()), bound)
    assert proven > 1000


def test_a_slanted_plane_is_proven_lit_where_depth_bounds_are_not():
    h, w = 64, 64
    gx, gy = 4e-4, 1e-4  # more than a bias per tile: no tile's least depth is in front
    depth = _slanted(h, w, gx, gy)
    planes = plane_bounds(depth, TILE, [2.0])
    inner = planes[2:-2, 2:-2]
    assert np.allclose(inner[..., 1], gx, rtol=1e-4) and np.allclose(inner[..., 2], gy, rtol=1e-4)
    # The bound: the plane itself, less rounding; a receiver on it with the usual bias passes.
    assert np.all(inner[..., 3] > -1e-5)
    assert np.all(planes[:1, :, 3] <= NO_BOUND)  # the reach leaves the map: nothing proven


def test_maps_not_made_of_whole_tiles_have_no_planes():
    assert plane_bounds(np.zeros((10, 16), np.float32), TILE, [2.0]) is None

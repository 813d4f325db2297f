"""Per-tile depth planes of the sun shadow map: the exact "lit" early-out for sloped receivers.

The depth bounds (runtime/shadow_map.py depth_bounds) prove a receiver lit only when it lies in
front of the least depth within reach, which a surface at a slant to the sun never does: its
own depth across one tile varies by more than the bias. Here each tile gets the plane that best
fits its stored depths (least squares) and a lower bound on how far any stored depth within a
kernel's reach of the tile lies above that plane. runtime/shaders/shadow.glsl's sun_shadow then
proves every tap lit, the answer the taps would give, wherever the receiver's own plane (the
one its taps extrapolate: the receiver-plane bias) stays below that bound over the reach: on
the sunlit floor, table top and walls, where the Poisson loops ran for nothing before.

Written by hand: no library fits planes to tiles of a depth map and bounds the residuals of
the neighbourhood against them.
"""

from __future__ import annotations

import numpy as np

# Under this residual (depth units, 1 = the map's depth range) a tile proves nothing: tiles
# without a plane (fewer than three surface texels) and tiles whose reach leaves the map.
NO_BOUND = -1.0e30
# Subtracted from each bound, for the shader's float32 arithmetic: depths lie in [0, 1], where
# a handful of float32 operations err by well under 1e-6.
MARGIN = 2.0e-6


def _fit_planes(tiles: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares planes d = c + gx x + gy y (x, y texels from the tile centre) through each
    tile's surface texels (depth < 1; 1 is "nothing"), float32-rounded as the shader reads
    them, and whether a tile has one. Tiles are (rows of tiles, y, columns, x), float32: the
    fit need only be close, the residuals are taken from the plane it gives."""
    tile = tiles.shape[1]
    o = (np.arange(tile) + 0.5 - 0.5 * tile).astype(np.float32)
    surface = tiles < 1.0
    w = surface.astype(np.float32)
    d = np.where(surface, tiles, np.float32(0.0))

    def moment(a: np.ndarray, ey: int, ex: int) -> np.ndarray:  # sum of a y^ey x^ex per tile
        return np.einsum("aybx,y,x->ab", a, o**ey, o**ex, optimize=True).astype(np.float64)

    n, sx, sy = moment(w, 0, 0), moment(w, 0, 1), moment(w, 1, 0)
    sxx, syy, sxy = moment(w, 0, 2), moment(w, 2, 0), moment(w, 1, 1)
    normal = np.stack(
        [np.stack([n, sx, sy], -1), np.stack([sx, sxx, sxy], -1), np.stack([sy, sxy, syy], -1)],
        -2,
    )
    rhs = np.stack([moment(d, 0, 0), moment(d, 0, 1), moment(d, 1, 0)], -1)
    ok = (n >= 3) & (np.abs(np.linalg.det(normal)) > 1e-9)
    solution = np.zeros(n.shape + (3,))
    solution[ok] = np.linalg.solve(normal[ok], rhs[ok][..., None])[..., 0]
    return solution.astype(np.float32).astype(np.float64), ok, o


def plane_bounds(depth: np.ndarray, tile: int, reach_texels: list[float]) -> np.ndarray | None:
    """(h / tile, len(reach) * w / tile, 4) float32, the reaches side by side: for each tile
    its plane (c, gx, gy: depth at the tile centre, per texel in x and y) and r, such that every
    stored depth a tap within `reach` texels (plus its 2x2 gather) of a point in the tile can
    read is at least c + g . (texel centre - tile centre) + r. NO_BOUND where unproven; None
    when the map is not a whole number of tiles."""
    h, w = depth.shape
    if h % tile or w % tile:
        return None
    th, tw = h // tile, w // tile
    tiles = np.asarray(depth, np.float32).reshape(th, tile, tw, tile)
    planes, ok, offset = _fit_planes(tiles)
    c, gx, gy = planes[..., 0], planes[..., 1], planes[..., 2]
    across, down = offset[None, None, None, :], offset[None, :, None, None]
    c32, gx32, gy32 = (a.astype(np.float32)[:, None, :, None] for a in (c, gx, gy))
    fitted = c32 + gx32 * across + gy32 * down  # float32: MARGIN covers its rounding
    own = np.where(ok, (tiles - fitted).min(axis=(1, 3)), NO_BOUND)  # stored >= plane + own
    lowest = tiles.min(axis=(1, 3)).astype(np.float64)
    half = 0.5 * (tile - 1)  # texel centres lie within this of their tile's centre, per axis
    out = []
    for reach in reach_texels:
        k = int(np.ceil((reach + 1.5) / tile))  # tiles each side the footprint can touch
        bound = np.full((th, tw), np.inf)
        for dy in range(-k, k + 1):
            for dx in range(-k, k + 1):
                ys, xs = slice(max(0, -dy), th - max(0, dy)), slice(max(0, -dx), tw - max(0, dx))
                yj, xj = slice(max(0, dy), th + min(0, dy)), slice(max(0, dx), tw + min(0, dx))
                ci, gxi, gyi = c[ys, xs], gx[ys, xs], gy[ys, xs]
                # This tile's plane at the neighbour's centre, and its largest rise from there
                # over the neighbour's texels.
                at_centre = ci + (gxi * dx + gyi * dy) * tile
                # Over neighbour j's texels: stored >= plane_j + own_j, and stored >= lowest_j.
                by_plane = (
                    own[yj, xj]
                    + c[yj, xj]
                    - at_centre
                    - (np.abs(gx[yj, xj] - gxi) + np.abs(gy[yj, xj] - gyi)) * half
                )
                by_lowest = lowest[yj, xj] - at_centre - (np.abs(gxi) + np.abs(gyi)) * half
                term = np.maximum(np.where(ok[yj, xj], by_plane, NO_BOUND), by_lowest)
                bound[ys, xs] = np.minimum(bound[ys, xs], term)
        bound[~ok] = NO_BOUND
        # A footprint that leaves the map reads clamped edge texels at other positions.
        bound[:k, :] = bound[-k:, :] = bound[:, :k] = bound[:, -k:] = NO_BOUND
        out.append(np.stack([c, gx, gy, np.maximum(bound - MARGIN, NO_BOUND)], -1))
    return np.ascontiguousarray(np.concatenate(out, axis=1), np.float32)

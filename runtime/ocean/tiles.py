"""Instanced tile grid for the ocean: nested square rings, coarser with distance, crack-free.

All vertices live on one integer lattice of spacing `unit` metres, so positions are computed
exactly (integers) and two tiles that share a border point compute the same world position,
the same displacement lookup and so the same displaced vertex, bit for bit.

Layout (a tile-instanced geometry clipmap, after Losasso & Hoppe 2004):
  level 0      6 x 6 tiles of M x M quads, vertex spacing 1 unit (tile side T0 = M units)
  level l >= 1 6 x 6 tiles of side T_l = M 2^l, vertex spacing 2^l, minus a 3 x 3 tile hole
               where the whole of level l-1 (6 T_{l-1} = 3 T_l wide) sits.
Level l's square starts at a multiple of T_{l+1} (so the next level's vertices land on its
even border vertices); the hole sits 1 or 2 tiles in, whichever keeps that alignment, so each
level follows the camera in its own tile steps and vertices never swim across the sea.
Across a level change the fine side has twice the vertices of the coarse side: on a tile edge
that borders the coarser level (the outer edge of its level's square) the vertex shader moves
each odd border vertex onto its even neighbour, so the fine edge's vertices are exactly the
coarse edge's (degenerate slivers, no T-junctions, no cracks). `stitched_lattice` is the same
rule in numpy for the tests.

The camera is always at least M 2^L units from the outer edge (level 0 keeps >= 2 T0 around
it, every ring at least one of its tiles), which `guaranteed_radius` reports for the fog.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STITCH_NEG_X, STITCH_POS_X, STITCH_NEG_Z, STITCH_POS_Z = 1, 2, 4, 8
TILES_PER_SIDE = 6  # level square in tiles
HOLE = 3  # inner hole in tiles (= the finer level's square)


@dataclass(frozen=True)
class TileLayout:
    quads: int = 16  # M: quads per tile side (even)
    unit: float = 0.25  # metres per lattice unit = level-0 vertex spacing
    levels: int = 8

    def __post_init__(self) -> None:
        if self.quads < 2 or self.quads % 2:
            raise ValueError(f"tile quads {self.quads} must be even and >= 2")
        if self.levels < 1 or self.unit <= 0:
            raise ValueError("a tile layout needs >= 1 level and a positive unit")

    def tile_size(self, level: int) -> int:
        """Tile side of a level, in lattice units."""
        return self.quads << level

    @property
    def guaranteed_radius(self) -> float:
        """Metres from the camera to the grid's outer edge, at least, wherever it is."""
        return float(self.quads << self.levels) * self.unit

    @classmethod
    def covering(cls, extent: float, unit: float, quads: int = 16) -> TileLayout:
        """The fewest levels whose guaranteed radius reaches `extent` metres."""
        levels = max(1, math.ceil(math.log2(max(extent / (quads * unit), 2.0))))
        return cls(quads=quads, unit=unit, levels=levels)


def tile_mesh(quads: int) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 2) int32 local lattice indices 0..M, indices (6 M^2,) uint32).

    Triangles wind counter-clockwise seen from +Y (normal up), e.g. (0,0), (0,1), (1,0) in (x, z).
    Each quadrant's diagonals point at the tile's corner: where two stitched edges meet, the
    corner quad then keeps both collapsed neighbours on separate triangles (with the other
    diagonal its middle vertex would sit on a triangle's edge: a T-junction).
    """
    m = quads
    i, j = np.meshgrid(np.arange(m + 1), np.arange(m + 1), indexing="xy")
    vertices = np.stack([i.ravel(), j.ravel()], axis=-1).astype(np.int32)
    qi, qj = np.meshgrid(np.arange(m), np.arange(m), indexing="xy")
    a = (qi + (m + 1) * qj).ravel()  # (x, z) corner
    b, c, d = a + m + 1, a + 1, a + m + 2  # (x, z+1), (x+1, z), (x+1, z+1)
    main = ((qi < m // 2) == (qj < m // 2)).ravel()  # diagonal a-d, else b-c
    along_bc = np.stack([a, b, c, c, b, d], axis=-1)
    along_ad = np.stack([a, b, d, a, d, c], axis=-1)
    indices = np.where(main[:, None], along_ad, along_bc).ravel().astype(np.uint32)
    return vertices, indices


def level_corners(layout: TileLayout, camera_xz) -> list[tuple[int, int]]:
    """Lower corner (x, z) of each level's square, lattice units, for a camera at camera_xz (m)."""
    m = layout.quads
    cam = np.asarray(camera_xz, dtype=np.float64) / layout.unit
    step = 2 * m  # level 0's corner is a multiple of T1 = 2 M
    corner = [int(math.floor((c - 3 * m) / step + 0.5)) * step for c in cam]
    corners = [tuple(corner)]
    for level in range(1, layout.levels):
        t = layout.tile_size(level)
        nxt = []
        for c in corners[-1]:
            q = c // t  # exact: the finer corner is a multiple of this level's tile
            offset = 1 if q % 2 else 2  # keeps this corner a multiple of 2 t = T_{l+1}
            nxt.append((q - offset) * t)
        corners.append(tuple(nxt))
    return corners


def instances(layout: TileLayout, camera_xz) -> np.ndarray:
    """(T, 4) int32 per tile: origin x, origin z (lattice units), level, stitch mask."""
    corners = level_corners(layout, camera_xz)
    rows = []
    n = TILES_PER_SIDE
    for level, (cx, cz) in enumerate(corners):
        t = layout.tile_size(level)
        if level > 0:
            fx, fz = corners[level - 1]
            hole_x, hole_z = (fx - cx) // t, (fz - cz) // t
        outer = level < layout.levels - 1  # the outermost square borders nothing coarser
        for b in range(n):
            for a in range(n):
                if level > 0 and hole_x <= a < hole_x + HOLE and hole_z <= b < hole_z + HOLE:
                    continue
                mask = 0
                if outer:
                    mask |= STITCH_NEG_X * (a == 0) | STITCH_POS_X * (a == n - 1)
                    mask |= STITCH_NEG_Z * (b == 0) | STITCH_POS_Z * (b == n - 1)
                rows.append((cx + a * t, cz + b * t, level, mask))
    return np.asarray(rows, dtype=np.int32)


def stitched_lattice(tiles: np.ndarray, quads: int) -> np.ndarray:
    """(T, V, 2) int64 lattice positions of every tile vertex after stitching.

    The numpy twin of the rule in ocean_surface.glsl (tests compare the two).
    """
    local, _ = tile_mesh(quads)
    li = np.broadcast_to(local[None], (len(tiles), len(local), 2)).astype(np.int64).copy()
    mask = tiles[:, 3:4]
    x0, z0 = local[None, :, 0], local[None, :, 1]
    odd_x, odd_z = (x0 & 1) == 1, (z0 & 1) == 1
    dz = ((mask & STITCH_NEG_X) != 0) & (x0 == 0) | ((mask & STITCH_POS_X) != 0) & (x0 == quads)
    dx = ((mask & STITCH_NEG_Z) != 0) & (z0 == 0) | ((mask & STITCH_POS_Z) != 0) & (z0 == quads)
    li[..., 1] -= dz & odd_z
    li[..., 0] -= dx & odd_x
    scale = 1 << tiles[:, 2:3].astype(np.int64)
    return tiles[:, None, :2].astype(np.int64) + li * scale[..., None]


class OceanTiles:
    """GPU buffers for the grid: one tile mesh, instanced; instances follow the camera."""

    def __init__(self, ctx, layout: TileLayout) -> None:
        self.ctx, self.layout = ctx, layout
        vertices, indices = tile_mesh(layout.quads)
        self.vbo = ctx.buffer(vertices.tobytes())
        self.ibo = ctx.buffer(indices.tobytes())
        self.vertex_count = len(vertices)
        self.index_count = len(indices)
        self.max_tiles = TILES_PER_SIDE**2 * layout.levels
        self.instance_buffer = ctx.buffer(reserve=self.max_tiles * 16)
        self.tiles = np.zeros((0, 4), np.int32)
        self._corner: tuple[int, int] | None = None

    def follow(self, camera_xz) -> None:
        """Re-place the tiles when level 0 moved by a tile step; cheap otherwise."""
        corner = level_corners(TileLayout(self.layout.quads, self.layout.unit, 1), camera_xz)[0]
        if corner != self._corner:
            self.tiles = instances(self.layout, camera_xz)
            self._corner = corner

    def upload(self, planes: np.ndarray | None, level: float, bound: tuple[float, float]) -> int:
        """Write the tiles to draw into the instance buffer and return how many: those whose
        box (their square at sea level, grown by `bound`, the displacement's (across, up)
        limit) is not wholly outside one of the frustum `planes`; every tile without planes.
        Tiles left out have no vertex in the view, so the frame is the same."""
        tiles = self.tiles
        if planes is not None and len(tiles):
            unit, across, up = self.layout.unit, bound[0], bound[1]
            side = (self.layout.quads << tiles[:, 2].astype(np.int64)) * unit
            x0, z0 = tiles[:, 0] * unit, tiles[:, 1] * unit
            lo = np.stack([x0 - across, np.full(len(tiles), level - up), z0 - across], 1)
            hi = np.stack(
                [x0 + side + across, np.full(len(tiles), level + up), z0 + side + across], 1
            )
            corner = np.where(planes[None, :, :3] >= 0.0, hi[:, None, :], lo[:, None, :])
            outside = (np.einsum("tij,ij->ti", corner, planes[:, :3]) + planes[:, 3] < 0.0).any(1)
            tiles = tiles[~outside]
        self.instance_buffer.orphan(self.max_tiles * 16)
        self.instance_buffer.write(np.ascontiguousarray(tiles, np.int32).tobytes())
        return len(tiles)

    def vertex_array(self, program, indexed: bool = True):
        content = [
            (self.vbo, "2i", "a_local"),
            (self.instance_buffer, "4i/i", "a_tile"),
        ]
        return self.ctx.vertex_array(program, content, self.ibo if indexed else None)

    def release(self) -> None:
        for buf in (self.vbo, self.ibo, self.instance_buffer):
            buf.release()

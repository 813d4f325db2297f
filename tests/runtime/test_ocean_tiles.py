"""The ocean's tile grid (runtime/ocean/tiles.py) and its vertex shader (ocean_surface.glsl).

Independent checks:
- Coverage: rasterising every tile's footprint on the lattice counts each cell of the outer
  square exactly once (no gaps, no overlaps), for several camera positions; the camera keeps
  at least `guaranteed_radius` to the edge.
- No cracks: the mesh the tiles make, in lattice coordinates after stitching, is watertight:
  every edge of a non-degenerate triangle is shared by exactly two triangles except on the
  outer square's perimeter (a T-junction leaves single edges). The same check with stitching
  off must find the cracks, so it can fail.
- After displacement, on the GPU (transform feedback of the real vertex shader, displaced by
  FFT fields): the shader's lattice equals the numpy rule, and every lattice point shared by
  several tiles, of the same or different levels, gets bit-identical displaced positions.
"""

from __future__ import annotations

from collections import Counter

import moderngl
import numpy as np
import pytest

from seacabin.runtime.frame import Frame, Settings
from seacabin.runtime.gl import check_gl_error, create_headless_context
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.ocean.tiles import TileLayout, instances, stitched_lattice, tile_mesh
from seacabin.runtime.passes.ocean import OceanLook

from .test_ocean_pass import horizon_camera, ocean_pass, synthetic_scene

CAMERAS = [(0.0, 0.0), (3.7, -11.2), (-41.0, 26.5), (1000.3, 2.0)]


def footprint_counts(layout: TileLayout, tiles: np.ndarray):
    outer = layout.tile_size(layout.levels - 1) * 6
    lo = tiles[:, :2].min(axis=0)
    counts = np.zeros((outer, outer), np.int32)
    for x, z, level, _ in tiles:
        t = layout.tile_size(int(level))
        counts[z - lo[1] : z - lo[1] + t, x - lo[0] : x - lo[0] + t] += 1
    return counts, lo, outer


@pytest.mark.parametrize("camera", CAMERAS)
def test_tiles_cover_the_square_once(camera):
    layout = TileLayout(quads=4, unit=0.5, levels=4)
    tiles = instances(layout, camera)
    counts, lo, outer = footprint_counts(layout, tiles)
    assert np.all(counts == 1)
    cam = np.asarray(camera) / layout.unit
    margin = min((cam - lo).min(), (lo + outer - cam).min()) * layout.unit
    assert margin >= layout.guaranteed_radius
    # Each level's tiles sit on their own lattice: origin a multiple of the tile size.
    sizes = np.array([layout.tile_size(int(lv)) for lv in tiles[:, 2]])
    assert np.all(tiles[:, 0] % sizes == 0) and np.all(tiles[:, 1] % sizes == 0)


def open_edges(tiles: np.ndarray, quads: int) -> list:
    """Edges used by one non-degenerate triangle only, in lattice coordinates."""
    lattice = stitched_lattice(tiles, quads)
    _, indices = tile_mesh(quads)
    tris = lattice[:, indices.reshape(-1, 3)]  # (T, F, 3, 2)
    tris = tris.reshape(-1, 3, 2)
    a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert np.all(area <= 0), "every live triangle winds the same way"  # (x, z): CCW from +Y
    tris = tris[area != 0]
    edges = Counter()
    for i, j in ((0, 1), (1, 2), (2, 0)):
        p, q = tris[:, i], tris[:, j]
        key = np.concatenate([p, q], axis=1)
        swap = (p[:, 0] > q[:, 0]) | ((p[:, 0] == q[:, 0]) & (p[:, 1] > q[:, 1]))
        key[swap] = np.concatenate([q, p], axis=1)[swap]
        edges.update(map(tuple, key.tolist()))
    return [e for e, n in edges.items() if n == 1]


@pytest.mark.parametrize("camera", CAMERAS[:2])
def test_mesh_is_watertight_across_levels(camera):
    layout = TileLayout(quads=4, unit=0.5, levels=4)
    tiles = instances(layout, camera)
    _, lo, outer = footprint_counts(layout, tiles)
    hi = lo + outer
    single = open_edges(tiles, layout.quads)
    for x0, z0, x1, z1 in single:
        on_border = (x0 == x1 and x0 in (lo[0], hi[0])) or (z0 == z1 and z0 in (lo[1], hi[1]))
        assert on_border, f"crack at {(x0, z0)}-{(x1, z1)}"
    # Negative control: without stitching the level borders have T-junctions.
    unstitched = tiles.copy()
    unstitched[:, 3] = 0
    assert len(open_edges(unstitched, layout.quads)) > len(single)


@pytest.fixture(scope="module")
def gl():
    ctx = create_headless_context()
    yield ctx
    check_gl_error(ctx, "tiles")
    ctx.release()


def test_displaced_borders_coincide_on_the_gpu(gl, tmp_path):
    ctx = gl
    scene = synthetic_scene(ctx, tmp_path, n=32, sea={"extent": 60.0, "wind_speed": 10.0})
    programs = ProgramCache(ctx)
    ocean = ocean_pass(ctx, scene, programs, look=OceanLook(tile_quads=4))
    size = (64, 36)
    cam = horizon_camera(size)
    ocean.update(1.3)
    fbo = ctx.framebuffer([ctx.texture(size, 4, dtype="f2")])
    fbo.use()
    # Sets the per-frame uniforms; fast paths off: every tile in the instance buffer, unculled.
    ocean.draw(Frame(cam, 1.3, Settings(fast_paths=False), size[0], size[1]))
    tf = programs.program("ocean_surface.glsl", None, varyings=["v_world", "v_lattice"])
    for name in ocean.program:  # the same uniform values as the pass's own draw
        member = ocean.program[name]
        if isinstance(member, moderngl.Uniform) and name in tf:
            tf[name].value = member.value
    tiles = ocean.tiles.tiles
    quads = ocean.layout.quads
    verts = (quads + 1) ** 2
    out = ctx.buffer(reserve=len(tiles) * verts * 5 * 4)
    ocean.sim.displacement.use(0)
    vao = ocean.tiles.vertex_array(tf, indexed=False)
    vao.transform(out, moderngl.POINTS, vertices=verts, instances=len(tiles))
    check_gl_error(ctx, "transform feedback")
    data = np.frombuffer(out.read(), np.float32).reshape(len(tiles), verts, 5)
    world, lattice = data[..., :3], data[..., 3:].astype(np.int64)
    assert np.array_equal(lattice, stitched_lattice(tiles, quads))
    assert np.abs(world[..., 1]).max() > 0.05, "the sea is displaced"
    by_point: dict = {}
    shared = Counter()
    for t in range(len(tiles)):
        for v in range(verts):
            key = tuple(lattice[t, v])
            pos = world[t, v].tobytes()  # bit-exact comparison
            if key not in by_point:
                by_point[key] = (pos, t)
                continue
            first_pos, first_tile = by_point[key]
            assert first_pos == pos, f"crack at lattice {key}"
            if first_tile != t:
                same = tiles[first_tile, 2] == tiles[t, 2]
                shared["same level" if same else "across levels"] += 1
    assert shared["same level"] > 0 and shared["across levels"] > 0

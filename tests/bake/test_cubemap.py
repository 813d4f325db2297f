"""Cube map orientation and resampling (bake/ibl/cubemap.py), checked against the OpenGL
specification's face table (GL 4.5 core, table 8.19) written out here, against the GL driver's
own cube sampling, and against analytic panoramas that encode their direction as colour."""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.bake.ibl import cubemap
from seacabin.runtime.gl import create_headless_context
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.ibl_textures import upload_cube_levels

# GL 4.5 table 8.19: face -> (major axis index, major sign, sc = (axis, sign), tc = (axis, sign))
GL_TABLE = {
    0: (0, +1, (2, -1), (1, -1)),  # +X: sc = -rz, tc = -ry
    1: (0, -1, (2, +1), (1, -1)),  # -X: sc = +rz, tc = -ry
    2: (1, +1, (0, +1), (2, +1)),  # +Y: sc = +rx, tc = +rz
    3: (1, -1, (0, +1), (2, -1)),  # -Y: sc = +rx, tc = -rz
    4: (2, +1, (0, +1), (1, -1)),  # +Z: sc = +rx, tc = -ry
    5: (2, -1, (0, -1), (1, -1)),  # -Z: sc = -rx, tc = -ry
}


@pytest.fixture(scope="module")
def ctx():
    context = create_headless_context()
    yield context
    context.release()


def eval_ibl(
    ctx, dirs, roughness=0.0, positions=None, nv=None, specular=None, lut=None, **uniforms
) -> np.ndarray:
    """Run ibl.glsl's IBL_EVAL_KERNEL: returns (N, 4, 4) outputs for directions (N, 3).

    `specular` (a TextureCube) goes to unit 0 and `lut` (a Texture) to unit 1; 1x1 stand-ins
    fill what is not given, as each sampler type needs its own bound unit.
    """
    dirs = np.asarray(dirs, np.float32).reshape(-1, 3)
    n = len(dirs)
    data = np.zeros((n, 2, 4), np.float32)
    data[:, 0, :3] = dirs
    data[:, 0, 3] = roughness
    data[:, 1, :3] = 0.0 if positions is None else positions
    data[:, 1, 3] = 1.0 if nv is None else nv
    prog = ProgramCache(ctx).compute("ibl.glsl", {"IBL_EVAL_KERNEL": 1})
    owned = []
    if specular is None:
        specular = ctx.texture_cube((1, 1), 4, np.zeros(6 * 16, np.uint8).tobytes(), dtype="f4")
        owned.append(specular)
    if lut is None:
        lut = ctx.texture((1, 1), 2, np.zeros(8, np.uint8).tobytes(), dtype="f4")
        owned.append(lut)
    specular.use(0)
    lut.use(1)
    src = ctx.buffer(data.tobytes())
    dst = ctx.buffer(reserve=n * 64)
    owned += [src, dst]
    src.bind_to_storage_buffer(0)
    dst.bind_to_storage_buffer(1)
    uniforms = {"u_specular": 0, "u_lut": 1, "u_count": n, **uniforms}
    for name, value in uniforms.items():
        if name in prog:
            prog[name] = value
    prog.run((n + 63) // 64)
    ctx.memory_barrier()
    out = np.frombuffer(dst.read(), np.float32).reshape(n, 4, 4).copy()
    for res in owned:
        res.release()
    assert ctx.error == "GL_NO_ERROR"
    return out


def _spec_face_st(d: np.ndarray) -> tuple[int, float, float]:
    """The specification's rule, written independently of the module."""
    axis = int(np.argmax(np.abs(d)))
    sign = 1 if d[axis] >= 0 else -1
    face = [f for f, (a, s, _, _) in GL_TABLE.items() if a == axis and s == sign][0]
    _, _, (sa, ss), (ta, ts) = GL_TABLE[face]
    ma = abs(d[axis])
    return face, (ss * d[sa] / ma + 1) / 2, (ts * d[ta] / ma + 1) / 2


def test_texel_directions_follow_the_gl_table():
    """Each texel (face f, row r, col c) of face_directions maps back, by the spec's table,
    to face f at s = (c + 0.5)/n, t = (r + 0.5)/n; exact to 1e-12."""
    n = 4
    dirs = cubemap.face_directions(n)
    for f in range(6):
        for r in range(n):
            for c in range(n):
                face, s, t = _spec_face_st(dirs[f, r, c])
                assert face == f
                assert s == pytest.approx((c + 0.5) / n, abs=1e-12)
                assert t == pytest.approx((r + 0.5) / n, abs=1e-12)


def test_gl_driver_samples_our_faces_where_we_say(ctx):
    """Faces whose texels hold their own direction, uploaded as they would go to KTX2, sampled
    by GL's samplerCube at 500 random directions (nearest texel, seamless off): the colour is
    the texel centre nearest to the direction, within one texel (2/n rad at most)."""
    n = 16
    faces = cubemap.face_directions(n).astype(np.float32)
    rgba = np.concatenate([faces, np.ones(faces.shape[:3] + (1,), np.float32)], -1)
    tex = upload_cube_levels(ctx, [rgba])
    tex.filter = (0x2600, 0x2600)  # GL_NEAREST
    rng = np.random.default_rng(4)
    d = rng.standard_normal((500, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    got = eval_ibl(ctx, d, specular=tex, u_levels=1.0)[:, 1, :3]
    tex.release()
    angle = np.arccos(np.clip(np.sum(got * d, axis=1) / np.linalg.norm(got, axis=1), -1, 1))
    assert angle.max() < 2.0 / n
    # and the same texel as our own nearest lookup, exactly
    np.testing.assert_allclose(got, cubemap.sample_cube(faces, d, nearest=True), atol=1e-6)


def test_panorama_convention():
    """Equirect u = 0.5 + atan2(z, x)/2pi, v = acos(y)/pi from the top (Blender's, Y up):
    image centre looks along +X, a quarter to the right along +Z, the top row straight up."""
    h, w = 64, 128
    d = cubemap.equirect_directions(h, w)
    np.testing.assert_allclose(d[h // 2, w // 2], [1, 0, 0], atol=0.06)
    np.testing.assert_allclose(d[h // 2, 3 * w // 4], [0, 0, 1], atol=0.06)
    np.testing.assert_allclose(d[h // 2, w // 4], [0, 0, -1], atol=0.06)
    assert d[0, :, 1].min() > 0.99 and d[-1, :, 1].max() < -0.99


def test_direction_colours_round_trip_equirect_to_cube_to_lookup():
    """A panorama whose pixels hold their direction, resampled to 32^2 faces and looked up at
    1000 random directions, returns the direction: angle error under 1.5 texels (0.1 rad)."""
    pano = cubemap.equirect_directions(256, 512).astype(np.float32)
    cube = cubemap.equirect_to_cube(pano, 32)
    rng = np.random.default_rng(5)
    d = rng.standard_normal((1000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    got = cubemap.sample_cube(cube, d)
    cos = np.sum(got * d, axis=1) / np.linalg.norm(got, axis=1)
    assert np.arccos(np.clip(cos, -1, 1)).max() < 0.1
    # texel centres themselves come back within a tenth of a texel
    centres = cubemap.face_directions(32)
    err = np.linalg.norm(cube / np.linalg.norm(cube, axis=-1, keepdims=True) - centres, axis=-1)
    assert err.max() < 0.1 * 2 / 32


def _edge_pairs(n: int):
    """(texel, neighbour) index pairs across face edges, found geometrically: for each border
    texel, the nearest texel centre on another face."""
    dirs = cubemap.face_directions(n).reshape(6, n * n, 3)
    pairs = []
    for f in range(6):
        border = [(r, c) for r in range(n) for c in range(n) if r in (0, n - 1) or c in (0, n - 1)]
        for r, c in border:
            d = dirs[f, r * n + c]
            others = [(g, int(np.argmax(dirs[g] @ d))) for g in range(6) if g != f]
            g, k = max(others, key=lambda gk: dirs[gk[0], gk[1]] @ d)
            pairs.append(((f, r, c), (g, k // n, k % n)))
    return pairs


def test_no_seams_between_faces():
    """A smooth environment resampled to a cube: texels across a face edge differ no more than
    1.5x the largest difference between neighbours inside a face (a seam would be far more)."""
    n = 16
    pano_dirs = cubemap.equirect_directions(128, 256)
    pano = (1.0 + pano_dirs[..., :1] * 0.5 + pano_dirs[..., 1:2] ** 2).astype(np.float32)
    cube = cubemap.equirect_to_cube(pano, n)[..., 0]
    inside = max(np.abs(np.diff(cube, axis=1)).max(), np.abs(np.diff(cube, axis=2)).max())
    across = max(abs(cube[a] - cube[b]) for a, b in _edge_pairs(n))
    assert across <= 1.5 * inside


def test_solid_angles_sum_to_4pi_and_match_numerical_integration():
    """Texel solid angles: six faces sum to 4 pi (1e-12); one texel equals a 200x200 midpoint
    integration of dA / (1 + x^2 + y^2)^(3/2) over it (1e-6 relative)."""
    n = 8
    omega = cubemap.texel_solid_angles(n)
    assert 6 * omega.sum() == pytest.approx(4 * np.pi, rel=1e-12)
    x0, x1, y0, y1 = -1.0, -0.75, 0.25, 0.5  # texel (row 5, col 0)
    m = 200
    xs = x0 + (np.arange(m) + 0.5) / m * (x1 - x0)
    ys = y0 + (np.arange(m) + 0.5) / m * (y1 - y0)
    xx, yy = np.meshgrid(xs, ys)
    integral = np.sum((1 + xx**2 + yy**2) ** -1.5) * (x1 - x0) * (y1 - y0) / m**2
    assert omega[5, 0] == pytest.approx(integral, rel=1e-6)


def test_mip_chain_box_filter_keeps_the_mean():
    rng = np.random.default_rng(6)
    faces = rng.random((6, 16, 16, 3))
    chain = cubemap.mip_chain(faces)
    assert [lv.shape[1] for lv in chain] == [16, 8, 4, 2, 1]
    np.testing.assert_allclose(chain[-1][:, 0, 0], faces.mean(axis=(1, 2)), rtol=1e-12)


def test_box_projected_reflection_hits_the_influence_box(ctx):
    """ibl.glsl's parallax correction: from a point inside the probe's box, probe centre plus
    the returned vector is where the ray pos + t r (t > 0) leaves the box: on one of its
    faces (1e-4) and along r. Outside the box r comes back unchanged."""
    rng = np.random.default_rng(8)
    box_min, box_max, probe = (
        np.array([-2.0, 0.0, -1.5]),
        np.array([3.0, 2.5, 1.0]),
        np.array([0.5, 1.2, 0.0]),
    )
    pos = box_min + rng.random((200, 3)) * (box_max - box_min)
    pos[:20] = [10.0, 0.0, 0.0]  # outside
    r = rng.standard_normal((200, 3))
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    out = eval_ibl(
        ctx,
        r,
        positions=pos,
        u_probe_pos=tuple(probe),
        u_box_min=tuple(box_min),
        u_box_max=tuple(box_max),
    )[:, 2, :3]
    np.testing.assert_allclose(out[:20], r[:20], atol=1e-6)
    hit = probe + out[20:]
    on_face = np.minimum(np.abs(hit - box_min), np.abs(hit - box_max)).min(axis=1)
    assert on_face.max() < 1e-4
    assert np.all(hit >= box_min - 1e-4) and np.all(hit <= box_max + 1e-4)
    t = np.sum((hit - pos[20:]) * r[20:], axis=1)
    assert np.all(t > 0)
    np.testing.assert_allclose(hit - pos[20:], t[:, None] * r[20:], atol=1e-4)

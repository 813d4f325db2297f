"""The planar mirror pass (runtime/passes/mirror.py) on a fixture scene
(tests/fixtures/build_mirror_scene.py): a framed 1.6 m x 1.2 m wall mirror in the plane
z = -2 (glTF axes), normal +Z, coloured objects in front of it, a magenta cube
behind it.

Independent references, each with its tolerance:
- reflection: the scene rendered by the plain PBR pass from a camera built geometrically
  (eye, target and up reflected about z = -2, then look_at), flipped left-right and masked by
  the frame's stencil, times the back-silvered glass reflectance computed here from the exact
  Fresnel equations: mean FLIP (LDR) over the mirror's pixels below 0.01 (the brief allows
  0.05; measured 0.0006 to 0.0020; the unflipped image measures > 0.1 and must fail);
- glass: frame(glass on) / frame(glass off) against the exact-Fresnel second-surface model,
  within 0.012 per channel (Schlick vs exact Fresnel differs by at most 0.0061; measured
  max 0.0023);
- outline: the mirror's corners projected analytically and rasterised in numpy; the stencil
  mask and every pixel that the mirror changes lie inside it (1 px of edge slack), and the
  mask covers it minus the analytic silhouettes of the occluders in front of the glass (the
  frame bars, a box), 1 px slack;
- clipping: the magenta cube behind the mirror never shows in the mirror pixels (and does
  show when the clip plane is removed, so the check can fail);
- robustness: grazing and 1 cm cameras give finite values, no GL error, nothing outside;
- a camera behind the mirror plane, looking away or with Settings.mirror off runs no
  reflection (draw_scene calls counted).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import flip_evaluator
import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Camera, Settings
from seacabin.runtime.gl import check_gl_error
from seacabin.runtime.gl_raw import GL_CLIP_DISTANCE0, GL_STENCIL_TEST
from seacabin.runtime.headless import open_view, render_image
from seacabin.runtime.mathutil import look_at, perspective
from seacabin.runtime.passes.mirror import GLASS_IOR, GLASS_T0, SILVER_F0
from tests.bake.scenes import bake

SIZE = (320, 180)
FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "build_mirror_scene.py"
PLANE_Z = -2.0  # the fixture's mirror plane in glTF axes (Blender y = 2 -> glTF z = -2)
NORMAL = np.array([0.0, 0.0, 1.0])
# Corners in glTF axes (x, z, -y) of the Blender quad centre (0, 2, 1.3), 1.6 x 1.2.
CORNERS = np.array(
    [[sx * 0.8, 1.3 + sy * 0.6, PLANE_Z] for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
)


def _box(center_blender, size_blender) -> np.ndarray:
    """The 8 corners, in glTF axes (x, z, -y), of a fixture box given in Blender axes."""
    (x, y, z), (sx, sy, sz) = center_blender, size_blender
    return np.array(
        [
            [x + a * sx / 2, z + c * sz / 2, -(y + b * sy / 2)]
            for a in (-1, 1)
            for b in (-1, 1)
            for c in (-1, 1)
        ]
    )


GREEN_BOX = _box((0.75, 0.4, 0.35), (0.7, 0.7, 0.7))
# The fixture's frame: 8 cm bars, 6 cm deep, straddling the glass; only their 3 cm on the
# room side can hide glass, so that half is the occluder.
FRAME_BARS = [
    _box((0.0, 1.985, 1.94), (1.76, 0.03, 0.08)),
    _box((0.0, 1.985, 0.66), (1.76, 0.03, 0.08)),
    _box((-0.84, 1.985, 1.3), (0.08, 0.03, 1.2)),
    _box((0.84, 1.985, 1.3), (0.08, 0.03, 1.2)),
]
SETTINGS = Settings(ambient=0.1)
FOV = np.radians(50.0)

CAMERAS = {  # eye, target, near (glTF axes)
    "preset": ((0.7, 1.5, 2.8), (0.0, 1.2, -2.0), 0.1),
    "grazing": ((-2.6, 1.3, -1.635), (0.0, 1.3, -2.0), 0.05),  # 8 deg off the glass
    "close": ((0.1, 1.25, -1.99), (0.1, 1.25, -3.0), 0.005),  # 1 cm, looking straight in
    "close_oblique": ((0.0, 1.3, -1.99), (1.0, 1.1, -2.6), 0.005),  # 1 cm, glancing
}


def _camera(eye, target, up=(0.0, 1.0, 0.0), near=0.1, fov=FOV) -> Camera:
    eye = np.asarray(eye, np.float64)
    proj = perspective(fov, SIZE[0] / SIZE[1], near, 100.0)
    return Camera(eye, look_at(eye, target, up), proj, near, 100.0)


def _reflect_point(p) -> np.ndarray:
    p = np.array(p, np.float64)
    p[2] = 2 * PLANE_Z - p[2]
    return p


# Every step but the lightmap: the oracles compare the renderer with itself from a reflected
# camera, so where the diffuse indirect light comes from (lightmap or probes) changes none of
# them, and the lightmap is the costliest step of this fixture.
STEPS = ("markers", "scene", "shadow", "ocean", "sky", "probes", "brdf_lut", "ibl")


@pytest.fixture(scope="module")
def baked(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("mirror")
    blend = root / "mirror.blend"
    subprocess.run([sys.executable, str(FIXTURE), str(blend)], check=True, capture_output=True)
    return bake(blend, root / "baked", steps=STEPS).scene_dir


@pytest.fixture(scope="module")
def gl(baked):
    view = open_view(BakedSet(baked), SIZE)
    yield view.renderer, view.output
    view.ctx.release()


def _hdr(renderer) -> np.ndarray:
    w, h = SIZE
    data = np.frombuffer(renderer.target.color.read(), np.float16).reshape(h, w, 4)
    return data[::-1, :, :3].astype(np.float32)


def _stencil(renderer) -> np.ndarray:
    w, h = SIZE
    return np.frombuffer(renderer.raw.read_stencil(renderer.target.fbo, SIZE), np.uint8).reshape(
        h, w
    )[::-1]


def _frame(gl, camera, mirror=True, glass=True):
    """Render; return (hdr, stencil mask) of the HDR target."""
    renderer, out = gl
    renderer.mirror.glass = glass
    settings = Settings(ambient=SETTINGS.ambient, mirror=mirror)
    try:
        render_image(renderer, out, camera, settings)
    finally:
        renderer.mirror.glass = True
    return _hdr(renderer), _stencil(renderer) > 0


def _reference(gl, camera) -> np.ndarray:
    """The ordinary main-view scene drawing from `camera` (no reflection matrix, no stencil,
    normal winding), with geometry behind the mirror plane clipped. The clip plane sits 1 mm
    in front of the glass so that the mirror surface itself is clipped too."""
    renderer, _ = gl
    ctx = renderer.ctx
    renderer.target.fbo.use()
    ctx.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
    frame = renderer.frame(camera, 0.0, SETTINGS).with_camera(
        camera, [0.0, 0.0, 1.0, -PLANE_Z - 1e-3], mirrored=False
    )
    renderer.raw.Enable(GL_CLIP_DISTANCE0)
    renderer.draw_scene(frame)
    renderer.raw.Disable(GL_CLIP_DISTANCE0)
    check_gl_error(ctx, "reference")
    return _hdr(renderer)


def _reflected_reference_camera(eye, target, near) -> Camera:
    """The mirror's virtual camera built geometrically: eye, target and up reflected about
    the plane, then an ordinary (right-handed) look_at, whose image is the mirror image."""
    up = _reflect_point(np.add(eye, (0, 1, 0))) - _reflect_point(eye)
    return _camera(_reflect_point(eye), _reflect_point(target), up, near)


def _pixel_mu(camera) -> np.ndarray:
    """|cos| between each pixel's view ray and the mirror normal (pixel centres)."""
    w, h = SIZE
    x = (np.arange(w) + 0.5) / w * 2 - 1
    y = 1 - (np.arange(h) + 0.5) / h * 2  # top row first
    xx, yy = np.meshgrid(x, y)
    ndc = np.stack([xx, yy, np.ones_like(xx), np.ones_like(xx)], -1)
    world = ndc @ np.linalg.inv(camera.view_proj).T
    d = world[..., :3] / world[..., 3:] - camera.position
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return np.abs(d @ NORMAL)


def _glass_exact(mu: np.ndarray) -> np.ndarray:
    """Back-silvered mirror reflectance with the exact unpolarised Fresnel equations (Born &
    Wolf 1.5.3) at n = 1.5, Snell refraction, Beer-Lambert glass absorption over the slant path
    and the geometric series of internal bounces: an independent derivation of the shader's
    model, which uses Schlick's approximation."""
    n = GLASS_IOR
    mu = mu[..., None]
    mu_t = np.sqrt(1 - (1 - mu**2) / n**2)
    rs = (mu - n * mu_t) / (mu + n * mu_t)
    rp = (n * mu - mu_t) / (n * mu + mu_t)
    f = (rs**2 + rp**2) / 2
    back = np.asarray(SILVER_F0) * np.asarray(GLASS_T0) ** (2 / mu_t)
    return f + (1 - f) ** 2 * back / (1 - f * back)


def _ldr(hdr: np.ndarray) -> np.ndarray:
    c = np.clip(hdr, 0, 1)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055).astype(np.float32)


def _masked_flip(frame_hdr, expected_hdr, mask) -> float:
    """Mean FLIP over `mask`; outside it both images hold the frame, so only the mirror counts."""
    expected = frame_hdr.copy()
    expected[mask] = expected_hdr[mask]
    error_map, _, _ = flip_evaluator.evaluate(
        _ldr(expected), _ldr(frame_hdr), "LDR", applyMagma=False
    )
    return float(np.asarray(error_map).reshape(SIZE[1], SIZE[0], -1)[..., 0][mask].mean())


def _polygon_mask(points_world, camera, hull=False) -> np.ndarray:
    """Pixel centres inside the projection of a convex polygon (or of the convex hull of a
    point set): half-plane tests in numpy, independent of the rasteriser."""
    clip = np.c_[points_world, np.ones(len(points_world))] @ camera.view_proj.T
    assert np.all(clip[:, 3] > 0), "analytic outline assumes every corner in front of the eye"
    w, h = SIZE
    px = (clip[:, :2] / clip[:, 3:] * 0.5 + 0.5) * (w, h)
    px[:, 1] = h - px[:, 1]  # top row first
    c = px.mean(axis=0)
    px = px[np.argsort(np.arctan2(px[:, 1] - c[1], px[:, 0] - c[0]))]
    if hull:
        from scipy.spatial import ConvexHull

        px = px[ConvexHull(px).vertices]
    xx, yy = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    inside = np.ones((h, w), bool)
    for a, b in zip(px, np.roll(px, -1, axis=0), strict=True):
        cross = (b[0] - a[0]) * (yy - a[1]) - (b[1] - a[1]) * (xx - a[0])
        inside &= cross >= 0 if _orientation(px) > 0 else cross <= 0
    return inside


def _orientation(px) -> float:
    x, y = px[:, 0], px[:, 1]
    return float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _grow(mask, r=1):
    from scipy.ndimage import binary_dilation

    return binary_dilation(mask, iterations=r)


def _shrink(mask, r=1):
    from scipy.ndimage import binary_erosion

    return binary_erosion(mask, iterations=r)


@pytest.mark.parametrize("name", list(CAMERAS))
def test_reflection_matches_explicitly_reflected_camera(gl, name):
    eye, target, near = CAMERAS[name]
    camera = _camera(eye, target, near=near)
    frame_hdr, mask = _frame(gl, camera)
    assert gl[0].mirror.reflections_drawn == ["Mirror"]
    assert mask.sum() > 800, "the camera must see the mirror"
    reference = _reference(gl, _reflected_reference_camera(eye, target, near))
    expected = reference[:, ::-1] * _glass_exact(_pixel_mu(camera))
    error = _masked_flip(frame_hdr, expected, mask)
    print(f"{name}: mirror pixels {mask.sum()}, mean FLIP {error:.4f}")
    assert error < 0.01
    if name == "preset":  # the flip matters: the unflipped image must fail the same check
        unflipped = reference * _glass_exact(_pixel_mu(camera))
        assert _masked_flip(frame_hdr, unflipped, mask) > 0.1


def test_glass_reflectance_matches_exact_fresnel(gl):
    """Grazing and near-normal views cover mu from ~0.05 to ~1."""
    for name in ("preset", "grazing", "close"):
        eye, target, near = CAMERAS[name]
        camera = _camera(eye, target, near=near)
        bare, mask = _frame(gl, camera, glass=False)
        glass, mask2 = _frame(gl, camera, glass=True)
        assert np.array_equal(mask, mask2)
        sel = mask[..., None] & (bare > 0.05)
        ratio = glass[sel] / bare[sel]
        expected = np.broadcast_to(_glass_exact(_pixel_mu(camera)), bare.shape)[sel]
        err = np.abs(ratio - expected)
        print(f"{name}: {sel.sum()} samples, ratio {ratio.mean():.4f}, max |err| {err.max():.4f}")
        assert sel.sum() > 300
        assert err.max() < 0.012


def test_object_behind_mirror_never_reflected(gl, monkeypatch):
    def magenta(hdr):  # the cube is (1, 0, 1); nothing else in the fixture has r, b >> g
        r, g, b = hdr[..., 0], hdr[..., 1], hdr[..., 2]
        return (r > 3 * g + 0.01) & (b > 3 * g + 0.01)

    for name, (eye, target, near) in CAMERAS.items():
        frame_hdr, mask = _frame(gl, _camera(eye, target, near=near))
        assert not np.any(magenta(frame_hdr) & mask), name
    # Without the clip plane the cube sits between the virtual eye and the glass: it shows.
    mirror = gl[0].mirror
    original = mirror.reflected_frame
    monkeypatch.setattr(
        mirror,
        "reflected_frame",
        lambda frame, m, rect=None: original(frame, m, rect).with_camera(
            original(frame, m, rect).camera, [0.0, 0.0, 0.0, 1.0], mirrored=True, scissor=rect
        ),
    )
    eye, target, near = CAMERAS["preset"]
    frame_hdr, mask = _frame(gl, _camera(eye, target, near=near))
    assert np.sum(magenta(frame_hdr) & mask) > 100


@pytest.mark.parametrize("name", ["front", "occluded", "grazing_2deg", *CAMERAS])
def test_reflection_stays_inside_projected_outline(gl, name):
    targets = {"front": ((0.0, 1.6, 4.0), (0.0, 0.6, 0.0), 0.1)}
    targets["grazing_2deg"] = ((-2.6, 1.3, -1.88), (0.0, 1.3, -2.0), 0.05)
    targets["occluded"] = ((0.9, 0.5, 1.5), (0.0, 1.3, -2.0), 0.1)  # GreenBox hides the bottom
    eye, target, near = {**CAMERAS, **targets}[name]
    camera = _camera(eye, target, near=near)
    on, mask = _frame(gl, camera)
    off, _ = _frame(gl, camera, mirror=False)
    assert np.all(np.isfinite(on)), "NaN or inf in the HDR target"
    outline = _polygon_mask(CORNERS, camera) if name not in ("close", "close_oblique") else None
    if outline is None:  # at 1 cm the outline's corners project far off-screen: clip them
        outline = _polygon_mask_clipped(camera)
    changed = np.any(np.abs(on - off) > 1e-3, axis=-1)
    assert not np.any(changed & ~_grow(outline)), "reflection pixels outside the mirror"
    assert not np.any(mask & ~_grow(outline)), "stencil outside the mirror"
    if name in ("close", "close_oblique"):
        return  # the frame bars cannot hide glass from an eye 1 cm off it: no occluder check
    # Occluders in front of the glass (analytic box silhouettes): the frame, the green box.
    box = _polygon_mask(GREEN_BOX, camera, hull=True)
    hidden = box | np.any([_polygon_mask(bar, camera, hull=True) for bar in FRAME_BARS], axis=0)
    if name == "occluded":
        assert np.sum(outline & box) > 300, "the box must hide part of the mirror"
    assert not np.any(mask & _shrink(hidden)), "stencil over an occluder"
    assert np.all(mask[_shrink(outline & ~hidden)]), "stencil misses visible mirror pixels"


def _polygon_mask_clipped(camera) -> np.ndarray:
    """The outline for a camera 1 cm from the glass: every pixel whose ray meets the plane
    inside the mirror rectangle (ray-plane intersection in numpy)."""
    w, h = SIZE
    x = (np.arange(w) + 0.5) / w * 2 - 1
    y = 1 - (np.arange(h) + 0.5) / h * 2
    xx, yy = np.meshgrid(x, y)
    ndc = np.stack([xx, yy, np.ones_like(xx), np.ones_like(xx)], -1)
    world = ndc @ np.linalg.inv(camera.view_proj).T
    d = world[..., :3] / world[..., 3:] - camera.position
    t = (PLANE_Z - camera.position[2]) / d[..., 2]
    hit = camera.position + t[..., None] * d
    return (t > 0) & (np.abs(hit[..., 0]) <= 0.8) & (np.abs(hit[..., 1] - 1.3) <= 0.6)


@pytest.mark.parametrize(
    "eye,target,settings",
    [
        ((0.3, 1.3, -3.0), (0.0, 1.3, 2.0), SETTINGS),  # behind the plane, looking at its back
        ((0.0, 1.3, -2.0), (0.0, 1.3, 2.0), SETTINGS),  # in the plane
        ((0.0, 1.5, 2.5), (0.0, 1.5, 6.0), SETTINGS),  # in front, looking away: off-screen
        ((0.7, 1.5, 2.8), (0.0, 1.2, -2.0), Settings(ambient=0.1, mirror=False)),
    ],
)
def test_no_reflection_pass(gl, monkeypatch, eye, target, settings):
    renderer, out = gl
    calls = []
    draw_scene = renderer.draw_scene
    monkeypatch.setattr(renderer, "draw_scene", lambda f: (calls.append(f.mirrored), draw_scene(f)))
    render_image(renderer, out, _camera(eye, target), settings)
    assert calls == [False], "only the main view is drawn"
    assert renderer.mirror.reflections_drawn == []
    assert not np.any(_stencil(renderer))


def test_reflection_pass_counted_once(gl, monkeypatch):
    """One reflected draw_scene, with the user clip plane and the stencil test enabled (GL
    state queried: llvmpipe clips by gl_ClipDistance even when GL_CLIP_DISTANCE0 is off, so
    the pictures alone would not catch a missing enable that real GPUs need)."""
    renderer, out = gl
    raw = renderer.raw
    calls = []
    draw_scene = renderer.draw_scene

    def spy(frame):
        state = raw.IsEnabled(GL_CLIP_DISTANCE0), raw.IsEnabled(GL_STENCIL_TEST)
        calls.append((frame.mirrored, *map(bool, state)))
        draw_scene(frame)

    monkeypatch.setattr(renderer, "draw_scene", spy)
    eye, target, _ = CAMERAS["preset"]
    render_image(renderer, out, _camera(eye, target), SETTINGS)
    assert calls == [(False, True, False), (True, True, True)], "main view, then one reflection"
    assert not raw.IsEnabled(GL_CLIP_DISTANCE0) and not raw.IsEnabled(GL_STENCIL_TEST)

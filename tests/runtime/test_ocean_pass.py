"""OceanPass frames, headless, on a synthetic sea: gradient sky cubemap, a sun, a baked h0.

Checks (each against an independent computation):
- flat sea, uniform white sky, no sun, no scatter: every water pixel is Schlick's Fresnel
  F(theta) = F0 + (1 - F0)(1 - cos theta)^5 with F0 = ((1.33 - 1)/2.33)^2 at the angle the
  pixel's ray meets the plane (numpy ray geometry), within 0.004 absolute (1/250 of the sky);
- under dense fog the far sea is the sky's horizon radiance in each pixel's azimuth (the
  analytic gradient sky, which varies across the frame) within 3 %; with the default fog the
  sea approaches it toward the horizon; the water moves between frames (t = 0, 1.5, 3 s);
- the clip plane removes the sea, and wireframe mode draws lines with gaps between them.
Frames are written to pytest's temporary folder (ocean_frames*/) for viewing (tone mapped
x/(1+x), sRGB).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import moderngl
import numpy as np
import pytest

from seacabin.bake.pipeline import StepContext, StepResult
from seacabin.bake.steps import ocean as ocean_step
from seacabin.runtime.contract import MarkersData, OceanData, SunMarker, encode
from seacabin.runtime.frame import Camera, Frame, Settings
from seacabin.runtime.gl import check_gl_error, create_headless_context
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.mathutil import look_at, perspective
from seacabin.runtime.ocean import BakedOcean, load_spectrum
from seacabin.runtime.passes.ocean import OceanLook, OceanPass
from seacabin.runtime.scene import Sun

ZENITH = np.array([0.10, 0.25, 0.65])
HORIZON = np.array([0.55, 0.68, 0.85])
SUN_GLOW = np.array([0.60, 0.45, 0.25])


def sky_radiance(d: np.ndarray, sun_dir=None) -> np.ndarray:
    """The synthetic sky: zenith-to-horizon gradient, a glow around the sun's azimuth, a dim
    lower hemisphere. d: (..., 3) unit directions."""
    y = d[..., 1:2]
    up = np.clip(y, 0.0, 1.0) ** 0.5
    rgb = HORIZON + (ZENITH - HORIZON) * up
    if sun_dir is not None:
        s = np.asarray(sun_dir) / np.linalg.norm(sun_dir)
        glow = np.clip(np.sum(d * s, axis=-1, keepdims=True), 0.0, 1.0) ** 8
        rgb = rgb + SUN_GLOW * glow * (1.0 - up)
    below = np.clip(-y, 0.0, 1.0)
    return np.where(y >= 0.0, rgb, rgb * (1.0 - 0.6 * below**0.5))


def face_directions(size: int) -> np.ndarray:
    """(6, size, size, 3) unit directions of texel centres, OpenGL cube face order/orientation."""
    t = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    sc, tc = np.meshgrid(t, t, indexing="xy")
    one = np.ones_like(sc)
    faces = [
        (one, -tc, -sc),  # +X
        (-one, -tc, sc),  # -X
        (sc, one, tc),  # +Y
        (sc, -one, -tc),  # -Y
        (sc, -tc, one),  # +Z
        (-sc, -tc, -one),  # -Z
    ]
    d = np.stack([np.stack(f, axis=-1) for f in faces])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def sky_cubemap(ctx: moderngl.Context, size: int, fn) -> moderngl.TextureCube:
    rgb = fn(face_directions(size)).astype(np.float32)
    rgba = np.concatenate([rgb, np.ones(rgb.shape[:-1] + (1,), np.float32)], axis=-1)
    tex = ctx.texture_cube((size, size), 4, rgba.tobytes(), dtype="f4")
    tex.build_mipmaps()
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    return tex


class FakeBakeset:
    def __init__(self, root: Path, data: dict) -> None:
        self.root, self.data = root, data

    def path(self, rel: str) -> Path:
        return self.root / rel

    def read(self, record: type):
        return self.data[record.STEP]


def bake_sea(out_dir: Path, sea: dict, options: ocean_step.Options) -> FakeBakeset:
    sun = SunMarker("Sun", (0.0, 1.0, 0.0), (1.0, 1.0, 1.0), 1.0, 0.0)
    data = encode(MarkersData(sun, (), None, None, (), ())) | {"sea": sea}
    markers = StepResult("markers", "k", out_dir, {}, data, {})
    ctx = StepContext(
        blend=out_dir / "fake.blend", scene="fake", out_dir=out_dir, deps={"markers": markers}
    )
    data = ocean_step.run(ctx, options)
    return FakeBakeset(out_dir, {"ocean": data})


def synthetic_scene(ctx, out_dir: Path, n: int = 64, sea: dict | None = None, sky=True, sun=None):
    sea = {"level": 0.0, "extent": 3000.0, "wind_speed": 8.0, "wind_direction": [0.8, 0.6]} | (
        sea or {}
    )
    bakeset = bake_sea(out_dir, sea, replace(ocean_step.Options(), n=n))
    sun_dir = np.array([0.55, 0.32, 0.77]) if sun is None else np.asarray(sun[0])
    sun_dir = sun_dir / np.linalg.norm(sun_dir)
    radiance = np.array([7.0, 6.3, 5.2]) if sun is None else np.asarray(sun[1])
    cube = sky_cubemap(ctx, 64, lambda d: sky_radiance(d, sun_dir)) if sky is True else sky
    data = bakeset.read(OceanData)
    return SimpleNamespace(
        ocean=BakedOcean(data, load_spectrum(bakeset.path(data.file), data)),
        sun=Sun(sun_dir, radiance, 0.0),
        sky_cubemap=cube,
    )


def ocean_pass(ctx, scene, programs: ProgramCache | None = None, **kwargs) -> OceanPass:
    """The ocean pass over a synthetic scene, given what the renderer would give it."""
    programs = programs or ProgramCache(ctx)
    return OceanPass(ctx, programs, scene.ocean, scene.sun, scene.sky_cubemap, **kwargs)


def horizon_camera(size, height=3.0, yaw_dir=(0.6, -0.8), pitch_deg=-6.0, fov_deg=60.0, far=4000.0):
    eye = np.array([0.0, height, 0.0])
    d = np.array([yaw_dir[0], np.tan(np.radians(pitch_deg)), yaw_dir[1]])
    view = look_at(eye, eye + d)
    proj = perspective(np.radians(fov_deg), size[0] / size[1], 0.3, far)
    return Camera(eye, view, proj, 0.3, far)


_TARGETS: dict = {}


def target(ctx, size) -> moderngl.Framebuffer:
    """RGBA16F + depth, kept per size: moderngl rebinds a released framebuffer when it makes
    the next one (GL_INVALID_OPERATION), so targets are reused instead."""
    key = (id(ctx), tuple(size))
    if key not in _TARGETS:
        color = ctx.texture(size, 4, dtype="f2")
        _TARGETS[key] = ctx.framebuffer([color], ctx.depth_renderbuffer(size))
    return _TARGETS[key]


def render(ctx, ocean: OceanPass, camera: Camera, size, t: float, settings=None, **frame_kw):
    """Linear premultiplied RGBA (h, w, 4) float32, top row first; the pass on a cleared target."""
    fbo = target(ctx, size)
    fbo.use()
    ctx.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    ocean.update(t)
    frame = Frame(camera, t, settings or Settings(), size[0], size[1], **frame_kw)
    ocean.draw(frame)
    check_gl_error(ctx, "ocean draw")
    data = np.frombuffer(fbo.read(components=4, dtype="f2"), np.float16).astype(np.float32)
    return data.reshape(size[1], size[0], 4)[::-1]


def pixel_rays(camera: Camera, size) -> np.ndarray:
    """(h, w, 3) world-space unit ray directions through pixel centres, top row first."""
    w, h = size
    x = (np.arange(w) + 0.5) / w * 2.0 - 1.0
    y = 1.0 - (np.arange(h) + 0.5) / h * 2.0
    xx, yy = np.meshgrid(x, y, indexing="xy")
    inv = np.linalg.inv(camera.proj @ camera.view)
    far = np.stack([xx, yy, np.ones_like(xx), np.ones_like(xx)], axis=-1) @ inv.T
    far = far[..., :3] / far[..., 3:]
    d = far - camera.position
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def composite_sky(image: np.ndarray, camera: Camera, sun_dir) -> np.ndarray:
    """The background a sky pass would have drawn, under the premultiplied ocean."""
    sky = sky_radiance(pixel_rays(camera, (image.shape[1], image.shape[0])), sun_dir)
    return image[..., :3] + (1.0 - image[..., 3:4]) * sky


def save_png(path: Path, radiance: np.ndarray) -> None:
    from PIL import Image

    x = np.maximum(radiance, 0.0)
    x = x / (1.0 + x)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray((np.clip(srgb, 0, 1) * 255 + 0.5).astype(np.uint8)).save(path)


@pytest.fixture(scope="module")
def ctx():
    ctx = create_headless_context()
    yield ctx
    for key in [k for k in _TARGETS if k[0] == id(ctx)]:
        del _TARGETS[key]
    ctx.release()


@pytest.fixture(scope="module")
def frames_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("ocean_frames")


@pytest.fixture(scope="module")
def sea_setup(ctx, tmp_path_factory):
    scene = synthetic_scene(ctx, tmp_path_factory.mktemp("ocean"), n=64)
    ocean = ocean_pass(ctx, scene, backend="gpu")  # the GPU path, not timed
    return scene, ocean


def test_frames_move_and_fog_into_the_horizon(ctx, sea_setup, frames_dir):
    scene, ocean = sea_setup
    size = (320, 180)
    cam = horizon_camera(size)
    frames = []
    for t in (0.0, 1.5, 3.0):
        img = render(ctx, ocean, cam, size, t)
        assert np.all(np.isfinite(img)) and img[..., :3].min() >= 0.0
        frames.append(img)
        save_png(frames_dir / f"test_t{t:.1f}.png", composite_sky(img, cam, scene.sun.direction))
    rays = pixel_rays(cam, size)
    water = frames[0][..., 3] > 0.99
    assert water[-1].all() and not water[0].any(), "sea below, sky above the horizon"
    # The sea moves: the near half of the frame changes between t = 0 and 1.5 s.
    near = slice(size[1] * 3 // 4, None)
    change = np.abs(frames[1][near, :, :3] - frames[0][near, :, :3]).mean()
    assert change > 0.01 * frames[0][near, :, :3].mean()
    # The far sea approaches the sky's horizon radiance: the last rows above the first all-water
    # row are closer to it than rows further down.
    rows = np.where(water.all(axis=1))[0]
    horizon = _horizon_radiance(rays, scene.sun.direction)
    err = np.abs(frames[0][..., :3] - horizon).mean(axis=(1, 2))
    assert err[rows[0]] < err[rows[0] + 20] < err[rows[0] + 60]


def _horizon_radiance(rays: np.ndarray, sun_dir) -> np.ndarray:
    d = rays.copy()
    d[..., 1] = 0.0
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    d[..., 1] = 0.03  # the shader's horizon direction in each pixel's azimuth
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return sky_radiance(d, sun_dir)


def test_fog_fades_to_the_sky_horizon_not_a_constant(ctx, sea_setup, frames_dir):
    scene, _ = sea_setup
    ocean = ocean_pass(ctx, scene, look=OceanLook(fog_density=0.05))
    size = (320, 180)
    cam = horizon_camera(size, pitch_deg=-12.0, yaw_dir=(0.95, 0.3))  # the sun just off frame
    img = render(ctx, ocean, cam, size, 0.0)
    save_png(frames_dir / "test_dense_fog.png", composite_sky(img, cam, scene.sun.direction))
    rays = pixel_rays(cam, size)
    # Rows whose sea lies beyond 150 m: fog transmittance exp(-0.05 * 150) < 6e-4.
    far = (rays[..., 1] < 0) & (3.0 / np.maximum(-rays[..., 1], 1e-9) > 150.0)
    rows = np.where(far.all(axis=1))[0]
    assert len(rows) >= 3
    got = img[rows][..., :3]
    want = _horizon_radiance(rays[rows], scene.sun.direction)
    assert np.all(np.abs(got - want) / want < 0.03)
    # It follows the sky's azimuthal variation (brighter toward the sun) across the frame.
    left, right = want[:, :20].mean(), want[:, -20:].mean()
    assert abs(right - left) > 0.02
    assert np.sign(got[:, -20:].mean() - got[:, :20].mean()) == np.sign(right - left)


def test_flat_sea_reflects_schlick_fresnel(ctx, tmp_path):
    white = sky_cubemap(ctx, 16, lambda d: np.ones(d.shape))
    scene = synthetic_scene(
        ctx, tmp_path, n=32, sea={"amplitude": 0.0}, sky=white, sun=([0, 1, 0], [0, 0, 0])
    )
    look = OceanLook(scatter=(0, 0, 0), sss=(0, 0, 0))
    ocean = ocean_pass(ctx, scene, look=look)
    size = (96, 64)
    cam = horizon_camera(size, height=2.0, pitch_deg=-35.0)
    img = render(ctx, ocean, cam, size, 0.0, Settings(fog=False))
    rays = pixel_rays(cam, size)
    cos_theta = -rays[..., 1]  # angle between the ray and the plane's normal
    f0 = ((1.33 - 1.0) / (1.33 + 1.0)) ** 2
    expected = f0 + (1.0 - f0) * (1.0 - cos_theta) ** 5
    water = cos_theta > 0.05
    err = np.abs(img[..., 1] - expected)[water]
    assert water.sum() > 0.5 * water.size and err.max() < 0.004, err.max()


def test_clip_plane_and_wireframe(ctx, sea_setup):
    _, ocean = sea_setup
    size = (160, 90)
    cam = horizon_camera(size)
    from seacabin.runtime.gl_raw import GL_CLIP_DISTANCE0, RawGL

    raw = RawGL(ctx)
    raw.Enable(GL_CLIP_DISTANCE0)
    try:
        clipped = render(ctx, ocean, cam, size, 0.0, clip_plane=np.array([0.0, 1.0, 0.0, -50.0]))
    finally:
        raw.Disable(GL_CLIP_DISTANCE0)
    assert clipped[..., 3].max() == 0.0, "everything below y = 50 m is clipped"
    wire = render(ctx, ocean, cam, size, 0.0, Settings(ocean_wireframe=True, fog=False))
    near = wire[size[1] // 2 :, :, 3]
    assert 0.05 < (near > 0.5).mean() < 0.95, "lines with gaps between them"


def test_cpu_fallback_draws_the_same_frame(ctx, sea_setup):
    """The numpy fallback feeds the same textures: its frame matches the GPU path's within
    1e-3 of the mean radiance per pixel (float32 fields differ by ~1e-7 relative; the RGBA16F
    target rounds to 1e-3)."""
    scene, gpu = sea_setup
    cpu = ocean_pass(ctx, scene, backend="cpu")
    assert cpu.sim.backend == "cpu" and gpu.sim.backend == "gpu"
    size = (160, 90)
    cam = horizon_camera(size)
    a = render(ctx, gpu, cam, size, 2.0)
    b = render(ctx, cpu, cam, size, 2.0)
    assert np.abs(a - b).max() < 1e-3 * a[..., :3].mean() + 2e-3
    cpu.release()


def test_mirrored_frames_flip_the_winding(ctx, sea_setup):
    """A reflected camera (x -> -x in view space) turns every triangle around: drawn with
    `mirrored` the sea still covers the frame; without it back-face culling would drop it."""
    _, ocean = sea_setup
    size = (160, 90)
    cam = horizon_camera(size)
    flip = np.diag([-1.0, 1.0, 1.0, 1.0])
    mirrored_cam = replace(cam, view=flip @ cam.view)
    normal = render(ctx, ocean, cam, size, 0.5)[..., 3] > 0.99
    mirrored = render(ctx, ocean, mirrored_cam, size, 0.5, mirrored=True)[..., 3] > 0.99
    wrong = render(ctx, ocean, mirrored_cam, size, 0.5, mirrored=False)[..., 3] > 0.99
    assert mirrored.mean() > 0.95 * normal.mean() and wrong.mean() < 0.2 * normal.mean()


def test_a_bad_h0_file_names_itself(ctx, tmp_path):
    from seacabin.runtime.bakeset import BakedSetError

    sea = {"level": 0.0, "extent": 100.0, "wind_speed": 8.0, "wind_direction": [1.0, 0.0]}
    bakeset = bake_sea(tmp_path, sea, replace(ocean_step.Options(), n=16))
    (tmp_path / "ocean" / "h0.exr").write_bytes(b"not an exr")
    data = bakeset.read(OceanData)
    with pytest.raises(BakedSetError, match="h0.exr.*make bake"):
        load_spectrum(bakeset.path(data.file), data)


def test_mip_roughness_table_bounds(sea_setup):
    """The slope variance a mip level averages away: none at level 0, more at each level, and
    at the 1x1 level (the mean, slope 0) all of it, sum k^2 (|h0(k)|^2 + |h0(-k)|^2)."""
    from seacabin.runtime.passes.ocean import lost_slope_variance

    _, ocean = sea_setup
    spec = ocean.spectrum
    table = lost_slope_variance(spec)
    levels = int(np.log2(spec.n))
    for c in range(spec.cascades):
        kx, kz = spec.wavevectors(c)
        total = np.sum((kx**2 + kz**2) * np.sum(spec.h0[c].astype(np.float64) ** 2, axis=-1))
        assert table[c, 0] == 0.0
        assert np.all(np.diff(table[c, : levels + 1]) > 0)
        assert table[c, levels] == pytest.approx(total, rel=1e-9)

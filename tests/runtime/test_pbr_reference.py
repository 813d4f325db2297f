"""The headless PBR render of a sphere on a plane, lit by the sun, against the glTF 2.0 BRDF
evaluated per pixel in numpy on the same camera rays (analytic sphere/plane intersection,
analytic normals): an independent path that shares no code with the shaders.

The scene is written as glTF in the test (analytic vertex normals, constant materials), so no
baked texture noise enters. Tolerance: mean FLIP (LDR) below 0.012 (measured 0.0081; the rest
is the tessellated silhouette). Dropping the Smith visibility term (G = 1) measures 0.0180.
"""

from __future__ import annotations

import sys
from pathlib import Path

import flip_evaluator
import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import OffscreenOutput, render_image
from seacabin.runtime.renderer import Renderer, camera_from_preset
from seacabin.runtime.scene import Scene

SIZE = (320, 180)
AMBIENT = 0.03
# (base colour, roughness, metallic) of the two materials, written into the test's glTF.
SPHERE = (np.array([0.8, 0.2, 0.1]), 0.4, 0.0)
GROUND = (np.array([0.6, 0.6, 0.6]), 0.8, 0.0)
CENTER, RADIUS = np.array([0.0, 0.5, 0.0]), 0.5
EYE, TARGET = np.array([0.0, 1.6, 4.0]), np.array([0.0, 0.45, 0.0])


@pytest.fixture(scope="module")
def sphere_on_plane(tmp_path_factory):
    """A baked set built in the test: a sphere on a 6 m plane, a sun, one camera preset."""
    fixtures = Path(__file__).resolve().parents[1] / "fixtures"
    sys.path.insert(0, str(fixtures))
    import shadow_scene as fx

    sphere = fx.sphere("Sphere", RADIUS, CENTER)
    sphere.color, sphere.roughness, sphere.metallic = tuple(SPHERE[0]), SPHERE[1], SPHERE[2]
    ground = fx.plane("Ground", 6.0)
    ground.color, ground.roughness, ground.metallic = tuple(GROUND[0]), GROUND[1], GROUND[2]
    sun = fx.sun_toward(50.0, 30.0)
    markers = fx.markers(sun, ((-3, 0, -5), (3, 3, 5)))
    forward = (TARGET - EYE) / np.linalg.norm(TARGET - EYE)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    up = np.cross(right / np.linalg.norm(right), forward)
    markers["cameras"] = [
        {
            "name": "front",
            "order": 0,
            "position": EYE.tolist(),
            "forward": forward.tolist(),
            "up": up.tolist(),
            "yfov": 0.6,
            "near": 0.1,
            "far": 100.0,
        }
    ]
    root = tmp_path_factory.mktemp("pbr") / "sphere"
    return fx.bake_set(root, [sphere, ground], markers, 256, with_shadow=False)


def _srgb(c):
    c = np.clip(c, 0, 1)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def _pbr_neutral(c):
    """Khronos PBR Neutral, from the published specification (independent of post.glsl)."""
    x = c.min(axis=-1, keepdims=True)
    offset = np.where(x < 0.08, x - 6.25 * x * x, 0.04)
    c = c - offset
    peak = c.max(axis=-1, keepdims=True)
    start, desat = 0.76, 0.15
    d = 1 - start
    new_peak = 1 - d * d / (peak + d - start)
    g = 1 - 1 / (desat * (peak - new_peak) + 1)
    compressed = c * new_peak / np.maximum(peak, 1e-9)
    compressed = compressed * (1 - g) + new_peak * g
    return np.where(peak < start, c, compressed)


def _gltf_brdf(n, v, l, base, metallic, rough, e_sun):
    """glTF 2.0 Appendix B: GGX D, height-correlated Smith V, Schlick F; alpha = r^2."""
    h = v + l
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    ndl = np.clip((n * l).sum(-1), 0, 1)[..., None]
    ndv = np.clip(np.abs((n * v).sum(-1)), 1e-4, 1)[..., None]
    ndh = np.clip((n * h).sum(-1), 0, 1)[..., None]
    vdh = np.clip((v * h).sum(-1), 0, 1)[..., None]
    a = np.maximum(rough**2, 1e-3)
    a2 = a * a
    d = a2 / (np.pi * (ndh**2 * (a2 - 1) + 1) ** 2)
    vis = 0.5 / (
        ndl * np.sqrt(ndv**2 * (1 - a2) + a2) + ndv * np.sqrt(ndl**2 * (1 - a2) + a2) + 1e-12
    )
    f0 = 0.04 * (1 - metallic) + base * metallic
    f = f0 + (1 - f0) * (1 - vdh) ** 5
    c_diff = base * (1 - metallic)
    direct = ((1 - f) * c_diff / np.pi + f * d * vis) * e_sun * ndl
    return direct + AMBIENT * c_diff


def _reference(scene: Scene, camera, size) -> np.ndarray:
    w, h = size
    inv = np.linalg.inv(camera.view_proj)
    xs = (np.arange(w) + 0.5) / w * 2 - 1
    ys = 1 - (np.arange(h) + 0.5) / h * 2
    px, py = np.meshgrid(xs, ys)
    near = np.stack([px, py, -np.ones_like(px), np.ones_like(px)], -1) @ inv.T
    far = np.stack([px, py, np.ones_like(px), np.ones_like(px)], -1) @ inv.T
    o = near[..., :3] / near[..., 3:]
    d = far[..., :3] / far[..., 3:] - o
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    img = np.zeros((h, w, 3))
    t_best = np.full((h, w), np.inf)
    c, r = CENTER, RADIUS
    oc = o - c
    b = (oc * d).sum(-1)
    disc = b * b - ((oc * oc).sum(-1) - r * r)
    ts = np.where(disc > 0, -b - np.sqrt(np.maximum(disc, 0)), np.inf)
    ts = np.where(ts > 0, ts, np.inf)
    # Plane y = 0, |x|, |z| <= 3.
    tp = np.where(np.abs(d[..., 1]) > 1e-9, -o[..., 1] / d[..., 1], np.inf)
    hit_p = o + tp[..., None] * d
    tp = np.where(
        (tp > 0) & (np.abs(hit_p[..., 0]) <= 3) & (np.abs(hit_p[..., 2]) <= 3), tp, np.inf
    )
    l = np.broadcast_to(scene.sun.direction, (h, w, 3))
    for t, (base, roughness, metallic), normal in (
        (ts, SPHERE, lambda p: (p - c) / r),
        (tp, GROUND, lambda p: np.broadcast_to([0.0, 1.0, 0.0], p.shape)),
    ):
        p = o + np.where(np.isfinite(t), t, 0)[..., None] * d
        shade = _gltf_brdf(normal(p), -d, l, base, metallic, roughness, scene.sun.irradiance)
        closer = t < t_best
        img[closer] = shade[closer]
        t_best = np.minimum(t_best, t)
    return _srgb(_pbr_neutral(img))


def test_sphere_and_plane_match_numpy_brdf(gl_ctx, sphere_on_plane, tmp_path):
    from PIL import Image

    scene = Scene(gl_ctx, BakedSet(sphere_on_plane))
    renderer = Renderer(gl_ctx, scene, SIZE)
    output = OffscreenOutput(gl_ctx, SIZE)
    camera = camera_from_preset(scene.camera_preset("front"), SIZE[0] / SIZE[1])
    settings = Settings(
        ibl=False, shadows="off", sky=False, ocean=False, mirror=False, ambient=AMBIENT
    )
    rendered = render_image(renderer, output, camera, settings).astype(np.float32) / 255
    reference = _reference(scene, camera, SIZE).astype(np.float32)
    flip_map, mean, _ = flip_evaluator.evaluate(reference, rendered, "LDR", applyMagma=False)
    Image.fromarray((np.clip(reference, 0, 1) * 255).astype(np.uint8)).save(tmp_path / "ref.png")
    Image.fromarray((rendered * 255).astype(np.uint8)).save(tmp_path / "render.png")
    assert rendered.std() > 0.05, "render is blank"
    print(f"mean FLIP {mean:.4f}")
    assert mean < 0.012, f"mean FLIP {mean:.4f} (images in {tmp_path})"

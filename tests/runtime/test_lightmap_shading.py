"""The runtime's use of a lightmap, against the numpy shading reference.

The shading reference's plane (tests/runtime/shading_scene.py) gets a second UV set (TEXCOORD_1
= its TEXCOORD_0: u = (x + 2) / 4, v = (z + 2) / 4) and a lightmap step with a float EXR that
varies linearly in u and in v (bilinear filtering reproduces a linear function exactly between
texel centres). The sphere has no TEXCOORD_1.

Light counted once: the render with the lightmap minus the render without it isolates the
lightmap's part. On the plane it must equal diffuse_albedo * (L(u, v) - SH9 irradiance / pi *
ao): the lightmap replaces the probe's diffuse term, unoccluded by the baked AO (Cycles' bake
has the occlusion in it), weighted by the same energy split 1 - (F0 A + B); the specular part
and the lamps stay. On the sphere, which has no lightmap, the two renders must be equal.
Measured on llvmpipe (192x144): the region means agree within 0.2%, pixels at the 95th
percentile within 0.5%; the sphere's largest difference is 0.
"""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Settings
from seacabin.runtime.headless import OffscreenOutput, render_image
from seacabin.runtime.renderer import Renderer, camera_from_preset
from seacabin.runtime.scene import Scene

from . import analytic_environment as env
from . import lightmap_scene, shading_scene
from . import shading_reference as ref
from .lightmap_scene import LIGHTMAP_SIZE, lightmap_radiance

SIZE = (192, 144)
REGION_TOLERANCE = 0.012
PIXEL_TOLERANCE = 0.03


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    return lightmap_scene.build(tmp_path_factory.mktemp("lightmap") / "shading")


def _render(ctx, root, lightmap: bool):
    scene = Scene(ctx, BakedSet(root))
    renderer = Renderer(ctx, scene, SIZE)
    output = OffscreenOutput(ctx, SIZE)
    camera = camera_from_preset(scene.camera_preset("head_on"), SIZE[0] / SIZE[1])
    settings = Settings(ibl=True, shadows="off", sky=False, ocean=False, mirror=False)
    settings.lightmap = lightmap
    render_image(renderer, output, camera, settings)
    hdr = np.frombuffer(renderer.target.color.read(), np.float16).reshape(SIZE[1], SIZE[0], 4)
    return hdr[::-1, :, :3].astype(np.float64), camera


def test_lightmap_replaces_the_probe_diffuse_term(gl_ctx, baked):
    with_map, camera = _render(gl_ctx, baked, True)
    without, _ = _render(gl_ctx, baked, False)
    s = ref.surfaces(camera.view_proj, SIZE)
    u = (s.position[..., 0] + shading_scene.PLANE_HALF) / (2 * shading_scene.PLANE_HALF)
    v = (s.position[..., 2] + shading_scene.PLANE_HALF) / (2 * shading_scene.PLANE_HALF)
    ndv = np.clip((s.normal * s.view).sum(-1), 1e-4, 1)
    metal = s.metallic[..., None]
    f0 = 0.04 * (1 - metal) + s.base * metal
    ab = ref.split_sum_ab(ndv, s.roughness)
    diffuse_albedo = (1 - (f0 * ab[..., :1] + ab[..., 1:])) * (1 - metal) * s.base
    probe = env.irradiance_over_pi(s.normal)[..., None] * s.ao[..., None]
    want = diffuse_albedo * (lightmap_radiance(u, v) - probe)
    # Inside the outer texel centres (the map clamps beyond them) and away from stripe edges.
    margin = shading_scene.PLANE_HALF * (1 - 1.0 / LIGHTMAP_SIZE)
    inner = np.abs(s.position[..., [0, 2]]).max(-1) < margin - 0.05
    plane = (s.hit == ref.PLANE) & inner & (s.stripe_u > 0.1) & (s.stripe_u < 0.9) & (ndv > 0.1)
    assert plane.sum() > 2000
    got = with_map - without
    for k in range(len(shading_scene.STRIPES)):
        mask = plane & (s.stripe == k)
        mean_got, mean_want = got[mask].mean(0), want[mask].mean(0)
        rel = np.abs(mean_got - mean_want) / np.maximum(np.abs(mean_want), 1e-3)
        assert rel.max() <= REGION_TOLERANCE, f"stripe {k}: {mean_got} vs {mean_want}"
    pixel = np.abs(got[plane] - want[plane]).sum(-1) / np.abs(want[plane]).sum(-1)
    p95 = np.percentile(pixel, 95)
    assert p95 <= PIXEL_TOLERANCE, f"95th percentile pixel error {p95:.4f}"
    sphere = (s.hit == ref.SPHERE) & (ndv > 0.3)  # away from its silhouette
    assert np.abs(got[sphere]).max() == 0.0, "the sphere has no lightmap: probes light it"

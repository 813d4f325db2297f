"""The runtime's shading (IBL, point and spot lamps, texture reading, normal mapping) against
a numpy reference renderer (shading_reference.py) that shares no code with the shaders, on a
scene built in the test (shading_scene.py) whose every input is known exactly: a textured
plane with a striped normal map and a metal sphere under an analytic environment and two
lamps, seen head-on and at grazing angles (N.V down to 0.08, so Fresnel matters).

Compared in linear radiance (the HDR target, before tone mapping):
- per region (each normal-map stripe's interior, the sphere away from its silhouette, the
  pool of the spot lamp, the point lamp's grazing highlight): every channel's mean within
  REGION_TOLERANCE (relative) of the reference's;
- per pixel over those regions: the 95th percentile of the relative error below
  PIXEL_TOLERANCE;
- the whole picture, tone mapped the same way for both: mean FLIP (LDR) below FLIP_TOLERANCE.
Measured (192x144, llvmpipe): region means within 0.0037, per-pixel 95th percentiles within
0.019 (the tessellated sphere), mean FLIP 0.011 on both views; what remains is mip and LUT
interpolation and float16 storage. Each planted bug of tests/mutants.py that names this file
moves some region by 1.5% or more (e.g. the specular mip picked as for sqrt roughness: the
sphere by 1.7% and its 95th percentile pixel by 10%; Fresnel dropped from the lamps: the
grazing highlight by 8-25%; the IBL energy split dropped: every stripe by 4-18%).
"""

from __future__ import annotations

import flip_evaluator
import numpy as np
import pytest
from PIL import Image

from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.frame import Camera, Settings
from seacabin.runtime.headless import OffscreenOutput, render_image
from seacabin.runtime.renderer import Renderer, camera_from_preset
from seacabin.runtime.scene import Scene

from . import shading_reference as ref
from . import shading_scene

SIZE = (192, 144)
REGION_TOLERANCE = 0.012
PIXEL_TOLERANCE = 0.03
FLIP_TOLERANCE = 0.02
MIN_PIXELS = 40  # a region smaller than this says the scene no longer frames it


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    return shading_scene.build(tmp_path_factory.mktemp("shading") / "shading")


def _tone_map(c: np.ndarray) -> np.ndarray:
    """Khronos PBR Neutral and sRGB (the same for both pictures: FLIP sees shading only)."""
    x = c.min(-1, keepdims=True)
    c = c - np.where(x < 0.08, x - 6.25 * x * x, 0.04)
    peak = c.max(-1, keepdims=True)
    start, d = 0.76, 0.24
    new_peak = 1 - d * d / (peak + d - start)
    g = 1 - 1 / (0.15 * (peak - new_peak) + 1)
    squeezed = c * new_peak / np.maximum(peak, 1e-9) * (1 - g) + new_peak * g
    c = np.clip(np.where(peak < start, c, squeezed), 0, 1)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def _render(ctx, baked, camera_name: str) -> tuple[np.ndarray, Camera]:
    scene = Scene(ctx, BakedSet(baked))
    renderer = Renderer(ctx, scene, SIZE)
    output = OffscreenOutput(ctx, SIZE)
    camera = camera_from_preset(scene.camera_preset(camera_name), SIZE[0] / SIZE[1])
    settings = Settings(ibl=True, shadows="off", sky=False, ocean=False, mirror=False)
    render_image(renderer, output, camera, settings)
    hdr = np.frombuffer(renderer.target.color.read(), np.float16).reshape(SIZE[1], SIZE[0], 4)
    return hdr[::-1, :, :3].astype(np.float64), camera


def _regions(s: ref.Surfaces, parts: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Pixel masks well inside one surface, one stripe and one lighting situation."""
    total = parts["total"].sum(-1) + 1e-9
    on_plane = (s.hit == ref.PLANE) & (np.abs(s.position[..., [0, 2]]).max(-1) < 1.9)
    ndv = (s.normal * s.view).sum(-1)
    # N.V < 0.1: a normal-map slope turned away from a grazing view, where N.V is clamped.
    interior = on_plane & (s.stripe_u > 0.2) & (s.stripe_u < 0.8) & (ndv > 0.1)
    out = {f"stripe {k}": interior & (s.stripe == k) for k in range(len(shading_scene.STRIPES))}
    out["sphere"] = (s.hit == ref.SPHERE) & (ndv > 0.3)
    out["spot pool"] = interior & (parts["spot"].sum(-1) > 0.4 * total)
    out["point highlight"] = interior & (parts["point"].sum(-1) > 0.4 * total)
    return {k: m for k, m in out.items() if m.sum() >= MIN_PIXELS}


@pytest.mark.parametrize("camera_name", ["head_on", "grazing"])
def test_render_matches_numpy_reference(gl_ctx, baked, camera_name, tmp_path):
    rendered, camera = _render(gl_ctx, baked, camera_name)
    parts, s = ref.render(camera.view_proj, SIZE)
    reference = parts["total"]
    regions = _regions(s, parts)
    expected = {"head_on": {"spot pool", "sphere"}, "grazing": {"point highlight", "sphere"}}
    assert expected[camera_name] <= set(regions), f"regions framed: {sorted(regions)}"

    report, failures = [], []
    for name, mask in regions.items():
        got, want = rendered[mask].mean(0), reference[mask].mean(0)
        rel = np.abs(got - want) / np.maximum(want, 1e-3)
        pixel = np.abs(rendered[mask] - reference[mask]).sum(-1) / reference[mask].sum(-1)
        p95 = float(np.percentile(pixel, 95))
        report.append(f"{name:16} n={mask.sum():5} mean rel {rel.max():.4f} p95 pixel {p95:.4f}")
        if rel.max() > REGION_TOLERANCE:
            failures.append(f"{name}: mean {got.round(4)} vs reference {want.round(4)}")
        if p95 > PIXEL_TOLERANCE:
            failures.append(f"{name}: 95th percentile pixel error {p95:.4f}")

    ldr_ref = _tone_map(reference).astype(np.float32)
    ldr_got = _tone_map(rendered).astype(np.float32)
    _, flip_mean, _ = flip_evaluator.evaluate(ldr_ref, ldr_got, "LDR", applyMagma=False)
    report.append(f"mean FLIP {flip_mean:.4f}")
    for label, img in (("reference", ldr_ref), ("render", ldr_got)):
        Image.fromarray((img * 255).round().astype(np.uint8)).save(tmp_path / f"{label}.png")
    print(f"{camera_name}:\n  " + "\n  ".join(report))  # noqa: T201 - shown with pytest -s
    if flip_mean > FLIP_TOLERANCE:
        failures.append(f"mean FLIP {flip_mean:.4f}")
    assert not failures, f"{camera_name} (images in {tmp_path}): " + "; ".join(failures)

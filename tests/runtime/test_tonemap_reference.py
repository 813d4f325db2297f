"""The post pass (exposure, Khronos PBR Neutral, sRGB encoding) against input -> output pairs
computed here from the Khronos reference implementation (KhronosGroup/ToneMapping,
PBR_Neutral/pbrNeutral.glsl, transcribed to plain Python floats below, one pixel at a time) and
the sRGB transfer function of IEC 61966-2-1.

The HDR input is a float texture of chosen colours; the post pass writes into a float32
framebuffer so that no 8-bit rounding hides a difference. Tolerance 1e-5 per channel (the
shader computes in float32; measured 1.7e-7).
A `startCompression` of 0.72 instead of 0.76 moves the compressed outputs by 0.005 to 0.05.
"""

from __future__ import annotations

import math

import moderngl
import numpy as np

from seacabin.runtime.frame import Camera, Frame, Settings
from seacabin.runtime.glsl import ProgramCache
from seacabin.runtime.passes.post import PostPass

TOLERANCE = 1e-5


def pbr_neutral_reference(r: float, g: float, b: float) -> tuple[float, float, float]:
    """Khronos PBR Neutral (2024) reference implementation, line for line."""
    start_compression = 0.8 - 0.04
    desaturation = 0.15
    x = min(r, g, b)
    offset = x - 6.25 * x * x if x < 0.08 else 0.04
    r, g, b = r - offset, g - offset, b - offset
    peak = max(r, g, b)
    if peak < start_compression:
        return r, g, b
    d = 1.0 - start_compression
    new_peak = 1.0 - d * d / (peak + d - start_compression)
    r, g, b = (c * new_peak / peak for c in (r, g, b))
    k = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0)
    return tuple(c * (1.0 - k) + new_peak * k for c in (r, g, b))


def srgb_encode(c: float) -> float:
    c = min(max(c, 0.0), 1.0)
    return 12.92 * c if c <= 0.0031308 else 1.055 * math.pow(c, 1.0 / 2.4) - 0.055


# Colours on both sides of every branch: the toe (min < 0.08), the linear part, the shoulder
# just past startCompression, strong compression, saturated and grey, black.
INPUTS = [
    (0.0, 0.0, 0.0),
    (0.01, 0.02, 0.03),
    (0.05, 0.2, 0.5),
    (0.18, 0.18, 0.18),
    (0.5, 0.4, 0.3),
    (0.70, 0.30, 0.10),
    (0.75, 0.75, 0.75),
    (0.78, 0.60, 0.20),
    (0.80, 0.80, 0.80),
    (0.85, 0.85, 0.85),
    (0.9, 0.1, 0.1),
    (1.0, 1.0, 1.0),
    (1.5, 0.9, 0.3),
    (2.0, 2.0, 2.0),
    (4.0, 0.5, 0.05),
    (10.0, 8.0, 6.0),
    (0.2, 3.0, 0.2),
    (100.0, 100.0, 100.0),
]


def _post(ctx: moderngl.Context, hdr_rgb: np.ndarray, exposure: float) -> np.ndarray:
    w = len(hdr_rgb)
    rgba = np.concatenate([hdr_rgb, np.ones((w, 1))], axis=1).astype("f4")
    hdr = ctx.texture((w, 1), 4, rgba.tobytes(), dtype="f4")
    hdr.filter = (moderngl.NEAREST, moderngl.NEAREST)
    out = ctx.texture((w, 1), 4, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[out])
    post = PostPass(ctx, ProgramCache(ctx), lambda: hdr)
    camera = Camera(np.zeros(3), np.eye(4), np.eye(4), 0.1, 10.0)
    frame = Frame(camera, 0.0, Settings(exposure=exposure), w, 1)
    fbo.use()
    ctx.viewport = (0, 0, w, 1)
    post.draw(frame)
    result = np.frombuffer(fbo.read(components=3, dtype="f4"), "f4").reshape(w, 3).copy()
    ctx.sentinel_fbo.use()
    fbo.release()
    out.release()
    hdr.release()
    return result


def test_post_pass_matches_khronos_pbr_neutral(gl_ctx):
    got = _post(gl_ctx, np.array(INPUTS), exposure=0.0)
    want = np.array([[srgb_encode(c) for c in pbr_neutral_reference(*rgb)] for rgb in INPUTS])
    err = np.abs(got - want).max(axis=1)
    worst = int(err.argmax())
    assert err.max() < TOLERANCE, (
        f"input {INPUTS[worst]}: post pass {got[worst]}, reference {want[worst]}"
    )


def test_exposure_scales_before_tone_mapping(gl_ctx):
    """EV +1 doubles the radiance that enters the tone mapper."""
    got = _post(gl_ctx, np.array(INPUTS), exposure=1.0)
    want = np.array(
        [[srgb_encode(c) for c in pbr_neutral_reference(*(2 * v for v in rgb))] for rgb in INPUTS]
    )
    assert np.abs(got - want).max() < TOLERANCE

"""Bake step: the split-sum BRDF LUT (Karis 2013), ibl/brdf_lut.ktx2.

Independent of the scene: u = N.V, v = perceptual roughness, RG = (A, B) so that the specular
directional albedo is F0 * A + B, integrated on the GPU with runtime/shaders/brdf.glsl (see
bake/ibl/brdf_lut.py). Stored as R16G16_SFLOAT.
"""

from __future__ import annotations

from dataclasses import dataclass

from seacabin.bake.ibl import brdf_lut
from seacabin.bake.pipeline import StepContext
from seacabin.runtime.contract import BrdfLutData

NAME = "brdf_lut"
DEPENDS: tuple[str, ...] = ()
READS_BLEND = False
OUTPUT = BrdfLutData.FILE


@dataclass(frozen=True)
class Options:
    size: int = 256  # LUT width and height
    samples: int = 1024  # visible-normal samples per texel (max error ~0.0025 at 1024)


PROFILES = {"preview": Options(), "final": Options(samples=4096)}


def run(ctx: StepContext, options: Options) -> BrdfLutData:
    from seacabin.runtime.gl import create_headless_context

    gl = create_headless_context()
    try:
        ctx.progress(0.1)
        lut = brdf_lut.compute_brdf_lut(gl, options.size, options.samples)
    finally:
        gl.release()
    brdf_lut.write_brdf_lut(ctx.out_dir / OUTPUT, lut)
    ctx.progress(1.0)
    return BrdfLutData(
        file=OUTPUT,
        size=options.size,
        format="R16G16_SFLOAT",
        u="N.V",
        v="perceptual roughness",
        r="A, scale on F0",
        g="B, bias",
    )

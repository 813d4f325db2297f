"""Split-sum BRDF LUT (Karis 2013) on the GPU: the specular BRDF's directional albedo as
scale A and bias B on F0, integrated with the BRDF of runtime/shaders/brdf.glsl.

Layout: texel (row j, column i) of a size^2 LUT holds u = N.V = (i + 0.5) / size and
v = perceptual roughness = (j + 0.5) / size; R = A, G = B, so that the specular
directional albedo is F0 * A + B. Row 0 is v = 0 (GL texture coordinates, first row first):
the KTX2 file says so with KTXorientation "ru".
"""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np

from seacabin.bake.formats.ktx2 import write_ktx2
from seacabin.runtime.gl import check_gl_error
from seacabin.runtime.glsl import ProgramCache

SHADER = "ibl_brdf_lut.glsl"
MAX_SAMPLES = 65535  # llvmpipe ends any shader loop after 65535 iterations
ORIENTATION = "ru"  # KTXorientation: x right, y up (first row is v = 0)


def compute_brdf_lut(ctx: moderngl.Context, size: int = 256, samples: int = 1024) -> np.ndarray:
    """(size, size, 2) float32 LUT: [row = roughness, column = N.V] -> (A, B)."""
    if size < 1 or not 1 <= samples <= MAX_SAMPLES:
        raise ValueError(f"size must be >= 1 and samples in 1..{MAX_SAMPLES}")
    prog = ProgramCache(ctx).compute(SHADER)
    target = ctx.texture((size, size), 2, dtype="f4")
    try:
        target.bind_to_image(0, read=False, write=True)
        prog["size"] = size
        prog["sample_count"] = samples
        groups = (size + 7) // 8
        prog.run(groups, groups, 1)
        ctx.memory_barrier()
        lut = np.frombuffer(target.read(), np.float32).reshape(size, size, 2).copy()
    finally:
        target.release()
    check_gl_error(ctx, "compute_brdf_lut")
    return lut


def write_brdf_lut(path: Path | str, lut: np.ndarray) -> None:
    """The LUT as a KTX2 2D texture, R16G16_SFLOAT, one level."""
    write_ktx2(path, [lut[None].astype(np.float16)], orientation=ORIENTATION)

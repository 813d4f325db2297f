"""One environment's IBL set, the library call behind the ibl step and `seacabin-bake env`:

    DIR/cubemap.ktx2     the environment as a cube (box-filtered mips), RGBA16F
    DIR/specular.ktx2    GGX-prefiltered, mip m = roughness m/(levels-1), RGBA16F
    DIR/irradiance.ktx2  32^2 cube of E/pi (constant L = 1 gives 1), RGBA16F
    DIR/sh9.json         SH9 radiance and irradiance (E/pi) coefficients
EnvOptions' defaults are the only ones: the ibl step's Options and the CLI flags read them.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from seacabin.bake.formats.ktx2 import write_ktx2
from seacabin.bake.ibl import cubemap, sh9
from seacabin.bake.ibl.prefilter import PrefilterOptions, prefilter_specular

log = logging.getLogger(__name__)

HALF_MAX = 65504.0  # largest finite float16: brighter texels are clamped, never infinite


@dataclass(frozen=True)
class EnvOptions:
    size: int = 512  # cube face size of cubemap.ktx2 and specular.ktx2 (a power of two)
    samples: int = PrefilterOptions().samples  # importance samples per texel, at most


def half_rgba(levels: list[np.ndarray]) -> list[np.ndarray]:
    """Levels as RGBA float16 for KTX2 (alpha 1, clamped to float16's finite range)."""
    out = []
    for lv in levels:
        rgba = np.ones(lv.shape[:3] + (4,), np.float32)
        rgba[..., : lv.shape[3]] = lv[..., :4]
        out.append(np.clip(rgba, -HALF_MAX, HALF_MAX).astype(np.float16))
    return out


def write_ibl_set(
    ctx: moderngl.Context,
    faces: np.ndarray,
    out_dir: Path,
    options: EnvOptions = EnvOptions(),
    progress: Callable[[float], None] = lambda fraction: None,
) -> dict:
    """Write cubemap/specular/irradiance KTX2 files and sh9.json for source faces (6,n,n,3).

    Returns the JSON-able summary (file names, levels, SH coefficients) for a manifest.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    prefilter_options = PrefilterOptions(samples=options.samples)
    levels = int(np.log2(faces.shape[1])) + 1
    write_ktx2(out_dir / "cubemap.ktx2", half_rgba(cubemap.mip_chain(faces)))
    specular = prefilter_specular(ctx, faces, levels, prefilter_options, progress)
    write_ktx2(out_dir / "specular.ktx2", half_rgba(specular))
    write_ktx2(out_dir / "irradiance.ktx2", half_rgba([sh9.irradiance_cube(faces)]))
    radiance_sh = sh9.project_sh9(faces)
    sh = {
        "basis": "real orthonormal SH, bands 0-2, index l(l+1)+m, of glTF world (x, y, z)",
        "order": list(sh9.SH_NAMES),
        "radiance": radiance_sh.tolist(),
        "irradiance_convention": "E/pi: a constant radiance 1 gives 1",
        "irradiance": sh9.irradiance_coefficients(radiance_sh).tolist(),
    }
    (out_dir / "sh9.json").write_text(json.dumps(sh, indent=1) + "\n")
    return {
        "files": ["cubemap.ktx2", "specular.ktx2", "irradiance.ktx2", "sh9.json"],
        "size": int(faces.shape[1]),
        "specular_levels": levels,
        "samples": options.samples,
        "sh9_irradiance": sh["irradiance"],
    }

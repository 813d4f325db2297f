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


SH9_SOURCE = 64  # face size the SH9 coefficients are projected from (or the cube's, if smaller)


def _level(chain: list[np.ndarray], size: int) -> np.ndarray:
    """The first level of a mip chain whose faces are at most `size` (level 0 if smaller)."""
    return next((lv for lv in chain if lv.shape[1] <= size), chain[-1])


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
    chain = cubemap.mip_chain(faces[..., :3])  # once: the file, the prefilter, the irradiance
    write_ktx2(out_dir / "cubemap.ktx2", half_rgba(chain))
    specular = prefilter_specular(ctx, faces, levels, prefilter_options, progress, chain)
    write_ktx2(out_dir / "specular.ktx2", half_rgba(specular))
    # The irradiance cube box-filters its source down to 32² first: the chain's 32² level is
    # that copy. SH9 (bands 0-2, lobes tens of degrees wide) is projected from the 64² level:
    # on the courtyard panorama its coefficients are those of the full cube to 2e-4 of the
    # largest, at 1/16 of the cost.
    write_ktx2(out_dir / "irradiance.ktx2", half_rgba([sh9.irradiance_cube(_level(chain, 32))]))
    radiance_sh = sh9.project_sh9(_level(chain, SH9_SOURCE))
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

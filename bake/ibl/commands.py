"""`seacabin-bake env` and `seacabin-bake brdf-lut`: the standalone IBL tools.

    seacabin-bake env PANORAMA.(hdr|exr) --out DIR [--size N] [--samples N]
        DIR/cubemap.ktx2     the environment as a cube (box-filtered mips), RGBA16F
        DIR/specular.ktx2    GGX-prefiltered, mip m = roughness m/(levels-1), RGBA16F
        DIR/irradiance.ktx2  32^2 cube of E/pi (constant L = 1 gives 1), RGBA16F
        DIR/sh9.json         SH9 radiance and irradiance (E/pi) coefficients
    seacabin-bake brdf-lut --size N --out FILE.ktx2 [--samples N]

`write_ibl_set` is the library call behind `env`; flags only choose its arguments, and their
defaults are EnvOptions' and bake.steps.brdf_lut.Options'.
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from bake.errors import BakeError
from bake.formats.ktx2 import write_ktx2
from bake.ibl import cubemap, sh9
from bake.ibl.brdf_lut import MAX_SAMPLES as LUT_MAX_SAMPLES
from bake.ibl.brdf_lut import compute_brdf_lut, write_brdf_lut
from bake.ibl.prefilter import MAX_SAMPLES, PrefilterOptions, prefilter_specular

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


def _progress_bar(label: str):
    from rich.progress import Progress

    bar = Progress(transient=True)
    task = bar.add_task(label, total=1.0)
    return bar, lambda fraction: bar.update(task, completed=fraction)


def _setup_logging() -> None:
    if not logging.getLogger().handlers:  # the standalone tools print their one summary line
        logging.basicConfig(level=logging.INFO, format="%(message)s")


def env_main(argv: list[str]) -> int:
    """seacabin-bake env: bake one panorama into an IBL set. Bad input raises BakeError."""
    defaults = EnvOptions()
    parser = argparse.ArgumentParser(prog="seacabin-bake env", description=__doc__.split("\n")[0])
    parser.add_argument("panorama", type=Path, help="equirectangular .hdr or .exr (2:1)")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--size", type=int, default=defaults.size, help="cube face size")
    parser.add_argument("--samples", type=int, default=defaults.samples, help="samples/texel")
    args = parser.parse_args(argv)
    _setup_logging()
    from runtime.gl import create_headless_context

    if args.size < 1 or args.size & (args.size - 1):
        raise BakeError(args.panorama, f"--size {args.size} is not a power of two")
    if not 1 <= args.samples <= MAX_SAMPLES:
        raise BakeError(args.panorama, f"--samples {args.samples} is not in 1..{MAX_SAMPLES}")
    t0 = time.perf_counter()
    faces = cubemap.equirect_to_cube(cubemap.read_panorama(args.panorama), args.size)
    ctx = create_headless_context()
    bar, progress = _progress_bar("prefiltering")
    try:
        with bar:
            info = write_ibl_set(
                ctx, faces, args.out, EnvOptions(args.size, args.samples), progress
            )
    finally:
        ctx.release()
    seconds = time.perf_counter() - t0
    log.info("wrote %s to %s in %.1f s", ", ".join(info["files"]), args.out, seconds)
    return 0


def brdf_lut_main(argv: list[str]) -> int:
    """seacabin-bake brdf-lut: write the split-sum LUT as a KTX2 file."""
    from bake.steps.brdf_lut import Options
    from runtime.gl import create_headless_context

    defaults = Options()
    parser = argparse.ArgumentParser(prog="seacabin-bake brdf-lut")
    parser.add_argument("--size", type=int, default=defaults.size, help="LUT width and height")
    parser.add_argument("--samples", type=int, default=defaults.samples, help="samples/texel")
    parser.add_argument("--out", type=Path, required=True, help="output .ktx2 file")
    args = parser.parse_args(argv)
    _setup_logging()
    if args.size < 1 or not 1 <= args.samples <= LUT_MAX_SAMPLES:
        raise BakeError(args.out, f"--size must be >= 1 and --samples in 1..{LUT_MAX_SAMPLES}")
    ctx = create_headless_context()
    try:
        write_brdf_lut(args.out, compute_brdf_lut(ctx, args.size, args.samples))
    finally:
        ctx.release()
    log.info("wrote %s (%dx%d)", args.out, args.size, args.size)
    return 0

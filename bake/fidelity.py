"""Fidelity harness: the viewer's frame of each camera preset against Cycles rendering the .blend.

For every camera preset of a baked set, blender_scripts/render_fidelity.py renders the source
.blend with Cycles (the same camera, the same sky world and sun, a flat sea plane for the render
only, OpenImageDenoise, Blender's "Khronos PBR Neutral" view transform at the same exposure),
and the viewer renders the baked set headless at the same size. Per preset it writes

- mean FLIP (LDR, NVIDIA FLIP on the two display images),
- the luminance bias in EV, log2(mean viewer Y / mean Cycles Y) on linear radiance, over the
  pixels the sun lights and over the pixels it does not reach (sun-shadowed),
- `<preset>.png`: viewer | Cycles | FLIP map (magma) side by side,

and `fidelity.json` with all numbers, under the output folder (out/fidelity by default).

Which pixels the sun lights is read from the viewer: the frame rendered again with the sun's
irradiance at zero; the sun's share of a pixel is the difference. Pixels of the sky and the sea
(the frame again with neither drawn) enter neither mask: the flat sea plane stands in for the
FFT ocean, so only the scene's own surfaces are judged there. Nor do the pixels on a mask's
border (judged_masks): Cycles' pixel filter (Blackman-Harris, 1.5 px wide) blends the
neighbours into each pixel and the viewer's frame does not, so a shadowed pixel beside the sky
or a sunlit one is brighter in Cycles by the filter alone. On the cabin's table view those
pixels carried most of the shadowed bias: -0.33 EV with them, -0.19 EV eroded by 1 px, -0.15
and -0.14 EV by 2 and 3 px.

Cycles references are cached under <out>/cycles/<key>/, keyed by the .blend's bytes and the
job, so a second run after a runtime change renders only the viewer.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import shutil
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import flip_evaluator
import numpy as np
from PIL import Image
from scipy.ndimage import binary_erosion

from seacabin.runtime.bakeset import BakedSet, BakedSetError, sha256_file
from seacabin.runtime.contract import MarkersData
from seacabin.runtime.frame import Settings
from seacabin.runtime.gl import create_headless_context
from seacabin.runtime.headless import OffscreenOutput, render_image
from seacabin.runtime.image_read import ImageReadError, read_float_image
from seacabin.runtime.renderer import Renderer, camera_from_preset
from seacabin.runtime.scene import Scene

from .blender import SCRIPTS, run_blender_script
from .errors import BakeError
from .steps.sky import (
    LightPaths,
    SeaSurface,
    SkyModel,
    gltf_to_blender,
    sea_job,
    sun_job,
)

log = logging.getLogger(__name__)

LUMA = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 / linear sRGB luminance
SUN_LIT_SHARE = 0.25  # the sun gives at least this share of a "lit" pixel's radiance
SUN_DARK_SHARE = 0.02  # and at most this share of a "sun-shadowed" one
BORDER = np.ones((3, 3), bool)  # a pixel with a 3x3 neighbour outside its mask is not judged


@dataclass(frozen=True)
class Options:
    size: tuple[int, int] = (480, 270)
    samples: int = 64
    denoise: bool = True
    seed: int = 1
    exposure: float = 0.0  # EV, the viewer's default
    paths: LightPaths = LightPaths(clamp_indirect=10.0)  # Cycles' defaults
    world_map: int = 256
    threads: int = 0  # 0: Cycles picks


@dataclass
class PresetResult:
    name: str
    flip: float
    bias_lit_ev: float | None
    bias_shadow_ev: float | None
    lit_pixels: int
    shadow_pixels: int
    picture: str


def _luminance(rgb: np.ndarray) -> np.ndarray:
    return rgb[..., :3] @ LUMA


def _read_exr(path: Path) -> np.ndarray:
    try:
        return read_float_image(path, "the Cycles reference", channels=3)[..., :3]
    except ImageReadError as exc:
        raise BakeError(exc.path, exc.problem) from None


def _reference_job(bakeset: BakedSet, blend: Path, options: Options) -> dict:
    markers = bakeset.read(MarkersData)
    sea = sea_job(markers.sea, SeaSurface())
    box = markers.camera_box
    centre = [(a + b) / 2 for a, b in zip(box.min, box.max, strict=True)] if box else [0] * 3
    w, h = options.size
    render = dict(
        asdict(options.paths),
        width=w,
        height=h,
        samples=options.samples,
        seed=options.seed,
        denoise=options.denoise,
        threads=options.threads,
        world_map=options.world_map,
    )
    cameras = [
        {
            "name": c.name,
            "position": gltf_to_blender(c.position),
            "forward": gltf_to_blender(c.forward),
            "up": gltf_to_blender(c.up),
            "yfov": float(c.yfov),
            "near": max(0.05, float(c.near)),  # as runtime camera_from_preset
        }
        for c in markers.cameras
    ]
    return {
        "blend": str(blend),
        "sun": sun_job(markers.sun, blend),
        "sky_defaults": asdict(SkyModel()),
        "sea": sea,
        "sea_centre": gltf_to_blender(centre)[:2],
        "render": render,
        "exposure": options.exposure,
        "cameras": cameras,
    }


def cycles_references(bakeset: BakedSet, blend: Path, options: Options, out: Path) -> Path:
    """Folder with <preset>.exr and <preset>.png from Cycles; rendered once per key."""
    job = _reference_job(bakeset, blend, options)
    keyed = dict(job, blend=None)  # the .blend's bytes are keyed, not where it lies
    key_src = json.dumps(keyed, sort_keys=True) + sha256_file(blend)
    key_src += sha256_file(SCRIPTS / "render_fidelity.py")
    key = hashlib.sha256(key_src.encode()).hexdigest()[:16]
    folder = out / "cycles" / key
    if (folder / "done").is_file():
        log.info("fidelity: Cycles references cached in %s", folder)
        return folder
    tmp = out / "cycles" / f"{key}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    for cam in job["cameras"]:
        cam["exr"] = str(tmp / f"{cam['name']}.exr")
        cam["png"] = str(tmp / f"{cam['name']}.png")
    log.info("fidelity: Cycles renders %d presets at %dx%d", len(job["cameras"]), *options.size)
    run_blender_script("render_fidelity", job, blend)
    (tmp / "done").write_text(json.dumps(job, indent=1))
    shutil.rmtree(folder, ignore_errors=True)
    tmp.rename(folder)
    return folder


class ViewerFrames:
    """The viewer's frames of a baked set: display image, linear radiance, sun share, surfaces."""

    def __init__(self, bakeset: BakedSet, size: tuple[int, int], settings: Settings) -> None:
        self.ctx = create_headless_context()
        self.scene = Scene(self.ctx, bakeset)
        self.renderer = Renderer(self.ctx, self.scene, size)
        self.output = OffscreenOutput(self.ctx, size)
        self.size, self.settings = size, settings

    def _hdr(self) -> np.ndarray:
        w, h = self.size
        data = np.frombuffer(self.renderer.target.color.read(), np.float16)
        return data.reshape(h, w, 4)[::-1, :, :3].astype(np.float32)

    def render(self, preset: str) -> dict[str, np.ndarray]:
        cam = camera_from_preset(self.scene.camera_preset(preset), self.size[0] / self.size[1])
        ldr = render_image(self.renderer, self.output, cam, self.settings)
        hdr = self._hdr()
        program = self.renderer.pbr.program
        sun = tuple(self.scene.sun.irradiance)
        program["u_sun_irradiance"] = (0.0, 0.0, 0.0)
        render_image(self.renderer, self.output, cam, self.settings)
        no_sun = self._hdr()
        program["u_sun_irradiance"] = sun
        bare = replace(self.settings, sky=False, ocean=False, mirror=False)
        render_image(self.renderer, self.output, cam, bare)
        surfaces = _luminance(self._hdr()) > 0.0
        return {"ldr": ldr, "hdr": hdr, "no_sun": no_sun, "surfaces": surfaces}


def bias_ev(test: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> float | None:
    """log2 of the ratio of mean luminances over the mask (None when the mask is empty)."""
    if not np.any(mask):
        return None
    t, r = float(_luminance(test)[mask].mean()), float(_luminance(reference)[mask].mean())
    return float(np.log2(max(t, 1e-9) / max(r, 1e-9)))


def judged_masks(frames: dict) -> tuple[np.ndarray, np.ndarray]:
    """(sunlit, sun-shadowed) pixels whose bias is judged: surfaces where the sun gives at
    least SUN_LIT_SHARE (at most SUN_DARK_SHARE) of the viewer's radiance, less each mask's
    border pixels (see the module docstring)."""
    y = _luminance(frames["hdr"])
    sun_share = (y - _luminance(frames["no_sun"])) / np.maximum(y, 1e-6)
    lit = frames["surfaces"] & (sun_share >= SUN_LIT_SHARE)
    shadow = frames["surfaces"] & (sun_share <= SUN_DARK_SHARE)
    return (
        binary_erosion(lit, BORDER, border_value=1),
        binary_erosion(shadow, BORDER, border_value=1),
    )


def compare_preset(name: str, frames: dict, ref_dir: Path, out: Path) -> PresetResult:
    ref_ldr = np.asarray(Image.open(ref_dir / f"{name}.png").convert("RGB"))
    ref_hdr = _read_exr(ref_dir / f"{name}.exr")
    if ref_ldr.shape != frames["ldr"].shape:
        raise BakeError(
            ref_dir / f"{name}.png", f"is {ref_ldr.shape}, viewer {frames['ldr'].shape}"
        )
    flip_map, mean_flip, _ = flip_evaluator.evaluate(
        ref_ldr.astype(np.float32) / 255.0, frames["ldr"].astype(np.float32) / 255.0, "LDR"
    )
    lit, shadow = judged_masks(frames)
    magma = (np.clip(flip_map, 0.0, 1.0) * 255).astype(np.uint8)
    picture = out / f"{name}.png"
    Image.fromarray(np.concatenate([frames["ldr"], ref_ldr, magma], axis=1)).save(picture)
    return PresetResult(
        name=name,
        flip=float(mean_flip),
        bias_lit_ev=bias_ev(frames["hdr"], ref_hdr, lit),
        bias_shadow_ev=bias_ev(frames["hdr"], ref_hdr, shadow),
        lit_pixels=int(lit.sum()),
        shadow_pixels=int(shadow.sum()),
        picture=str(picture),
    )


def run_fidelity(
    baked: Path,
    blend: Path,
    out: Path,
    options: Options = Options(),
    settings: Settings | None = None,
) -> list[PresetResult]:
    """Compare every camera preset; write pictures and fidelity.json under `out`."""
    bakeset = BakedSet(baked)
    source = bakeset.manifest.get("source", {})
    if not blend.is_file():
        raise BakeError(blend, "file not found (the .blend the baked set was made from)")
    if source.get("sha256") and source["sha256"] != sha256_file(blend):
        raise BakeError(baked / "manifest.json", f"was baked from another {blend.name}; make bake")
    out.mkdir(parents=True, exist_ok=True)
    ref_dir = cycles_references(bakeset, blend, options, out)
    viewer = ViewerFrames(bakeset, options.size, settings or Settings(exposure=options.exposure))
    try:
        results = [
            compare_preset(name, viewer.render(name), ref_dir, out) for name in viewer.scene.cameras
        ]
    finally:
        viewer.ctx.release()
    record = {
        "baked": str(baked),
        "profile": bakeset.manifest.get("profile"),
        "options": asdict(options),
        "presets": [asdict(r) for r in results],
    }
    (out / "fidelity.json").write_text(json.dumps(record, indent=1) + "\n")
    return results


def format_table(results: list[PresetResult]) -> str:
    def ev(v: float | None) -> str:
        return "-" if v is None else f"{v:+.2f}"

    lines = ["| preset | mean FLIP | bias lit (EV) | bias sun-shadowed (EV) |", "|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r.name} | {r.flip:.3f} | {ev(r.bias_lit_ev)} | {ev(r.bias_shadow_ev)} |")
    return "\n".join(lines)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """`seacabin-bake fidelity`'s arguments (bake/cli.py shows their defaults)."""
    p.add_argument("baked", type=Path, help="a baked scene, e.g. baked/cabin")
    p.add_argument("--blend", type=Path, help="its .blend (default: assets_src/<scene>.blend)")
    p.add_argument("--out", type=Path, default=Path("out/fidelity"), help="output folder")
    p.add_argument("--size", default="480x270", help="WxH of every frame")
    p.add_argument("--samples", type=int, default=Options.samples, help="Cycles samples")


def run_command(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        raise BakeError(args.baked, f"--size must be WxH, not {args.size!r}") from None
    blend = args.blend or Path("assets_src") / f"{args.baked.name}.blend"
    try:
        results = run_fidelity(
            args.baked, blend, args.out, Options(size=(w, h), samples=args.samples)
        )
    except BakedSetError as exc:
        raise BakeError(exc.path, str(exc).split(": ", 1)[-1]) from None
    print(format_table(results))  # noqa: T201 - the tool's output
    return 0

"""Headless stills and flythroughs of a baked set (EGL, no display needed)."""

from __future__ import annotations

import logging
from pathlib import Path

from PIL import Image
from rich.progress import track

from .bakeset import BakedSet
from .camera_path import FlyCamera, preset_path
from .frame import Settings
from .headless import open_view, render_image
from .renderer import camera_from_preset
from .scene import UnknownPresetError

log = logging.getLogger(__name__)


def _setup(bakeset: BakedSet, size: tuple[int, int]):
    view = open_view(bakeset, size)
    return view.ctx, view.scene, view.renderer, view.output


def render_still(
    bakeset: BakedSet,
    out: Path,
    camera: str | None,
    size: tuple[int, int],
    settings: Settings,
    time: float = 0.0,
) -> Path:
    ctx, scene, renderer, output = _setup(bakeset, size)
    name = camera or next(iter(scene.cameras), None)
    if name is None:
        raise UnknownPresetError("the baked scene has no camera presets")
    cam = camera_from_preset(scene.camera_preset(name), size[0] / size[1])
    image = render_image(renderer, output, cam, settings, time)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(out)
    return Path(out)


def render_flythrough(
    bakeset: BakedSet, out_dir: Path, frames: int, size: tuple[int, int], settings: Settings
) -> list[Path]:
    ctx, scene, renderer, output = _setup(bakeset, size)
    presets = list(scene.cameras.values())
    if not presets:
        raise UnknownPresetError("the baked scene has no camera presets to fly through")
    path = preset_path(presets, scene.camera_box)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    fps = 24.0
    for i in track(range(frames), description="flythrough"):
        fly: FlyCamera = path(i / frames)
        image = render_image(renderer, output, fly.camera(size[0] / size[1]), settings, i / fps)
        target = out_dir / f"frame_{i:04d}.png"
        Image.fromarray(image).save(target)
        written.append(target)
    return written

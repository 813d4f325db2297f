"""Headless recordings: a camera path through the scene's presets rendered to a video (or PNGs).

`seacabin-view --record out.mp4 --path presets --seconds 10 --fps 30 --size 1280x720`.
The path is either "presets" (through every camera preset in order, Catmull-Rom through the
keys, eased in and out) or one preset's name (a slow orbit-and-dolly around what it looks at,
a loop that starts and ends on the preset). An OUT without a suffix is a folder of PNGs.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
from PIL import Image
from rich.progress import track

from .bakeset import BakedSet
from .camera_path import FlyCamera, preset_path
from .contract import CameraPreset, MarkersData
from .frame import Settings
from .headless import open_view, render_image
from .mathutil import normalize
from .scene import Scene, UnknownPresetError, unknown_preset

log = logging.getLogger(__name__)

ALL_PRESETS = "presets"
VIDEO_SUFFIXES = (".mp4", ".mkv", ".mov", ".webm", ".avi")
ORBIT_DEGREES = 15.0  # half the yaw swing of a single-preset orbit
DOLLY = 0.2  # fraction of the pivot distance the orbit moves in at its middle
PIVOT_RANGE = (0.5, 6.0)  # m: the orbit's pivot lies this far ahead of the preset, at most


class RecordingError(ValueError):
    """A recording option that cannot work (the CLI prints it as one line)."""


def _smoothstep(s: float) -> float:
    """Ease in and out: zero velocity at both ends of an open path."""
    return s * s * (3.0 - 2.0 * s)


def orbit_path(
    preset: CameraPreset, box=None, pivot: np.ndarray | None = None
) -> Callable[[float], FlyCamera]:
    """s in [0, 1) -> a camera orbiting `pivot` (default: a point ahead of the preset) by
    +-ORBIT_DEGREES in yaw while dollying in by DOLLY; s = 0 and s = 1 are the preset itself."""
    pos = np.asarray(preset.position, np.float64)
    fwd = normalize(preset.forward)
    if pivot is None:
        pivot = pos + fwd * PIVOT_RANGE[1] / 2
    pivot = np.asarray(pivot, np.float64)
    arm = pos - pivot

    def at(s: float) -> FlyCamera:
        phase = 2.0 * np.pi * s
        angle = np.radians(ORBIT_DEGREES) * np.sin(phase)
        reach = 1.0 - DOLLY * (1.0 - np.cos(phase)) / 2.0
        c, sn = np.cos(angle), np.sin(angle)
        rotated = np.array([c * arm[0] + sn * arm[2], arm[1], -sn * arm[0] + c * arm[2]])
        eye = pivot + rotated * reach
        return FlyCamera.looking(eye, pivot - eye, preset.yfov, box)

    return at


def _pivot(scene: Scene, preset: CameraPreset) -> np.ndarray:
    """What the preset looks at: the scene's centre projected onto its view ray, kept in range."""
    pos = np.asarray(preset.position, np.float64)
    fwd = normalize(preset.forward)
    centre = (np.asarray(scene.bounds[0]) + np.asarray(scene.bounds[1])) / 2.0
    distance = float(np.clip(np.dot(centre - pos, fwd), *PIVOT_RANGE))
    return pos + fwd * distance


def camera_path(scene: Scene, name: str) -> tuple[Callable[[float], FlyCamera], bool]:
    """The path called `name` and whether it loops (a loop's last frame is not its first)."""
    presets = list(scene.cameras.values())
    if not presets:
        raise UnknownPresetError("the baked scene has no camera presets to record")
    if name == ALL_PRESETS:
        path = preset_path(presets, scene.camera_box, closed=False)
        return (lambda s: path(_smoothstep(s))), False
    preset = scene.camera_preset(name)  # UnknownPresetError naming the presets when unknown
    return orbit_path(preset, scene.camera_box, _pivot(scene, preset)), True


def frame_count(seconds: float, fps: float) -> int:
    return max(1, round(seconds * fps))


def record(
    bakeset: BakedSet,
    out: Path,
    path_name: str,
    seconds: float,
    fps: float,
    size: tuple[int, int],
    settings: Settings,
) -> int:
    """Render the path to a video (OUT with a video suffix) or numbered PNGs (a folder).
    Returns the number of frames written."""
    if seconds <= 0 or fps <= 0:
        raise RecordingError(f"--seconds and --fps must be positive, not {seconds} and {fps}")
    out = Path(out)
    to_video = out.suffix.lower() in VIDEO_SUFFIXES
    if out.suffix and not to_video:
        raise RecordingError(f"{out}: record to a video ({', '.join(VIDEO_SUFFIXES)}) or a folder")
    if to_video and (size[0] % 2 or size[1] % 2):
        raise RecordingError(f"video size {size[0]}x{size[1]} must be even (H.264 4:2:0)")
    names = [c.name for c in bakeset.read(MarkersData).cameras]
    if path_name != ALL_PRESETS and path_name not in names:  # before any GL work
        raise unknown_preset(path_name, names)
    view = open_view(bakeset, size)
    scene, renderer, output = view.scene, view.renderer, view.output
    path, loops = camera_path(scene, path_name)
    n = frame_count(seconds, fps)
    aspect = size[0] / size[1]
    if to_video:
        out.parent.mkdir(parents=True, exist_ok=True)
        # macro_block_size=1: imageio must not rescale; the size is even already.
        writer = imageio.get_writer(
            out, format="FFMPEG", fps=fps, codec="libx264", quality=8, macro_block_size=1
        )
    else:
        out.mkdir(parents=True, exist_ok=True)
    try:
        for i in track(range(n), description=f"recording {out.name}"):
            s = i / n if loops else (i / (n - 1) if n > 1 else 0.0)
            image = render_image(renderer, output, path(s).camera(aspect), settings, i / fps)
            if to_video:
                writer.append_data(image)
            else:
                Image.fromarray(image).save(out / f"frame_{i:05d}.png")
    finally:
        if to_video:
            writer.close()
    log.info("recorded %d frames (%.1f s at %g fps) to %s", n, n / fps, fps, out)
    return n

"""Render every camera preset of a baked set and time it: the child process of bench_frame.py.

Run with PYTHONPATH at the tree to measure (today's or an old commit's worktree), so it uses
only the runtime calls every version has had: Scene, Renderer, camera_from_preset,
OffscreenOutput, render_image and Settings. LP_NUM_THREADS=0 makes Mesa llvmpipe rasterize on
this thread, so the process's CPU time is the frame's work however loaded the machine is.

Prints one JSON object: {preset: {"cpu_s": [...], "wall_s": [...], "png": path}}; with
--unoptimized (today's tree only) the frames are drawn with Settings(fast_paths=False) too.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from pathlib import Path

from PIL import Image


def _runtime(package: str, module: str):
    """A runtime module by the tree's own import name: `runtime` at commits from before the
    distribution's seacabin.* names, `seacabin.runtime` after."""
    return importlib.import_module(f"{package}.{module}")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--baked", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True, help="folder for one PNG per preset")
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--frames", type=int, default=1)
    ap.add_argument("--variants", default="default", help="comma list: default, unoptimized")
    ap.add_argument("--package", default="seacabin.runtime", help="the runtime's import name")
    args = ap.parse_args(argv)
    BakedSet = _runtime(args.package, "bakeset").BakedSet
    Settings = _runtime(args.package, "frame").Settings
    create_headless_context = _runtime(args.package, "gl").create_headless_context
    headless = _runtime(args.package, "headless")
    OffscreenOutput, render_image = headless.OffscreenOutput, headless.render_image
    renderer_module = _runtime(args.package, "renderer")
    Renderer, camera_from_preset = renderer_module.Renderer, renderer_module.camera_from_preset
    Scene = _runtime(args.package, "scene").Scene
    size = tuple(int(v) for v in args.size.split("x"))
    ctx = create_headless_context()
    scene = Scene(ctx, BakedSet(args.baked))
    renderer = Renderer(ctx, scene, size)
    output = OffscreenOutput(ctx, size)
    args.out.mkdir(parents=True, exist_ok=True)
    result: dict[str, dict] = {}
    # Variants of one preset back to back: the ocean's tile grid follows the camera with
    # hysteresis, so a frame depends a little on the camera before it.
    variants = args.variants.split(",")
    for index, (name, preset) in enumerate(scene.cameras.items()):
        camera = camera_from_preset(preset, size[0] / size[1])  # old: a dict, same camera
        for variant in variants:
            settings = Settings() if variant == "default" else Settings(fast_paths=False)
            if index == 0:  # warm-up: llvmpipe compiles a shader variant at its first draw
                render_image(renderer, output, camera, settings)
            cpu, wall = [], []
            for _ in range(args.frames):
                c0, w0 = time.process_time(), time.perf_counter()
                image = render_image(renderer, output, camera, settings)  # reads back: finished
                cpu.append(time.process_time() - c0)
                wall.append(time.perf_counter() - w0)
            png = args.out / f"{variant}-{name}.png"
            Image.fromarray(image).save(png)
            result[f"{variant}/{name}"] = {"cpu_s": cpu, "wall_s": wall, "png": str(png)}
    json.dump(result, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

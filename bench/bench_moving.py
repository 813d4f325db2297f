"""The viewer window while the camera moves: frame rate at 1280x720 and the time to the
full-resolution frame after the camera stops, measured as a user meets them.

A private Xvfb server, the real viewer (`seacabin-view -v`, which logs one line a frame) on
the cabin at each camera preset, and a mouse drag (xdotool, X11 XTEST) that turns the camera
for DRAG_S seconds. Rows per preset: frames per second over the moving frames after the first
second (the render scale adapts toward --moving-fps in that second), the mean render scale of
those frames, and the seconds from the last moving frame to the full-size frame that follows
it. Goal (issue: fast where users wait): >= 5 fps while moving, full size within 1 s.

The scene: $SEACABIN_BENCH_BAKED if set, else the cabin baked with the preview profile.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.bench_viewer import _baked_scene
from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.contract import MarkersData

log = logging.getLogger(__name__)

SIZE = (1280, 720)
DRAG_S = 6.0  # seconds of mouse drag per preset
ADAPT_S = 1.0  # moving frames in the first second are left out (the scale adapts)
STARTUP_S = 300.0  # the cabin's first frame on llvmpipe
FRAME = re.compile(r"^frame (\d+): ([\d.]+) ms since the last, scale ([\d.]+), (moving|still)")


class _Display:
    """A private X server; Xvfb picks its own display number (-displayfd)."""

    def __enter__(self) -> str:
        read, write = os.pipe()
        self.proc = subprocess.Popen(
            ["Xvfb", "-displayfd", str(write), "-screen", "0", "1600x900x24", "-nolisten", "tcp"],
            pass_fds=(write,),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(write)
        with os.fdopen(read) as fh:
            return f":{fh.readline().strip()}"

    def __exit__(self, *exc) -> None:
        self.proc.terminate()
        self.proc.wait(timeout=10)


def _xdotool(env: dict, *args: str) -> str:
    return subprocess.run(
        ["xdotool", *args], env=env, capture_output=True, text=True, check=True
    ).stdout


def _wait_for(path: Path, text: str, proc: subprocess.Popen, timeout: float) -> None:
    t0 = time.monotonic()
    while text not in path.read_text():
        if proc.poll() is not None or time.monotonic() - t0 > timeout:
            raise RuntimeError(f"viewer: no '{text}' in its log:\n{path.read_text()[-2000:]}")
        time.sleep(0.1)


def _frames(log_text: str) -> list[tuple[float, float, bool]]:
    """(ms since the last frame, scale, moving) of each frame line, in order."""
    out = []
    for line in log_text.splitlines():
        m = FRAME.match(line)
        if m:
            out.append((float(m.group(2)), float(m.group(3)), m.group(4) == "moving"))
    return out


def summarize(frames: list[tuple[float, float, bool]]) -> dict:
    """Frame rate and mean scale over the moving frames after ADAPT_S seconds of motion, and
    the seconds from the last moving frame to the next full-size frame drawn."""
    moving = [i for i, f in enumerate(frames) if f[2]]
    if len(moving) < 3:
        raise RuntimeError(f"only {len(moving)} moving frames logged")
    first, last = moving[0], moving[-1]
    # frames[i][0] is the time between frame i-1 and frame i: frame i-1's cost.
    elapsed, kept = 0.0, []
    for i in range(first + 1, last + 1):
        elapsed += frames[i][0] / 1000.0
        if elapsed > ADAPT_S and frames[i - 1][2]:
            kept.append(i)
    if not kept:
        raise RuntimeError("the drag was shorter than the adaptation second")
    seconds = sum(frames[i][0] for i in kept) / 1000.0
    scale = sum(frames[i - 1][1] for i in kept) / len(kept)
    refine, wait = None, 0.0
    for k in range(last + 1, len(frames)):
        wait += frames[k][0] / 1000.0  # frame k - 1's time: it is done when frame k begins
        if k - 1 > last and frames[k - 1][1] == 1.0:
            refine = wait
            break
    return {"fps": len(kept) / seconds, "scale": scale, "refine_s": refine}


def _preset(env: dict, baked: Path, camera: str, cwd: Path) -> dict:
    log_path = cwd / f"viewer-{camera}.log"
    cmd = [sys.executable, "-m", "seacabin.runtime.cli", "--baked", str(baked), "-v"]
    cmd += ["--size", f"{SIZE[0]}x{SIZE[1]}", "--camera", camera]
    with open(log_path, "w") as fh:
        proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=fh, stderr=fh)
    try:
        _wait_for(log_path, "viewer ready", proc, STARTUP_S)
        window = _xdotool(env, "search", "--sync", "--name", "^seacabin$").split()[0]
        _xdotool(env, "windowfocus", "--sync", window)
        _xdotool(env, "mousemove", "--window", window, str(SIZE[0] // 2), str(SIZE[1] // 2))
        time.sleep(2.0)  # a few still frames first
        _xdotool(env, "mousedown", "1")
        t0 = time.monotonic()
        while time.monotonic() - t0 < DRAG_S:
            _xdotool(env, "mousemove_relative", "--", "-2", "0")
            time.sleep(0.02)
        _xdotool(env, "mouseup", "1")
        time.sleep(4.0)  # the refined frame
        _xdotool(env, "key", "Escape")
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    return summarize(_frames(log_path.read_text()))


def run() -> list[dict]:
    for tool, package in (("Xvfb", "xvfb"), ("xdotool", "xdotool")):
        if shutil.which(tool) is None:
            raise RuntimeError(f"{tool} is not installed (apt-get install -y {package})")
    rows = []
    with tempfile.TemporaryDirectory() as tmp, _Display() as display:
        baked = _baked_scene(Path(tmp)).resolve()  # the viewer runs in tmp
        cameras = [c.name for c in BakedSet(baked).read(MarkersData).cameras]
        env = dict(os.environ, DISPLAY=display)
        env.pop("LP_NUM_THREADS", None)  # the window as a user runs it: llvmpipe on every core
        for camera in cameras:
            r = _preset(env, baked, camera, Path(tmp))
            label = f"window {camera} {SIZE[0]}x{SIZE[1]} moving"
            rows.append({"name": f"{label}: fps (goal >= 5)", "value": r["fps"], "unit": "fps"})
            rows.append({"name": f"{label}: mean render scale", "value": r["scale"], "unit": ""})
            if r["refine_s"] is not None:
                rows.append(
                    {
                        "name": f"window {camera}: full size after the stop (goal <= 1 s)",
                        "value": r["refine_s"],
                        "unit": "s",
                    }
                )
            log.info("%s: %s", camera, r)
    return rows

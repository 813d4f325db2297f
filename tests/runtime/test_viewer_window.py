"""The real viewer window under Xvfb, driven by real key presses (xdotool, X11 XTEST): the
screenshot keys write PNGs into screenshots/, and the pictures change exactly when they must.

Independent expectations: +1 EV doubles linear radiance, so after tone mapping every pixel is
at least as bright and the mean is clearly brighter; -1 EV back gives the same picture (the
test scene without its sea is static; tolerance 1/255 per channel); another camera preset,
moving with W and shadows off each change the picture, and so do B (a debug view; Shift+B
back) and circling in orbit mode (V), which starts from the free camera's picture; the panel
is closed until Tab and drawn only into the Shift+F12 shot. Without an X server the window
mode says so in one line."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

SIZE = (480, 270)
TIMEOUT = 120.0  # s for the window to come up on llvmpipe with two busy cores


@pytest.fixture(scope="module")
def display():
    """A private X server; its display number is chosen by Xvfb itself (-displayfd)."""
    for tool, package in (("Xvfb", "xvfb"), ("xdotool", "xdotool")):
        if shutil.which(tool) is None:
            pytest.skip(f"{tool} is not installed (apt-get install -y {package})")
    read, write = os.pipe()
    proc = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    with os.fdopen(read) as fh:
        number = fh.readline().strip()
    assert number, "Xvfb did not report a display number"
    yield f":{number}"
    proc.terminate()
    proc.wait(timeout=10)


@pytest.fixture
def two_preset_scene(baked_test_scene, tmp_path) -> Path:
    """The test scene with a second camera preset ("side"): markers live in the manifest."""
    root = tmp_path / "test"
    shutil.copytree(baked_test_scene, root)
    path = root / "manifest.json"
    manifest = json.loads(path.read_text())
    cameras = manifest["steps"]["markers"]["data"]["cameras"]
    side = dict(cameras[0], name="side", position=[3.0, 1.2, 0.0], forward=[-1.0, -0.3, 0.0])
    side["up"] = [0.0, 1.0, 0.0]
    cameras.append(side)
    path.write_text(json.dumps(manifest))
    return root


class Viewer:
    def __init__(self, display: str, baked: Path, cwd: Path, *extra: str) -> None:
        self.env = dict(os.environ, DISPLAY=display)
        self.cwd = cwd
        self.log = cwd / "viewer.log"
        size = f"{SIZE[0]}x{SIZE[1]}"
        # --no-ocean: the sea moves with time, everything else is still, so pictures taken a
        # moment apart are equal unless a key changed something (C turns the sea on below).
        cmd = [sys.executable, "-m", "seacabin.runtime.cli", "--baked", str(baked), "--size", size]
        cmd += ["--no-ocean", *extra]
        with open(self.log, "w") as log:
            self.proc = subprocess.Popen(cmd, cwd=cwd, env=self.env, stdout=log, stderr=log)
        self._wait(lambda: "viewer ready" in self.log.read_text(), "the first frame")
        out = self.xdotool("search", "--sync", "--name", "^seacabin$")
        self.window = out.split()[0]
        self.xdotool("windowfocus", "--sync", self.window)

    def _wait(self, done, what: str, timeout: float = TIMEOUT) -> None:
        t0 = time.monotonic()
        while not done():
            if self.proc.poll() is not None:
                raise AssertionError(f"viewer exited waiting for {what}:\n{self.log.read_text()}")
            if time.monotonic() - t0 > timeout:
                raise AssertionError(f"timed out waiting for {what}:\n{self.log.read_text()}")
            time.sleep(0.1)

    def xdotool(self, *args: str) -> str:
        proc = subprocess.run(["xdotool", *args], env=self.env, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        return proc.stdout

    def keys(self, *keys: str) -> None:
        self.xdotool("key", "--delay", "30", *keys)

    def shots(self) -> list[Path]:
        folder = self.cwd / "screenshots"
        return sorted(folder.glob("seacabin_*.png")) if folder.is_dir() else []

    def shot(self, key: str = "F12") -> np.ndarray:
        before = set(self.shots())
        self.keys(key)
        self._wait(lambda: set(self.shots()) - before, f"a screenshot after {key}", 60.0)
        (new,) = set(self.shots()) - before
        # The file exists from the moment PIL opens it; on a loaded machine the encoding can
        # take longer than a moment, so read until it decodes whole.
        t0 = time.monotonic()
        while True:
            try:
                return np.asarray(Image.open(new).convert("RGB"), np.int16)
            except OSError:
                if time.monotonic() - t0 > 30.0:
                    raise
                time.sleep(0.2)


def _differs(a: np.ndarray, b: np.ndarray, fraction: float = 0.01) -> bool:
    """More than `fraction` of the pixels changed by more than 2/255 in some channel."""
    return (np.abs(a - b).max(axis=2) > 2).mean() > fraction


def test_viewer_keys_and_screenshots(display, two_preset_scene, tmp_path):
    viewer = Viewer(display, two_preset_scene, tmp_path)
    try:
        base = viewer.shot("F12")
        assert base.shape == (SIZE[1], SIZE[0], 3) and base.max() > 0

        viewer.keys("equal", "equal")  # +1 EV
        brighter = viewer.shot("p")
        assert (brighter >= base - 1).all() and brighter.mean() > base.mean() + 5
        viewer.keys("minus", "minus")
        assert np.abs(viewer.shot() - base).max() <= 1

        viewer.keys("2")
        assert _differs(viewer.shot(), base, 0.2), "preset 2 ('side') looks like preset 1"
        viewer.keys("1")
        assert np.abs(viewer.shot() - base).max() <= 1

        viewer.keys("o", "o")  # pcf -> pcss -> off
        assert _differs(viewer.shot(), base, 0.005), "shadows off did not change the picture"
        viewer.keys("o")  # back to pcf
        changed = {}
        for key in ("i", "r", "c", "x", "f"):  # IBL, mirror, ocean, wireframe, fog
            viewer.keys(key)
            changed[key] = _differs(viewer.shot(), base, 0.001)
            viewer.keys(key)
        print("toggles that change the test scene:", changed)

        viewer.xdotool("keydown", "w")
        time.sleep(1.5)  # held over a few frames of a loaded software rasterizer
        viewer.xdotool("keyup", "w")
        assert _differs(viewer.shot(), base), "W did not move the camera"
        viewer.keys("1")

        viewer.keys("b")  # debug view: base colour, unlit
        assert _differs(viewer.shot(), base, 0.2), "B did not change the view"
        viewer.keys("shift+b")  # back to the full frame
        assert np.abs(viewer.shot() - base).max() <= 1

        viewer.keys("v")  # orbit: starts at the free camera's eye, looking the same way
        assert np.abs(viewer.shot() - base).max() <= 1
        viewer.xdotool("keydown", "d")  # circles the target
        time.sleep(1.5)  # held over a few frames of a loaded software rasterizer
        viewer.xdotool("keyup", "d")
        assert _differs(viewer.shot(), base), "D did not circle the orbit camera"
        viewer.keys("v", "1")  # free again, back at preset 1
        assert np.abs(viewer.shot() - base).max() <= 1

        assert np.abs(viewer.shot("shift+F12") - base).max() <= 1, "panel open before Tab"
        viewer.keys("Tab")
        with_panel = viewer.shot("shift+F12")
        clean = viewer.shot("F12")
        assert _differs(with_panel[:100, :150], clean[:100, :150], 0.3)
        assert np.abs(with_panel[:, -100:] - clean[:, -100:]).max() <= 1
        viewer.keys("h")
        with_help = viewer.shot("shift+F12")
        assert _differs(with_help[:100, -100:], clean[:100, -100:], 0.3)

        names = [p.name for p in viewer.shots()]
        assert len(names) == len(set(names)) == 21  # every shot above, none overwritten
        viewer.keys("Escape")
        assert viewer.proc.wait(timeout=30) == 0
    finally:
        if viewer.proc.poll() is None:
            viewer.proc.kill()


def _scale_lines(log: str) -> list[tuple[float, str]]:
    """(scale, size) of each 'render scale S: WxH drawn' line, in order."""
    out = []
    for line in log.splitlines():
        if line.startswith("render scale "):
            scale, rest = line[len("render scale ") :].split(":", 1)
            out.append((float(scale), rest.split()[0]))
    return out


def test_render_scale_drops_while_moving_and_returns(display, baked_test_scene, tmp_path):
    """Dragging the mouse turns the camera (yaw has no bound, so it moves for as long as the
    drag lasts): frames are drawn smaller than the window (the test scene is cheap, so
    --moving-fps asks for more frames than llvmpipe gives at full size), and only smaller;
    after the drag stops the viewer draws a full-resolution frame again. The seconds from
    the release to that frame are printed (the goal is 1 s; a loaded machine stretches it)."""
    viewer = Viewer(display, baked_test_scene, tmp_path, "--moving-fps", "500")
    try:
        assert _scale_lines(viewer.log.read_text()) == []  # still: full size from the start
        w, h = SIZE
        viewer.xdotool("mousemove", "--window", viewer.window, str(w - 60), str(h // 2))
        viewer.xdotool("mousedown", "1")
        t0 = time.monotonic()
        while not _scale_lines(viewer.log.read_text()) or time.monotonic() - t0 < 1.5:
            viewer.xdotool("mousemove_relative", "--", "-3", "0")
            time.sleep(0.05)
            assert time.monotonic() - t0 < TIMEOUT, viewer.log.read_text()
        moving = _scale_lines(viewer.log.read_text())
        viewer.xdotool("mouseup", "1")
        released = time.monotonic()
        viewer._wait(
            lambda: _scale_lines(viewer.log.read_text())[-1][0] == 1.0, "full size again", 60.0
        )
        refine_s = time.monotonic() - released
        lines = _scale_lines(viewer.log.read_text())
        print("render scales:", lines, f"full size {refine_s:.2f} s after release")  # noqa: T201
        assert moving and all(scale < 1.0 for scale, _ in moving), moving
        low = moving[0]
        assert low[1] == f"{round(w * low[0])}x{round(h * low[0])}"
        assert lines[-1] == (1.0, f"{w}x{h}")
        viewer.keys("Escape")
        assert viewer.proc.wait(timeout=30) == 0
    finally:
        if viewer.proc.poll() is None:
            viewer.proc.kill()


def test_no_x_server_is_one_line(baked_test_scene, tmp_path):
    """DISPLAY names a server that is not there: one line saying so, exit status 2."""
    env = dict(os.environ, DISPLAY=":59999")
    cmd = [sys.executable, "-m", "seacabin.runtime.cli", "--baked", str(baked_test_scene)]
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "seacabin-view: error: cannot open a window (X11: Failed to open display :59999); "
        "render headless with --render, --record or --flythrough"
    ]

"""`seacabin-view --record`: a 2-second recording at 640x360 is a video with exactly
seconds x fps frames of that size (read back independently through imageio's ffmpeg reader);
an orbit path starts on its preset and moves; a folder gets numbered PNGs."""

from __future__ import annotations

import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest

from seacabin.runtime.camera_path import FlyCamera
from seacabin.runtime.cli import main
from seacabin.runtime.contract import CameraPreset
from seacabin.runtime.recording import frame_count, orbit_path

FPS = 12  # a 2 s clip of 24 frames keeps the test short on llvmpipe


def _record(baked, out, *args: str) -> subprocess.CompletedProcess:
    cmd = [
        sys.executable,
        "-m",
        "seacabin.runtime.cli",
        "--baked",
        str(baked),
        "--record",
        str(out),
    ]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=600)


def test_two_second_video_has_every_frame(baked_test_scene, tmp_path):
    out = tmp_path / "clip.mp4"
    args = ("--seconds", "2", "--fps", str(FPS), "--size", "640x360", "--path", "front")
    proc = _record(baked_test_scene, out, *args)
    assert proc.returncode == 0, proc.stderr
    frames = iio.imread(out)
    assert frames.shape == (2 * FPS, 360, 640, 3)
    meta = iio.immeta(out)
    assert meta["fps"] == pytest.approx(FPS)
    first, middle = frames[0].astype(np.int16), frames[FPS].astype(np.int16)
    assert np.abs(first - middle).mean() > 2.0, "the orbit did not move the camera"


def test_png_folder(baked_test_scene, tmp_path):
    out = tmp_path / "frames"
    argv = ["--baked", str(baked_test_scene), "--record", str(out), "--seconds", "0.25"]
    assert main([*argv, "--fps", "8", "--size", "64x48"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["frame_00000.png", "frame_00001.png"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--size", "65x48"], "video size 65x48 must be even (H.264 4:2:0)"),
        (["--path", "nowhere"], "no camera preset 'nowhere' (presets: front)"),
        (["--fps", "0"], "--seconds and --fps must be positive, not 1.0 and 0.0"),
    ],
)
def test_bad_options_are_one_line(baked_test_scene, tmp_path, capsys, args, message):
    argv = ["--baked", str(baked_test_scene), "--record", str(tmp_path / "x.mp4")]
    assert main([*argv, "--seconds", "1", *args]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [f"seacabin-view: error: {message}"]
    assert not (tmp_path / "x.mp4").exists()


def test_orbit_starts_on_the_preset_and_keeps_the_pivot_in_view():
    """s = 0 is the preset itself; at every s the camera looks straight at the pivot, and the
    distance to it shrinks by the dolly fraction at s = 1/2 (the rotation keeps lengths)."""
    preset = CameraPreset("p", 0, (0.0, 1.0, 4.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0), 0.8, 0.1, 100)
    pivot = np.array([0.0, 1.0, 0.0])
    path = orbit_path(preset, None, pivot)
    start = path(0.0)
    np.testing.assert_allclose(start.position, preset.position, atol=1e-9)
    np.testing.assert_allclose(start.forward, preset.forward, atol=1e-9)
    for s in (0.1, 0.25, 0.5, 0.8):
        cam: FlyCamera = path(s)
        to_pivot = pivot - cam.position
        np.testing.assert_allclose(cam.forward, to_pivot / np.linalg.norm(to_pivot), atol=1e-9)
    assert np.linalg.norm(pivot - path(0.5).position) == pytest.approx(4.0 * 0.8)
    assert frame_count(2.0, 12) == 24 and frame_count(0.01, 12) == 1

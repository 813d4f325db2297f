"""Render scale while moving: a frame whose cost goes as scale^2 (the per-pixel model the scale
rule assumes) settles at the largest scale step that meets the 0.2 s target, the scale returns
to 1 once the camera has been still for settle_s, and a still camera is never scaled down."""

from __future__ import annotations

import math

from seacabin.runtime.motion_scale import HEADROOM, MotionScale, scaled_size


def test_moving_scale_meets_the_frame_target():
    full_frame_s = 1.2  # a 1280x720 frame at scale 1
    motion = MotionScale()
    now, frame_s = 0.0, 0.0
    for _ in range(12):
        scale = motion.update(True, now, frame_s)
        frame_s = full_frame_s * scale**2
        now += frame_s
    want = math.sqrt(HEADROOM * motion.target_s / full_frame_s)  # 0.387
    assert want - 1.0 / 16 - 1e-9 <= scale <= want  # the step at or below it
    assert frame_s <= motion.target_s  # 5 fps or more


def test_full_resolution_after_settling():
    motion = MotionScale()
    assert motion.update(False, 0.0, 0.0) == 1.0  # still from the start: full size
    assert motion.update(True, 0.1, 1.0) < 1.0
    assert motion.update(False, 0.2, 0.1) < 1.0  # just stopped: not yet settled
    assert motion.update(False, 0.2 + motion.settle_s + 1e-9, 0.1) == 1.0
    assert motion.update(False, 5.0, 1.0) == 1.0


def test_cheap_frames_are_not_scaled_below_need():
    motion = MotionScale()
    for i in range(10):
        scale = motion.update(True, i * 0.05, 0.05)  # a fast machine: 20 fps at any scale
    assert scale == 1.0


def test_scaled_size():
    assert scaled_size((1280, 720), 0.5) == (640, 360)
    assert scaled_size((3, 3), 0.01) == (1, 1)

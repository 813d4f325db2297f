"""Render scale of the viewer window: lower while the camera moves, full once it rests.

A frame's cost is mostly per pixel (the PBR pass shades each visible pixel once), so it goes
as scale^2: while moving, the scale follows sqrt(HEADROOM * target / measured) toward a frame
time of `target_s`; once the camera has been still for `settle_s`, the next frame is drawn at
full resolution. Scales are rounded down to 1/STEPS (the HDR target is not reallocated every
frame, and a step never takes the frame time over the target); HEADROOM keeps the rate at the
goal through the frame-to-frame jitter of a busy machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

STEPS = 16
HEADROOM = 0.9


@dataclass
class MotionScale:
    target_s: float = 0.2  # 5 fps while moving
    settle_s: float = 0.15  # still this long: refine to full resolution
    min_scale: float = 0.25
    max_moving_scale: float = 1.0  # a GPU that meets the target moves at full size
    scale: float = 1.0
    _still_since: float | None = None
    _moving_scale: float = 0.5

    def update(self, moving: bool, now: float, last_frame_s: float) -> float:
        """The scale for the next frame. `last_frame_s`: how long the last frame took, drawn
        at the current `scale` (0 when unknown)."""
        if moving:
            self._still_since = None
            if last_frame_s > 0.0:  # the last frame's time at the current scale: adapt
                wanted = self.scale * math.sqrt(HEADROOM * self.target_s / last_frame_s)
                self._moving_scale = min(max(wanted, self.min_scale), self.max_moving_scale)
            self.scale = self._rounded(self._moving_scale)
            return self.scale
        if self._still_since is None:
            self._still_since = now
        if now - self._still_since >= self.settle_s:
            self.scale = 1.0
        return self.scale

    def _rounded(self, scale: float) -> float:
        scale = min(max(scale, self.min_scale), self.max_moving_scale)
        return max(math.floor(scale * STEPS + 1e-9), 1) / STEPS


def scaled_size(size: tuple[int, int], scale: float) -> tuple[int, int]:
    w, h = size
    return max(1, round(w * scale)), max(1, round(h * scale))

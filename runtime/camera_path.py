"""Camera motion: a free-fly camera kept inside the scene's camera box, and smooth paths
through the camera presets (for the flythrough and recordings)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .contract import CameraPreset
from .frame import Camera
from .mathutil import look_at, normalize, perspective


def yaw_pitch_direction(yaw: float, pitch: float) -> np.ndarray:
    """Unit vector: yaw 0 looks along -Z, turning toward +X; pitch up toward +Y."""
    cp = np.cos(pitch)
    return np.array([np.sin(yaw) * cp, np.sin(pitch), -np.cos(yaw) * cp])


@dataclass
class FlyCamera:
    """Yaw/pitch camera. Yaw 0 looks along -Z; pitch is limited short of straight up/down."""

    position: np.ndarray
    yaw: float
    pitch: float
    yfov: float
    box: tuple[np.ndarray, np.ndarray] | None = None
    near: float = 0.05
    far: float = 3000.0

    @classmethod
    def looking(cls, position, forward, yfov: float, box=None) -> FlyCamera:
        f = normalize(forward)
        yaw = float(np.arctan2(f[0], -f[2]))
        pitch = float(np.arcsin(np.clip(f[1], -1.0, 1.0)))
        cam = cls(np.asarray(position, np.float64), yaw, pitch, float(yfov), box)
        cam.clamp()
        return cam

    @classmethod
    def from_preset(cls, preset: CameraPreset, box=None) -> FlyCamera:
        return cls.looking(preset.position, preset.forward, preset.yfov, box)

    @property
    def forward(self) -> np.ndarray:
        return yaw_pitch_direction(self.yaw, self.pitch)

    @property
    def right(self) -> np.ndarray:
        return np.array([np.cos(self.yaw), 0.0, np.sin(self.yaw)])

    def clamp(self) -> None:
        self.pitch = float(np.clip(self.pitch, -1.5, 1.5))
        if self.box is not None:
            self.position = np.clip(self.position, self.box[0], self.box[1])

    def move(self, forward: float, right: float, up: float) -> None:
        self.position = self.position + forward * self.forward + right * self.right
        self.position[1] += up
        self.clamp()

    def look(self, d_yaw: float, d_pitch: float) -> None:
        self.yaw += d_yaw
        self.pitch += d_pitch
        self.clamp()

    def camera(self, aspect: float) -> Camera:
        view = look_at(self.position, self.position + self.forward, (0.0, 1.0, 0.0))
        proj = perspective(self.yfov, aspect, self.near, self.far)
        return Camera(self.position.copy(), view, proj, self.near, self.far)


def _catmull_rom(p0, p1, p2, p3, t: float) -> np.ndarray:
    """Uniform Catmull-Rom segment between p1 and p2 (C1 continuous through the key points)."""
    t2, t3 = t * t, t * t * t
    return 0.5 * (
        2 * p1
        + (-p0 + p2) * t
        + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2
        + (-p0 + 3 * p1 - 3 * p2 + p3) * t3
    )


def preset_path(presets: list[CameraPreset], box=None, closed: bool = True):
    """A function s in [0, 1] -> FlyCamera, passing smoothly through the presets in order."""
    pos = [np.asarray(p.position, np.float64) for p in presets]
    fwd = [normalize(p.forward) for p in presets]
    yfov = [p.yfov for p in presets]
    n = len(presets)
    segments = n if closed and n > 1 else max(n - 1, 1)

    def key(seq, i):
        return seq[i % n] if closed else seq[min(max(i, 0), n - 1)]

    def at(s: float) -> FlyCamera:
        x = (s % 1.0 if closed else min(max(s, 0.0), 1.0)) * segments
        i = min(int(x), segments - 1)
        t = x - i
        p = _catmull_rom(*(key(pos, i + k) for k in (-1, 0, 1, 2)), t)
        f = normalize(_catmull_rom(*(key(fwd, i + k) for k in (-1, 0, 1, 2)), t))
        fov = (1 - t) * key(yfov, i) + t * key(yfov, i + 1)
        return FlyCamera.looking(p, f, fov, box)

    return at

"""The orbit camera: turns around a target point, kept inside the camera box as the free
camera is (runtime.camera_path.FlyCamera). It takes the free camera's calls with orbit
meanings, so the viewer drives either one the same way: `look` orbits, `move` zooms (forward),
circles (right) and rises over the target (up)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .camera_path import FlyCamera, yaw_pitch_direction
from .frame import Camera
from .mathutil import look_at, perspective

MIN_DISTANCE = 0.2  # m: closer than this the target fills the view
MAX_DISTANCE = 50.0
PITCH_LIMIT = 1.5  # rad, short of straight over or under the target, as FlyCamera's


@dataclass
class OrbitCamera:
    """Eye at target + distance * (direction from yaw, pitch); yaw 0 puts the eye on +Z of the
    target, looking along -Z (FlyCamera's yaw 0)."""

    target: np.ndarray
    distance: float
    yaw: float
    pitch: float
    yfov: float
    box: tuple[np.ndarray, np.ndarray] | None = None
    near: float = 0.05
    far: float = 3000.0

    @classmethod
    def around(cls, fly: FlyCamera, centre) -> OrbitCamera:
        """Orbit the point ahead of `fly` nearest to `centre` (the scene's middle), keeping
        the free camera's eye and direction as the start."""
        forward = fly.forward
        ahead = float(np.dot(np.asarray(centre, np.float64) - fly.position, forward))
        distance = float(np.clip(ahead, 1.0, 10.0))
        target = fly.position + distance * forward  # the eye stays bounded, not the target
        orbit = cls(target, distance, fly.yaw, fly.pitch, fly.yfov, fly.box, fly.near, fly.far)
        orbit.clamp()
        return orbit

    @property
    def forward(self) -> np.ndarray:
        """The direction from the (unclamped) eye to the target."""
        return yaw_pitch_direction(self.yaw, self.pitch)

    @property
    def position(self) -> np.ndarray:
        eye = self.target - self.distance * self.forward
        if self.box is not None:
            eye = np.clip(eye, self.box[0], self.box[1])
        return eye

    def clamp(self) -> None:
        self.pitch = float(np.clip(self.pitch, -PITCH_LIMIT, PITCH_LIMIT))
        self.distance = float(np.clip(self.distance, MIN_DISTANCE, MAX_DISTANCE))

    def look(self, d_yaw: float, d_pitch: float) -> None:
        self.yaw += d_yaw
        self.pitch += d_pitch
        self.clamp()

    def move(self, forward: float, right: float, up: float) -> None:
        """forward: metres closer to the target; right, up: metres along the orbit (the eye
        moves right or up, so the view turns the other way to keep the target)."""
        radius = max(self.distance, MIN_DISTANCE)
        self.distance -= forward
        self.yaw -= right / radius
        self.pitch -= up / radius
        self.clamp()

    def free(self) -> FlyCamera:
        """A free camera where this one is, looking at the target."""
        eye = self.position
        direction = self.target - eye
        if np.linalg.norm(direction) < 1e-6:
            direction = self.forward
        fly = FlyCamera.looking(eye, direction, self.yfov, self.box)
        fly.near, fly.far = self.near, self.far
        return fly

    def camera(self, aspect: float) -> Camera:
        eye = self.position
        target = self.target if np.linalg.norm(self.target - eye) > 1e-6 else eye + self.forward
        view = look_at(eye, target, (0.0, 1.0, 0.0))
        proj = perspective(self.yfov, aspect, self.near, self.far)
        return Camera(eye.copy(), view, proj, self.near, self.far)

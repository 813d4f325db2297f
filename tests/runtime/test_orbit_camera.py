"""The orbit camera (runtime/orbit_camera.py): it keeps looking at its target while it turns,
keeps its distance while the eye is free, never leaves the camera box, and hands back a free
camera at its eye looking at the target. Expectations from geometry, not from the code: the
eye on a circle of the orbit radius, the target at the centre of the view (clip x = y = 0)."""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.runtime.camera_path import FlyCamera
from seacabin.runtime.orbit_camera import MIN_DISTANCE, OrbitCamera

BOX = (np.array([-2.0, 0.0, -2.0]), np.array([2.0, 2.5, 2.0]))


def _clip(camera, point) -> np.ndarray:
    p = camera.view_proj @ np.append(point, 1.0)
    return p[:3] / p[3]


def _orbit() -> OrbitCamera:
    fly = FlyCamera.looking([0.0, 1.2, 1.5], [0.0, 0.0, -1.0], 0.9, BOX)
    return OrbitCamera.around(fly, centre=[0.0, 1.2, 0.0])


def test_starts_where_the_free_camera_was_looking():
    orbit = _orbit()
    np.testing.assert_allclose(orbit.target, [0.0, 1.2, 0.0], atol=1e-9)  # 1.5 m ahead
    np.testing.assert_allclose(orbit.position, [0.0, 1.2, 1.5], atol=1e-9)


@pytest.mark.parametrize("d_yaw", [0.3, 1.0, -2.0, 3.0])
def test_turning_keeps_the_target_centred_and_the_radius(d_yaw):
    orbit = _orbit()
    orbit.look(d_yaw, 0.2)
    eye = orbit.position
    assert np.linalg.norm(eye - orbit.target) == pytest.approx(1.5, abs=1e-9)
    x, y, _ = _clip(orbit.camera(16 / 9), orbit.target)
    assert abs(x) < 1e-9 and abs(y) < 1e-9


def test_moving_right_circles_the_eye_to_the_right():
    orbit = _orbit()
    right_before = np.cross(orbit.target - orbit.position, [0.0, 1.0, 0.0])
    before = orbit.position.copy()
    orbit.move(0.0, 0.1, 0.0)
    assert np.dot(orbit.position - before, right_before) > 0
    orbit.move(0.0, 0.0, 0.1)  # up: over the target
    assert orbit.position[1] > before[1]


def test_zoom_is_bounded():
    orbit = _orbit()
    orbit.move(10.0, 0.0, 0.0)  # far past the target
    assert orbit.distance == MIN_DISTANCE
    assert np.linalg.norm(orbit.position - orbit.target) == pytest.approx(MIN_DISTANCE)


@pytest.mark.parametrize("d_yaw, d_pitch, zoom", [(0.0, 0.0, -20.0), (1.4, 1.0, -5.0)])
def test_the_eye_stays_in_the_camera_box(d_yaw, d_pitch, zoom):
    orbit = _orbit()
    orbit.look(d_yaw, d_pitch)
    orbit.move(zoom, 0.0, 0.0)  # backs far out of the box
    eye = orbit.position
    assert np.all(eye >= BOX[0] - 1e-12) and np.all(eye <= BOX[1] + 1e-12)
    x, y, _ = _clip(orbit.camera(1.0), orbit.target)  # still aimed at the target
    assert abs(x) < 1e-9 and abs(y) < 1e-9


def test_free_camera_back_at_the_eye_looking_at_the_target():
    orbit = _orbit()
    orbit.look(0.7, -0.3)
    fly = orbit.free()
    np.testing.assert_allclose(fly.position, orbit.position, atol=1e-9)
    x, y, _ = _clip(fly.camera(1.0), orbit.target)
    assert abs(x) < 1e-6 and abs(y) < 1e-6

"""Culling tests against brute force: a box is culled only when none of many points sampled in
it (corners, faces, inside) projects into the view volume, or lies in a lamp's reach and cone.
The sampling is the independent computation; a culled box with a visible sample is a bug, and
the tests also require that clearly outside boxes are culled (otherwise culling is a no-op)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from seacabin.runtime.culling import (
    box_outside_cone,
    box_outside_planes,
    frustum_planes,
    lamp_mask,
    view_planes,
)
from seacabin.runtime.mathutil import look_at, perspective

RNG = np.random.default_rng(16)


def _samples(lo: np.ndarray, hi: np.ndarray, n: int = 400) -> np.ndarray:
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    t = np.vstack([corners, RNG.random((n, 3))])
    faces = RNG.random((n, 3))
    faces[np.arange(n), RNG.integers(0, 3, n)] = RNG.integers(0, 2, n)  # points on the faces
    return lo + np.vstack([t, faces]) * (hi - lo)


def _inside_clip(view_proj: np.ndarray, points: np.ndarray) -> np.ndarray:
    clip = np.hstack([points, np.ones((len(points), 1))]) @ view_proj.T
    w = clip[:, 3:4]
    return np.all(np.abs(clip[:, :3]) <= w, axis=1) & (w[:, 0] > 0)


def _random_box() -> tuple[np.ndarray, np.ndarray]:
    centre = RNG.uniform(-30, 30, 3)
    half = RNG.uniform(0.05, 6.0, 3)
    return centre - half, centre + half


@pytest.mark.parametrize("mirrored", [False, True])
def test_frustum_culls_only_invisible_boxes(mirrored):
    view = look_at((1.0, 2.0, 3.0), (4.0, 1.5, -6.0))
    if mirrored:  # the mirror pass's reflected view (det < 0) must cull as correctly
        view = view @ np.diag([1.0, -1.0, 1.0, 1.0])
    view_proj = perspective(np.radians(60), 16 / 9, 0.1, 40.0) @ view
    planes = frustum_planes(view_proj)
    culled = kept_invisible = 0
    for _ in range(600):
        lo, hi = _random_box()
        visible = _inside_clip(view_proj, _samples(lo, hi)).any()
        if box_outside_planes(planes, lo, hi):
            assert not visible, f"box {lo} {hi} culled but a sample of it is in view"
            culled += 1
        elif not visible:
            kept_invisible += 1
    assert culled > 200, f"only {culled} of 600 boxes culled"
    print(f"culled {culled}, kept though invisible {kept_invisible} (conservative)")  # noqa: T201


def _in_rect(view_proj, points, rect, size):
    """Samples that land inside the pixel rectangle (x, y, w, h) of a `size` frame."""
    clip = np.hstack([points, np.ones((len(points), 1))]) @ view_proj.T
    inside = _inside_clip(view_proj, points)
    pixel = (clip[:, :2] / np.where(clip[:, 3:4] > 0, clip[:, 3:4], 1.0) * 0.5 + 0.5) * size
    x, y, w, h = rect
    in_rect = (pixel[:, 0] >= x) & (pixel[:, 0] <= x + w) & (pixel[:, 1] >= y)
    return inside & in_rect & (pixel[:, 1] <= y + h)


def test_scissored_view_culls_only_boxes_outside_its_rectangle_or_clip_plane():
    """The mirror's reflected view: the frustum through its screen rectangle, minus what its
    clip plane removes. A box with a sample inside the rectangle and in front of the plane is
    never culled; many boxes the whole frustum keeps are culled by the rectangle, and many by
    the plane."""
    eye, target = np.array([1.0, 2.0, 3.0]), np.array([4.0, 1.5, -6.0])
    view = look_at(eye, target) @ np.diag([1.0, -1.0, 1.0, 1.0])
    view_proj = perspective(np.radians(60), 16 / 9, 0.1, 40.0) @ view
    size, rect = (1280, 720), (700, 100, 300, 250)
    clip_plane = np.array([-0.3, 0.0, 1.0, 5.22])  # across the view 8 m out; the eye side kept
    planes = view_planes(view_proj, rect, size, clip_plane)
    whole = view_planes(view_proj, None, size, (0.0, 0.0, 0.0, 1.0))
    unscissored = view_planes(view_proj, None, size, clip_plane)
    forward = (target - eye) / np.linalg.norm(target - eye)
    visible = by_rect = by_plane = 0
    for _ in range(800):  # boxes strewn along the view, where the culling has to decide
        centre = eye + forward * RNG.uniform(0.5, 16.0) + RNG.uniform(-5.0, 5.0, 3)
        half = RNG.uniform(0.05, 2.0, 3)
        lo, hi = centre - half, centre + half
        points = _samples(lo, hi)
        points = points[points @ clip_plane[:3] + clip_plane[3] >= 0.0]
        seen = bool(_in_rect(view_proj, points, rect, size).any())
        visible += seen
        cut = box_outside_planes(unscissored, lo, hi)  # by the whole frustum or the plane
        if box_outside_planes(planes, lo, hi):
            assert not seen, f"box {lo} {hi} culled but a sample of it reaches the rectangle"
            by_rect += not cut
        by_plane += cut and not box_outside_planes(whole, lo, hi)
    assert visible > 50, f"only {visible} boxes reach the rectangle: the test decides nothing"
    assert by_rect > 100, f"only {by_rect} boxes culled by the rectangle alone"
    assert by_plane > 50, f"only {by_plane} boxes culled by the clip plane alone"
    assert np.allclose(whole[:6], frustum_planes(view_proj))


def _in_cone(points, apex, axis, cos_outer):
    v = points - apex
    d = np.linalg.norm(v, axis=1)
    return (v @ axis) >= cos_outer * d


def test_cone_test_keeps_every_box_the_cone_touches():
    culled = 0
    for _ in range(600):
        apex = RNG.uniform(-3, 3, 3)
        axis = RNG.normal(size=3)
        axis /= np.linalg.norm(axis)
        cos_outer = float(np.cos(RNG.uniform(0.05, 1.6)))
        lo, hi = _random_box()
        touched = _in_cone(_samples(lo, hi), apex, axis, cos_outer).any()
        if box_outside_cone(apex, axis, cos_outer, lo, hi):
            assert not touched, "box culled though a sample of it is inside the cone"
            culled += 1
    assert culled > 100, f"only {culled} of 600 boxes outside the cone"


def test_lamp_mask_reach_and_cone():
    point = SimpleNamespace(type="point", position=(0.0, 0.0, 0.0), direction=(0, 0, 0))
    spot = SimpleNamespace(type="spot", position=(0.0, 3.0, 0.0), direction=(0.0, -1.0, 0.0))
    spot.outer_cone = np.radians(30)
    near = (np.array([1.0, -0.5, -0.5]), np.array([2.0, 0.5, 0.5]))  # 1 m from the point lamp
    below = (np.array([-0.5, -0.5, -0.5]), np.array([0.5, 0.5, 0.5]))  # under the spot
    aside = (np.array([9.0, -0.5, -0.5]), np.array([10.0, 0.5, 0.5]))  # outside the cone
    lamps, reach = [point, spot], [5.0, np.inf]
    assert lamp_mask(lamps, reach, *near) == 0b11  # the spot's cone at y=0 is 1.7 m wide
    assert lamp_mask(lamps, reach, *below) == 0b11
    assert lamp_mask(lamps, reach, *aside) == 0b00  # 9 m > 5 m reach, outside the cone
    assert lamp_mask(lamps, [np.inf, np.inf], *aside) == 0b01

"""bake/steps/shadow.py: the light frustum and the depth it stores, checked against geometry.

Independent references: ray-plane intersection for every texel of a known plane (depth within
1e-4 of the depth range), and the light direction, depth range and texel size recovered from
the stored matrix by inverting it (within 1e-6 relative) rather than read from the step.
"""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.bake.errors import BakeError
from seacabin.bake.pipeline import STEP_NAMES
from seacabin.bake.steps import shadow
from seacabin.runtime.bakeset import BakedSet
from seacabin.runtime.gltf_model import load_model
from seacabin.runtime.shadow_map import read_depth_exr
from tests.fixtures.shadow_scene import bake_set, box, markers, plane, sun_toward

NDC_TO_TEXTURE = np.array([[0.5, 0, 0, 0.5], [0, 0.5, 0, 0.5], [0, 0, 0.5, 0.5], [0, 0, 0, 1.0]])
SIZE = 512


def texture_matrix(data: dict) -> np.ndarray:
    return NDC_TO_TEXTURE @ np.asarray(data["view_proj"])


@pytest.fixture(scope="module")
def tilted(tmp_path_factory):
    """One plane, tilted off every axis, under an oblique sun."""
    normal = np.array([0.25, 1.0, -0.35])
    sun = sun_toward(50.0, 35.0)
    cam_box = ((-2.0, -1.0, -2.0), (2.0, 2.0, 2.0))
    meshes = [plane("Tilted", 12.0, (0.1, 0.3, -0.2), normal)]
    root = bake_set(tmp_path_factory.mktemp("tilted"), meshes, markers(sun, cam_box), SIZE)
    bs = BakedSet(root)
    data = bs.step("shadow")
    return bs, data, read_depth_exr(bs.path(data["map"])), normal / np.linalg.norm(normal), sun


def test_step_is_registered_after_scene():
    assert STEP_NAMES.index("shadow") > STEP_NAMES.index("scene")
    assert shadow.PROFILES["preview"].size == shadow.PROFILES["final"].size == 4096


def test_map_is_float32_single_channel(tilted):
    import OpenImageIO as oiio

    bs, data, depth, _, _ = tilted
    spec = oiio.ImageInput.open(str(bs.path(data["map"]))).spec()
    assert (spec.width, spec.height, spec.nchannels) == (SIZE, SIZE, 1)
    assert spec.format == oiio.FLOAT
    assert depth.dtype == np.float32


def test_matrix_looks_along_the_sun(tilted):
    """Inverting the stored matrix: d = 0 -> 1 runs along -sun for depth_range metres, and one
    texel step is texel_size_xy metres perpendicular to the sun."""
    _, data, _, _, sun = tilted
    inv = np.linalg.inv(texture_matrix(data))
    along = inv @ np.array([0.0, 0.0, 1.0, 0.0])
    assert np.allclose(along[:3] / np.linalg.norm(along[:3]), -sun, atol=1e-6)
    assert np.linalg.norm(along[:3]) == pytest.approx(data["depth_range"], rel=1e-6)
    for axis in range(2):
        step = inv @ np.eye(4)[axis] / SIZE
        assert np.linalg.norm(step[:3]) == pytest.approx(data["texel_size_xy"][axis], rel=1e-6)
        assert abs(np.dot(step[:3], sun)) < 1e-9
    assert data["texel_size"] == pytest.approx(max(data["texel_size_xy"]))


def test_depth_of_known_plane_matches_ray_intersection(tilted):
    """Each texel centre's light ray p(d) = P0 + d D meets the plane n.(p - c) = 0 at the
    analytic d*; the stored depth equals d* within 1e-4 (the unit is the depth range)."""
    _, data, depth, normal, _ = tilted
    inv = np.linalg.inv(texture_matrix(data))
    n = SIZE
    u, v = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n)  # row = v
    p0 = np.stack([u, v, np.zeros_like(u), np.ones_like(u)], -1) @ inv.T
    direction = inv @ np.array([0.0, 0.0, 1.0, 0.0])
    center = np.array([0.1, 0.3, -0.2])
    d_star = (center @ normal - p0[..., :3] @ normal) / (direction[:3] @ normal)
    hit = p0[..., :3] + d_star[..., None] * direction[:3]
    # Keep texels whose hit lies inside the square, one texel from its border.
    a = np.cross(normal, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(normal, a)
    rel = hit - center
    inside = (np.abs(rel @ a) < 6.0 - 0.1) & (np.abs(rel @ b) < 6.0 - 0.1)
    inside &= d_star < 1.0 - 1e-3  # the plane runs past the receiver box's far side: clipped
    assert np.all(depth[d_star > 1.0 + 1e-3] == 1.0)
    assert inside.mean() > 0.5  # the plane covers most of the map
    err = np.abs(depth[inside] - d_star[inside])
    print(f"max depth error {err.max():.2e} of the depth range over {inside.sum()} texels")
    assert err.max() < 1e-4, f"max depth error {err.max():.2e} of the depth range"


@pytest.fixture(scope="module")
def pole_scene(tmp_path_factory):
    """A ground larger than the camera box and a tall pole outside it, between it and the sun."""
    sun = sun_toward(35.0, 60.0)
    cam_box = ((-1.5, -0.5, -1.5), (1.5, 1.0, 1.5))
    foot = np.array([sun[0], 0.0, sun[2]]) / np.hypot(sun[0], sun[2]) * 3.0
    meshes = [plane("Ground", 20.0), box("Pole", (0.2, 2.5, 0.2), tuple(foot))]
    root = bake_set(tmp_path_factory.mktemp("pole"), meshes, markers(sun, cam_box), 256)
    bs = BakedSet(root)
    data = bs.step("shadow")
    return bs, data, read_depth_exr(bs.path(data["map"])), cam_box


def _project(data: dict, points: np.ndarray) -> np.ndarray:
    return (np.c_[points, np.ones(len(points))] @ texture_matrix(data).T)[:, :3]


def test_frustum_is_fitted_to_receivers_in_view(pole_scene):
    """The map's rectangle is the light-space bounding box of the camera box (clipped to the
    model and grown by the margin): its corners land inside [0,1]^3 and touch all four sides."""
    bs, data, _, cam_box = pole_scene
    model = load_model(bs.path("scene.gltf"))
    lo = np.maximum(model.bounds()[0], cam_box[0]) - shadow.Options().margin
    hi = np.minimum(model.bounds()[1], cam_box[1]) + shadow.Options().margin
    assert np.allclose([data["receiver_box"]["min"], data["receiver_box"]["max"]], [lo, hi])
    corners = np.array([[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)])
    s = _project(data, corners)
    assert np.all(s >= -1e-9) and np.all(s <= 1 + 1e-9)
    assert s[:, :2].min(axis=0) == pytest.approx([0.0, 0.0], abs=1e-9)
    assert s[:, :2].max(axis=0) == pytest.approx([1.0, 1.0], abs=1e-9)
    # A 20 m ground would need ~8x larger texels if the frustum fitted the model instead.
    assert data["texel_size"] < 6.0 / 256


def test_near_plane_includes_casters_outside_the_box(pole_scene):
    """The pole's top is nearer the sun than anything in the camera box; it must sit inside the
    depth range and be in the map (so its shadow reaches the receivers)."""
    bs, data, depth, _ = pole_scene
    model = load_model(bs.path("scene.gltf"))
    pole = next(p for p in model.primitives if p.node_name == "Pole")
    s = _project(data, pole.positions.astype(np.float64))
    on_map = np.all((s[:, :2] >= 0) & (s[:, :2] <= 1), axis=1)
    assert on_map.any(), "the pole's shadow should reach the camera box"
    assert s[on_map, 2].min() >= 0.0
    top = s[on_map, 2].min()
    assert depth.min() == pytest.approx(top, abs=2e-3)  # the nearest stored surface is the pole


def test_bad_markers_fail_with_one_line(tmp_path):
    cam_far_away = ((50.0, 0.0, 50.0), (51.0, 1.0, 51.0))
    with pytest.raises(BakeError, match="camera box does not overlap"):
        bake_set(tmp_path / "a", [plane("G", 2.0)], markers(sun_toward(45, 0), cam_far_away), 64)
    no_sun = markers(sun_toward(45, 0), ((-1, -1, -1), (1, 1, 1)))
    no_sun["sun"]["direction"] = [0.0, 0.0, 0.0]
    with pytest.raises(BakeError, match="no sun direction"):
        bake_set(tmp_path / "b", [plane("G", 2.0)], no_sun, 64)

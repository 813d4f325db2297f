"""The lightmap atlas (bake/uv_layout.py density_layout): one xatlas atlas for all meshes at one
texel density in texels per metre, no two triangles on one texel, and a one-line refusal for a
mesh that cannot be charted.

Independent checks: the density is measured from the result (UV area in texels² over surface
area in m²), overlaps by check_uvs (itself checked against brute-force rasterization in
test_uv_layout.py)."""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.blender_scripts.uv_layout import ChartError, check_uvs, density_layout


def _box(size, offset=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """An axis-aligned box of `size` metres: 8 vertices, 12 triangles."""
    corners = np.array([[(i >> k) & 1 for k in range(3)] for i in range(8)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return corners * size + offset, np.array(tris)


def _areas(p, t):
    q = p[t]
    return 0.5 * np.linalg.norm(np.cross(q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]), axis=1)


def _uv_area(uv):
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    return 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def test_one_density_for_all_meshes():
    meshes = [_box((4.0, 3.0, 2.5)), _box((0.5, 0.5, 0.5), (6.0, 0.0, 0.0))]
    layouts, side = density_layout(meshes, texels_per_unit=16.0, padding=2)
    for (p, t), uv in zip(meshes, layouts, strict=True):
        assert uv.min() >= 0.0 and uv.max() <= 1.0
        density = np.sqrt(_uv_area(uv).sum() * side**2 / _areas(p, t).sum())
        assert density == pytest.approx(16.0, rel=0.03)
    alluv = np.concatenate(layouts)
    check = check_uvs(alluv, side)
    assert check.ok, check.reason()


def test_density_lowered_to_fit_the_largest_side():
    layouts, side = density_layout([_box((50.0, 50.0, 1.0))], 64.0, 2, max_side=512)
    assert side <= 512
    assert check_uvs(layouts[0], side).ok


@pytest.mark.parametrize(
    ("positions", "problem"),
    [
        (np.zeros((3, 3)), "no triangle has any area"),
        (np.array([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], float), "not finite"),
    ],
)
def test_a_mesh_that_cannot_be_charted_is_named(positions, problem):
    good = _box((1.0, 1.0, 1.0))
    with pytest.raises(ChartError, match=problem) as info:
        density_layout([good, (positions, np.array([[0, 1, 2]]))], 8.0, 2)
    assert info.value.index == 1

"""UV checks and xatlas layouts.

Overlap means what it means to a bake: two triangles that would write the same texel, i.e. a
texel centre ((i + 0.5) / resolution) strictly inside both. Independent computation: here every
triangle is rasterized over the whole texel grid on its own (barycentric coordinates of every
texel centre) and two triangles overlap iff their texel sets meet; the code under test uses a
grid of buckets, the separating axis theorem and only the texels the pair's boxes share. Both
must agree on every pair, exactly. Clipping (Sutherland-Hodgman) checks the hand-made cases.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from seacabin.blender_scripts.uv_layout import check_uvs, find_overlaps, new_layout, pack_layouts


def _ccw(t: np.ndarray) -> np.ndarray:
    e1, e2 = t[1] - t[0], t[2] - t[0]
    return t if e1[0] * e2[1] - e1[1] * e2[0] > 0 else t[::-1]


def _clip_area(a: np.ndarray, b: np.ndarray) -> float:
    """Area of triangle a ∩ triangle b by Sutherland-Hodgman clipping of a by b's edges."""
    poly = list(_ccw(a))
    b = _ccw(b)
    for i in range(3):
        p, q = b[i], b[(i + 1) % 3]
        edge = q - p

        def inside(x, p=p, edge=edge):
            return edge[0] * (x[1] - p[1]) - edge[1] * (x[0] - p[0]) >= 0

        out = []
        for j, cur in enumerate(poly):
            prev = poly[j - 1]
            if inside(cur):
                if not inside(prev):
                    out.append(_intersect(prev, cur, p, q))
                out.append(cur)
            elif inside(prev):
                out.append(_intersect(prev, cur, p, q))
        poly = out
        if not poly:
            return 0.0
    x = np.array([v[0] for v in poly])
    y = np.array([v[1] for v in poly])
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _intersect(a, b, p, q):
    d1, d2 = b - a, q - p
    t = ((p[0] - a[0]) * d2[1] - (p[1] - a[1]) * d2[0]) / (d1[0] * d2[1] - d1[1] * d2[0])
    return a + t * d1


RESOLUTION = 256


def _texels_written(tri: np.ndarray, resolution: int) -> np.ndarray:
    """(resolution², ) bool: the texel centres strictly inside triangle tri (3, 2)."""
    centres = np.stack(np.meshgrid(np.arange(resolution), np.arange(resolution)), -1) + 0.5
    x = centres.reshape(-1, 2) / resolution
    (x0, y0), (x1, y1), (x2, y2) = tri
    det = (y1 - y2) * (x0 - x2) + (x2 - x1) * (y0 - y2)
    if det == 0:
        return np.zeros(len(x), bool)
    l0 = ((y1 - y2) * (x[:, 0] - x2) + (x2 - x1) * (x[:, 1] - y2)) / det
    l1 = ((y2 - y0) * (x[:, 0] - x2) + (x0 - x2) * (x[:, 1] - y2)) / det
    return (l0 > 0) & (l1 > 0) & (1 - l0 - l1 > 0)


def _brute_pairs(tris: np.ndarray, resolution: int) -> set:
    """Pairs of triangles that write at least one common texel."""
    written = np.array([_texels_written(t, resolution) for t in tris])
    shared = written.astype(np.int32) @ written.T.astype(np.int32)
    return {(i, j) for i, j in zip(*np.nonzero(np.triu(shared, 1)), strict=True)}


def test_shared_edge_is_not_overlap():
    quad = np.array([[[0, 0], [1, 0], [0, 1]], [[1, 0], [1, 1], [0, 1]]], float)
    assert len(find_overlaps(quad, RESOLUTION)) == 0
    assert check_uvs(quad, RESOLUTION).ok


def test_contained_and_crossing_triangles_overlap():
    big = [[0, 0], [1, 0], [0, 1]]
    inner = [[0.1, 0.1], [0.3, 0.1], [0.1, 0.3]]  # no edge of either crosses the other
    star = [[0.5, -0.1], [0.9, 0.6], [0.1, 0.6]]  # crosses `big`
    tris = np.array([big, inner, star], float)
    assert _clip_area(tris[1], tris[2]) == 0.0  # inner and star are apart
    assert {tuple(p) for p in find_overlaps(tris, RESOLUTION)} == {(0, 1), (0, 2)}


def test_sliver_between_texel_centres_is_not_overlap():
    """A sliver that crosses its neighbour between texel centres writes no texel of it."""
    half = 0.5 / RESOLUTION  # texel centres lie at odd multiples of `half`
    big = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]])
    sliver = np.array([[0.1, 4 * half - 1e-4], [0.3, 4 * half - 1e-4], [0.2, 4 * half + 1e-4]])
    assert _clip_area(big, sliver) > 0  # their interiors do meet ...
    assert len(find_overlaps(np.array([big, sliver]), RESOLUTION)) == 0  # ... on no texel
    covering = sliver + [0, half + 5e-5]  # now it covers texel centres at y = 5 half
    assert {tuple(p) for p in find_overlaps(np.array([big, covering]), RESOLUTION)} == {(0, 1)}
    # A centre exactly on an edge is inside neither triangle (the same rule as for shared edges).
    on_edge = np.array([[0.1, half], [0.3, half], [0.2, half + 1e-4]])
    assert len(find_overlaps(np.array([big, on_edge]), RESOLUTION)) == 0


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1))
@example(seed=223179534)  # a 7e-7 sliver overlapping its neighbour by 3.5e-7
def test_grid_sat_matches_rasterization(seed):
    rng = np.random.default_rng(seed)
    centres = rng.random((60, 1, 2))
    tris = centres + rng.normal(0, 0.06, (60, 3, 2))
    found = {tuple(int(i) for i in p) for p in find_overlaps(tris, RESOLUTION)}
    assert found == _brute_pairs(tris, RESOLUTION)


def test_check_reports_each_problem():
    assert check_uvs(None, RESOLUTION).missing
    tri = np.array([[[0, 0], [1, 0], [0, 1]]], float)
    assert check_uvs(tri + 0.5, RESOLUTION).outside == 1
    flat = np.array([[[0.1, 0.1], [0.2, 0.2], [0.3, 0.3]]], float)
    assert check_uvs(flat, RESOLUTION).degenerate == 1
    stacked = np.concatenate([tri * 0.5, tri * 0.5])
    assert check_uvs(stacked, RESOLUTION).overlapping == 2
    # Triangles of different materials bake into different images: they may share texels.
    assert check_uvs(stacked, RESOLUTION, groups=np.array([0, 1])).ok


def _quad(size: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    p = np.array([[0, 0, z], [size, 0, z], [size, size, z], [0, size, z]], float)
    return p, np.array([[0, 1, 2], [0, 2, 3]])


def _uv_area(uv: np.ndarray) -> np.ndarray:
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    return 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def test_new_layout_is_valid_and_uniform():
    pytest.importorskip("xatlas")
    meshes = [_quad(1.0, 0.0), _quad(2.0, 1.0)]
    layouts = new_layout(meshes, resolution=256, padding=4)
    both = np.concatenate(layouts)
    assert check_uvs(both, 256).ok
    assert both.min() >= 0.0 and both.max() <= 1.0
    # One texel density for all meshes: UV area / world area is the same (planar charts).
    density = [_uv_area(uv).sum() / s**2 for uv, s in zip(layouts, (1.0, 2.0), strict=True)]
    assert density[0] == pytest.approx(density[1], rel=0.02)
    # Charts are at least `padding` texels apart: the two quads' boxes do not come closer.
    lo0, hi0 = layouts[0].reshape(-1, 2).min(0) * 256, layouts[0].reshape(-1, 2).max(0) * 256
    lo1, hi1 = layouts[1].reshape(-1, 2).min(0) * 256, layouts[1].reshape(-1, 2).max(0) * 256
    gap = np.maximum(lo1 - hi0, lo0 - hi1).max()
    assert gap >= 4 - 1e-3
    again = new_layout(meshes, resolution=256, padding=4)
    assert all(np.array_equal(a, b) for a, b in zip(layouts, again, strict=True))  # deterministic


def test_pack_layouts_keeps_each_layout_rigid():
    """Three overlapping full-square layouts of surfaces 1, 4 and 9 m²: packed, they do not
    overlap, stay in [0, 1], keep their shapes (a uniform scale and a shift each) and share
    one texel density (UV area proportional to surface area)."""
    base = np.array([[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]], float)
    layouts = [base, base * 0.5, base]  # the middle one covers a quarter of its square
    areas = [1.0, 4.0, 9.0]
    packed = pack_layouts(layouts, areas, resolution=256, padding=4)
    both = np.concatenate(packed)
    assert check_uvs(both, 256).ok
    assert both.min() >= 0 and both.max() <= 1
    for before, after in zip(layouts, packed, strict=True):
        d0 = before.reshape(-1, 2) - before.reshape(-1, 2)[0]
        d1 = after.reshape(-1, 2) - after.reshape(-1, 2)[0]
        scale = np.linalg.norm(d1) / np.linalg.norm(d0)
        np.testing.assert_allclose(d1, d0 * scale, atol=1e-12)
    density = [_uv_area(uv).sum() / a for uv, a in zip(packed, areas, strict=True)]
    np.testing.assert_allclose(density, density[0], rtol=1e-9)

"""Mesh cleanup (pymeshlab): what it removes, what it keeps, and the corner bookkeeping.

Independent checks: a unit cube's surface area is 6 m² and its signed volume (divergence
theorem, sum of det[p0 p1 p2] / 6 over outward triangles) is +1 m³ exactly when every triangle
faces outward; counts of the defects planted in the input are known. Area tolerance 0.1 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from seacabin.blender_scripts.mesh_cleanup import clean_mesh, triangle_areas

# Box corner i has x = bit 0, y = bit 1, z = bit 2; quads wound outward.
_BOX = ((0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5))


def _box(z0: float = 0.0, split: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """A unit cube; `split`: every quad with vertices of its own (24 coincident-in-threes)."""
    corners = np.array([(i & 1, (i >> 1) & 1, z0 + ((i >> 2) & 1)) for i in range(8)], float)
    tris = []
    if not split:
        for a, b, c, d in _BOX:
            tris += [[a, b, c], [a, c, d]]
        return corners, np.array(tris)
    points = []
    for quad in _BOX:
        base = len(points)
        points += [corners[i] for i in quad]
        tris += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return np.array(points), np.array(tris)


def _volume(p: np.ndarray, t: np.ndarray) -> float:
    q = p[t]
    return float(np.einsum("ij,ij->i", q[:, 0], np.cross(q[:, 1], q[:, 2])).sum() / 6.0)


def test_clean_cube_unchanged():
    p, t = _box()
    c = clean_mesh(p, t)
    assert not c.report.changed
    assert len(c.triangles) == 12 and len(c.positions) == 8
    assert c.report.area_after == pytest.approx(6.0, rel=1e-3)


def test_planted_defects_are_fixed():
    p, t = _box(split=True)  # 24 vertices where 8 are meant
    t = t.copy()
    t[3] = t[3][::-1]  # one triangle inside-out
    t = np.vstack([t, t[5][[1, 2, 0]], [[0, 0, 1]], [[0, 1, 1]]])  # a duplicate, two degenerate
    c = clean_mesh(p, t)
    r = c.report
    assert r.vertices_after == 8 and r.merged_vertices == 16
    assert r.duplicate_triangles == 1
    assert r.degenerate_triangles == 2
    assert r.flipped_triangles == 1 and c.flipped.sum() == 1
    assert c.source[c.flipped][0] == 3  # the planted one, not its neighbours
    assert len(c.triangles) == 12
    assert r.area_after == pytest.approx(6.0, rel=1e-3)  # the unique surface, within 0.1 %
    assert r.area_after == pytest.approx(r.area_kept, rel=1e-3)
    assert r.area_before == pytest.approx(6.5)  # the duplicate's 0.5 m² counted twice
    assert _volume(c.positions, c.triangles) == pytest.approx(1.0, abs=1e-9)  # all outward


def test_corner_bookkeeping():
    """Output corner k of triangle t is input corner corners[t, k] of triangle source[t]."""
    p, t = _box(split=True)
    t = t.copy()
    t[7] = t[7][::-1]
    c = clean_mesh(p, t)
    for i in range(len(c.triangles)):
        src = t[c.source[i]]
        np.testing.assert_allclose(c.positions[c.triangles[i]], p[src[c.corners[i]]])


def test_majority_orientation_wins():
    """A patch whose seed triangle is the odd one must not come out inside-out."""
    p, t = _box()
    t = t[:, ::-1].copy()  # all inward ...
    t[0] = t[0][::-1]  # ... but triangle 0, which MeshLab would take as its seed
    c = clean_mesh(p, t)
    assert c.report.flipped_triangles == 1
    assert _volume(c.positions, c.triangles) == pytest.approx(-1.0)  # the author's choice


def _edge_uses(t: np.ndarray) -> np.ndarray:
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0, return_counts=True)[1]


@pytest.mark.parametrize("other_diagonal", [False, True])
def test_touching_boxes_lose_their_shared_face(other_diagonal):
    """Stacked boxes share a face. Merged, its two copies (opposite windings, split along the
    same or the other diagonal) lie inside the solid and make its edges non-manifold: both go,
    as in a boolean union, leaving a closed manifold of the 10 outer unit squares and 2 m³."""
    p1, t1 = _box(0.0)
    p2, t2 = _box(1.0)
    p, t = np.vstack([p1, p2]), np.vstack([t1, t2 + 8])
    if other_diagonal:  # the top box's bottom quad (0, 2, 3, 1) split along 2-1 instead
        t[12], t[13] = [8 + 0, 8 + 2, 8 + 1], [8 + 2, 8 + 3, 8 + 1]
    t[15] = t[15][::-1]  # top box, one inside-out triangle on its -y side
    c = clean_mesh(p, t)
    assert c.report.merged_vertices == 4
    assert c.report.interior_triangles == 4 and c.report.duplicate_triangles == 0
    assert 15 in set(c.source[c.flipped])
    assert triangle_areas(c.positions, c.triangles).sum() == pytest.approx(10.0, rel=1e-3)
    assert (_edge_uses(c.triangles) == 2).all(), "edges are not manifold"
    assert _volume(c.positions, c.triangles) == pytest.approx(2.0, rel=1e-6)
    assert c.report.area_after == pytest.approx(c.report.area_kept, rel=1e-3)


def test_double_sided_sheet_stays():
    """A square and its flipped copy (a sheet made double-sided): nothing holds its border, so
    it is no wall between solids and both sides stay."""
    p = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], float)
    t = np.array([[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]])
    c = clean_mesh(p, t)
    assert c.report.interior_triangles == 0 and len(c.triangles) >= 2
    assert triangle_areas(c.positions, c.triangles).sum() >= 1.0 - 1e-9


def test_face_touched_in_part_stays():
    """A small box against the middle of a big box's face: the small box's face is covered
    whole and goes; the big face is covered only in part and stays, so nothing opens."""
    big_p, big_t = _box(0.0)
    big_p = big_p * [4.0, 4.0, 1.0]  # 4 x 4 x 1, top face at z = 1
    small_p, small_t = _box(1.0)
    # 2 x 2 x 1 on top, in the middle: the big face's triangles have their centroids on it
    small_p = small_p * [2.0, 2.0, 1.0] + [1.0, 1.0, 0.0]
    p, t = np.vstack([big_p, small_p]), np.vstack([big_t, small_t + 8])
    c = clean_mesh(p, t)
    assert c.report.interior_triangles == 2
    # big box 48 m², small box 16 m² less its bottom (4 m²)
    assert triangle_areas(c.positions, c.triangles).sum() == pytest.approx(60.0, rel=1e-6)

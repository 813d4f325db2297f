"""Mesh cleanup before baking, with pymeshlab: the geometry a bake and the runtime can trust.

Merges coincident vertices, removes duplicate and degenerate (zero-area) triangles, interior
walls (see below) and the vertices no triangle uses, and orients the triangles of each
connected piece coherently. The
caller carries per-corner data (UVs, normals) and per-triangle data (materials) across with
`source` and `corners`: output triangle t is input triangle source[t], its corner k is input
corner corners[t, k].

Interior walls: boxes that share a whole face inside one object (walls modelled as touching
boxes) leave, once their vertices merge, two coincident triangles of opposite winding on the
shared face, inside the solid, each of whose edges then has four triangles. Such non-manifold
edges give Cycles wrong shading normals and AO around them, so each such pair is removed, the
way a boolean union would: only when every edge of the pair still has other triangles, so a
sheet made double-sided by a flipped copy (its border edges have no other triangle) stays.

Orientation is defined only across edges that exactly two triangles share; MeshLab's
re-orientation refuses a mesh with any other edge (boxes that touch, as modelled furniture
has). So the mesh is split into manifold patches, and each patch with an incoherent edge is
re-oriented on its own by MeshLab. MeshLab keeps one seed triangle and propagates from it, so a
patch whose seed was the odd one out would come out inside-out: a patch whose area mostly flips
is flipped back. Within a patch the odd triangles are made to agree; the author's majority
orientation wins.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass

import numpy as np
import pymeshlab
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

log = logging.getLogger(__name__)

# The six orderings of a triangle's corners; the last three reverse its winding.
_PERMUTATIONS = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1], [0, 2, 1], [2, 1, 0], [1, 0, 2]])


@dataclass(frozen=True)
class CleanupReport:
    vertices_before: int
    vertices_after: int
    triangles_before: int
    triangles_after: int
    merged_vertices: int
    duplicate_triangles: int
    degenerate_triangles: int
    unreferenced_vertices: int
    flipped_triangles: int
    interior_triangles: int  # coincident opposite pairs inside touching solids, removed
    area_before: float  # all input triangles
    area_kept: float  # the input triangles that were kept, as they were
    area_after: float  # the same triangles after merging: within 0.1 % of area_kept

    @property
    def changed(self) -> bool:
        return bool(
            self.merged_vertices
            or self.duplicate_triangles
            or self.degenerate_triangles
            or self.unreferenced_vertices
            or self.flipped_triangles
            or self.interior_triangles
        )

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass
class CleanMesh:
    positions: np.ndarray  # (v, 3) float64
    triangles: np.ndarray  # (t, 3) int64
    source: np.ndarray  # (t,) input triangle of each output triangle
    corners: np.ndarray  # (t, 3) input corner (0..2) of each output corner
    flipped: np.ndarray  # (t,) bool: winding reversed relative to the input triangle
    report: CleanupReport


def triangle_areas(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    p = np.asarray(positions, np.float64)[np.asarray(triangles)]
    return 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)


def _half_edges(triangles: np.ndarray, n_vertices: int):
    """Sorted undirected edge keys, their triangles, and whether each runs low -> high."""
    directed = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    forward = directed[:, 0] < directed[:, 1]
    lo, hi = directed.min(axis=1), directed.max(axis=1)
    key = lo * n_vertices + hi
    owner = np.tile(np.arange(len(triangles)), 3)
    order = np.argsort(key, kind="stable")
    return key[order], owner[order], forward[order]


def _plane_keys(positions: np.ndarray, triangles: np.ndarray):
    """Per triangle: unit normal, and a hashable key of its plane (and of the opposite plane)."""
    p = positions[triangles]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    d = np.einsum("ij,ij->i", n, p[:, 0])
    q = np.hstack([np.rint(n * 1e3), np.rint(d * 1e4)[:, None]]).astype(np.int64)
    return n, [tuple(r) for r in q], [tuple(r) for r in -q]


def _centroids_inside(centroids: np.ndarray, tris: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(k,) bool: each point (k, 3) lies inside (or on) one of the coplanar triangles (m, 3, 3)."""
    axis = int(np.argmax(np.abs(normal)))  # project onto the plane's dominant axes
    keep = [i for i in range(3) if i != axis]
    c, t = centroids[:, keep], tris[:, :, keep]
    a, b, e = t[:, 0], t[:, 1], t[:, 2]
    det = (b[:, 0] - a[:, 0]) * (e[:, 1] - a[:, 1]) - (e[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    rel = c[:, None, :] - a[None]
    u = (rel[..., 0] * (e[:, 1] - a[:, 1]) - (e[:, 0] - a[:, 0]) * rel[..., 1]) / det
    v = ((b[:, 0] - a[:, 0]) * rel[..., 1] - rel[..., 0] * (b[:, 1] - a[:, 1])) / det
    eps = 1e-5  # barycentric: float32 corners on a shared edge land a hair either side
    return ((u >= -eps) & (v >= -eps) & (u + v <= 1 + eps)).any(axis=1)


def interior_walls(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(t,) bool: triangles of faces shared by two touching solids (see the module docstring).

    A triangle is on such a face when its centroid and its corners lie on coplanar triangles
    facing the other way. A flat sheet made double-sided by a flipped copy has the same
    property, but its border edges have only the two copies on them: the planes of such a
    sheet are left alone.
    """
    t = len(triangles)
    found = np.zeros(t, bool)
    if t == 0:
        return found
    normals, key, opposite = _plane_keys(positions, triangles)
    planes: dict[tuple, list[int]] = {}
    for i, k in enumerate(key):
        planes.setdefault(k, []).append(i)
    centroids = positions[triangles].mean(axis=1)
    for members in planes.values():
        facing = planes.get(opposite[members[0]])
        if not facing:
            continue
        members = np.asarray(members)
        other = positions[triangles[np.asarray(facing)]]
        # Covered whole: the centroid and all three corners lie on the facing triangles (a
        # face that a smaller box touches only in part keeps its triangles).
        covered = _centroids_inside(centroids[members], other, normals[members[0]])
        for corner in range(3):
            corners = positions[triangles[members, corner]]
            covered &= _centroids_inside(corners, other, normals[members[0]])
        found[members] = covered
    if not found.any():
        return found
    edges = np.sort(
        np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1
    )
    _, edge_id, uses = np.unique(edges, axis=0, return_inverse=True, return_counts=True)
    edge_id = edge_id.ravel()
    owner = np.tile(np.arange(t), 3)
    plane_id = np.unique(np.asarray(key), axis=0, return_inverse=True)[1].ravel()
    opposite_id = {tuple(k): i for i, k in enumerate(np.unique(np.asarray(key), axis=0))}
    flip_id = np.array([opposite_id.get(o, -1) for o in opposite])
    # A sheet's border: an edge that only the triangle and its flipped twin use (two found
    # triangles on opposite planes). Where solids meet, more triangles share the edge.
    two = np.flatnonzero(uses[edge_id] == 2)
    order = two[np.argsort(edge_id[two], kind="stable")]  # each such edge's two uses, adjacent
    a_tri, b_tri = owner[order[0::2]], owner[order[1::2]]
    border = found[a_tri] & found[b_tri] & (flip_id[a_tri] == plane_id[b_tri])
    sheet_planes = np.unique(np.concatenate([plane_id[a_tri[border]], plane_id[b_tri[border]]]))
    return found & ~np.isin(plane_id, sheet_planes)


def _orientation_flips(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(t,) bool: triangles to reverse so every manifold patch is coherently oriented."""
    t = len(triangles)
    key, owner, forward = _half_edges(triangles, len(positions))
    _, first, count = np.unique(key, return_index=True, return_counts=True)
    pair = first[count == 2]  # manifold edges: their two half-edges sit next to each other
    graph = coo_matrix((np.ones(len(pair)), (owner[pair], owner[pair + 1])), shape=(t, t))
    label = connected_components(graph, directed=False)[1]
    # Coherent neighbours traverse their shared edge in opposite directions.
    bad = pair[forward[pair] == forward[pair + 1]]
    flips = np.zeros(t, bool)
    area = triangle_areas(positions, triangles)
    for patch in np.unique(label[owner[bad]]):
        members = np.flatnonzero(label == patch)
        used, local = np.unique(triangles[members], return_inverse=True)
        mesh = pymeshlab.Mesh(positions[used], local.reshape(-1, 3).astype(np.int32))
        mesh.add_face_custom_scalar_attribute(members.astype(np.float64), "member")
        ms = pymeshlab.MeshSet()
        ms.add_mesh(mesh)
        try:
            ms.meshing_re_orient_faces_coherently()
        except pymeshlab.PyMeshLabException as exc:  # not orientable (a Moebius strip)
            log.info("patch of %d triangles left as it is: %s", len(members), exc)
            continue
        out = ms.current_mesh()
        who = np.rint(out.face_custom_scalar_attribute_array("member")).astype(np.int64)
        now = used[np.asarray(out.face_matrix(), np.int64)]
        before = triangles[who][:, _PERMUTATIONS[3:]]  # the three reversed orderings
        flipped = (before == now[:, None, :]).all(axis=2).any(axis=1)
        if area[who][flipped].sum() > 0.5 * area[who].sum():
            flipped = ~flipped  # the seed was the odd one: keep the author's majority
        flips[who] = flipped
    return flips


def clean_mesh(
    positions: np.ndarray, triangles: np.ndarray, merge_distance: float = 1e-5
) -> CleanMesh:
    """Clean one triangle mesh (positions (v, 3), triangles (t, 3)); see the module docstring."""
    positions = np.asarray(positions, np.float64)
    triangles = np.asarray(triangles, np.int64)
    mesh = pymeshlab.Mesh(positions, triangles.astype(np.int32))
    mesh.add_face_custom_scalar_attribute(np.arange(len(triangles), dtype=np.float64), "source")
    ms = pymeshlab.MeshSet()
    ms.add_mesh(mesh)

    def counts() -> tuple[int, int]:
        m = ms.current_mesh()
        return m.vertex_number(), m.face_number()

    v0, f0 = counts()
    ms.meshing_merge_close_vertices(threshold=pymeshlab.PureValue(merge_distance))
    v1, f1 = counts()  # merging also drops triangles whose corners merged
    # Interior walls go before duplicate removal, which would keep one copy of a shared face.
    merged = ms.current_mesh()
    merged_pos = np.asarray(merged.vertex_matrix(), np.float64)
    merged_tri = np.asarray(merged.face_matrix(), np.int64)
    interior = interior_walls(merged_pos, merged_tri)
    if interior.any():
        kept = pymeshlab.Mesh(merged_pos, merged_tri[~interior].astype(np.int32))
        merged_source = merged.face_custom_scalar_attribute_array("source")[~interior]
        kept.add_face_custom_scalar_attribute(merged_source, "source")
        ms = pymeshlab.MeshSet()
        ms.add_mesh(kept)
    walls = int(interior.sum())
    ms.meshing_remove_duplicate_faces()
    _, f2 = counts()
    ms.meshing_remove_null_faces()
    _, f3 = counts()
    ms.meshing_remove_unreferenced_vertices()
    v4, _ = counts()
    out = ms.current_mesh()
    out_pos = np.asarray(out.vertex_matrix(), np.float64)
    out_tri = np.asarray(out.face_matrix(), np.int64)
    source = np.rint(out.face_custom_scalar_attribute_array("source")).astype(np.int64)
    flip = _orientation_flips(out_pos, out_tri)
    out_tri[flip] = out_tri[flip][:, ::-1]

    # Each input vertex went to the output vertex it was merged into (the nearest one).
    kept = np.unique(triangles[source])
    remap = np.full(len(positions), -1, np.int64)
    remap[kept] = cKDTree(out_pos).query(positions[kept])[1]
    mapped = remap[triangles[source]]  # (t, 3): input corners in output vertex numbers
    match = (mapped[:, _PERMUTATIONS] == out_tri[:, None, :]).all(axis=2)
    if not match.any(axis=1).all():
        raise RuntimeError("pymeshlab changed a triangle beyond reordering its corners")
    which = match.argmax(axis=1)
    corners = _PERMUTATIONS[which]
    flipped = which >= 3

    report = CleanupReport(
        vertices_before=v0,
        vertices_after=len(out_pos),
        triangles_before=f0,
        triangles_after=len(out_tri),
        merged_vertices=v0 - v1,
        duplicate_triangles=f1 - walls - f2,
        degenerate_triangles=(f0 - f1) + (f2 - f3),
        unreferenced_vertices=v1 - v4,
        flipped_triangles=int(flipped.sum()),
        interior_triangles=int(interior.sum()),
        area_before=float(triangle_areas(positions, triangles).sum()),
        area_kept=float(triangle_areas(positions, triangles[source]).sum()),
        area_after=float(triangle_areas(out_pos, out_tri).sum()),
    )
    if abs(report.area_after - report.area_kept) > 1e-3 * report.area_kept:
        log.warning("cleanup changed the surface area by more than 0.1 %%: %s", report)
    return CleanMesh(out_pos, out_tri, source, corners, flipped, report)

"""UV checks and fresh UV layouts for baking.

A bake writes every triangle's texels into one image, so the UVs that it bakes through must lie in
[0, 1] and must not overlap: two triangles on the same texels would overwrite each other's
ambient occlusion and shading. `check_uvs` computes that (it never assumes it); `new_layout` asks
xatlas for a fresh non-overlapping atlas when a layout fails the check.

The overlap test is hand-written (no installed library offers a bulk 2D triangle-triangle test):
triangles are bucketed into a uniform grid over their bounding boxes, and candidate pairs that
share a cell are tested with the separating axis theorem (two convex polygons are disjoint iff
their projections onto some edge normal of either one are disjoint; Gottschalk et al. 1996).

What "overlap" means is the bake's own question: two triangles overlap when they would write the
same texel at the bake's resolution, i.e. some texel centre ((i + 0.5) / resolution) lies strictly
inside both. The SAT only finds pairs whose interiors meet; those are then settled by testing the
texel centres they share. Triangles that only share an edge or a vertex never overlap, and a
sliver crossing its neighbour between texel centres harms no texel and does not count either.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xatlas

log = logging.getLogger(__name__)

# A UV triangle smaller than this (in UV units²) gets no texel centre at 4096²: degenerate.
DEGENERATE_AREA = 1e-10
_PAIR_CHUNK = 1 << 20
_TEXEL_CHUNK = 1 << 22


@dataclass(frozen=True)
class UVCheck:
    """What is wrong with one UV layout (all counts are triangles)."""

    triangles: int
    missing: bool = False
    outside: int = 0
    degenerate: int = 0
    overlapping: int = 0

    @property
    def ok(self) -> bool:
        return not (self.missing or self.outside or self.degenerate or self.overlapping)

    def reason(self) -> str:
        if self.missing:
            return "no UV map"
        parts = []
        if self.outside:
            parts.append(f"{self.outside} triangles outside 0-1")
        if self.degenerate:
            parts.append(f"{self.degenerate} zero-area UV triangles")
        if self.overlapping:
            parts.append(f"{self.overlapping} overlapping triangles")
        return ", ".join(parts) or "ok"


def _signed_area(tri_uv: np.ndarray) -> np.ndarray:
    e1 = tri_uv[:, 1] - tri_uv[:, 0]
    e2 = tri_uv[:, 2] - tri_uv[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def _candidate_pairs(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Pairs (i < j) of boxes that share a cell of a uniform grid; (k, 2) int64."""
    n = len(lo)
    if n < 2:
        return np.empty((0, 2), np.int64)
    origin = lo.min(axis=0)
    extent = np.maximum(hi.max(axis=0) - origin, 1e-12)
    # Cells no smaller than a median triangle and about n of them: a large triangle then
    # covers at most ~n cells, and a cell holds a handful of small ones.
    size = np.median(hi - lo, axis=0).max()
    cells = int(np.clip(min(np.sqrt(n), extent.max() / max(size, 1e-9)), 1, 1024))
    cell = extent / cells
    c0 = np.clip(((lo - origin) / cell).astype(np.int64), 0, cells - 1)
    c1 = np.clip(((hi - origin) / cell).astype(np.int64), 0, cells - 1)
    span = c1 - c0 + 1
    count = span[:, 0] * span[:, 1]
    tri = np.repeat(np.arange(n), count)
    k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    cx = c0[tri, 0] + k % span[tri, 0]
    cy = c0[tri, 1] + k // span[tri, 0]
    key = cy * cells + cx
    order = np.argsort(key, kind="stable")
    key, tri = key[order], tri[order]
    start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    size_of = np.diff(np.r_[start, len(key)])
    group_start = np.repeat(start, size_of)
    group_end = group_start + np.repeat(size_of, size_of)
    partners = group_end - np.arange(len(key)) - 1  # later entries of the same cell
    a = np.repeat(np.arange(len(key)), partners)
    b = a + 1 + (np.arange(partners.sum()) - np.repeat(np.cumsum(partners) - partners, partners))
    pairs = np.stack([tri[a], tri[b]], axis=1)
    pairs.sort(axis=1)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    return np.unique(pairs, axis=0)


def _sat_overlap(ta: np.ndarray, tb: np.ndarray) -> np.ndarray:
    """(k,) bool: the interiors of triangles ta[k], tb[k] (k, 3, 2) meet (penetrate on all axes)."""
    edges = np.concatenate([np.roll(ta, -1, axis=1) - ta, np.roll(tb, -1, axis=1) - tb], axis=1)
    axes = np.stack([-edges[..., 1], edges[..., 0]], axis=-1)  # (k, 6, 2) edge normals
    length = np.linalg.norm(axes, axis=-1, keepdims=True)
    axes = axes / np.maximum(length, 1e-30)
    pa = np.einsum("kvd,kad->kav", ta, axes)  # (k, 6 axes, 3 vertices)
    pb = np.einsum("kvd,kad->kav", tb, axes)
    depth = np.minimum(pa.max(-1), pb.max(-1)) - np.maximum(pa.min(-1), pb.min(-1))
    depth = np.where(length[..., 0] > 0, depth, np.inf)  # a zero-length edge gives no axis
    return (depth > 0).all(axis=1)


def _strictly_inside(tri: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(m,) bool: points (m, 2) strictly inside triangles tri (m, 3, 2), either winding."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]

    def edge(p, q):  # > 0 left of p->q
        return (q[:, 0] - p[:, 0]) * (points[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (
            points[:, 0] - p[:, 0]
        )

    e0, e1, e2 = edge(a, b), edge(b, c), edge(c, a)
    return ((e0 > 0) & (e1 > 0) & (e2 > 0)) | ((e0 < 0) & (e1 < 0) & (e2 < 0))


def _texel_spans(ta: np.ndarray, tb: np.ndarray, resolution: int):
    """First texel index (k, 2) and span (k, 2) of the image's texel centres ((i + 0.5) /
    resolution, 0 <= i < resolution) inside the intersection of the triangles' bounding boxes."""
    lo = np.maximum(ta.min(axis=1), tb.min(axis=1))
    hi = np.minimum(ta.max(axis=1), tb.max(axis=1))
    first = np.maximum(np.ceil(lo * resolution - 0.5), 0).astype(np.int64)
    last = np.minimum(np.floor(hi * resolution - 0.5), resolution - 1).astype(np.int64)
    return first, np.maximum(last - first + 1, 0)


def _share_a_texel(
    ta: np.ndarray, tb: np.ndarray, first: np.ndarray, span: np.ndarray, resolution: int
) -> np.ndarray:
    """(k,) bool: some texel centre in the span lies strictly inside both ta[k] and tb[k]."""
    count = span[:, 0] * span[:, 1]
    pair = np.repeat(np.arange(len(ta)), count)
    k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    width = span[pair, 0]
    ix = first[pair, 0] + k % np.maximum(width, 1)
    iy = first[pair, 1] + k // np.maximum(width, 1)
    centres = (np.stack([ix, iy], axis=1) + 0.5) / resolution
    both = _strictly_inside(ta[pair], centres) & _strictly_inside(tb[pair], centres)
    return np.bincount(pair[both], minlength=len(ta)) > 0


def find_overlaps(tri_uv: np.ndarray, resolution: int) -> np.ndarray:
    """Pairs (i, j), i < j, of UV triangles (n, 3, 2) that would write a common texel in a
    `resolution`² bake; (k, 2) int64."""
    tri_uv = np.asarray(tri_uv, np.float64)
    lo, hi = tri_uv.min(axis=1), tri_uv.max(axis=1)
    pairs = _candidate_pairs(lo, hi)
    found = []
    for s in range(0, len(pairs), _PAIR_CHUNK):
        p = pairs[s : s + _PAIR_CHUNK]
        boxes = (np.minimum(hi[p[:, 0]], hi[p[:, 1]]) - np.maximum(lo[p[:, 0]], lo[p[:, 1]])) > 0
        p = p[boxes.all(axis=1)]
        p = p[_sat_overlap(tri_uv[p[:, 0]], tri_uv[p[:, 1]])]
        first, span = _texel_spans(tri_uv[p[:, 0]], tri_uv[p[:, 1]], resolution)
        # Test the shared texel centres in batches of about _TEXEL_CHUNK (bounds memory).
        batch = np.cumsum(span[:, 0] * span[:, 1]) // _TEXEL_CHUNK
        for b in np.unique(batch):
            m = batch == b
            q = p[m]
            hit = _share_a_texel(tri_uv[q[:, 0]], tri_uv[q[:, 1]], first[m], span[m], resolution)
            found.append(q[hit])
    return np.concatenate(found) if found else np.empty((0, 2), np.int64)


def check_uvs(
    tri_uv: np.ndarray | None,
    resolution: int,
    groups: np.ndarray | None = None,
    areas: np.ndarray | None = None,
) -> UVCheck:
    """Check per-corner UVs (n, 3, 2) for a `resolution`² bake. None means no UV map.

    groups (n,): only triangles of the same group (material: each bakes into its own image)
    can overlap each other. areas (n,): surface areas; with them a UV triangle is degenerate
    only where its surface would get texels at the mesh's median texel density (slivers
    that are tiny in 3D too are harmless)."""
    if tri_uv is None:
        return UVCheck(triangles=0, missing=True)
    tri_uv = np.asarray(tri_uv, np.float64)
    n = len(tri_uv)
    outside = int((((tri_uv < 0.0) | (tri_uv > 1.0)).any(axis=(1, 2))).sum())
    uv_area = np.abs(_signed_area(tri_uv))
    degenerate = uv_area < DEGENERATE_AREA
    if areas is not None and n:
        areas = np.asarray(areas, np.float64)
        ok = (areas > 0) & ~degenerate
        density = np.median(uv_area[ok] / areas[ok]) if ok.any() else 0.0
        degenerate &= areas * density > 1e3 * DEGENERATE_AREA
    live = np.flatnonzero(~degenerate)
    hit = np.zeros(n, bool)
    group_of = np.zeros(n, np.int64) if groups is None else np.asarray(groups)
    for g in np.unique(group_of[live]):
        members = live[group_of[live] == g]
        pairs = find_overlaps(tri_uv[members], resolution)
        hit[members[pairs.ravel()]] = True
    return UVCheck(n, False, outside, int(degenerate.sum()), int(hit.sum()))


def new_layout(
    meshes: Sequence[tuple[np.ndarray, np.ndarray]], resolution: int, padding: int
) -> list[np.ndarray]:
    """One xatlas atlas for all `meshes` (positions (v, 3), triangles (t, 3)) in one square
    image of `resolution`²: per-corner UVs (t, 3, 2) in [0, 1], charts about `padding` texels
    apart, one texel density for all. Triangle and corner order are kept. Positions should be
    in world units so that all meshes get the same density."""
    area = sum(float(_area3d(p, t).sum()) for p, t in meshes)
    options = xatlas.PackOptions()
    options.padding = padding
    options.bilinear = True
    options.rotate_charts = True
    # No fixed resolution: xatlas then always makes one atlas (never spills into a second),
    # sized by the density; start from the density that fills 60% of the image.
    options.texels_per_unit = 0.6 * resolution / np.sqrt(max(area, 1e-12))
    for _attempt in range(4):
        atlas = xatlas.Atlas()
        for positions, triangles in meshes:
            atlas.add_mesh(
                np.ascontiguousarray(positions, np.float32),
                np.ascontiguousarray(triangles, np.uint32),
            )
        atlas.generate(xatlas.ChartOptions(), options)
        side = max(atlas.width, atlas.height)
        if side <= resolution:
            break
        options.texels_per_unit *= 0.97 * resolution / side
    log.debug("xatlas: %d charts in %dx%d texels", atlas.chart_count, atlas.width, atlas.height)
    out = []
    for i, (_positions, triangles) in enumerate(meshes):
        vmapping, indices, uvs = atlas[i]
        if not np.array_equal(vmapping[indices], np.asarray(triangles)):
            raise RuntimeError("xatlas reordered triangles or corners")  # relied on below
        texels = uvs[indices].astype(np.float64) * (atlas.width, atlas.height)
        out.append(texels / side)  # square texels: scale both axes alike
    return out


def _area3d(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    p = np.asarray(positions, np.float64)[np.asarray(triangles)]
    return 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)


def _shelves(sizes: np.ndarray, gap: float) -> tuple[np.ndarray, float, float]:
    """Shelf-pack rectangles (k, 2), tallest first, rows no wider than 1: origins, width, height."""
    order = np.argsort(-sizes[:, 1], kind="stable")
    origins = np.zeros_like(sizes)
    x = y = row_h = width = 0.0
    for i in order:
        w, h = sizes[i]
        if x > 0 and x + w > 1.0:
            y, x, row_h = y + row_h + gap, 0.0, 0.0
        origins[i] = (x, y)
        x += w + gap
        row_h = max(row_h, h)
        width = max(width, x - gap)
    return origins, width, y + row_h


def pack_layouts(
    layouts: Sequence[np.ndarray], areas: Sequence[float], resolution: int, padding: int
) -> list[np.ndarray]:
    """Place several valid layouts (per-corner UVs (t, 3, 2)) side by side in one [0, 1] square,
    each moved and scaled as a whole (its own charts and their spacing kept), the scales chosen
    for one texel density (UV area / surface `areas`), `padding` texels between layouts.

    Hand-written shelf packing: xatlas repacks single charts, not whole layouts as one block.
    """
    lo = np.array([uv.reshape(-1, 2).min(axis=0) for uv in layouts])
    hi = np.array([uv.reshape(-1, 2).max(axis=0) for uv in layouts])
    uv_area = np.array([np.abs(_signed_area(uv)).sum() for uv in layouts])
    density = np.sqrt(np.asarray(areas, np.float64) / np.maximum(uv_area, 1e-30))
    box = (hi - lo) * density[:, None]
    gap = padding / resolution
    # The largest common scale whose shelves fit in the unit square (bisection).
    small, big = 0.0, 1.0 / max(box.max(), 1e-30)
    for _ in range(50):
        mid = 0.5 * (small + big)
        _, w, h = _shelves(box * mid, gap)
        small, big = (mid, big) if (w <= 1.0 and h <= 1.0) else (small, mid)
    origins, _, _ = _shelves(box * small, gap)
    return [origins[i] + (uv - lo[i]) * (density[i] * small) for i, uv in enumerate(layouts)]


class ChartError(ValueError):
    """xatlas could not chart mesh number `index` of a lightmap atlas."""

    def __init__(self, index: int, problem: str) -> None:
        super().__init__(problem)
        self.index = index


def density_layout(
    meshes: Sequence[tuple[np.ndarray, np.ndarray]],
    texels_per_unit: float,
    padding: int,
    max_side: int = 4096,
) -> tuple[list[np.ndarray], int]:
    """One xatlas atlas for all `meshes` (world positions (v, 3), triangles (t, 3)) at
    `texels_per_unit` texels per metre: per-corner UVs (t, 3, 2) in [0, 1] of a square image,
    and its side in texels. The density is lowered (with a warning) when the atlas would need
    more than `max_side` texels. A mesh whose triangles get no chart raises ChartError."""
    density = float(texels_per_unit)
    for _attempt in range(6):
        atlas = xatlas.Atlas()
        for i, (positions, triangles) in enumerate(meshes):
            p = np.ascontiguousarray(positions, np.float32)
            t = np.ascontiguousarray(triangles, np.uint32)
            if not np.isfinite(p).all():
                raise ChartError(i, "vertex positions are not finite")
            if len(t) == 0 or float(_area3d(p, t).sum()) <= 0.0:
                raise ChartError(i, "no triangle has any area to chart")
            try:
                atlas.add_mesh(p, t)
            except (RuntimeError, ValueError) as exc:
                raise ChartError(i, f"xatlas rejects the mesh ({exc})") from None
        options = xatlas.PackOptions()
        options.padding = padding
        options.bilinear = True
        options.rotate_charts = True
        options.texels_per_unit = density
        atlas.generate(xatlas.ChartOptions(), options)
        side = max(atlas.width, atlas.height, 1)
        if side <= max_side:
            break
        log.warning("lightmap atlas of %d texels: density lowered to fit %d", side, max_side)
        density *= 0.97 * max_side / side
    out = []
    for i, (positions, triangles) in enumerate(meshes):
        vmapping, indices, uvs = atlas[i]
        if len(indices) != len(triangles) or not np.array_equal(vmapping[indices], triangles):
            raise ChartError(i, "xatlas dropped or reordered triangles")
        uv = uvs[indices].astype(np.float64) * (atlas.width, atlas.height) / side
        lost = (np.abs(_signed_area(uv)) <= 0.0) & (_area3d(positions, triangles) > 0.0)
        if lost.all():
            raise ChartError(i, "xatlas gave none of its triangles a chart")
        out.append(uv)
    return out, side

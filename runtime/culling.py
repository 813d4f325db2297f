"""Which primitives and lamps can reach a frame: view-frustum culling of world boxes and, per
draw, the mask of lamps that can light a box at all.

Both tests are conservative (a box is dropped only when nothing of it can be seen or lit), so a
culled frame equals the unculled one; they run once per draw on the CPU, like a GPU engine's
draw-call culling, and hand the shader a uniform (a lamp bit mask), never a per-pixel branch
that diverges.
"""

from __future__ import annotations

import numpy as np


def frustum_planes(view_proj: np.ndarray) -> np.ndarray:
    """(6, 4) world planes (a, b, c, d), inside where a x + b y + c z + d >= 0: left, right,
    bottom, top, near, far (Gribb & Hartmann 2001, "Fast Extraction of Viewing Frustum Planes
    from the World-View-Projection Matrix": row 3 of the matrix plus or minus rows 0, 1, 2)."""
    m = np.asarray(view_proj, np.float64)
    rows = [m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]]
    return np.array(rows)


def scissor_matrix(rect: tuple[int, int, int, int], size: tuple[int, int]) -> np.ndarray:
    """4x4 clip-space map that takes the pixel rectangle (x, y, w, h) of a `size` frame onto
    the whole of NDC x and y: its frustum planes (frustum_planes of this times view_proj) are
    those of the view through that rectangle alone."""
    x, y, w, h = rect
    width, height = size
    lo = np.array([2.0 * x / width - 1.0, 2.0 * y / height - 1.0])
    hi = np.array([2.0 * (x + w) / width - 1.0, 2.0 * (y + h) / height - 1.0])
    m = np.eye(4)
    m[[0, 1], [0, 1]] = 2.0 / (hi - lo)
    m[[0, 1], 3] = -(hi + lo) / (hi - lo)
    return m


def view_planes(
    view_proj: np.ndarray,
    scissor: tuple[int, int, int, int] | None,
    size: tuple[int, int],
    clip_plane,
) -> np.ndarray:
    """The planes a draw's geometry must be inside of to reach the frame: the view frustum,
    narrowed to the `scissor` rectangle (pixels; None: the whole frame of `size`), and the
    user clip plane (inside where a x + b y + c z + d >= 0, as the frustum's)."""
    m = np.asarray(view_proj, np.float64)
    if scissor is not None:
        m = scissor_matrix(scissor, size) @ m
    return np.vstack([frustum_planes(m), np.asarray(clip_plane, np.float64)[None]])


def box_outside_planes(planes: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """True when the box [lo, hi] lies wholly on the outer side of one of the planes: the box
    corner farthest along the plane's normal (the "positive vertex") is outside it."""
    normals = planes[:, :3]
    corner = np.where(normals >= 0.0, hi, lo)
    return bool(np.any(np.einsum("ij,ij->i", normals, corner) + planes[:, 3] < 0.0))


def box_distance(point: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """Distance from `point` to the nearest point of the box (0 inside)."""
    return float(np.linalg.norm(np.maximum(np.maximum(lo - point, point - hi), 0.0)))


def box_outside_cone(
    apex: np.ndarray, axis: np.ndarray, cos_outer: float, lo: np.ndarray, hi: np.ndarray
) -> bool:
    """True when no point of the box lies inside the cone (apex, unit axis, half-angle whose
    cosine is cos_outer). The box is bounded by its sphere; the sphere misses the cone when
    its centre is farther than its radius from the cone's surface (the angle test of Eberly,
    "Intersection of a Sphere and a Cone", Geometric Tools), or wholly behind the apex."""
    centre = (lo + hi) / 2.0
    radius = float(np.linalg.norm(hi - lo)) / 2.0
    v = centre - apex
    dist = float(np.linalg.norm(v))
    if dist <= radius:
        return False  # the apex is inside the sphere
    if cos_outer <= 0.0:
        return float(np.dot(v, axis)) < -radius  # a cone of 90 degrees or more: a half-space
    angle_to_axis = np.arccos(np.clip(np.dot(v, axis) / dist, -1.0, 1.0))
    half_angle = np.arccos(np.clip(cos_outer, -1.0, 1.0))
    widening = np.arcsin(min(radius / dist, 1.0))  # the sphere's angular radius from the apex
    return bool(angle_to_axis > half_angle + widening)


def lamp_mask(lamps: list, reach: list[float], lo: np.ndarray, hi: np.ndarray) -> int:
    """Bit i set when lamp i can light some point of the box [lo, hi].

    reach[i]: metres beyond which lamp i lights nothing (its glTF range, or the farthest
    surface its baked shadow cube sees, since anything farther is behind that surface);
    infinity when unknown. A spot lamp lights only inside its outer cone.
    """
    mask = 0
    for i, lamp in enumerate(lamps):
        position = np.asarray(lamp.position, np.float64)
        if box_distance(position, lo, hi) > reach[i]:
            continue
        if lamp.type == "spot":
            axis = np.asarray(lamp.direction, np.float64)
            axis = axis / max(float(np.linalg.norm(axis)), 1e-12)
            if box_outside_cone(position, axis, float(np.cos(lamp.outer_cone)), lo, hi):
                continue
        mask |= 1 << i
    return mask

"""Mesh building blocks for build_cabin.py: boxes, lathes, tubes, prisms in one bmesh per object.

Each primitive can carry a per-face float ("plank_tone", "book_tint") that the materials read
through an Attribute node, so one material gives every board or book its own tone.
finish() bevels the sharp edges for real (bmesh bevel, not a modifier), writes the mesh, marks
sharp edges by angle and gives it Smart UV Project coordinates.
"""

from __future__ import annotations

import math

import bmesh
import bpy
from mathutils import Matrix, Vector

# The room layout the builders share (metres, Blender Z up, floor top at z = 0).
RW, RD, RH = 5.0, 4.0, 2.6  # interior width (x), depth (y), height (z)
SHELF_Y = 1.42  # bookshelf centre on the east wall, beside the door

_COLLECTION = ["Cabin"]


def set_collection(name: str) -> None:
    """The collection that finish() links new objects into."""
    _COLLECTION[0] = name


def ensure_collection(name: str) -> bpy.types.Collection:
    coll = bpy.data.collections.get(name)
    if coll is None:
        coll = bpy.data.collections.new(name)
        bpy.context.scene.collection.children.link(coll)
    return coll


# Box corner i has x = bit 0, y = bit 1, z = bit 2; faces wound outward.
_BOX_FACES = ((0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5))


class Geo:
    """Accumulates primitives into one bmesh, optionally tagging faces with a float attribute."""

    def __init__(self, attr: str | None = None) -> None:
        self.bm = bmesh.new()
        self.layer = self.bm.faces.layers.float.new(attr) if attr else None

    def _faces(self, verts: list, faces: list, tone: float) -> None:
        vs = [self.bm.verts.new(v) for v in verts]
        for f in faces:
            face = self.bm.faces.new([vs[i] for i in f])
            if self.layer is not None:
                face[self.layer] = tone

    def box(self, lo, hi, tone: float = 0.0, matrix: Matrix | None = None) -> None:
        pts = [
            Vector(
                (hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2])
            )
            for i in range(8)
        ]
        if matrix is not None:
            pts = [matrix @ p for p in pts]
        self._faces(pts, _BOX_FACES, tone)

    def quad(self, pts) -> None:
        self._faces([Vector(p) for p in pts], [(0, 1, 2, 3)], 0.0)

    def beam(self, p0, p1, width: float, thick: float, tone: float = 0.0) -> None:
        """A board from p0 to p1, its width in the vertical plane through both points."""
        p0, p1 = Vector(p0), Vector(p1)
        ax = (p1 - p0).normalized()
        n = ax.cross(Vector((0, 0, 1))).normalized()
        wd = n.cross(ax)
        m = Matrix((ax, wd, n)).transposed().to_4x4()
        m.translation = p0
        self.box((0, -width / 2, -thick / 2), ((p1 - p0).length, width / 2, thick / 2), tone, m)

    def cylinder(self, p0, p1, r: float, segs: int, tone: float = 0.0) -> None:
        tube(self, [p0, p1], [r, r], segs, tone)

    def lathe(self, profile, origin, segs: int, closed: bool = False, tone: float = 0.0) -> None:
        """Revolve (r, z) points about the vertical axis through origin; r = 0 makes a pole.

        Walk the profile counter-clockwise in the (r, z) plane (up the outside, down the
        inside) for outward normals.
        """
        ox, oy, oz = origin
        verts, rings = [], []
        for r, z in profile:
            if r < 1e-9:
                rings.append([len(verts)])
                verts.append((ox, oy, oz + z))
                continue
            rings.append(list(range(len(verts), len(verts) + segs)))
            for j in range(segs):
                a = 2 * math.pi * j / segs
                verts.append((ox + r * math.cos(a), oy + r * math.sin(a), oz + z))
        pairs = list(zip(rings, rings[1:], strict=False))
        if closed:
            pairs.append((rings[-1], rings[0]))
        faces = []
        for a, b in pairs:
            for j in range(segs):
                k = (j + 1) % segs
                if len(a) == 1:
                    faces.append((a[0], b[k], b[j]))
                elif len(b) == 1:
                    faces.append((a[j], a[k], b[0]))
                else:
                    faces.append((a[j], a[k], b[k], b[j]))
        self._faces(verts, faces, tone)

    def sphere(self, center, r: float, segs: int, rings: int) -> None:
        prof = [
            (r * math.sin(math.pi * i / rings), -r * math.cos(math.pi * i / rings))
            for i in range(rings + 1)
        ]
        prof[0], prof[-1] = (0.0, -r), (0.0, r)
        self.lathe(prof, center, segs)

    def prism(self, outline, axis: str, a0: float, a1: float, tone: float = 0.0) -> None:
        """Extrude a 2D outline along x (outline in y, z) or z (outline in x, y)."""
        n = len(outline)

        def p(u, v, a):
            return (a, u, v) if axis == "x" else (u, v, a)

        verts = [p(u, v, a0) for u, v in outline] + [p(u, v, a1) for u, v in outline]
        faces = [tuple(range(n)), tuple(range(2 * n - 1, n - 1, -1))]
        faces += [(i, (i + 1) % n, n + (i + 1) % n, n + i) for i in range(n)]
        self._faces(verts, faces, tone)

    def prism_yz(self, outline, x0: float, x1: float, tone: float = 0.0) -> None:
        self.prism(outline, "x", x0, x1, tone)

    def curtain(self, x0, x1, y, z0, z1, folds: int, depth: float) -> None:
        """A hanging curtain: a wavy cross-section (vertical folds) extruded down."""
        n = folds * 8
        front = [
            (x0 + (x1 - x0) * i / n, y - depth * 0.5 * (1 - math.cos(2 * math.pi * folds * i / n)))
            for i in range(n + 1)
        ]
        back = [(x, yy + 0.008) for x, yy in reversed(front)]
        self.prism(front + back, "z", z0, z1)

    def append(self, other: bmesh.types.BMesh, matrix: Matrix, tone: float = 0.0) -> None:
        verts = [matrix @ v.co for v in other.verts]
        self._faces(verts, [[v.index for v in f.verts] for f in other.faces], tone)


def tube(geo: Geo, pts, radii, sides: int, tone: float = 0.0) -> None:
    """Sweep a circle along a polyline (parallel-transported frame), capped at both ends."""
    pts = [Vector(p) for p in pts]
    tangents = []
    for i in range(len(pts)):
        a, b = pts[max(i - 1, 0)], pts[min(i + 1, len(pts) - 1)]
        tangents.append((b - a).normalized())
    ref = Vector((0, 0, 1)) if abs(tangents[0].z) < 0.9 else Vector((1, 0, 0))
    u = tangents[0].cross(ref).normalized()
    verts, faces = [], []
    for i, (p, t, r) in enumerate(zip(pts, tangents, radii, strict=True)):
        u = (u - t * u.dot(t)).normalized()
        v = t.cross(u)
        for j in range(sides):
            a = 2 * math.pi * j / sides
            verts.append(p + r * (math.cos(a) * u + math.sin(a) * v))
        if i:
            b0, b1 = (i - 1) * sides, i * sides
            faces += [
                (b0 + j, b0 + (j + 1) % sides, b1 + (j + 1) % sides, b1 + j) for j in range(sides)
            ]
    last = (len(pts) - 1) * sides
    faces += [tuple(range(sides - 1, -1, -1)), tuple(range(last, last + sides))]
    geo._faces(verts, faces, tone)


def pillow(geo: Geo, center, size, tilt: float = 0.0) -> None:
    """A cube, subdivided and pinched toward a piped seam round its middle."""
    tmp = bmesh.new()
    bmesh.ops.create_cube(tmp, size=2.0)
    bmesh.ops.subdivide_edges(tmp, edges=tmp.edges[:], cuts=8, use_grid_fill=True)
    for v in tmp.verts:
        x, y, z = v.co
        f = 0.12 + 0.88 * math.sqrt(max(0.0, (1 - x**4) * (1 - y**4)))
        v.co = Vector((x * (1 + 0.04 * (1 - z * z)), y * (1 + 0.04 * (1 - z * z)), z * f))
    tmp.verts.index_update()
    m = (
        Matrix.Translation(center)
        @ Matrix.Rotation(tilt, 4, "X")
        @ Matrix.Diagonal((size[0] / 2, size[1] / 2, size[2] / 2, 1))
    )
    geo.append(tmp, m)
    tmp.free()


_PROFILES = {
    "kettle": [
        (0, 0),
        (0.07, 0),
        (0.085, 0.01),
        (0.095, 0.04),
        (0.094, 0.08),
        (0.085, 0.11),
        (0.065, 0.135),
        (0.045, 0.148),
        (0.045, 0.16),
        (0.03, 0.165),
        (0, 0.167),
    ],
    "vase": [
        (0, 0),
        (0.048, 0),
        (0.056, 0.008),
        (0.072, 0.05),
        (0.076, 0.1),
        (0.064, 0.16),
        (0.042, 0.205),
        (0.032, 0.235),
        (0.038, 0.262),
        (0.036, 0.266),
        (0.03, 0.262),
        (0.026, 0.235),
        (0.034, 0.205),
        (0.056, 0.16),
        (0.068, 0.1),
        (0.064, 0.05),
        (0.048, 0.02),
        (0, 0.015),
    ],
    "bowl": [
        (0, 0),
        (0.03, 0),
        (0.034, 0.004),
        (0.06, 0.025),
        (0.075, 0.05),
        (0.072, 0.054),
        (0.068, 0.05),
        (0.055, 0.03),
        (0.03, 0.014),
        (0, 0.012),
    ],
    "lamp_base": [
        (0, 0),
        (0.07, 0),
        (0.072, 0.01),
        (0.085, 0.06),
        (0.08, 0.11),
        (0.05, 0.15),
        (0.02, 0.17),
        (0.015, 0.175),
        (0, 0.175),
    ],
    "pendant": [
        (0.2, 0),
        (0.19, 0.03),
        (0.15, 0.1),
        (0.07, 0.17),
        (0.03, 0.2),
        (0.012, 0.2),
        (0.012, 0.19),
        (0.028, 0.185),
        (0.065, 0.158),
        (0.14, 0.095),
        (0.18, 0.028),
        (0.192, 0.0),
    ],
}


def lathe_profile(name: str) -> list[tuple[float, float]]:
    return list(_PROFILES[name])


def finish(
    geo: Geo,
    name: str,
    material: bpy.types.Material,
    bevel: tuple[float, int] | None = None,
    matrix: Matrix | None = None,
    smooth: float = math.radians(35.0),
    recalc: bool = True,
    coll: str | None = None,
) -> bpy.types.Object:
    """Bevel, write the mesh, shade by angle, UV-unwrap and link the object."""
    bm = geo.bm
    if recalc:
        bmesh.ops.recalc_face_normals(bm, faces=bm.faces[:])
    if bevel:
        edges = [e for e in bm.edges if e.is_manifold and e.calc_face_angle(0.0) > math.radians(30)]
        verts = list({v for e in edges for v in e.verts})
        bmesh.ops.bevel(
            bm,
            geom=edges + verts,
            offset=bevel[0],
            offset_type="OFFSET",
            segments=bevel[1],
            profile=0.5,
            affect="EDGES",
            clamp_overlap=True,
        )
    me = bpy.data.meshes.new(name)
    bm.to_mesh(me)
    bm.free()
    for p in me.polygons:
        p.use_smooth = True
    me.set_sharp_from_angle(angle=smooth)
    me.materials.append(material)
    ob = bpy.data.objects.new(name, me)
    if matrix is not None:
        ob.matrix_world = matrix
    ensure_collection(coll or _COLLECTION[0]).objects.link(ob)
    smart_uv(ob)
    return ob


def smart_uv(ob: bpy.types.Object, island_margin: float = 0.004) -> None:
    """Smart UV Project of one object (the contract asks for a UV map on every mesh)."""
    view_layer = bpy.context.view_layer
    for o in view_layer.objects.selected:
        o.select_set(False)
    view_layer.objects.active = ob
    ob.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.uv.smart_project(angle_limit=math.radians(66.0), island_margin=island_margin)
    bpy.ops.object.mode_set(mode="OBJECT")
    ob.select_set(False)

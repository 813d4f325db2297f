"""Geometry before the bake, inside Blender: real meshes, cleaned, with a UV map to bake through.

1. Every render-visible geometry object becomes a mesh of its own with its modifiers applied
   (curves and text too), so that what is baked is exactly what is exported.
2. Each mesh goes through mesh_cleanup.py (pymeshlab) and comes back as triangles; its UVs,
   corner normals and custom attributes follow each corner, so shading, the author's UVs and
   what Attribute nodes read survive the cleanup.
3. Per material (all its users bake into one image): each mesh's triangles of it keep their
   UVs if uv_layout.py finds them in 0-1, not degenerate and not overlapping, else get a
   fresh xatlas layout; the layouts of several meshes are then packed side by side, each moved
   and scaled as a whole. The result goes into the UV map BAKE_UV; the map the shaders read
   stays as it was.
"""

from __future__ import annotations

from dataclasses import dataclass

import bpy
import numpy as np
from job import JobError, detail, report
from mesh_cleanup import clean_mesh, triangle_areas
from uv_layout import ChartError, check_uvs, density_layout, new_layout, pack_layouts

GEOMETRY = {"MESH", "CURVE", "SURFACE", "FONT", "META"}
BAKE_UV = "seacabin_bake"
LIGHTMAP_UV = "seacabin_lightmap"  # exported second: glTF TEXCOORD_1
# Attribute types carried through the cleanup: foreach key, width, numpy type.
_ACCESS = {
    "FLOAT": ("value", 1, np.float32),
    "INT": ("value", 1, np.int32),
    "INT8": ("value", 1, np.int8),
    "BOOLEAN": ("value", 1, bool),
    "FLOAT2": ("vector", 2, np.float32),
    "FLOAT_VECTOR": ("vector", 3, np.float32),
    "FLOAT_COLOR": ("color", 4, np.float32),
    "BYTE_COLOR": ("color", 4, np.float32),
}
# Rebuilt from the arrays themselves (geometry, materials, shading) or meaningless afterwards.
_BUILTIN = {"position", "material_index", "sharp_face", "sharp_edge", "custom_normal"}


@dataclass
class MeshArrays:
    positions: np.ndarray  # (v, 3) object space
    triangles: np.ndarray  # (t, 3) vertex indices
    material: np.ndarray  # (t,) material slot
    normals: np.ndarray  # (t, 3, 3) corner normals
    uvs: dict[str, np.ndarray]  # name -> (t, 3, 2)
    render_uv: str | None  # the map that texture nodes read by default
    face_attrs: dict[str, tuple[str, np.ndarray]]  # name -> (type, (t, w)), per triangle
    corner_attrs: dict[str, tuple[str, np.ndarray]]  # name -> (type, (t, 3, w)); points too


def _get(collection, attr: str, count: int, width: int, dtype) -> np.ndarray:
    out = np.empty(count * width, dtype)
    collection.foreach_get(attr, out)
    return out.reshape(count, width) if width > 1 else out


def _attributes(mesh, tri_verts, tri_loops, tri_poly):
    """Custom attributes (Attribute nodes read them: plank tones, tints) per triangle/corner."""
    faces, corners = {}, {}
    skip = _BUILTIN | {layer.name for layer in mesh.uv_layers}
    for a in mesh.attributes:
        if a.name.startswith(".") or a.name in skip:
            continue
        if a.data_type not in _ACCESS or a.domain not in ("POINT", "FACE", "CORNER"):
            report(f"{mesh.name}: attribute '{a.name}' ({a.domain} {a.data_type}) dropped")
            continue
        key, width, dtype = _ACCESS[a.data_type]
        values = _get(a.data, key, len(a.data), width, dtype).reshape(len(a.data), width)
        if a.domain == "FACE":
            faces[a.name] = (a.data_type, values[tri_poly])
        else:
            corners[a.name] = (a.data_type, values[tri_verts if a.domain == "POINT" else tri_loops])
    return faces, corners


def read_mesh(mesh) -> MeshArrays:
    mesh.calc_loop_triangles()
    tris = mesh.loop_triangles
    n = len(tris)
    loops = _get(tris, "loops", n, 3, np.int64)
    tri_verts = _get(tris, "vertices", n, 3, np.int64)
    faces, corners = _attributes(
        mesh, tri_verts, loops, _get(tris, "polygon_index", n, 1, np.int64)
    )
    corner_normals = _get(mesh.corner_normals, "vector", len(mesh.loops), 3, np.float64)
    uvs = {
        layer.name: _get(layer.data, "uv", len(mesh.loops), 2, np.float64)[loops]
        for layer in mesh.uv_layers
    }
    render = next((layer.name for layer in mesh.uv_layers if layer.active_render), None)
    return MeshArrays(
        positions=_get(mesh.vertices, "co", len(mesh.vertices), 3, np.float64),
        triangles=tri_verts,
        material=_get(tris, "material_index", n, 1, np.int64),
        normals=corner_normals[loops],
        uvs=uvs,
        render_uv=render,
        face_attrs=faces,
        corner_attrs=corners,
    )


def write_mesh(name: str, data: MeshArrays, materials) -> bpy.types.Mesh:
    """A triangle mesh from arrays; corner normals become custom normals (exact shading)."""
    mesh = bpy.data.meshes.new(name)
    t = len(data.triangles)
    mesh.vertices.add(len(data.positions))
    mesh.vertices.foreach_set("co", data.positions.astype(np.float32).ravel())
    mesh.loops.add(3 * t)
    mesh.loops.foreach_set("vertex_index", data.triangles.astype(np.int32).ravel())
    mesh.polygons.add(t)
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * t, 3, dtype=np.int32))
    mesh.polygons.foreach_set("material_index", data.material.astype(np.int32))
    mesh.polygons.foreach_set("use_smooth", np.ones(t, bool))
    mesh.update(calc_edges=True)
    for m in materials:
        mesh.materials.append(m)
    for uv_name, uv in data.uvs.items():
        layer = mesh.uv_layers.new(name=uv_name, do_init=False)
        layer.data.foreach_set("uv", uv.astype(np.float32).ravel())
    if data.render_uv is not None and data.render_uv in mesh.uv_layers:
        mesh.uv_layers[data.render_uv].active_render = True
    for domain, attrs in (("FACE", data.face_attrs), ("CORNER", data.corner_attrs)):
        for attr_name, (kind, values) in attrs.items():
            attr = mesh.attributes.new(attr_name, kind, domain)
            attr.data.foreach_set(_ACCESS[kind][0], values.ravel())
    mesh.normals_split_custom_set(data.normals.reshape(-1, 3))
    return mesh


def realize(scene) -> list[bpy.types.Object]:
    """Render-visible geometry as single-user meshes with modifiers applied; others removed."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    objects = []
    for obj in sorted((o for o in scene.objects if o.type in GEOMETRY), key=lambda o: o.name):
        if obj.hide_render:
            report(f"{obj.name}: hidden from render, not exported")
            bpy.data.objects.remove(obj)
            continue
        mesh = bpy.data.meshes.new_from_object(
            obj.evaluated_get(depsgraph), preserve_all_data_layers=True, depsgraph=depsgraph
        )
        slots = [slot.material for slot in obj.material_slots]
        mesh.materials.clear()
        for m in slots:
            mesh.materials.append(m)
        if obj.type != "MESH":
            name, world = obj.name, obj.matrix_world.copy()
            collections = list(obj.users_collection)
            bpy.data.objects.remove(obj)
            obj = bpy.data.objects.new(name, mesh)
            for c in collections:
                c.objects.link(obj)
            obj.matrix_world = world
        else:
            obj.modifiers.clear()
            obj.shape_key_clear()
            obj.data = mesh
        for slot in obj.material_slots:
            slot.link = "DATA"
        objects.append(obj)
    return objects


def clean(objects, merge_distance: float) -> dict[str, dict]:
    """Clean each mesh with pymeshlab; return the per-mesh log."""
    log, changed = {}, 0
    for obj in objects:
        data = read_mesh(obj.data)
        c = clean_mesh(data.positions, data.triangles, merge_distance)
        sign = np.where(c.flipped, -1.0, 1.0)[:, None, None]
        cleaned = MeshArrays(
            positions=c.positions,
            triangles=c.triangles,
            material=data.material[c.source],
            normals=data.normals[c.source[:, None], c.corners] * sign,
            uvs={k: v[c.source[:, None], c.corners] for k, v in data.uvs.items()},
            render_uv=data.render_uv,
            face_attrs={k: (t, v[c.source]) for k, (t, v) in data.face_attrs.items()},
            corner_attrs={
                k: (t, v[c.source[:, None], c.corners]) for k, (t, v) in data.corner_attrs.items()
            },
        )
        old = obj.data
        obj.data = write_mesh(old.name, cleaned, list(old.materials))
        bpy.data.meshes.remove(old)
        r = c.report
        log[obj.name] = r.as_dict()
        changed += r.changed
        if r.changed:
            detail(
                f"{obj.name}: cleanup merged {r.merged_vertices} vertices, removed "
                f"{r.duplicate_triangles} duplicate, {r.degenerate_triangles} degenerate "
                f"triangles and {r.interior_triangles} interior-wall triangles, flipped "
                f"{r.flipped_triangles}; area {r.area_before:.4g} m², "
                f"kept {r.area_kept:.4g} -> {r.area_after:.4g} m²"
            )
    report(f"cleanup: {len(objects)} meshes, {changed} changed (each one's report: -v)")
    return log


def _world_positions(obj, positions: np.ndarray) -> np.ndarray:
    m = np.array(obj.matrix_world)
    return positions @ m[:3, :3].T + m[:3, 3]


def _apart(layouts) -> bool:
    """Whether the layouts' UV bounding boxes are pairwise disjoint (then they cannot overlap)."""
    lo = np.array([uv.reshape(-1, 2).min(axis=0) for uv in layouts])
    hi = np.array([uv.reshape(-1, 2).max(axis=0) for uv in layouts])
    inter = np.minimum(hi[:, None], hi[None]) - np.maximum(lo[:, None], lo[None])
    touching = (inter > 0).all(axis=2)
    np.fill_diagonal(touching, False)
    return not touching.any()


def lay_out(objects, resolution: int, padding: int) -> dict[str, dict]:
    """Give every mesh the UV map BAKE_UV; return per mesh, per material, what was done.

    Per material: each user's triangles keep their UVs if check_uvs passes them, else get a
    fresh xatlas layout; several users' layouts that overlap one another are then packed side
    by side, each moved and scaled as a whole, to one texel density (pack_layouts). Users whose
    layouts already lie in disjoint boxes (an authored shared atlas) are left as they are.
    """
    arrays = {o.name: read_mesh(o.data) for o in objects}
    bake_uv = {name: np.zeros((len(a.triangles), 3, 2)) for name, a in arrays.items()}
    users: dict[str, list[tuple[bpy.types.Object, np.ndarray]]] = {}
    for obj in objects:
        a = arrays[obj.name]
        for slot, mat in enumerate(obj.data.materials):
            tris = np.flatnonzero(a.material == slot)
            if mat is not None and len(tris):
                users.setdefault(mat.name, []).append((obj, tris))
    log: dict[str, dict] = {o.name: {} for o in objects}
    for mat_name in sorted(users):
        layouts, areas = [], []
        for obj, tris in users[mat_name]:
            a = arrays[obj.name]
            world = _world_positions(obj, a.positions)
            area = triangle_areas(world, a.triangles[tris])
            uv = a.uvs[a.render_uv][tris] if a.render_uv else None
            check = check_uvs(uv, resolution, areas=area)
            if check.ok:
                entry = {"uv": "kept"}
            else:
                used, local = np.unique(a.triangles[tris], return_inverse=True)
                uv = new_layout([(world[used], local.reshape(-1, 3))], resolution, padding)[0]
                entry = {"uv": "new layout", "reason": check.reason()}
                detail(f"{obj.name}: new UV layout for '{mat_name}' ({check.reason()})")
            log[obj.name][mat_name] = entry
            layouts.append(uv)
            areas.append(float(area.sum()))
        if len(layouts) > 1 and not _apart(layouts):
            layouts = pack_layouts(layouts, areas, resolution, padding)
            for obj, _tris in users[mat_name]:
                log[obj.name][mat_name]["packed"] = f"with {len(layouts) - 1} other meshes"
        for (obj, tris), uv in zip(users[mat_name], layouts, strict=True):
            bake_uv[obj.name][tris] = uv
    for obj in objects:
        _set_uv(obj, BAKE_UV, bake_uv[obj.name])
    return log


def _set_uv(obj, name: str, corner_uv: np.ndarray) -> None:
    layer = obj.data.uv_layers.new(name=name, do_init=False)
    # read_mesh's triangles are the mesh's loops in order (write_mesh made them so).
    tris = obj.data.loop_triangles
    loops = _get(tris, "loops", len(tris), 3, np.int64)
    flat = np.zeros((len(obj.data.loops), 2), np.float32)
    flat[loops.ravel()] = corner_uv.reshape(-1, 2)
    layer.data.foreach_set("uv", flat.ravel())


def lay_out_lightmap(objects, texels_per_metre: float, padding: int, blend: str) -> dict:
    """Give every mesh the UV map LIGHTMAP_UV: one xatlas atlas for the whole scene at one
    texel density (world metres), charts `padding` texels apart. Returns the atlas side."""
    meshes = []
    for obj in objects:
        a = read_mesh(obj.data)
        used, local = np.unique(a.triangles, return_inverse=True)
        meshes.append((_world_positions(obj, a.positions)[used], local.reshape(-1, 3)))
    try:
        layouts, side = density_layout(meshes, texels_per_metre, padding)
    except ChartError as exc:
        raise JobError(blend, f"mesh '{objects[exc.index].name}': lightmap UVs: {exc}") from None
    for obj, uv in zip(objects, layouts, strict=True):
        _set_uv(obj, LIGHTMAP_UV, uv)
    report(f"lightmap atlas: {side}² texels at {texels_per_metre:g} texels/m")
    return {"size": side, "texels_per_metre": texels_per_metre, "padding": padding}


def keep_only_bake_uv(objects) -> None:
    """The exported meshes carry the UV map the textures were baked through (TEXCOORD_0) and,
    where there is one, the lightmap's (TEXCOORD_1)."""
    keep = (BAKE_UV, LIGHTMAP_UV)
    for obj in objects:
        layers = obj.data.uv_layers
        for layer in [layer for layer in layers if layer.name not in keep]:
            layers.remove(layer)
        layers[BAKE_UV].name = "UVMap"
        layers["UVMap"].active = True
        layers["UVMap"].active_render = True

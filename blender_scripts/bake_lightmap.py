"""Child job: Cycles-bake the scene's lightmap through its glTF's TEXCOORD_1.

The .blend gives the lights (its sun lamp and lamps, with their radii) and the world, rebuilt
as the physical sky of step `sky` without its disc; its geometry is replaced by the baked glTF
(the triangles, baked materials and emission the runtime draws, so what the lightmap holds is
exactly what falls on what the viewer shows), plus the render-only sea plane.

Light counted once: the runtime computes the direct light of the sun and the lamps itself, so
the lightmap holds the rest of the diffuse light. Two DIFFUSE bakes, light only (no COLOR):
  1. INDIRECT in the full scene: every light path with at least one bounce (sun, sky, lamps and
     emissive surfaces bounced off walls, floor, furniture, sea);
  2. DIRECT with the sun lamp and the lamps hidden: the sky and emissive surfaces seen directly.
Their sum is what a white Lambertian surface reflects, E / pi (Cycles' diffuse light passes are
radiance over albedo), the same unit as the probes' SH9 irradiance. Written as a float32 (h, w,
3) .npy per pass, rows bottom first (Blender's pixel order).

Part of the atlas: with "part": [k, n] the child bakes only the k-th of n groups of meshes
(dealt out by their area in the atlas, so the groups cost about the same), the whole scene still
lighting and shadowing them; the n parts' charts are disjoint and nothing is baked outside them
(no bake margin: the parent fills the gaps), so their sum covers the whole atlas. A child joins
the meshes it bakes into one object first (`_joined`); a part's object is then not the whole
atlas's, and Cycles draws other random paths for its texels than one child does: the same
estimate with other noise (bench/bench_dask.py compares the two).

Job: {"blend", "gltf", "size", "samples", "seed", "threads", "sun", "sky_defaults", "sea",
"world_map", "paths" (bake/steps/sky.py LightPaths), "part": [k, n], "out": {"indirect",
"direct"}}.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bpy  # noqa: E402
import numpy as np  # noqa: E402
from job import CyclesPasses, JobError, main, open_blend, report  # noqa: E402
from render_environment import add_sea, build_world, resolve_sky  # noqa: E402

UV_NAME = "seacabin_lightmap"
IMAGE = "seacabin_lightmap"


def _replace_geometry(scene, gltf: str) -> list:
    """The .blend's lights stay; its geometry gives way to the baked glTF's meshes."""
    for ob in list(scene.objects):
        if ob.type != "LIGHT":
            bpy.data.objects.remove(ob, do_unlink=True)
    before = set(bpy.data.objects)
    bpy.ops.import_scene.gltf(filepath=gltf, import_shading="NORMALS")
    meshes = []
    for ob in set(bpy.data.objects) - before:
        if ob.type != "MESH":
            bpy.data.objects.remove(ob, do_unlink=True)  # its lamps and cameras: the .blend's stay
        elif len(ob.data.uv_layers) >= 2:
            ob.data.uv_layers[1].name = UV_NAME
            meshes.append(ob)
    if not meshes:
        raise JobError(gltf, "no mesh has a second UV set (TEXCOORD_1) to bake a lightmap into")
    return sorted(meshes, key=lambda o: o.name)


def _atlas_area(ob) -> float:
    """The mesh's area in the lightmap atlas (UV units)."""
    mesh = ob.data
    mesh.calc_loop_triangles()
    loops = np.empty(len(mesh.loop_triangles) * 3, np.int64)
    mesh.loop_triangles.foreach_get("loops", loops)
    uv = np.empty(len(mesh.loops) * 2, np.float64)
    mesh.uv_layers[UV_NAME].data.foreach_get("uv", uv)
    a, b, c = (uv.reshape(-1, 2)[loops].reshape(-1, 3, 2)[:, i] for i in range(3))
    return float(0.5 * np.abs(np.cross(b - a, c - a)).sum())


def _part(meshes: list, part: int, parts: int) -> list:
    """The meshes of group `part` of `parts`: largest first, each to the lightest group."""
    areas = {ob.name: _atlas_area(ob) for ob in meshes}
    load, mine = [0.0] * parts, []
    for ob in sorted(meshes, key=lambda o: (-areas[o.name], o.name)):
        k = min(range(parts), key=lambda i: (load[i], i))
        load[k] += areas[ob.name]
        if k == part:
            mine.append(ob)
    return sorted(mine, key=lambda o: o.name)


def _joined(meshes: list) -> list:
    """The meshes to bake, as one object. Blender bakes selected objects one at a time and
    Cycles syncs the whole scene for each: the cabin's 54 objects cost about 50 s a pass that
    way, whatever the sample count. Their charts share one atlas and the join keeps UV maps by
    name, so the one object bakes the same texels in one call (the material bakes' proxy,
    bake_proxy.py, does the same for their passes)."""
    if len(meshes) <= 1:
        return meshes
    bpy.ops.object.select_all(action="DESELECT")
    for ob in meshes:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = meshes[0]
    bpy.ops.object.join()
    return [meshes[0]]


def _target_image(meshes, size: int):
    image = bpy.data.images.new(IMAGE, size, size, float_buffer=True, alpha=False)
    image.colorspace_settings.name = "Non-Color"
    for mat in {m for ob in meshes for m in ob.data.materials if m is not None}:
        mat.use_nodes = True
        node = mat.node_tree.nodes.new("ShaderNodeTexImage")
        node.image = image
        mat.node_tree.nodes.active = node  # Cycles bakes into the active image node
    return image


def _configure(scene, job: dict) -> None:
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device, c.samples, c.use_adaptive_sampling = "CPU", int(job["samples"]), False
    c.seed, c.use_animated_seed, c.use_denoising = int(job["seed"]), False, False
    paths = job["paths"]  # the probes' and the fidelity reference's (bake/steps/sky.py)
    c.sample_clamp_direct, c.sample_clamp_indirect = 0.0, float(paths["clamp_indirect"])
    c.max_bounces, c.diffuse_bounces = paths["max_bounces"], paths["diffuse_bounces"]
    c.glossy_bounces = paths["glossy_bounces"]
    c.transmission_bounces = paths["transmission_bounces"]
    c.transparent_max_bounces = paths["transparent_bounces"]
    if job.get("threads"):
        scene.render.threads_mode, scene.render.threads = "FIXED", int(job["threads"])
    bake = scene.render.bake
    # No margin: one part's would spill into the charts of another; the parent grows the same
    # EXTEND margin over the summed parts and fills the rest (bake/steps/lightmap.py).
    bake.margin = 0
    bake.target = "IMAGE_TEXTURES"


def _bake(scene, meshes, image, pass_filter: set[str], path: str) -> None:
    w, h = image.size
    if not meshes:  # a part with no mesh (more parts than meshes): nothing of the atlas
        np.save(path, np.zeros((h, w, 3), np.float32))
        return
    bpy.ops.object.select_all(action="DESELECT")
    for ob in meshes:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = meshes[0]
    bpy.ops.object.bake(type="DIFFUSE", pass_filter=pass_filter, uv_layer=UV_NAME, use_clear=True)
    pixels = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(pixels)
    np.save(path, pixels.reshape(h, w, 4)[:, :, :3])


def run(job: dict) -> dict:
    scene = open_blend(job["blend"])
    settings = resolve_sky(scene, job)
    scene.world = build_world(settings, job["sun"], False, int(job["world_map"]))
    meshes = _replace_geometry(scene, job["gltf"])
    if job["sea"] is not None:
        add_sea(scene.collection, job["sea"], (0.0, 0.0))
    _configure(scene, job)
    image = _target_image(meshes, int(job["size"]))
    part, parts = (int(v) for v in job.get("part", (0, 1)))
    baked = _part(meshes, part, parts) if parts > 1 else meshes
    names, count = [ob.name for ob in meshes], len(baked)
    baked = _joined(baked)
    lights = [ob for ob in scene.objects if ob.type == "LIGHT"]
    # The passes are independent: the parent may ask for one per child, to run them side by side.
    passes = CyclesPasses(len(job["out"]))
    if "indirect" in job["out"]:
        _bake(scene, baked, image, {"INDIRECT"}, job["out"]["indirect"])
        passes.finished()
        report(f"lightmap: indirect pass over {count} meshes, {image.size[0]}² texels")
    if "direct" in job["out"]:
        for ob in lights:  # the runtime's own direct light: not in the direct pass
            ob.hide_render = True
        # The DIRECT pass keeps the light of the first hit alone, which a path of no bounce
        # gives whole: next-event estimation plus the BSDF-sampled ray to the emitter or sky
        # it reaches (MIS), both before any bounce. The bounces after it were traced and
        # thrown away: 60% of the cabin's lightmap time (tests/bake/test_lightmap_light_once.py
        # holds the pass to the sky's integral).
        scene.cycles.max_bounces = 0
        _bake(scene, baked, image, {"DIRECT"}, job["out"]["direct"])
        passes.finished()
        report(f"lightmap: direct sky and emission pass ({len(lights)} lights hidden)")
    return {"meshes": names, "lights_hidden": [ob.name for ob in lights]}


if __name__ == "__main__":
    main(run)

"""Child job: validate the .blend, prepare its meshes, bake its materials, export glTF 2.0.

Job: {"blend", "out_dir", "maps_dir", "resolution", "samples", "ao_samples", "ao_distance",
"padding", "merge_distance", "threads"}. Writes out_dir/scene.gltf + scene.bin (geometry with the
UV map the maps were baked through as TEXCOORD_0, MikkTSpace tangents for it, and the lightmap
atlas as TEXCOORD_1), and one .npz of
baked planes per material into maps_dir; the parent turns those into textures and points the
glTF materials at them (bake/steps/scene.py).

Lights are exported in the units KHR_lights_punctual specifies (the exporter's SPEC mode, also
its importer's default): the sun's intensity is its illuminance, E W/m² x 683 lm/W in lux, a
point or spot lamp's its luminous intensity P/(4π) x 683 in candela. Any glTF tool, and
Blender's importer as it comes, reads back the source's watts and W/m²; the runtime divides by
683 once on reading (runtime/gltf_model.py LUMENS_PER_WATT).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bpy  # noqa: E402
from bake_materials import PASSES, bake_materials, save_maps  # noqa: E402
from contract import use_render_levels  # noqa: E402
from job import CyclesPasses, JobError, main, open_blend, report  # noqa: E402
from markers import read_markers  # noqa: E402
from prepare_meshes import (  # noqa: E402
    GEOMETRY,
    clean,
    keep_only_bake_uv,
    lay_out,
    lay_out_lightmap,
    realize,
)


def validate(scene, blend: str) -> None:
    """Bad input that Blender would export silently: meshes without faces, missing images."""
    geometry = [o for o in scene.objects if o.type in GEOMETRY and not o.hide_render]
    if not geometry:
        raise JobError(blend, "the scene has no render-visible mesh")
    for obj in sorted(scene.objects, key=lambda o: o.name):
        if obj.type == "MESH" and len(obj.data.polygons) == 0:
            raise JobError(blend, f"mesh '{obj.name}' has no faces")
    for image in sorted(bpy.data.images, key=lambda i: i.name):
        if image.source == "FILE" and not image.packed_file and image.users:
            path = Path(bpy.path.abspath(image.filepath))
            if not path.is_file():
                problem = f"image '{image.name}' used by {Path(blend).name} does not exist"
                raise JobError(path, problem)


def plain_materials(objects) -> None:
    """After the bake the exporter needs only each material's name and sidedness: the parent
    writes the textures. A bare Principled BSDF keeps the exporter from writing images."""
    mats = {m for o in objects for m in o.data.materials if m is not None}
    for mat in sorted(mats, key=lambda m: m.name):
        tree = mat.node_tree
        if tree is None:
            continue
        tree.nodes.clear()
        out = tree.nodes.new("ShaderNodeOutputMaterial")
        bsdf = tree.nodes.new("ShaderNodeBsdfPrincipled")
        tree.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])


def run(job: dict) -> dict:
    blend = job["blend"]
    t0 = time.perf_counter()
    scene = open_blend(blend)
    validate(scene, blend)
    use_render_levels(scene)  # bake and export what a render shows, not the viewport
    read_markers(scene, blend)  # the markers step reads them; here only their errors count
    objects = realize(scene)
    cleanup = clean(objects, float(job["merge_distance"]))
    t1 = time.perf_counter()
    uv = lay_out(objects, int(job["resolution"]), int(job["padding"]))
    lightmap = None
    if job.get("lightmap_texels_per_metre"):
        lightmap = lay_out_lightmap(
            objects, float(job["lightmap_texels_per_metre"]), int(job["lightmap_padding"]), blend
        )
    t2 = time.perf_counter()
    passes = CyclesPasses(len(PASSES) + 1)  # the material bakes, then the glTF export
    maps = bake_materials(scene, objects, job, passes.finished)
    files = save_maps(maps, Path(job["maps_dir"]))
    t3 = time.perf_counter()
    plain_materials(objects)
    keep_only_bake_uv(objects)
    out = Path(job["out_dir"])
    out.mkdir(parents=True, exist_ok=True)
    bpy.ops.export_scene.gltf(
        filepath=str(out / "scene.gltf"),
        export_format="GLTF_SEPARATE",
        export_extras=True,
        export_lights=True,
        export_cameras=True,
        export_tangents=True,
        export_yup=True,
        export_apply=True,
        export_import_convert_lighting_mode="SPEC",
    )
    passes.finished()
    t4 = time.perf_counter()
    report(
        f"{len(objects)} meshes: open + cleanup {t1 - t0:.1f} s, UVs {t2 - t1:.1f} s, "
        f"bake {t3 - t2:.1f} s, glTF export {t4 - t3:.1f} s"
    )
    meshes = {o.name: {"cleanup": cleanup[o.name], "uv": uv[o.name]} for o in objects}
    return {"meshes": meshes, "maps": files, "lightmap_atlas": lightmap}


if __name__ == "__main__":
    main(run)

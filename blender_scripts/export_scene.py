"""Child job: validate the .blend, prepare its meshes, save them for the material bakes, export
glTF 2.0.

Job: {"blend", "out_dir", "prepared", "resolution", "padding", "merge_distance",
"lightmap_texels_per_metre", "lightmap_padding"}. Writes out_dir/scene.gltf + scene.bin
(geometry with the UV map the maps are baked through as TEXCOORD_0, MikkTSpace tangents for
it, and the lightmap atlas as TEXCOORD_1), and `prepared`: the .blend with the cleaned meshes,
their bake UVs and their own materials, from which blender_scripts/bake_scene_maps.py bakes the
material maps (one child per pass, or all passes in one; bake/steps/scene.py decides). The
parent turns those maps into textures and points the glTF materials at them.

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
from contract import use_render_levels  # noqa: E402
from job import JobError, main, open_blend, progress, report  # noqa: E402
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
    # The bakes open this copy: cleaned meshes, both UV maps, the materials as the .blend has
    # them, and the images they read packed inside, since the copy may go to another machine.
    bpy.ops.file.pack_all()
    bpy.ops.wm.save_as_mainfile(filepath=job["prepared"], copy=True)
    progress(0.5)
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
    t4 = time.perf_counter()
    report(
        f"{len(objects)} meshes: open + cleanup {t1 - t0:.1f} s, UVs {t2 - t1:.1f} s, "
        f"saved for the bakes {t3 - t2:.1f} s, glTF export {t4 - t3:.1f} s"
    )
    meshes = {o.name: {"cleanup": cleanup[o.name], "uv": uv[o.name]} for o in objects}
    return {"meshes": meshes, "objects": [o.name for o in objects], "lightmap_atlas": lightmap}


if __name__ == "__main__":
    main(run)

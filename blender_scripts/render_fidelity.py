"""Child job: Cycles reference frames of the .blend from the baked camera presets.

The ground truth `make fidelity` compares the viewer with (bake/fidelity.py). The .blend itself
renders: its materials, lamps and sun lamp, under the same physical sky world as step `sky`
(settings from the .blend world, the disc shown to camera rays only, as the viewer's skybox
draws it) and the same flat sea plane at the sea marker, added for this render only.

Each camera arrives in Blender axes (the parent converts from glTF): position, forward, up and
the vertical field of view the viewer uses, so both renders frame the same view. Two files per
camera: `exr`, linear scene-referred radiance, and `png`, the same pixels through Blender's own
"Khronos PBR Neutral" view transform at the job's exposure (an independent path to the display
values the viewer's post pass computes).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bpy  # noqa: E402
from job import CyclesPasses, JobError, main, open_blend, report  # noqa: E402
from mathutils import Matrix, Vector  # noqa: E402 - importable only once bpy is loaded
from render_environment import add_sea, build_world, configure_cycles, resolve_sky  # noqa: E402

VIEW_TRANSFORM = "Khronos PBR Neutral"


def add_camera(scene, cam: dict):
    data = bpy.data.cameras.new(f"seacabin_fidelity_{cam['name']}")
    data.sensor_fit = "VERTICAL"  # angle_y is then exactly the viewer's vertical FOV
    data.angle_y = cam["yfov"]
    data.clip_start, data.clip_end = cam["near"], 1.0e5  # the sea plane reaches 20 km
    ob = bpy.data.objects.new(data.name, data)
    back = -Vector(cam["forward"]).normalized()  # a camera looks along its -Z
    right = Vector(cam["up"]).cross(back).normalized()
    up = back.cross(right)
    rot = Matrix((right, up, back)).transposed()
    ob.matrix_world = Matrix.Translation(Vector(cam["position"])) @ rot.to_4x4()
    scene.collection.objects.link(ob)
    return ob


def save_display(scene, path: str, exposure: float) -> None:
    """The last render through the view transform, as an 8-bit sRGB PNG."""
    vs = scene.view_settings
    vs.view_transform, vs.look, vs.exposure, vs.gamma = VIEW_TRANSFORM, "None", exposure, 1.0
    fmt = scene.render.image_settings
    fmt.file_format, fmt.color_mode, fmt.color_depth = "PNG", "RGB", "8"
    bpy.data.images["Render Result"].save_render(path, scene=scene)
    vs.view_transform, vs.exposure = "Standard", 0.0
    fmt.file_format, fmt.color_mode, fmt.color_depth = "OPEN_EXR", "RGB", "32"


def run(job: dict) -> dict:
    scene = open_blend(job["blend"])
    try:  # the transforms come from the OpenColorIO config: a dynamic enum, so try it
        scene.view_settings.view_transform = VIEW_TRANSFORM
    except TypeError:
        raise JobError(
            job["blend"], f"this Blender has no view transform {VIEW_TRANSFORM!r}"
        ) from None
    settings = resolve_sky(scene, job)
    configure_cycles(scene, job["render"])
    scene.world = build_world(settings, job["sun"], True, job["render"]["world_map"])
    if job["sea"] is not None:  # no sea marker: no sea
        add_sea(scene.collection, job["sea"], job["sea_centre"])
    passes = CyclesPasses(len(job["cameras"]))
    for cam in job["cameras"]:
        scene.camera = add_camera(scene, cam)
        Path(cam["exr"]).parent.mkdir(parents=True, exist_ok=True)
        scene.render.filepath = cam["exr"]
        bpy.ops.render.render(write_still=True, scene=scene.name)
        if not Path(cam["exr"]).is_file():
            raise JobError(cam["exr"], "Cycles wrote no image")
        save_display(scene, cam["png"], job["exposure"])
        passes.finished()
        report(f"fidelity reference {cam['name']}: {cam['exr']}")
    return {"sky": settings, "view_transform": VIEW_TRANSFORM}


if __name__ == "__main__":
    main(run)

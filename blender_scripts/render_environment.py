"""Child job: Cycles equirectangular panoramas for image-based lighting.

mode "sky": the physical sky, the sea and a sun lamp like the scene's (no scene geometry), from
`position`, written twice: `ibl` without the sun disc and, if named, `display` with it.
mode "probes": the opened .blend itself (its materials, lamps and sun lamp) with the same sky
world (disc off) and the same sea plane, one panorama per probe.

Everything arrives in Blender axes (the parent converts from glTF): positions in metres, the sun
as the sky texture's own angles. Sky texture convention (measured with Cycles 5.0.1): the sun
lies along (cos e sin r, cos e cos r, sin e) for elevation e and rotation r.

Panorama orientation: the camera is rotated by (90°, 0, -90°) so that Cycles' equirectangular
camera writes the same mapping as its equirectangular environment lookup: the image centre looks
along Blender +X, column u = 0.5 - atan2(y, x) / 2pi, row from the top v = acos(z) / pi.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bpy  # noqa: E402
from job import CyclesPasses, JobError, main, open_blend, report  # noqa: E402
from mathutils import Vector  # noqa: E402 - importable only once bpy is loaded
from sun_disc import disc_irradiance  # noqa: E402

PHYSICAL_SKIES = ("MULTIPLE_SCATTERING", "SINGLE_SCATTERING", "NISHITA")  # best first
SKY_FIELDS = ("altitude", "air_density", "aerosol_density", "ozone_density", "sun_intensity")


def _sky_types() -> set[str]:
    rna = bpy.types.ShaderNodeTexSky.bl_rna.properties["sky_type"]
    return {item.identifier for item in rna.enum_items}


def blend_sky(scene) -> dict | None:
    """The physical sky settings of the scene's world, or None when it has no such sky."""
    world = scene.world
    if world is None or world.node_tree is None:
        return None
    nodes = world.node_tree.nodes
    sky = next((n for n in nodes if n.bl_idname == "ShaderNodeTexSky"), None)
    if sky is None or sky.sky_type not in PHYSICAL_SKIES:
        return None  # legacy Preetham/Hosek-Wilkie or no sky: the job's defaults apply
    found = {"sky_type": sky.sky_type, **{k: float(getattr(sky, k)) for k in SKY_FIELDS}}
    bg = next((n for n in nodes if n.bl_idname == "ShaderNodeBackground"), None)
    if bg is not None and not bg.inputs["Strength"].is_linked:
        found["strength"] = float(bg.inputs["Strength"].default_value)
    return found


def resolve_sky(scene, job: dict) -> dict:
    """Job defaults, overridden by the .blend world's physical sky where it has one; an HDRI
    world (job["hdri"], prepared by bake/hdri_world.py) replaces the sky altogether."""
    if job.get("hdri"):
        hdri = job["hdri"]
        return {
            "sky_type": "ENVIRONMENT_TEXTURE",
            "source": f"blend world: {hdri['name']}",
            "strength": hdri["strength"],
            "hdri": hdri,
            "disc_irradiance": hdri["removed_irradiance"],
            "altitude": 0.0,
        }
    settings = dict(job["sky_defaults"])
    from_blend = blend_sky(scene)
    settings.update(from_blend or {})
    settings["source"] = "blend world" if from_blend else "defaults"
    available = _sky_types()
    if settings["sky_type"] not in available:
        best = next(t for t in PHYSICAL_SKIES if t in available)
        report(f"sky type {settings['sky_type']} is not in this Blender; using {best}")
        settings["sky_type"] = best
    if settings.get("strength") is None:
        # Balance sky and sun for this sun's elevation: the disc at strength 1, measured.
        disc = disc_irradiance(settings, job["sun"])
        settings["strength"] = job["sun"]["strength"] / disc[0]
        settings["disc_irradiance"] = disc
        report(f"sky strength {settings['strength']:.4g}: disc irradiance {disc[0]:.4g} W/m²")
    return settings


def _sky_node(nt, settings: dict, sun: dict, disc: bool):
    sky = nt.nodes.new("ShaderNodeTexSky")
    sky.sky_type = settings["sky_type"]
    for key in SKY_FIELDS:
        setattr(sky, key, settings[key])
    sky.sun_elevation, sky.sun_rotation = sun["elevation"], sun["rotation"]
    if sun["size"] > 0:
        sky.sun_size = sun["size"]  # the disc the display panorama draws matches the lamp
    sky.sun_disc = disc
    return sky


def _hdri_node(nt, settings: dict, sun: dict, disc: bool):
    """The world's HDRI: as photographed (disc=True, camera rays only) or with its sun disc
    removed (bake/hdri_world.py), Blender's default equirectangular mapping."""
    env = nt.nodes.new("ShaderNodeTexEnvironment")
    path = settings["hdri"]["display" if disc else "ibl"]
    env.image = bpy.data.images.load(path, check_existing=True)
    env.interpolation, env.projection = "Linear", "EQUIRECTANGULAR"
    return env


def build_world(settings: dict, sun: dict, display: bool, map_resolution: int):
    """A world of the physical sky alone, its sun where the sun lamp is, without its disc.

    display=True shows the disc to camera rays only (Light Path "Is Camera Ray" mixes a disc
    sky over the disc-less one): every other ray, the importance map included, sees the same
    disc-less sky, so the sea is lit by the sun lamp alone in both panoramas and the display
    panorama differs from the IBL one only where the camera looks straight at the disc.
    """
    world = bpy.data.worlds.new("seacabin_sky")
    # The importance map only steers sampling (noise, not the mean). Cycles' automatic size
    # evaluates the multiple-scattering sky on a map so large that it dominates a preview.
    world.cycles.sampling_method = "MANUAL"
    world.cycles.sample_map_resolution = map_resolution
    nt = world.node_tree
    for node in list(nt.nodes):
        if node.bl_idname != "ShaderNodeOutputWorld":
            nt.nodes.remove(node)
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputWorld")

    def background(disc: bool):
        bg = nt.nodes.new("ShaderNodeBackground")
        make = _hdri_node if settings.get("hdri") else _sky_node
        nt.links.new(make(nt, settings, sun, disc).outputs["Color"], bg.inputs["Color"])
        bg.inputs["Strength"].default_value = settings["strength"]
        return bg.outputs["Background"]

    if not display:
        nt.links.new(background(False), out.inputs["Surface"])
        return world
    mix = nt.nodes.new("ShaderNodeMixShader")
    ray = nt.nodes.new("ShaderNodeLightPath")
    nt.links.new(ray.outputs["Is Camera Ray"], mix.inputs[0])
    nt.links.new(background(False), mix.inputs[1])
    nt.links.new(background(True), mix.inputs[2])
    nt.links.new(mix.outputs["Shader"], out.inputs["Surface"])
    return world


def add_sun_lamp(collection, sun: dict) -> None:
    """The scene's sun lamp, for the sky render: it lights the sea, hidden from camera rays."""
    e, r = sun["elevation"], sun["rotation"]
    toward = Vector((math.cos(e) * math.sin(r), math.cos(e) * math.cos(r), math.sin(e)))
    lamp = bpy.data.lights.new("seacabin_sun", "SUN")
    lamp.energy, lamp.color, lamp.angle = sun["strength"], sun["color"], sun["size"]
    ob = bpy.data.objects.new("seacabin_sun", lamp)
    ob.rotation_euler = toward.to_track_quat("Z", "Y").to_euler()  # a sun shines along its -Z
    ob.visible_camera = False
    collection.objects.link(ob)


def add_sea(collection, sea: dict, centre_xy) -> None:
    """A flat square of water at sea level reaching the horizon (half_size metres each way).

    Dielectric, n = 1.33: Fresnel makes it a dark body colour looking down and a mirror of the
    sky at grazing angles, as the open sea looks from a few metres up.
    """
    h, (cx, cy), z = sea["half_size"], centre_xy, sea["level"]
    mesh = bpy.data.meshes.new("seacabin_sea")
    corners = [(cx - h, cy - h, z), (cx + h, cy - h, z), (cx + h, cy + h, z), (cx - h, cy + h, z)]
    mesh.from_pydata(corners, [], [(0, 1, 2, 3)])
    mat = bpy.data.materials.new("seacabin_sea")
    nt = mat.node_tree
    for node in list(nt.nodes):
        if node.bl_idname != "ShaderNodeOutputMaterial":
            nt.nodes.remove(node)
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.inputs["Base Color"].default_value = (*sea["color"], 1.0)
    bsdf.inputs["Roughness"].default_value = sea["roughness"]
    bsdf.inputs["IOR"].default_value = sea["ior"]
    bsdf.inputs["Metallic"].default_value = 0.0
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    mesh.materials.append(mat)
    collection.objects.link(bpy.data.objects.new("seacabin_sea", mesh))


def configure_cycles(scene, r: dict) -> None:
    """Every render setting the panorama depends on, so the .blend's own choices don't leak in."""
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = r["samples"]
    # Adaptive sampling: a pixel stops taking samples once Cycles' estimate of its noise is
    # below the threshold (0: exactly `samples` everywhere). Smooth sky and plain walls stop
    # early; the threshold bounds what is left for the denoiser, `samples` the noisiest pixels.
    threshold = float(r.get("adaptive_threshold", 0.0))
    c.use_adaptive_sampling = threshold > 0.0
    if threshold > 0.0:
        # Cycles' automatic minimum (16 / threshold^0.3: 64 at 0.01) would cap the saving at
        # samples / 64; the job's minimum lets smooth pixels stop sooner.
        c.adaptive_threshold = threshold
        c.adaptive_min_samples = int(r.get("adaptive_min_samples", 0))
    c.seed, c.use_animated_seed = r["seed"], False
    c.use_denoising = r["denoise"]
    if r["denoise"]:
        c.denoiser = "OPENIMAGEDENOISE"
        c.denoising_input_passes = "RGB_ALBEDO_NORMAL"
    c.max_bounces = r["max_bounces"]
    c.diffuse_bounces = r["diffuse_bounces"]
    c.glossy_bounces = r["glossy_bounces"]
    c.transmission_bounces = r["transmission_bounces"]
    c.transparent_max_bounces = r["transparent_bounces"]
    c.volume_bounces = 0
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = r["clamp_indirect"]
    c.film_exposure = 1.0  # Cycles scales the stored pixels by this; radiance stays radiance
    c.pixel_filter_type, c.filter_width = "BLACKMAN_HARRIS", 1.5
    scene.render.resolution_x, scene.render.resolution_y = r["width"], r["height"]
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.render.use_motion_blur = False
    if r.get("threads"):
        scene.render.threads_mode, scene.render.threads = "FIXED", r["threads"]
    # The EXR holds linear scene-referred radiance; a neutral view keeps any preview honest too.
    scene.view_settings.view_transform, scene.view_settings.look = "Standard", "None"
    scene.view_settings.exposure, scene.view_settings.gamma = 0.0, 1.0
    fmt = scene.render.image_settings
    fmt.file_format, fmt.color_mode, fmt.color_depth = "OPEN_EXR", "RGB", "32"
    fmt.exr_codec = "ZIP"


def add_panorama_camera(scene):
    cam = bpy.data.cameras.new("seacabin_env")
    cam.type, cam.panorama_type = "PANO", "EQUIRECTANGULAR"
    cam.latitude_min, cam.latitude_max = -math.pi / 2, math.pi / 2
    cam.longitude_min, cam.longitude_max = -math.pi, math.pi
    cam.clip_start, cam.clip_end = 0.002, 1.0e5  # the sea plane reaches 20 km and more
    ob = bpy.data.objects.new("seacabin_env", cam)
    ob.rotation_euler = (math.pi / 2, 0.0, -math.pi / 2)  # see the module docstring
    scene.collection.objects.link(ob)
    scene.camera = ob
    return ob


def render(scene, path: str) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True, scene=scene.name)
    if not Path(path).is_file():
        raise JobError(path, "Cycles wrote no image")


def run_sky(job: dict) -> dict:
    blend_scene = open_blend(job["blend"])
    settings = resolve_sky(blend_scene, job)
    scene = bpy.data.scenes.new("seacabin_sky")  # world, sea and sun lamp: no cabin geometry
    configure_cycles(scene, job["render"])
    pos = job["position"]
    if job["sea"] is not None:  # no sea marker: no sea
        add_sea(scene.collection, job["sea"], pos[:2])
    add_sun_lamp(scene.collection, job["sun"])
    add_panorama_camera(scene).location = pos
    scene.world = build_world(settings, job["sun"], False, job["render"]["world_map"])
    passes = CyclesPasses(2 if job["files"].get("display") else 1)
    render(scene, job["files"]["ibl"])
    passes.finished()
    if job["files"].get("display"):
        scene.world = build_world(settings, job["sun"], True, job["render"]["world_map"])
        render(scene, job["files"]["display"])
        passes.finished()
    return {"sky": settings}


def run_probes(job: dict) -> dict:
    scene = open_blend(job["blend"])
    settings = resolve_sky(scene, job)
    configure_cycles(scene, job["render"])
    scene.world = build_world(settings, job["sun"], False, job["render"]["world_map"])
    for ob in scene.objects:
        if ob.type == "LIGHT":
            # Lamps and the sun are analytic lights at runtime: the probe must not see them
            # (light counted once); they still light every surface it sees.
            ob.visible_camera = False
    probes = job["probes"]
    # The parent centres the sea under all the scene's probes: a job may render only some.
    if job["sea"] is not None:
        add_sea(scene.collection, job["sea"], tuple(job["sea_centre"]))
    camera = add_panorama_camera(scene)
    passes = CyclesPasses(len(probes))
    for probe in probes:
        camera.location = probe["position"]
        render(scene, probe["file"])
        passes.finished()
        report(f"probe {probe['name']}: {Path(probe['file']).name}")
    return {"sky": settings}


def run(job: dict) -> dict:
    if job["mode"] == "sky":
        return run_sky(job)
    if job["mode"] == "probes":
        return run_probes(job)
    raise JobError(job.get("blend", "?"), f"unknown render_environment mode {job['mode']!r}")


if __name__ == "__main__":
    main(run)

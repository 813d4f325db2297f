"""The normal irradiance of a physical sky's own sun disc, measured with Cycles.

The contract balances sky and sun by choosing the sky's Background strength so that the sky's
disc would deliver the SUN lamp's irradiance. The disc's brightness depends on the sun's
elevation (the air mass its light crosses) and on the sky's densities, so a fixed factor is
right for one elevation only. This measures it for the sky at hand: a pinhole camera aimed at
the sun with a field of view a few disc diameters wide renders the sky with and without its
disc (same seed, so the sky around cancels exactly), and the difference, weighted by each
pixel's solid angle, sums to the disc's irradiance on a plane facing the sun.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import bpy
import numpy as np
from mathutils import Vector

PIXELS = 96  # the disc spans about a third of them
SAMPLES = 16


def _world(settings: dict, sun: dict, disc: bool):
    world = bpy.data.worlds.new("seacabin_disc")
    nt = world.node_tree
    bg = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeBackground")
    sky = nt.nodes.new("ShaderNodeTexSky")
    sky.sky_type = settings["sky_type"]
    for key in ("altitude", "air_density", "aerosol_density", "ozone_density", "sun_intensity"):
        setattr(sky, key, settings[key])
    sky.sun_elevation, sky.sun_rotation = sun["elevation"], sun["rotation"]
    if sun["size"] > 0:
        sky.sun_size = sun["size"]
    sky.sun_disc = disc
    nt.links.new(sky.outputs["Color"], bg.inputs["Color"])
    bg.inputs["Strength"].default_value = 1.0
    return world


def _pixels(scene, path: Path) -> np.ndarray:
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True, scene=scene.name)
    image = bpy.data.images.load(str(path))
    rgba = np.array(image.pixels[:], np.float64).reshape(PIXELS, PIXELS, 4)
    bpy.data.images.remove(image)
    return rgba[..., :3]


def disc_irradiance(settings: dict, sun: dict) -> list[float]:
    """RGB irradiance (W/m² at Background strength 1) of the sky's disc, normal to the sun."""
    scene = bpy.data.scenes.new("seacabin_disc")
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device, c.samples, c.use_adaptive_sampling, c.use_denoising = "CPU", SAMPLES, False, False
    c.seed, c.pixel_filter_type, c.filter_width = 1, "BOX", 1.0
    c.film_exposure = 1.0
    scene.render.resolution_x = scene.render.resolution_y = PIXELS
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform, scene.view_settings.look = "Standard", "None"
    fmt = scene.render.image_settings
    fmt.file_format, fmt.color_mode, fmt.color_depth = "OPEN_EXR", "RGB", "32"
    half = 1.5 * max(sun["size"], math.radians(0.545))  # 3 disc diameters across
    cam = bpy.data.cameras.new("seacabin_disc")
    cam.sensor_fit, cam.sensor_width = "HORIZONTAL", 36.0
    cam.lens = 18.0 / math.tan(half)
    ob = bpy.data.objects.new("seacabin_disc", cam)
    e, r = sun["elevation"], sun["rotation"]
    toward = Vector((math.cos(e) * math.sin(r), math.cos(e) * math.cos(r), math.sin(e)))
    ob.rotation_euler = toward.to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(ob)
    scene.camera = ob
    # Solid angle of each pixel of a pinhole image: a² / (1 + x² + y²)^(3/2) in image-plane units.
    a = 2.0 * math.tan(half) / PIXELS
    x = (np.arange(PIXELS) + 0.5) * a - math.tan(half)
    omega = a * a / (1.0 + x[None, :] ** 2 + x[:, None] ** 2) ** 1.5
    with tempfile.TemporaryDirectory(prefix="seacabin-disc-") as tmp:
        frames = []
        for disc in (False, True):
            scene.world = _world(settings, sun, disc)
            frames.append(_pixels(scene, Path(tmp) / f"disc_{int(disc)}.exr"))
    bpy.data.scenes.remove(scene)
    disc_only = np.clip(frames[1] - frames[0], 0.0, None)
    return [float(v) for v in (disc_only * omega[..., None]).sum(axis=(0, 1))]

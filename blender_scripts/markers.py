"""Read the scene markers of an open .blend (see assets_src/README.md) in glTF coordinates.

Blender is +Z up; glTF is +Y up. The one conversion, (x, y, z) -> (x, z, -y), is `to_gltf`.
Every marker comes out in metres, world space, glTF axes.
"""

from __future__ import annotations

import math

import bpy  # mathutils is importable only once bpy is loaded
from contract import capture_point
from job import JobError
from mathutils import Vector

ROLE = "seacabin_role"


def to_gltf(v) -> list[float]:
    return [float(v[0]), float(v[2]), float(-v[1])]


def _box(obj) -> dict:
    """World box of a CUBE empty: location ± scale (an empty cube spans ±1 locally)."""
    loc = obj.matrix_world.translation
    scale = obj.matrix_world.to_scale()
    lo = [loc[i] - abs(scale[i]) * obj.empty_display_size for i in range(3)]
    hi = [loc[i] + abs(scale[i]) * obj.empty_display_size for i in range(3)]
    a, b = to_gltf(lo), to_gltf(hi)
    return {"min": list(map(min, a, b)), "max": list(map(max, a, b))}


def _sun(scene, blend) -> dict:
    suns = sorted(
        (o for o in scene.objects if o.type == "LIGHT" and o.data.type == "SUN"),
        key=lambda o: o.name,
    )
    if not suns:
        raise JobError(blend, "the scene has no sun lamp (a light of type SUN is required)")
    sun = suns[0]
    toward = sun.matrix_world.to_3x3() @ Vector((0.0, 0.0, 1.0))
    toward.normalize()
    return {
        "name": sun.name,
        "direction": to_gltf(toward),  # unit vector from the scene toward the sun
        "color": list(sun.data.color),
        "strength": float(sun.data.energy),  # irradiance, W/m^2 as Cycles uses it
        "angle": float(sun.data.angle),  # angular diameter, radians
    }


def world_hdri(scene) -> dict | None:
    """The world's Environment Texture as {file, strength}, or None (a physical-sky world).
    blender_scripts/contract.py has already checked that it is one plain, linked image."""
    world = scene.world
    tree = world.node_tree if world is not None else None
    env = next((n for n in tree.nodes if n.type == "TEX_ENVIRONMENT"), None) if tree else None
    if env is None or env.image is None:
        return None
    bg = next((n for n in tree.nodes if n.type == "BACKGROUND"), None)
    strength = float(bg.inputs["Strength"].default_value) if bg is not None else 1.0
    return {"file": bpy.path.abspath(env.image.filepath), "strength": strength}


def _mirror(obj, blend) -> dict:
    mesh = obj.data
    if not mesh.polygons:
        raise JobError(blend, f"mirror '{obj.name}' has no faces")
    mw = obj.matrix_world
    pts = [mw @ v.co for v in mesh.vertices]
    normal = (mw.to_3x3().inverted().transposed() @ mesh.polygons[0].normal).normalized()
    center = sum(pts, pts[0] * 0) / len(pts)
    off = max(abs((p - center).dot(normal)) for p in pts)
    if off > 1e-3:
        raise JobError(blend, f"mirror '{obj.name}' is not planar ({off * 1000:.1f} mm off)")
    n, c = to_gltf(normal), to_gltf(center)
    return {
        "name": obj.name,
        "normal": n,
        "center": c,
        # n·x + d = 0 with n toward the room
        "plane": n + [-sum(a * b for a, b in zip(n, c, strict=True))],
        "corners": [to_gltf(p) for p in pts],
    }


def _sea(obj) -> dict:
    wind = math.radians(float(obj.get("wind_direction", 0.0)))
    out = {"level": float(obj.matrix_world.translation.z)}
    out["wind_direction"] = [math.cos(wind), -math.sin(wind)]  # Blender XY -> glTF XZ
    for key, name in (
        ("ocean_extent", "extent"),
        ("wind_speed", "wind_speed"),
        ("amplitude", "amplitude"),
        ("choppiness", "choppiness"),
        ("patch_size", "patch_size"),
    ):
        if key in obj:
            out[name] = float(obj[key])
    return out


def vertical_fov(cam, scene) -> float:
    """The vertical field of view Blender renders `cam` with at the scene's resolution.

    As Blender's camera parameters do it: Sensor Fit picks the sensor side (AUTO: the sensor
    width along the larger image side; HORIZONTAL: the width along x; VERTICAL: the height
    along y) and the pixel aspect ratio counts in the image's shape.
    """
    render = scene.render
    width = render.resolution_x * render.pixel_aspect_x
    height = render.resolution_y * render.pixel_aspect_y
    fit, size = cam.sensor_fit, cam.sensor_width
    if fit == "AUTO":
        fit = "HORIZONTAL" if width >= height else "VERTICAL"
    elif fit == "VERTICAL":
        size = cam.sensor_height
    half = size / (2.0 * cam.lens)  # tan of half the angle along the fitted side
    if fit == "HORIZONTAL":
        half *= height / width
    return 2.0 * math.atan(half)


def _camera(obj, scene) -> dict:
    mw = obj.matrix_world
    rot = mw.to_3x3()
    forward = (rot @ Vector((0, 0, -1))).normalized()
    up = (rot @ Vector((0, 1, 0))).normalized()
    cam = obj.data
    return {
        "name": obj.name,
        "order": int(obj.get("seacabin_order", 0)),
        "position": to_gltf(mw.translation),
        "forward": to_gltf(forward),
        "up": to_gltf(up),
        "yfov": float(vertical_fov(cam, scene)),
        "near": float(cam.clip_start),
        "far": float(cam.clip_end),
    }


def read_markers(scene, blend: str) -> dict:
    def by_role(r: str) -> list:
        return sorted((o for o in scene.objects if o.get(ROLE) == r), key=lambda o: o.name)

    seas = by_role("sea")
    boxes = by_role("camera_box")
    cameras = sorted(
        (o for o in scene.objects if o.type == "CAMERA"),
        key=lambda o: (o.get("seacabin_order", 0), o.name),
    )
    return {
        "sun": _sun(scene, blend),
        "mirrors": [_mirror(o, blend) for o in by_role("mirror")],
        "sea": _sea(seas[0]) if seas else None,
        "camera_box": _box(boxes[0]) if boxes else None,
        "probes": [
            {"name": o.name, "position": to_gltf(capture_point(o)), "box": _box(o)}
            for o in by_role("probe")
        ],
        "cameras": [_camera(o, scene) for o in cameras],
        "world_hdri": world_hdri(scene),
    }

"""Build assets_src/gallery.blend: a concrete gallery room on a sea cliff (not the cabin).

    .venv/bin/python blender_scripts/build_gallery.py assets_src/gallery.blend

Made by following assets_src/README.md only, as a second scene that keeps the bake general:
walls of touching concrete blocks in one object (whole faces shared), a terrazzo floor and a
painting read from image textures (drawn by gallery_images.py), a normal-mapped plinth, gold
frames, a glossy red sphere, a wall mirror, a picture spot lamp, a sun 55° up over the sea
and a calm sea 12 m below. Interior x in [-3, 3], y in [-2.5, 2.5], z in [0, 3]; the sea side
is +Y, where a 2.4 m window opens, and a 1.4 m x 1.2 m skylight lets the sun onto the back
wall. Deterministic: fixed numbers and one seeded image RNG.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import bpy  # noqa: E402
import gallery_images  # noqa: E402
from cabin_geometry import smart_uv  # noqa: E402
from cabin_materials import Tree  # noqa: E402
from marker_empty import marker_empty  # noqa: E402
from mathutils import Vector  # noqa: E402

# isort: split
import bmesh  # noqa: E402 - importable only once bpy is loaded

X, Y, H, T = 3.0, 2.5, 3.0, 0.2  # interior half-sizes, height, wall thickness
SEA_Z = -12.0
SUN_ELEVATION, SUN_ROTATION = math.radians(55.0), math.radians(20.0)
SUN_STRENGTH = 8.0  # W/m²
# The sky's own disc at 55°: 160.3 W/m² (red) at strength 1, colour (1, 0.856, 0.669), measured
# with Cycles (blender_scripts/sun_disc.py); so the lamp has that colour and the sky this strength.
SUN_COLOR = (1.0, 0.856, 0.669)
SKY_STRENGTH = SUN_STRENGTH / 160.3
WINDOW = (-1.2, 1.2, 0.9, 2.3)  # x0, x1, z0, z1 of the opening in the +Y wall
SKYLIGHT = (-2.2, -0.8, -1.6, -0.4)  # x0, x1, y0, y1 of the opening in the roof


def link(ob) -> bpy.types.Object:
    bpy.context.scene.collection.objects.link(ob)
    return ob


def unwrap(ob) -> None:
    smart_uv(ob, island_margin=0.01)


def blocks(name: str, boxes, material) -> bpy.types.Object:
    """One object of axis boxes given as (x0, x1, y0, y1, z0, z1), each with its own eight
    vertices: where two boxes touch they share a whole face, as masonry modelled block by
    block does."""
    bm = bmesh.new()
    for x0, x1, y0, y1, z0, z1 in boxes:
        geom = bmesh.ops.create_cube(bm, size=1.0)
        bmesh.ops.scale(bm, vec=(x1 - x0, y1 - y0, z1 - z0), verts=geom["verts"])
        centre = ((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2)
        bmesh.ops.translate(bm, vec=centre, verts=geom["verts"])
    mesh = bpy.data.meshes.new(name)
    bm.to_mesh(mesh)
    bm.free()
    mesh.materials.append(material)
    ob = link(bpy.data.objects.new(name, mesh))
    unwrap(ob)
    return ob


def quad(name: str, corners, material, uv_repeat: float = 1.0) -> bpy.types.Object:
    """A quad with UVs (0,0) (1,0) (1,1) (0,1) times uv_repeat at its corners, in order."""
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([Vector(c) for c in corners], [], [(0, 1, 2, 3)])
    uv = mesh.uv_layers.new(name="UVMap")
    for loop, (u, v) in zip(uv.data, ((0, 0), (1, 0), (1, 1), (0, 1)), strict=True):
        loop.uv = (u * uv_repeat, v * uv_repeat)
    mesh.materials.append(material)
    return link(bpy.data.objects.new(name, mesh))


def materials() -> dict:
    m = {}
    t = Tree("Concrete")  # board-formed concrete: grey with soft mottling (Object coordinates)
    noise = t.node("ShaderNodeTexNoise", {"Vector": t.obj(), "Scale": 3.0, "Detail": 6.0})
    ramp = t.node("ShaderNodeMapRange", {0: noise.outputs["Fac"], 3: 0.45, 4: 0.66})
    t.put(t.bsdf.inputs["Base Color"], ramp.outputs[0])
    t.put(t.bsdf.inputs["Roughness"], 0.85)
    m["concrete"] = t.mat
    for key, name, image in (
        ("terrazzo", "Terrazzo", gallery_images.terrazzo()),
        ("canvas", "Painting", gallery_images.painting()),
    ):
        t = Tree(name)
        tex = t.node("ShaderNodeTexImage", image=image)  # the Vector input unlinked: by UV
        t.put(t.bsdf.inputs["Base Color"], tex.outputs["Color"])
        t.put(t.bsdf.inputs["Roughness"], 0.35 if key == "terrazzo" else 0.7)
        m[key] = t.mat
    t = Tree("Plinth_Plaster")
    tex = t.node("ShaderNodeTexImage", image=gallery_images.stud_normals())
    nmap = t.node("ShaderNodeNormalMap", {"Color": tex.outputs["Color"], "Strength": 1.0})
    t.put(t.bsdf.inputs["Normal"], nmap.outputs["Normal"])
    t.put(t.bsdf.inputs["Base Color"], (0.72, 0.70, 0.66))
    t.put(t.bsdf.inputs["Roughness"], 0.55)
    m["plinth"] = t.mat
    for key, name, color, metallic, rough in (
        ("gold", "Gold", (1.0, 0.766, 0.336), 1.0, 0.22),  # gold's F0 (Khronos glTF samples)
        ("plastic", "Plastic_Red", (0.65, 0.03, 0.02), 0.0, 0.1),
        ("mirror", "Mirror_Silver", (0.95, 0.95, 0.95), 1.0, 0.02),
        ("steel", "Steel_Dark", (0.06, 0.06, 0.065), 0.0, 0.45),
        ("rock", "Cliff_Rock", (0.18, 0.16, 0.14), 0.0, 0.9),
    ):
        t = Tree(name)
        t.put(t.bsdf.inputs["Base Color"], color)
        t.put(t.bsdf.inputs["Metallic"], metallic)
        t.put(t.bsdf.inputs["Roughness"], rough)
        m[key] = t.mat
    return m


def build_room(m: dict) -> None:
    wx0, wx1, wz0, wz1 = WINDOW
    sx0, sx1, sy0, sy1 = SKYLIGHT
    walls = [
        # the sea wall (+Y), block by block around the window: lower, middle, upper courses
        *[(-X - T, wx0, Y, Y + T, z0, z1) for z0, z1 in ((0, wz0), (wz0, wz1), (wz1, H))],
        *[(wx1, X + T, Y, Y + T, z0, z1) for z0, z1 in ((0, wz0), (wz0, wz1), (wz1, H))],
        (wx0, wx1, Y, Y + T, 0, wz0),  # sill block
        (wx0, wx1, Y, Y + T, wz1, H),  # lintel block
        # the back wall (-Y) and the side walls, two courses each
        *[(-X - T, X + T, -Y - T, -Y, z0, z1) for z0, z1 in ((0, 1.5), (1.5, H))],
        *[(-X - T, -X, -Y, Y, z0, z1) for z0, z1 in ((0, 1.5), (1.5, H))],
        *[(X, X + T, -Y, Y, z0, z1) for z0, z1 in ((0, 1.5), (1.5, H))],
        # the roof slab in four blocks around a skylight
        (-X - T, sx0, -Y - T, Y + T, H, H + T),
        (sx1, X + T, -Y - T, Y + T, H, H + T),
        (sx0, sx1, -Y - T, sy0, H, H + T),
        (sx0, sx1, sy1, Y + T, H, H + T),
    ]
    blocks("Walls", walls, m["concrete"])
    floor = quad("Floor", [(-X, -Y, 0), (X, -Y, 0), (X, Y, 0), (-X, Y, 0)], m["terrazzo"], 3.0)
    floor.data.polygons[0].use_smooth = False
    # The slab's top stays 2 cm under the floor: coplanar faces would fight for depth.
    blocks("Slab", [(-X - T, X + T, -Y - T, Y + T, -0.3, -0.02)], m["concrete"])
    blocks("Cliff", [(-14.0, 14.0, -14.0, Y + T + 1.5, SEA_Z - 2.0, -0.3)], m["rock"])
    blocks(
        "Window_Frame", [(wx0 - 0.02, wx1 + 0.02, Y + 0.08, Y + 0.12, wz0 - 0.02, wz0)], m["steel"]
    )


def build_art(m: dict) -> None:
    # The painting on the east wall (x = X) facing -X: u runs toward -Y... seen from the room,
    # left to right is +Y to -Y, so the image reads the right way round.
    cx, cy, cz, w, h = X - 0.012, 0.0, 1.6, 1.6, 1.2
    corners = [(cx, cy + w / 2, cz - h / 2), (cx, cy - w / 2, cz - h / 2)]
    corners += [(cx, cy - w / 2, cz + h / 2), (cx, cy + w / 2, cz + h / 2)]
    quad("Painting", corners, m["canvas"])
    f, d = 0.07, 0.04  # frame bar width and depth: four gold blocks touching end to end
    y0, y1, z0, z1 = cy - w / 2, cy + w / 2, cz - h / 2, cz + h / 2
    blocks(
        "Painting_Frame",
        [
            (X - d, X, y0 - f, y1 + f, z0 - f, z0),
            (X - d, X, y0 - f, y1 + f, z1, z1 + f),
            (X - d, X, y0 - f, y0, z0, z1),
            (X - d, X, y1, y1 + f, z0, z1),
        ],
        m["gold"],
    )
    # The mirror on the west wall (x = -X) facing +X, a few mm in front of its frame.
    mx, my, mz, mw, mh = -X + 0.025, -0.9, 1.5, 0.8, 1.2
    mirror = quad(
        "Mirror",
        [
            (mx, my - mw / 2, mz - mh / 2),
            (mx, my + mw / 2, mz - mh / 2),
            (mx, my + mw / 2, mz + mh / 2),
            (mx, my - mw / 2, mz + mh / 2),
        ],
        m["mirror"],
    )
    mirror["seacabin_role"] = "mirror"
    b0, b1 = my - mw / 2, my + mw / 2
    c0, c1 = mz - mh / 2, mz + mh / 2
    blocks(
        "Mirror_Frame",
        [
            (-X, -X + 0.02, b0 - f, b1 + f, c0 - f, c0),
            (-X, -X + 0.02, b0 - f, b1 + f, c1, c1 + f),
            (-X, -X + 0.02, b0 - f, b0, c0, c1),
            (-X, -X + 0.02, b1, b1 + f, c0, c1),
        ],
        m["steel"],
    )
    blocks("Plinth", [(0.55, 1.05, -1.45, -0.95, 0.0, 1.0)], m["plinth"])
    bpy.ops.mesh.primitive_uv_sphere_add(
        radius=0.22, location=(0.8, -1.2, 1.22), segments=48, ring_count=24
    )
    sphere = bpy.context.object
    sphere.name = "Sphere_Red"
    bpy.ops.object.shade_smooth()
    sphere.data.materials.append(m["plastic"])


def build_lights_and_markers() -> None:
    scene = bpy.context.scene
    toward = Vector(
        (
            math.cos(SUN_ELEVATION) * math.sin(SUN_ROTATION),
            math.cos(SUN_ELEVATION) * math.cos(SUN_ROTATION),
            math.sin(SUN_ELEVATION),
        )
    )
    sun = bpy.data.lights.new("Sun", "SUN")
    sun.energy, sun.color, sun.angle = SUN_STRENGTH, SUN_COLOR, math.radians(0.55)
    ob = link(bpy.data.objects.new("Sun", sun))
    ob.location = toward * 20.0
    ob.rotation_euler = (-toward).to_track_quat("-Z", "Y").to_euler()  # shines along its -Z
    spot = bpy.data.lights.new("Lamp_Picture", "SPOT")
    # 3000 K: Blender's blackbody colour, copied into `color` as the contract asks.
    spot.energy, spot.color, spot.shadow_soft_size = 25.0, (1.0, 0.49, 0.16), 0.05
    spot.spot_size, spot.spot_blend = math.radians(50.0), 0.3
    ob = link(bpy.data.objects.new("Lamp_Picture", spot))
    ob.location = (1.6, 0.0, 2.85)
    ob.rotation_euler = (Vector((X, 0.0, 1.6)) - ob.location).to_track_quat("-Z", "Y").to_euler()

    world = bpy.data.worlds.new("Sky")
    scene.world = world
    nt = world.node_tree
    sky = nt.nodes.new("ShaderNodeTexSky")
    sky.sky_type = "MULTIPLE_SCATTERING"
    sky.sun_elevation, sky.sun_rotation, sky.sun_disc = SUN_ELEVATION, SUN_ROTATION, False
    sky.altitude = 10.0  # as for the disc measurement above
    bg = nt.nodes["Background"]
    bg.inputs["Strength"].default_value = SKY_STRENGTH
    nt.links.new(sky.outputs["Color"], bg.inputs["Color"])

    def empty(name, role, loc, scale, kind="CUBE", **props):
        return marker_empty(bpy.context.scene.collection, name, role, loc, scale, kind, **props)

    empty(
        "Sea",
        "sea",
        (0, 0, SEA_Z),
        (1, 1, 1),
        "PLAIN_AXES",
        ocean_extent=3000.0,
        wind_speed=5.0,
        wind_direction=120.0,
        amplitude=0.6,
        choppiness=0.8,
        patch_size=48.0,
    )
    empty("Camera_Box", "camera_box", (0.0, 0.0, 1.5), (X - 0.2, Y - 0.2, 1.2))
    # The influence box is the interior grown by 5 cm, so the walls lie inside it, not on it.
    probe = empty("Probe_Gallery", "probe", (0.0, 0.0, H / 2), (X + 0.05, Y + 0.05, H / 2 + 0.05))
    probe["capture_point"] = (0.0, -0.5, 1.4)  # eye height, away from the walls

    presets = [  # name, location, target, vertical fov (degrees)
        ("entrance", (-2.4, -2.0, 1.6), (1.5, 1.6, 1.1), 70.0),
        ("window", (0.0, -0.6, 1.5), (0.3, 4.0, 0.9), 62.0),
        ("painting", (0.4, 0.3, 1.55), (X, -0.1, 1.5), 60.0),
        ("mirror", (-0.3, 0.9, 1.6), (-X, -0.9, 1.45), 62.0),
    ]
    for order, (name, loc, target, fov) in enumerate(presets):
        cd = bpy.data.cameras.new(name)
        cd.sensor_fit, cd.clip_start, cd.clip_end = "VERTICAL", 0.03, 4000.0
        cd.angle_y = math.radians(fov)
        ob = link(bpy.data.objects.new(name, cd))
        ob.location = loc
        ob.rotation_euler = (Vector(target) - Vector(loc)).to_track_quat("-Z", "Y").to_euler()
        ob["seacabin_order"] = order
        if order == 0:
            scene.camera = ob


def main(out: Path) -> None:
    t0 = time.perf_counter()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    m = materials()
    build_room(m)
    build_art(m)
    build_lights_and_markers()
    s = bpy.context.scene
    s.render.engine = "CYCLES"
    s.cycles.samples, s.cycles.use_denoising = 128, True
    s.render.resolution_x, s.render.resolution_y = 1280, 720
    out.parent.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(out.resolve()), compress=True)
    tris = sum(
        sum(len(p.vertices) - 2 for p in ob.data.polygons)
        for ob in bpy.data.objects
        if ob.type == "MESH"
    )
    print(f"build_gallery: {out} ({tris} triangles, {time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python blender_scripts/build_gallery.py OUT.blend")
    main(Path(sys.argv[1]))

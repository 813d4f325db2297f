"""Build the cabin scene from nothing: `python blender_scripts/build_cabin.py OUT.blend`.

A wooden cabin on stilts over the open sea, with the markers the bake reads (documented in
assets_src/README.md). Deterministic: factory-empty start, fixed numbers, one seeded RNG.
Blender Z up, metres. Room interior x in [-2.5, 2.5], y in [-2, 2], z in [0, 2.6]; the open
sea side is +Y (big window, door to the terrace); the floor top is z = 0.
"""

from __future__ import annotations

import math
import random
import sys
import time
from pathlib import Path

import bpy
from mathutils import Matrix, Vector

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cabin_furniture import (  # noqa: E402
    build_bed,
    build_curtains,
    build_furniture,
    build_lamps,
    build_mirror,
    build_props,
)
from cabin_geometry import RD, RH, RW, Geo, ensure_collection, finish, set_collection  # noqa: E402
from cabin_materials import build_materials  # noqa: E402
from marker_empty import marker_empty  # noqa: E402

# Room and structure.
WT = 0.14  # wall thickness: interior boards at the room face, cladding at the outside
TB = 0.022  # board thickness
ROWS = 16  # wall board rows; openings are cut on row lines
BH = RH / ROWS
XO, YO = RW / 2 + WT, RD / 2 + WT  # outer faces
TERRACE_Y = 4.0  # terrace reaches y = 4
SEA_Z = -3.0  # sea level, 3 m below the floor
ROOF_PITCH = math.radians(20.0)

# Sun: late afternoon, from the sea side (+Y), a little toward +X.
SUN_ELEVATION = math.radians(24.0)
SUN_ROTATION = math.radians(28.0)  # Blender sky: direction (cos e sin r, cos e cos r, sin e)
SUN_STRENGTH = 4.0  # W/m^2 (Blender's sun "strength" is irradiance)
# Colour of the sky model's own sun disc at this elevation, measured with Cycles (irradiance on
# a sun-facing white plane, disc on minus disc off): (143.5, 114.7, 77.1) -> normalised to R = 1.
SUN_COLOR = (1.0, 0.80, 0.54)
# Background strength that makes the sky's disc deliver SUN_STRENGTH: 4 / 143.5 (same measure).
# The disc itself is off in the saved scene: the SUN lamp is the sun, so light is counted once.
SKY_STRENGTH = 0.028


def rows_with_openings(length: float, openings: list[tuple[float, float, int, int]]):
    """Per board row: the x-intervals of wall left after cutting openings (x0, x1, row0, row1)."""
    for r in range(ROWS):
        spans = [(-length / 2, length / 2)]
        for x0, x1, r0, r1 in openings:
            if r0 <= r < r1:
                spans = [
                    s
                    for a, b in spans
                    for s in ((a, min(b, x0)), (max(a, x1), b))
                    if s[1] - s[0] > 1e-6
                ]
        yield r, spans


def staggered(a: float, b: float, rng: random.Random, lo: float, hi: float):
    """Split [a, b] into boards of random length in [lo, hi] (boards never shorter than lo/2)."""
    x = a
    while b - x > 1e-6:
        n = min(b, x + rng.uniform(lo, hi))
        if b - n < lo / 2:
            n = b
        yield x, n
        x = n


def build_walls(rng: random.Random, mats: dict) -> None:
    # Openings in each wall's local x (along the wall, from the viewer inside looking at it).
    north = [(-0.3, 2.1, 5, 13), (-1.75, -0.65, 0, 13)]  # big window, door (local x = -world x)
    east = [(-0.9, -0.1, 7, 11)]  # small side window (local x = world y)
    walls = [  # name, length, openings, origin, rotation about Z (local +y points into the room)
        ("Wall_North", RW, north, (0, RD / 2, 0), math.pi),
        ("Wall_South", RW, [], (0, -RD / 2, 0), 0.0),
        ("Wall_East", RD, east, (RW / 2, 0, 0), math.pi / 2),
        ("Wall_West", RD, [], (-RW / 2, 0, 0), -math.pi / 2),
    ]
    for name, length, openings, origin, rot in walls:
        inner, outer, skirt = Geo("plank_tone"), Geo("plank_tone"), Geo("plank_tone")
        for r, spans in rows_with_openings(length, openings):
            for a, b in spans:
                for x0, x1 in staggered(a, b, rng, 1.4, 3.2):
                    inner.box((x0, -TB, r * BH), (x1, 0, (r + 1) * BH), rng.random())
                # Cladding runs to the outer corners (corner posts hide the joint).
                a2 = a - WT if a <= -length / 2 + 1e-6 else a - 0.04
                b2 = b + WT if b >= length / 2 - 1e-6 else b + 0.04
                for x0, x1 in staggered(a2, b2, rng, 1.8, 3.6):
                    outer.box((x0, -WT, r * BH), (x1, -WT + TB, (r + 1) * BH), rng.random())
        for x0, x1 in rows_with_openings(length, [(o[0], o[1], 0, 1) for o in openings]).__next__()[
            1
        ]:
            skirt.box((x0, TB * 0.1, 0), (x1, 0.018, 0.11), 0.5)  # baseboard
        m = Matrix.Translation(origin) @ Matrix.Rotation(rot, 4, "Z")
        finish(inner, name, mats["Wood_Wall"], bevel=(0.004, 1), matrix=m, coll="Cabin")
        finish(outer, name + "_Cladding", mats["Wood_Weathered"], bevel=(0.005, 1), matrix=m)
        finish(skirt, name + "_Baseboard", mats["Wood_Walnut"], bevel=(0.003, 1), matrix=m)
        trims = Geo()
        for x0, x1, r0, r1 in openings:
            z0, z1 = r0 * BH, r1 * BH
            d0, d1 = -WT - 0.015, 0.015  # casing stands proud of both faces
            trims.box((x0 - 0.09, d0, z1), (x1 + 0.09, d1, z1 + 0.09))  # head
            for xa, xb in ((x0 - 0.09, x0), (x1, x1 + 0.09)):
                trims.box((xa, d0, z0 if r0 else 0), (xb, d1, z1))  # jambs
            if r0:  # window: sill board with an inside ledge, mullions
                trims.box((x0 - 0.12, d0 - 0.03, z0 - 0.05), (x1 + 0.12, 0.1, z0))
                n = max(1, round((x1 - x0) / 0.8))
                for i in range(1, n):
                    xm = x0 + (x1 - x0) * i / n
                    trims.box((xm - 0.03, -WT + 0.02, z0), (xm + 0.03, -0.02, z1))
                zt = z0 + (z1 - z0) * 0.72
                trims.box((x0, -WT + 0.02, zt - 0.025), (x1, -0.02, zt + 0.025))  # transom
            else:
                trims.box((x0, d0, -0.02), (x1, d1, 0.012))  # threshold
        if openings:
            finish(trims, name + "_Frames", mats["Paint_Sage"], bevel=(0.006, 2), matrix=m)


def build_shell(rng: random.Random, mats: dict) -> None:
    floor = Geo("plank_tone")
    n = 28
    for i in range(n):
        y0, y1 = -RD / 2 + RD * i / n, -RD / 2 + RD * (i + 1) / n
        for x0, x1 in staggered(-RW / 2, RW / 2, rng, 1.2, 2.6):
            floor.box((x0, y0, -0.028), (x1, y1, 0), rng.random())
    finish(floor, "Floor", mats["Wood_Floor"], bevel=(0.003, 1))
    ceil = Geo("plank_tone")
    for i in range(26):
        y0, y1 = -RD / 2 + RD * i / 26, -RD / 2 + RD * (i + 1) / 26
        for x0, x1 in staggered(-RW / 2, RW / 2, rng, 1.6, 3.0):
            ceil.box((x0, y0, RH), (x1, y1, RH + TB), rng.random())
    finish(ceil, "Ceiling", mats["Wood_Wall"], bevel=(0.003, 1))
    beams = Geo("plank_tone")  # local x along world y
    for i, x in enumerate((-1.875, -0.625, 0.625, 1.875)):
        beams.box((-RD / 2, -x - 0.06, RH - 0.18), (RD / 2, -x + 0.06, RH), 0.2 * i)
    beams.box((-RD / 2 - 0.01, -RW / 2, RH - 0.1), (RD / 2 + 0.01, -RW / 2 + 0.08, RH))
    beams.box((-RD / 2 - 0.01, RW / 2 - 0.08, RH - 0.1), (RD / 2 + 0.01, RW / 2, RH))
    rz = Matrix.Rotation(math.pi / 2, 4, "Z")
    finish(beams, "Ceiling_Beams", mats["Wood_Walnut"], bevel=(0.008, 2), matrix=rz)
    trim = Geo()  # interior corner battens
    for sx in (-1, 1):
        for sy in (-1, 1):
            cx, cy = sx * RW / 2, sy * RD / 2
            trim.box((cx - 0.025, cy - 0.025, 0), (cx + 0.025, cy + 0.025, RH))
    finish(trim, "Corner_Trims", mats["Wood_Walnut"], bevel=(0.004, 1))

    # Outside: corner posts, top plate, rim beams, roof, gables.
    ext = Geo("plank_tone")
    for sx in (-1, 1):
        for sy in (-1, 1):
            ext.box(
                (sx * XO - 0.09, sy * YO - 0.09, -0.32), (sx * XO + 0.09, sy * YO + 0.09, RH + 0.06)
            )
    ext.box((-XO, -YO, RH), (XO, -RD / 2, RH + 0.07))
    ext.box((-XO, RD / 2, RH), (XO, YO, RH + 0.07))
    ext.box((-XO, -YO, -0.32), (XO, -RD / 2 + 0.06, -0.028))  # rim beams
    ext.box((-XO, RD / 2 - 0.06, -0.32), (XO, YO, -0.028))
    for sx in (-1, 1):
        ext.box(
            (sx * XO - WT if sx > 0 else -XO, -YO, -0.32), (XO if sx > 0 else -XO + WT, YO, -0.028)
        )
    ridge = RH + 0.04 + YO * math.tan(ROOF_PITCH)
    for sx in (-1, 1):  # gable triangles above the side walls
        x0, x1 = (RW / 2, XO) if sx > 0 else (-XO, -RW / 2)
        ext.prism_yz([(-YO, RH + 0.06), (YO, RH + 0.06), (0, ridge)], x0, x1, rng.random())
    finish(ext, "Exterior_Frame", mats["Wood_Weathered"], bevel=(0.006, 1))
    run = YO + 0.45
    slope = run / math.cos(ROOF_PITCH)
    for name, rot in (("Roof_North", 0.0), ("Roof_South", math.pi)):
        roof = Geo()
        roof.box((-XO - 0.3, -0.05, 0.0), (XO + 0.3, slope, 0.09))
        m = (
            Matrix.Rotation(rot, 4, "Z")
            @ Matrix.Translation((0, 0, ridge))
            @ Matrix.Rotation(-ROOF_PITCH, 4, "X")
        )
        finish(roof, name, mats["Roof_Shingles"], bevel=(0.01, 1), matrix=m)
    cap = Geo()
    cap.box((-XO - 0.32, -0.09, ridge + 0.06), (XO + 0.32, 0.09, ridge + 0.14))
    finish(cap, "Roof_Ridge", mats["Metal_Brass"], bevel=(0.02, 2))


def build_terrace(rng: random.Random, mats: dict) -> None:
    deck = Geo("plank_tone")  # boards run along world y: local x = world y, local y = -world x
    pitch, n = 0.125, int(2 * (XO + 0.02) / 0.125)
    for i in range(n):
        y0 = -(XO + 0.02) + i * pitch
        deck.box((YO, y0, -0.05), (TERRACE_Y + 0.04, y0 + pitch - 0.01, -0.02), rng.random())
    finish(
        deck,
        "Terrace_Deck",
        mats["Wood_Weathered"],
        bevel=(0.005, 1),
        matrix=Matrix.Rotation(math.pi / 2, 4, "Z"),
    )
    frame = Geo("plank_tone")
    for x in (-XO + 0.1, -0.05 - 1.3, 0.0, 1.3, XO - 0.1):  # joists under the deck
        frame.box((x - 0.05, -YO, -0.34), (x + 0.05, TERRACE_Y, -0.05), rng.random())
    frame.box((-XO - 0.02, TERRACE_Y - 0.1, -0.34), (XO + 0.02, TERRACE_Y + 0.04, -0.05))
    post = 0.045
    xs = [-XO + 0.05, -1.3, 0.0, 1.3, XO - 0.05]
    for x in xs:  # railing posts along the sea edge
        frame.box(
            (x - post, TERRACE_Y - post - 0.02, -0.3), (x + post, TERRACE_Y + post - 0.02, 1.06)
        )
    for y in (YO + 0.6, YO + 1.25):
        for x in (-XO + 0.05, XO - 0.05):
            frame.box((x - post, y - post, -0.3), (x + post, y + post, 1.06))
    yr = TERRACE_Y - 0.02
    for z, h, w in ((1.02, 0.05, 0.13), (0.62, 0.04, 0.07), (0.3, 0.04, 0.07)):
        frame.box((-XO, yr - w / 2, z), (XO, yr + w / 2, z + h), rng.random())
        frame.box((-XO + 0.05 - w / 2, YO, z), (-XO + 0.05 + w / 2, yr, z + h), rng.random())
        for a, b in ((YO, YO + 0.6), (YO + 1.25, yr)):  # gap for the ladder on the east side
            frame.box((XO - 0.05 - w / 2, a, z), (XO - 0.05 + w / 2, b, z + h), rng.random())
    finish(frame, "Terrace_Railing", mats["Wood_Weathered"], bevel=(0.006, 1))

    stilts = Geo("plank_tone")
    for x in (-XO + 0.1, 0.0, XO - 0.1):
        for y in (-YO + 0.1, 0.0, YO - 0.1, TERRACE_Y - 0.06):
            stilts.cylinder((x, y, -6.0), (x, y, -0.3), 0.12, 14, rng.random())
    for y in (-YO + 0.1, YO - 0.1):  # cross bracing between stilts, above the water
        for xa, xb in ((-XO + 0.1, 0.0), (0.0, XO - 0.1)):
            stilts.beam((xa, y, -0.45), (xb, y, -2.6), 0.08, 0.04, rng.random())
            stilts.beam((xa, y, -2.6), (xb, y, -0.45), 0.08, 0.04, rng.random())
    for x in (-XO + 0.1, XO - 0.1):
        for ya, yb in ((-YO + 0.1, 0.0), (0.0, YO - 0.1), (YO - 0.1, TERRACE_Y - 0.06)):
            stilts.beam((x, ya, -0.45), (x, yb, -2.6), 0.08, 0.04, rng.random())
    ladder_x, y0, y1 = XO + 0.07, YO + 0.72, YO + 1.13
    for y in (y0, y1):
        stilts.cylinder((ladder_x, y, -4.2), (ladder_x, y, 0.95), 0.03, 10, 0.3)
    for k in range(17):
        z = -3.9 + 0.3 * k
        stilts.cylinder((ladder_x, y0, z), (ladder_x, y1, z), 0.018, 8, 0.6)
    finish(stilts, "Stilts", mats["Wood_Weathered"], bevel=(0.01, 1))


def build_lights_and_markers(lamps: list) -> None:
    scene = bpy.context.scene
    coll = ensure_collection("Lights")
    sun_dir = Vector(
        (
            math.cos(SUN_ELEVATION) * math.sin(SUN_ROTATION),
            math.cos(SUN_ELEVATION) * math.cos(SUN_ROTATION),
            math.sin(SUN_ELEVATION),
        )
    )
    sun = bpy.data.lights.new("Sun", "SUN")
    sun.energy, sun.color, sun.angle = SUN_STRENGTH, SUN_COLOR, math.radians(0.6)
    ob = bpy.data.objects.new("Sun", sun)
    ob.location = sun_dir * 20.0
    ob.rotation_euler = (-sun_dir).to_track_quat("-Z", "Y").to_euler()  # shines along local -Z
    coll.objects.link(ob)
    probe = bpy.data.lights.new("probe", "POINT")
    probe.use_temperature, probe.temperature = True, 2700.0
    warm = Vector(probe.temperature_color)  # Blender's own blackbody colour for 2700 K
    bpy.data.lights.remove(probe)
    warm /= max(warm)
    for name, kind, loc, watts in lamps:
        li = bpy.data.lights.new(name, kind)
        li.energy, li.color, li.shadow_soft_size = watts, tuple(warm), 0.03
        if kind == "SPOT":
            li.spot_size, li.spot_blend = math.radians(130.0), 0.35
        ob = bpy.data.objects.new(name, li)
        ob.location = loc
        coll.objects.link(ob)

    world = bpy.data.worlds.new("Sky")
    scene.world = world
    nt = world.node_tree
    sky = nt.nodes.new("ShaderNodeTexSky")
    sky.sky_type = "MULTIPLE_SCATTERING"
    sky.sun_elevation, sky.sun_rotation, sky.sun_disc = SUN_ELEVATION, SUN_ROTATION, False
    sky.altitude = 10.0
    bg = nt.nodes["Background"]
    bg.inputs["Strength"].default_value = SKY_STRENGTH
    nt.links.new(sky.outputs["Color"], bg.inputs["Color"])

    mk = ensure_collection("Markers")

    def empty(name, role, loc, scale, kind="CUBE", **props):
        return marker_empty(mk, name, role, loc, scale, kind, **props)

    empty(
        "Sea",
        "sea",
        (0, 0, SEA_Z),
        (1, 1, 1),
        "PLAIN_AXES",
        ocean_extent=2000.0,
        wind_speed=8.0,
        wind_direction=250.0,
        amplitude=1.0,
        choppiness=1.2,
        patch_size=64.0,
    )
    empty("Camera_Box", "camera_box", (0.0, 0.95, 1.35), (2.35, 2.85, 1.05))
    empty("Probe_Room", "probe", (0.0, 0.0, 1.3), (RW / 2, RD / 2, RH / 2))
    empty(
        "Probe_Terrace", "probe", (0.0, (YO + TERRACE_Y) / 2, 1.3), (XO, (TERRACE_Y - YO) / 2, 1.3)
    )

    cams = ensure_collection("Cameras")
    presets = [  # name, location, target, vertical fov
        ("interior", (2.05, -1.85, 1.62), (-0.8, 1.6, 1.0), 72.0),
        ("window", (0.15, -0.85, 1.42), (-0.35, 3.5, 1.22), 62.0),
        ("mirror", (-0.45, -0.75, 1.55), (-2.5, 0.5, 1.42), 62.0),
        ("table", (-0.3, 0.5, 1.18), (-0.92, 1.2, 0.84), 60.0),
    ]
    for order, (name, loc, target, fov) in enumerate(presets):
        cd = bpy.data.cameras.new(name)
        cd.sensor_fit, cd.clip_start, cd.clip_end = "VERTICAL", 0.03, 4000.0
        cd.angle_y = math.radians(fov)
        ob = bpy.data.objects.new(name, cd)
        ob.location = loc
        ob.rotation_euler = (Vector(target) - Vector(loc)).to_track_quat("-Z", "Y").to_euler()
        ob["seacabin_order"] = order
        cams.objects.link(ob)
        if order == 0:
            scene.camera = ob


def configure_render() -> None:
    s = bpy.context.scene
    s.unit_settings.system, s.unit_settings.scale_length = "METRIC", 1.0
    s.render.engine = "CYCLES"
    s.cycles.samples, s.cycles.use_denoising = 128, True
    s.render.resolution_x, s.render.resolution_y = 1920, 1080
    s.view_settings.view_transform = "AgX"
    s.view_settings.exposure = 1.0


def main(out: Path) -> None:
    t0 = time.perf_counter()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    rng = random.Random(20240607)
    mats = build_materials()
    set_collection("Cabin")
    build_shell(rng, mats)
    build_walls(rng, mats)
    build_terrace(rng, mats)
    set_collection("Furniture")
    build_bed(mats)
    build_furniture(rng, mats)
    build_mirror(mats)
    set_collection("Props")
    build_props(mats)
    build_curtains(mats)
    set_collection("Lamps")
    lamps = build_lamps(mats)
    build_lights_and_markers(lamps)
    configure_render()
    out.parent.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(out.resolve()), compress=True)  # zstd: ~1 MB, not 5.5
    tris = sum(
        sum(len(p.vertices) - 2 for p in ob.data.polygons)
        for ob in bpy.data.objects
        if ob.type == "MESH"
    )
    print(f"build_cabin: {out} ({tris} triangles, {time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python blender_scripts/build_cabin.py OUT.blend")
    main(Path(sys.argv[1]))

"""Check an open .blend against the bake contract (assets_src/README.md), all rules at once.

`violations(scene, blend)` returns one line per broken rule, each naming the object, material or
marker and what is wrong, so an author fixes them all in one round. The markers step runs it
before reading anything, and every step that starts Cycles depends on the markers step, so no
Cycles work starts on a .blend that breaks the contract. The rules are the README's, in its
order: geometry, materials, lights, world, markers, cameras.
"""

from __future__ import annotations

import math
from pathlib import Path

import bpy
from mathutils import Vector

ROLE = "seacabin_role"
ROLES = ("mirror", "sea", "camera_box", "probe")
MAX_TRIANGLES = 150_000
MAX_LAMPS = 8
# Principled BSDF inputs the runtime's BRDF has no term for: they must stay 0 (and unlinked).
UNSUPPORTED_INPUTS = (
    "Transmission Weight",
    "Subsurface Weight",
    "Sheen Weight",
    "Coat Weight",
    "Anisotropic",
)
SEA_FIELDS = {  # custom property -> test a value must pass, what it must be
    "ocean_extent": (lambda v: v > 0, "> 0"),
    "wind_speed": (lambda v: v > 0, "> 0"),
    "wind_direction": (math.isfinite, "finite"),
    "amplitude": (lambda v: v >= 0, ">= 0"),
    "choppiness": (lambda v: v >= 0, ">= 0"),
    "patch_size": (lambda v: v > 0, "> 0"),
}
SUN_MATCH_DEGREES = 1.0  # the sky texture's sun and the SUN lamp may differ this much


def render_objects(scene, kind: str) -> list:
    return sorted(
        (o for o in scene.objects if o.type == kind and not o.hide_render), key=lambda o: o.name
    )


def suns(scene) -> list:
    return [o for o in render_objects(scene, "LIGHT") if o.data.type == "SUN"]


def use_render_levels(scene) -> None:
    """Evaluate modifiers as a render does: render visibility and render subdivision levels."""
    for obj in scene.objects:
        for mod in obj.modifiers:
            mod.show_viewport = mod.show_render
            if mod.type in ("SUBSURF", "MULTIRES"):
                mod.levels = mod.render_levels
            if mod.type == "MULTIRES":
                mod.sculpt_levels = mod.render_levels


def _upstream(socket, seen=None):
    """Every (node, output socket) that feeds `socket`, through any chain of nodes."""
    seen = set() if seen is None else seen
    for link in socket.links:
        key = (link.from_node.name, link.from_socket.identifier)
        if key in seen:
            continue
        seen.add(key)
        yield link.from_node, link.from_socket
        for inp in link.from_node.inputs:
            yield from _upstream(inp, seen)


def reads_image_by_uv(material) -> str | None:
    """The name of an image the material looks up through UV coordinates, else None."""
    tree = material.node_tree
    if tree is None:
        return None
    for node in sorted(tree.nodes, key=lambda n: n.name):
        if node.type != "TEX_IMAGE" or node.image is None:
            continue
        vector = node.inputs["Vector"]
        if not vector.is_linked:
            return node.image.name  # an unlinked Vector means the UV map
        for src, out in _upstream(vector):
            if src.type == "UVMAP" or (src.type == "TEX_COORD" and out.identifier == "UV"):
                return node.image.name
    return None


def _geometry(scene, blend: str) -> list[str]:
    problems = []
    meshes = render_objects(scene, "MESH")
    if not meshes:
        problems.append("the scene has no render-visible mesh")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    triangles = 0
    for obj in meshes:
        if len(obj.data.polygons) == 0:
            problems.append(f"mesh '{obj.name}' has no faces")
            continue
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        mesh.calc_loop_triangles()
        triangles += len(mesh.loop_triangles)
        evaluated.to_mesh_clear()
        if obj.data.uv_layers:
            continue
        for mat in sorted({m for m in obj.data.materials if m}, key=lambda m: m.name):
            image = reads_image_by_uv(mat)
            if image:
                problems.append(
                    f"mesh '{obj.name}' has no UV map but its material '{mat.name}' reads "
                    f"image '{image}' by UV (add a UV map)"
                )
    if triangles > MAX_TRIANGLES:
        problems.append(f"the scene has {triangles} triangles (at most {MAX_TRIANGLES})")
    for image in sorted(bpy.data.images, key=lambda i: i.name):
        if image.source == "FILE" and not image.packed_file and image.users:
            path = Path(bpy.path.abspath(image.filepath))
            if not path.is_file():
                problems.append(
                    (str(path), f"image '{image.name}' used by {Path(blend).name} does not exist")
                )
    return problems


def _materials(scene) -> list[str]:
    problems = []
    used = {m for o in render_objects(scene, "MESH") for m in o.data.materials if m}
    for mat in sorted(used, key=lambda m: m.name):
        tree = mat.node_tree
        outputs = [n for n in tree.nodes if n.type == "OUTPUT_MATERIAL"] if tree else []
        if not any(o.inputs["Surface"].is_linked for o in outputs):
            problems.append(f"material '{mat.name}' has no shader wired to its Material Output")
            continue
        for node in sorted(tree.nodes, key=lambda n: n.name):
            if node.type != "BSDF_PRINCIPLED":
                continue
            for name in UNSUPPORTED_INPUTS:
                sock = node.inputs.get(name)
                if sock is not None and (sock.is_linked or sock.default_value > 0):
                    problems.append(
                        f"material '{mat.name}': '{name}' must be 0 (the runtime has no such term)"
                    )
    return problems


def _lights(scene) -> list[str]:
    problems = []
    sun_lamps = suns(scene)
    if not sun_lamps:
        problems.append("the scene has no sun lamp (a light of type SUN is required)")
    elif len(sun_lamps) > 1:
        # Refused rather than one used and the rest dropped: Cycles would render them all.
        names = ", ".join(f"'{o.name}'" for o in sun_lamps)
        problems.append(f"the scene has {len(sun_lamps)} SUN lamps ({names}); exactly one")
    lamps = []
    for obj in render_objects(scene, "LIGHT"):
        light = obj.data
        if light.type in ("POINT", "SPOT"):
            lamps.append(obj)
        elif light.type != "SUN":
            problems.append(f"light '{obj.name}' is of type {light.type} (only SUN, POINT, SPOT)")
        if light.use_temperature:
            problems.append(f"light '{obj.name}' uses Temperature; set its colour instead")
    if len(lamps) > MAX_LAMPS:
        problems.append(f"the scene has {len(lamps)} POINT/SPOT lamps (at most {MAX_LAMPS})")
    return problems


def _world_hdri(world, env) -> list:
    """An Environment Texture world: one linked equirectangular image, lit at a constant
    strength, with the default mapping (the bake reads the image's pixels itself)."""
    where = f"world '{world.name}'"
    if env.image is None:
        return [f"{where}: its Environment Texture has no image"]
    problems = []
    if env.projection != "EQUIRECTANGULAR":
        problems.append(f"{where}: the Environment Texture is {env.projection}, not equirect")
    if env.inputs["Vector"].is_linked:
        problems.append(
            f"{where}: the Environment Texture's Vector input is linked (rotate the "
            "image itself, and the SUN lamp with it)"
        )
    bgs = [n for n in world.node_tree.nodes if n.type == "BACKGROUND"]
    if len(bgs) != 1 or bgs[0].inputs["Strength"].is_linked:
        problems.append(f"{where}: an HDRI world needs one Background node, strength unlinked")
    if env.image.packed_file is not None:  # a missing file: _geometry's image check names it
        problems.append(f"{where}: image '{env.image.name}' is packed; keep the HDRI as a file")
    return problems


def _world(scene) -> list[str]:
    world = scene.world
    tree = world.node_tree if world is not None else None
    env = next((n for n in tree.nodes if n.type == "TEX_ENVIRONMENT"), None) if tree else None
    if env is not None:
        if any(n.type == "TEX_SKY" for n in tree.nodes):
            return [f"world '{world.name}': both a Sky Texture and an Environment Texture"]
        return _world_hdri(world, env)
    sky = next((n for n in tree.nodes if n.type == "TEX_SKY"), None) if tree else None
    sun_lamps = suns(scene)
    if sky is None or not sun_lamps:
        return []  # no sky world: the bake's physical sky is used
    problems = []
    if sky.sun_disc:
        problems.append(f"world '{world.name}': turn the sky's sun_disc off (the SUN lamp is it)")
    e, r = sky.sun_elevation, sky.sun_rotation
    sky_dir = Vector((math.cos(e) * math.sin(r), math.cos(e) * math.cos(r), math.sin(e)))
    toward = sun_lamps[0].matrix_world.to_3x3() @ Vector((0.0, 0.0, 1.0))
    angle = math.degrees(sky_dir.angle(toward.normalized(), 0.0))
    if angle > SUN_MATCH_DEGREES:
        problems.append(
            f"world '{world.name}': the sky's sun is {angle:.1f}° from SUN lamp "
            f"'{sun_lamps[0].name}' (set sun_elevation and sun_rotation to match it)"
        )
    return problems


def box_of(obj) -> tuple[Vector, Vector]:
    """World box of a CUBE empty: location ± scale × display size (Blender axes)."""
    loc = obj.matrix_world.translation
    half = Vector([abs(s) * obj.empty_display_size for s in obj.matrix_world.to_scale()])
    return loc - half, loc + half


def _inside(p, box, margin: float = 1e-6) -> bool:
    lo, hi = box
    return all(lo[i] - margin <= p[i] <= hi[i] + margin for i in range(3))


def capture_point(probe) -> Vector:
    """A probe's capture point: `capture_point` (world, m) if given, else its location."""
    if "capture_point" in probe:
        return Vector([float(v) for v in probe["capture_point"]])
    return probe.matrix_world.translation.copy()


def _box_empty(obj, role: str) -> list[str]:
    problems = []
    if obj.type != "EMPTY" or obj.empty_display_type != "CUBE":
        problems.append(f"{role} '{obj.name}' must be an empty with display type CUBE")
    elif obj.matrix_world.to_quaternion().angle > 1e-4:
        problems.append(f"{role} '{obj.name}' is rotated (boxes are axis-aligned)")
    return problems


def _markers(scene) -> list[str]:
    problems = []
    by_role: dict[str, list] = {r: [] for r in ROLES}
    for obj in sorted(scene.objects, key=lambda o: o.name):
        role = obj.get(ROLE)
        if role is None:
            continue
        if role not in ROLES:
            problems.append(f"object '{obj.name}' has unknown seacabin_role '{role}'")
            continue
        by_role[role].append(obj)
    for obj in by_role["mirror"]:
        if obj.type != "MESH" or not obj.data.polygons:
            problems.append(f"mirror '{obj.name}' must be a mesh with faces")
    if len(by_role["sea"]) > 1:
        names = ", ".join(f"'{o.name}'" for o in by_role["sea"])
        problems.append(f"there are {len(by_role['sea'])} sea markers ({names}); at most one")
    for obj in by_role["sea"]:
        if obj.type != "EMPTY":
            problems.append(f"sea '{obj.name}' must be an empty")
        for key, (ok, what) in SEA_FIELDS.items():
            if key not in obj:
                continue
            value = obj[key]
            if not isinstance(value, int | float) or not math.isfinite(value) or not ok(value):
                problems.append(f"sea '{obj.name}': {key} must be a number {what}, not {value!r}")
    boxes = by_role["camera_box"]
    if len(boxes) != 1:
        problems.append(f"the scene needs exactly one camera_box marker, it has {len(boxes)}")
    for obj in boxes:
        problems += _box_empty(obj, "camera_box")
    for obj in by_role["probe"]:
        found = _box_empty(obj, "probe")
        problems += found
        if not found and not _inside(capture_point(obj), box_of(obj)):
            problems.append(f"probe '{obj.name}': its capture point is outside its box")
    return problems


def _cameras(scene) -> list[str]:
    cameras = render_objects(scene, "CAMERA")
    if not cameras:
        return ["the scene has no camera (every camera object is a viewer preset; add one)"]
    problems = []
    boxes = [o for o in scene.objects if o.get(ROLE) == "camera_box" and o.type == "EMPTY"]
    for cam in cameras:
        if cam.data.type != "PERSP":
            problems.append(f"camera '{cam.name}' is {cam.data.type}; presets are perspective")
        if len(boxes) == 1 and not _inside(cam.matrix_world.translation, box_of(boxes[0])):
            p = cam.matrix_world.translation
            problems.append(
                f"camera '{cam.name}' at ({p.x:.2f}, {p.y:.2f}, {p.z:.2f}) is outside "
                f"camera_box '{boxes[0].name}'"
            )
    return problems


def violations(scene, blend: str) -> list[tuple[str, str]]:
    """Every way the open scene breaks the contract as (file, problem) pairs, the file being
    the .blend or a missing image it names (empty: the scene follows the contract)."""
    found = [
        *_geometry(scene, blend),
        *_materials(scene),
        *_lights(scene),
        *_world(scene),
        *_markers(scene),
        *_cameras(scene),
    ]
    return [p if isinstance(p, tuple) else (blend, p) for p in found]

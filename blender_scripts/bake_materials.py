"""Cycles bakes of every material into plain maps, inside Blender.

Per material: base colour, roughness and metallic (the shader's own inputs routed to an Emission
shader and baked as EMIT, so the value is exact and not weighted by lighting or by 1 - metallic
as a DIFFUSE colour bake would be), the emitted radiance (Emission Color times Emission Strength,
baked as EMIT the same way: linear W/(m^2 sr), may exceed 1), the tangent-space shading normal
(NORMAL: the closure normal, so Bump and Normal Map nodes are in it) and ambient occlusion (AO,
rays of length ao_distance).

All users of a material bake into one image through the UV map BAKE_UV (prepare_meshes.py made
their triangles disjoint there), all at once on the bake proxy (bake_proxy.py), each user
through its own copy of the material (its shader reads its own object). No bake margin: the
parent pads every empty texel (bake/steps/scene.py). Coverage comes from alpha: the images
start at alpha 0 and a bake writes alpha 1 into the texels it covers.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np
from bake_proxy import BAKE_UV, localize, make_proxy, remove_proxy
from job import report
from material_passes import EMIT_PASSES, PASSES

_BSDFS = {"BSDF_PRINCIPLED", "BSDF_DIFFUSE", "BSDF_GLOSSY", "BSDF_METALLIC", "BSDF_SHEEN"}
_CHANNEL_INPUT = {
    "BSDF_PRINCIPLED": {
        "base_color": "Base Color",
        "roughness": "Roughness",
        "metallic": "Metallic",
        "emission": "Emission Color",
        "emission_strength": "Emission Strength",
    },
    "EMISSION": {"emission": "Color", "emission_strength": "Strength"},
    "BSDF_DIFFUSE": {"base_color": "Color"},
    "BSDF_GLOSSY": {"base_color": "Color", "roughness": "Roughness"},
    "BSDF_METALLIC": {"base_color": "Base Color", "roughness": "Roughness"},
    "BSDF_SHEEN": {"base_color": "Color"},
}
# What a shader without such an input means in glTF terms (a diffuse surface: rough, dielectric).
_CHANNEL_DEFAULT = {
    "BSDF_DIFFUSE": {"roughness": 1.0, "metallic": 0.0},
    "BSDF_SHEEN": {"roughness": 1.0, "metallic": 0.0},
    "BSDF_GLOSSY": {"metallic": 1.0},
    "BSDF_METALLIC": {"metallic": 1.0},
}
_FALLBACK = {"base_color": 0.8, "roughness": 0.5, "metallic": 0.0}
_MIX = {
    "base_color": ("RGBA", "Color"),
    "emission": ("RGBA", "Color"),
    "normal": ("VECTOR", "Vector"),
}


@dataclass
class Target:
    material: bpy.types.Material  # the original
    copy: bpy.types.Material  # this object's copy, holding the target image
    obj: bpy.types.Object
    slot: int
    image: bpy.types.Image
    emission: bpy.types.Node  # Surface for the EMIT passes (and for AO: no shading needed)
    diffuse: bpy.types.Node  # Surface for the NORMAL pass: carries only the shading normal
    output: bpy.types.Node
    surface: bpy.types.NodeSocket | None  # what the output's Surface was linked to


def _through_reroutes(socket):
    while socket is not None and socket.node.type == "REROUTE":
        links = socket.node.inputs[0].links
        socket = links[0].from_socket if links else None
    return socket


def _linked(socket):
    return socket.links[0].from_socket if socket.links else None


def _mix(tree, fac, a, b, channel: str):
    data_type, kind = _MIX.get(channel, ("FLOAT", "Float"))
    mix = tree.nodes.new("ShaderNodeMix")
    mix.data_type = data_type
    inputs = {s.identifier: s for s in mix.inputs}
    _connect(tree, _linked(fac) or fac.default_value, inputs["Factor_Float"])
    _connect(tree, a, inputs[f"A_{kind}"])
    _connect(tree, b, inputs[f"B_{kind}"])
    return next(s for s in mix.outputs if s.identifier == f"Result_{kind}")


def _value(tree, socket, channel: str, warn: list[str]):
    """A socket or a constant giving `channel` of the shader that feeds `socket`. For
    'normal' the answer is a world-space normal socket, or None: the surface's own normal."""
    socket = _through_reroutes(socket)
    node = socket.node if socket is not None else None
    if node is not None and node.type == "MIX_SHADER":
        a = _value(tree, _linked(node.inputs[1]), channel, warn)
        b = _value(tree, _linked(node.inputs[2]), channel, warn)
        if channel == "normal":
            if a is None and b is None:
                return None
            geometry = tree.nodes.new("ShaderNodeNewGeometry").outputs["Normal"]
            a, b = a or geometry, b or geometry
        return _mix(tree, node.inputs["Fac"], a, b, channel)
    if channel == "normal":
        return (
            _linked(node.inputs["Normal"]) if node is not None and "Normal" in node.inputs else None
        )
    if channel == "emission":
        return _emission(tree, node)
    if node is None:
        return _FALLBACK[channel]
    name = _CHANNEL_INPUT.get(node.type, {}).get(channel)
    if name is None:
        if channel in _CHANNEL_DEFAULT.get(node.type, {}):
            return _CHANNEL_DEFAULT[node.type][channel]
        warn.append(f"{node.type} has no {channel}; baked {_FALLBACK[channel]} instead")
        return _FALLBACK[channel]
    inp = node.inputs[name]
    return _linked(inp) or inp.default_value


def _emission(tree, node):
    """Emitted radiance of one shader node: colour times strength (0 for a pure BSDF)."""
    names = _CHANNEL_INPUT.get(node.type if node is not None else "", {})
    if "emission" not in names:
        return 0.0
    color, strength = (node.inputs[names[k]] for k in ("emission", "emission_strength"))
    if not color.links and not strength.links:
        return [c * strength.default_value for c in color.default_value[:3]]
    scale = tree.nodes.new("ShaderNodeVectorMath")
    scale.operation = "SCALE"
    _connect(tree, _linked(color) or color.default_value, scale.inputs["Vector"])
    _connect(tree, _linked(strength) or strength.default_value, scale.inputs["Scale"])
    return scale.outputs["Vector"]


def _connect(tree, value, socket) -> None:
    if isinstance(value, bpy.types.NodeSocket):
        tree.links.new(value, socket)
    elif socket.type == "RGBA":
        v = list(value) if hasattr(value, "__len__") else [value] * 3
        socket.default_value = (*v[:3], 1.0)
    elif socket.type == "VECTOR":
        socket.default_value = tuple(value)[:3]
    else:
        socket.default_value = value if not hasattr(value, "__len__") else value[0]


def _targets(objects, resolution: int, warn: dict[str, list[str]]) -> list[Target]:
    """A material copy for every used (object, slot), targeting its material's image."""
    targets = []
    images: dict[str, bpy.types.Image] = {}
    for obj in objects:
        used = set(np.unique([p.material_index for p in obj.data.polygons]).tolist())
        for slot, mat in enumerate(obj.data.materials):
            if mat is None or slot not in used:
                continue
            if mat.name not in images:
                image = bpy.data.images.new(
                    f"seacabin-bake:{mat.name}",
                    resolution,
                    resolution,
                    alpha=True,
                    float_buffer=True,
                )
                image.colorspace_settings.is_data = True
                images[mat.name] = image
            copy = mat.copy()
            copy.name = f"seacabin-bake:{mat.name}:{obj.name}"
            tree = copy.node_tree
            localize(tree, obj, warn.setdefault(mat.name, []))
            output = tree.get_output_node("CYCLES")
            if output is None:
                output = tree.nodes.new("ShaderNodeOutputMaterial")
            links = output.inputs["Surface"].links
            node = tree.nodes.new("ShaderNodeTexImage")
            node.image = images[mat.name]
            tree.nodes.active = node  # the bake target
            emission = tree.nodes.new("ShaderNodeEmission")
            emission.inputs["Strength"].default_value = 1.0
            diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
            surface = links[0].from_socket if links else None
            targets.append(
                Target(mat, copy, obj, slot, images[mat.name], emission, diffuse, output, surface)
            )
    return targets


def _route(t: Target, channel: str, warn: list[str]) -> None:
    """Link the Surface to a shader that makes the pass `channel` cheap and exact: Emission of
    the channel's value (EMIT), a Diffuse BSDF with only the normal network (NORMAL), plain
    Emission for AO (the occlusion rays need no shading)."""
    tree = t.copy.node_tree
    surface = t.output.inputs["Surface"]
    for link in list(surface.links):
        tree.links.remove(link)
    if channel == "ao":
        _connect(tree, 0.0, t.emission.inputs["Color"])
        tree.links.new(t.emission.outputs["Emission"], surface)
        return
    if channel == "normal":
        for link in list(t.diffuse.inputs["Normal"].links):
            tree.links.remove(link)
        normal = _value(tree, t.surface, "normal", warn)
        if normal is not None:
            tree.links.new(normal, t.diffuse.inputs["Normal"])
        tree.links.new(t.diffuse.outputs["BSDF"], surface)
        return
    for link in list(t.emission.inputs["Color"].links):
        tree.links.remove(link)
    _connect(tree, _value(tree, t.surface, channel, warn), t.emission.inputs["Color"])
    tree.links.new(t.emission.outputs["Emission"], surface)


def _setup_cycles(scene, threads: int, ao_distance: float):
    """Cycles on the CPU, fixed seed; a bare world (no pass here reads it, and a sky texture
    costs a precomputation per sync) that holds the AO ray length. Returns what to restore."""
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.seed = 0
    cycles.use_animated_seed = False
    cycles.use_denoising = False
    # Blender's defaults, which the bakes used to take from the .blend: fixed here so that a
    # .blend's own render settings do not change the maps. (In a bake the threshold does not
    # act: AO next to a wall came out equally noisy at 0.002, 0.01 and 1.0.)
    cycles.use_adaptive_sampling = True
    cycles.adaptive_threshold = 0.01
    cycles.adaptive_min_samples = 0
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    world, scene.world = scene.world, bpy.data.worlds.new("seacabin-bake-world")
    scene.world.light_settings.distance = ao_distance
    return world


def bake_materials(
    scene,
    objects,
    job: dict,
    on_pass: Callable[[], None] = lambda: None,
    passes: tuple[str, ...] = PASSES,
) -> dict[str, dict[str, np.ndarray]]:
    """Bake `passes` of every used material; return material name -> pass -> top-down
    (H, W, C) float32, plus 'coverage' (H, W) bool. `on_pass` is called after each bake."""
    res = int(job["resolution"])
    world = _setup_cycles(scene, int(job.get("threads", 2)), float(job["ao_distance"]))
    warnings: dict[str, list[str]] = {}
    targets = _targets(objects, res, warnings)
    maps: dict[str, dict[str, np.ndarray]] = {}
    if not targets:
        return maps
    proxy, originals = make_proxy(scene, [(t.obj, t.slot, t.copy) for t in targets])
    bpy.ops.object.select_all(action="DESELECT")
    proxy.select_set(True)
    bpy.context.view_layer.objects.active = proxy
    blank = np.zeros(res * res * 4, np.float32)
    images = {t.material.name: t.image for t in targets}
    for name in passes:
        t0 = time.perf_counter()
        emit = name in EMIT_PASSES
        for t in targets:
            _route(t, name, warnings.setdefault(t.material.name, []))
        for image in images.values():
            image.pixels.foreach_set(blank)
        scene.cycles.samples = int(job["ao_samples"] if name == "ao" else job["samples"])
        bpy.ops.object.bake(
            type="EMIT" if emit else name.upper(),
            normal_space="TANGENT",
            margin=0,
            use_clear=False,
            uv_layer=BAKE_UV,
            target="IMAGE_TEXTURES",
        )
        for mat, image in images.items():
            px = np.empty(res * res * 4, np.float32)
            image.pixels.foreach_get(px)
            px = px.reshape(res, res, 4)[::-1]  # Blender rows run bottom-up, PNG rows top-down
            m = maps.setdefault(mat, {"coverage": px[:, :, 3] > 0.5})
            rgb = name in ("base_color", "emission", "normal")
            m[name] = np.ascontiguousarray(px[:, :, : 3 if rgb else 1])
        report(
            f"baked {name} for {len(maps)} materials at {res}², {scene.cycles.samples} samples: "
            f"{time.perf_counter() - t0:.1f} s"
        )
        on_pass()
    for mat, warn in sorted(warnings.items()):
        for w in sorted(set(warn)):
            report(f"material '{mat}': {w}")
    remove_proxy(proxy, originals)
    for t in targets:
        bpy.data.materials.remove(t.copy)
    for image in images.values():
        bpy.data.images.remove(image)
    bake_world, scene.world = scene.world, world
    bpy.data.worlds.remove(bake_world)
    return maps


def save_maps(maps: dict[str, dict[str, np.ndarray]], folder: Path) -> dict[str, str]:
    """One .npz per material; returns material name -> file name."""
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    for i, (mat, planes) in enumerate(sorted(maps.items())):
        fname = f"material_{i:03d}.npz"
        np.savez(folder / fname, **planes)
        files[mat] = fname
    return files

"""Post-process the exported glTF (plain JSON and numpy, no bpy): baked materials, tangents.

Each baked material becomes: baseColorTexture = <name>_base.png (sRGB), normalTexture =
<name>_normal.png (tangent space, OpenGL +Y as glTF wants), and occlusionTexture and
metallicRoughnessTexture both = <name>_arm.png (R = AO, G = roughness, B = metallic: glTF reads
occlusion from R and roughness/metallic from G/B). Factors are 1: the maps hold the values.
An emitting material also gets emissiveTexture = <name>_emissive.png (sRGB, radiance over its
brightest texel), emissiveFactor = 1 and KHR_materials_emissive_strength = that brightest
radiance (W/(m^2 sr), the .blend's Emission Color times Emission Strength).
The scene markers go into asset.extras["markers"].

MikkTSpace gives a zero tangent where a vertex touches only triangles of zero UV area (slivers
that get no texel); glTF requires unit tangents, so those get any unit vector perpendicular to
the normal (the normal map is flat there, so the frame's rotation does not matter).
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

# glTF sampler enums (glTF 2.0 spec, 5.26): LINEAR, LINEAR_MIPMAP_LINEAR, REPEAT.
_SAMPLER = {"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}
EMISSIVE_STRENGTH = "KHR_materials_emissive_strength"


@dataclass(frozen=True)
class MaterialTextures:
    base_color: str  # paths relative to the .gltf
    normal: str
    arm: str
    emissive: str | None = None  # absent when the material emits nothing
    emissive_strength: float = 0.0


def apply_baked_materials(
    gltf_path: Path, textures: dict[str, MaterialTextures], markers: dict | None
) -> list[str]:
    """Rewrite `gltf_path` in place; return the names of materials that got no textures."""
    gltf_path = Path(gltf_path)
    doc = json.loads(gltf_path.read_text())
    images: list[dict] = []
    index_of: dict[str, int] = {}

    def texture(uri: str) -> int:
        if uri not in index_of:
            index_of[uri] = len(images)
            images.append({"uri": uri, "mimeType": "image/png"})
        return index_of[uri]

    untextured = []
    for mat in doc.get("materials", []):
        tex = textures.get(mat.get("name", ""))
        for key in ("emissiveTexture", "normalTexture", "occlusionTexture"):  # ours replace them
            mat.pop(key, None)
        if tex is None:
            untextured.append(mat.get("name", ""))
            continue
        arm = texture(tex.arm)
        mat["pbrMetallicRoughness"] = {
            "baseColorTexture": {"index": texture(tex.base_color)},
            "metallicRoughnessTexture": {"index": arm},
        }
        mat["normalTexture"] = {"index": texture(tex.normal)}
        mat["occlusionTexture"] = {"index": arm}
        mat.pop("emissiveFactor", None)
        extensions = mat.get("extensions", {})
        extensions.pop(EMISSIVE_STRENGTH, None)
        if tex.emissive:
            mat["emissiveTexture"] = {"index": texture(tex.emissive)}
            mat["emissiveFactor"] = [1.0, 1.0, 1.0]
            if tex.emissive_strength != 1.0:
                extensions[EMISSIVE_STRENGTH] = {"emissiveStrength": tex.emissive_strength}
        if extensions:
            mat["extensions"] = extensions
        else:
            mat.pop("extensions", None)
    # Texture i samples image i; the exporter wrote none of its own (plain_materials).
    doc["images"] = images
    doc["textures"] = [{"sampler": 0, "source": i} for i in range(len(images))]
    doc["samplers"] = [dict(_SAMPLER)]
    if not images:
        for key in ("images", "textures", "samplers"):
            doc.pop(key)
    used = [e for e in doc.get("extensionsUsed", []) if e != EMISSIVE_STRENGTH]
    if any(EMISSIVE_STRENGTH in m.get("extensions", {}) for m in doc.get("materials", [])):
        used.append(EMISSIVE_STRENGTH)
    if used:
        doc["extensionsUsed"] = used
    else:
        doc.pop("extensionsUsed", None)
    if markers is not None:
        doc.setdefault("asset", {}).setdefault("extras", {})["markers"] = markers
    gltf_path.write_text(json.dumps(doc, indent=1) + "\n")
    if untextured:
        log.warning("%s: materials without baked textures: %s", gltf_path, ", ".join(untextured))
    return untextured


def _view(doc: dict, accessor: int, buffers: dict[int, bytearray]) -> np.ndarray:
    """A writable float32 (count, width) view of a tightly packed float accessor."""
    acc = doc["accessors"][accessor]
    view = doc["bufferViews"][acc["bufferView"]]
    width = {"VEC3": 3, "VEC4": 4}[acc["type"]]
    if acc["componentType"] != 5126 or view.get("byteStride", 4 * width) != 4 * width:
        raise ValueError(f"accessor {accessor} is not tightly packed float32")
    offset = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    data = np.frombuffer(buffers[view["buffer"]], np.float32, acc["count"] * width, offset)
    return data.reshape(acc["count"], width)


def fix_tangents(gltf_path: Path) -> int:
    """Replace zero-length TANGENTs in the .bin beside `gltf_path`; return how many."""
    gltf_path = Path(gltf_path)
    doc = json.loads(gltf_path.read_text())
    buffers = {
        i: bytearray((gltf_path.parent / b["uri"]).read_bytes())
        for i, b in enumerate(doc.get("buffers", []))
    }
    fixed = 0
    for mesh in doc.get("meshes", []):
        for prim in mesh["primitives"]:
            attrs = prim["attributes"]
            if "TANGENT" not in attrs or "NORMAL" not in attrs:
                continue
            tangent = _view(doc, attrs["TANGENT"], buffers)
            bad = np.linalg.norm(tangent[:, :3], axis=1) < 0.5
            if not bad.any():
                continue
            normal = _view(doc, attrs["NORMAL"], buffers)[bad].astype(np.float64)
            helper = np.where(np.abs(normal[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
            t = np.cross(normal, helper)
            t /= np.linalg.norm(t, axis=1, keepdims=True)
            tangent[bad] = np.column_stack([t, np.ones(len(t))]).astype(np.float32)
            fixed += int(bad.sum())
            log.info("%s: %d zero tangents of mesh %r replaced", gltf_path, bad.sum(), mesh["name"])
    if fixed:
        for i, b in enumerate(doc["buffers"]):
            (gltf_path.parent / b["uri"]).write_bytes(bytes(buffers[i]))
    return fixed

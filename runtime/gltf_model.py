"""glTF 2.0 to numpy: meshes in world space, materials, punctual lights. No GL here.

pygltflib parses the JSON; this module only walks the node tree and decodes accessors, so that
the shadow bake and the tests can use the same geometry as the viewer.
"""

from __future__ import annotations

import base64
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote

import numpy as np
import pygltflib

_COMPONENT = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


class GltfError(Exception):
    """A glTF the loader cannot use: `.problem`, and `.path` once load_model names the file."""

    def __init__(self, problem: str, path: Path | str | None = None) -> None:
        self.problem = problem
        self.path = Path(path) if path is not None else None
        super().__init__(problem if self.path is None else f"{self.path}: {problem}")


@dataclass
class TextureRef:
    image: Path
    srgb: bool
    texcoord: int = 0
    scale: float = 1.0  # normalTexture.scale or occlusionTexture.strength


@dataclass
class Material:
    name: str
    base_color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    metallic: float = 1.0
    roughness: float = 1.0
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)  # factor times emissive strength
    emissive_texture: TextureRef | None = None
    base_color_texture: TextureRef | None = None
    metallic_roughness_texture: TextureRef | None = None
    normal_texture: TextureRef | None = None
    occlusion_texture: TextureRef | None = None
    double_sided: bool = False
    alpha_mode: str = "OPAQUE"
    extras: dict = field(default_factory=dict)


@dataclass
class Primitive:
    mesh_name: str
    node_name: str
    positions: np.ndarray  # (n, 3) float32, world space
    normals: np.ndarray  # (n, 3) world space
    tangents: np.ndarray  # (n, 4) world space xyz + handedness w
    uvs: np.ndarray  # (n, 2)
    indices: np.ndarray  # (m,) uint32
    lightmap_uvs: np.ndarray | None  # (n, 2) TEXCOORD_1, the lightmap atlas; None without
    material: int  # index into Model.materials
    extras: dict = field(default_factory=dict)  # the node's extras (Blender custom properties)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.positions.min(axis=0), self.positions.max(axis=0)


@dataclass
class Light:
    name: str
    type: str  # point | spot | directional
    color: tuple[float, float, float]
    # Radiometric, as Cycles renders: W/sr for point/spot, W/m^2 for directional. The glTF holds
    # KHR_lights_punctual's candela and lux; _light divides by LUMENS_PER_WATT once.
    intensity: float
    position: np.ndarray
    direction: np.ndarray  # direction the light travels (spot, directional)
    range: float | None = None
    inner_cone: float = 0.0
    outer_cone: float = np.pi / 4


@dataclass
class CameraNode:
    """A glTF perspective camera placed in the world (it looks down its local -Z, +Y up)."""

    name: str
    yfov: float  # vertical field of view, radians
    aspect: float | None
    znear: float
    zfar: float | None
    world: np.ndarray  # (4, 4) camera-to-world


@dataclass
class Model:
    primitives: list[Primitive]
    materials: list[Material]
    lights: list[Light]
    cameras: list[CameraNode] = field(default_factory=list)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.min([p.bounds()[0] for p in self.primitives], axis=0)
        hi = np.max([p.bounds()[1] for p in self.primitives], axis=0)
        return lo, hi


def _floats(value, n: int, what: str) -> list[float] | None:
    """A JSON list of n finite numbers, or None when absent; GltfError otherwise."""
    if value is None:
        return None
    ok = isinstance(value, list | tuple) and len(value) == n
    ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    if not ok or not np.all(np.isfinite(np.asarray(value, np.float64))):
        raise GltfError(f"{what} must be {n} finite numbers, not {value!r}"[:200])
    return [float(v) for v in value]


def _int(value, what: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise GltfError(f"{what} must be a non-negative integer, not {value!r}"[:200])
    return value


def _item(seq, index, what: str):
    """seq[index] for a glTF index, GltfError when it points at nothing."""
    seq = seq if isinstance(seq, list) else []
    index = _int(index, f"{what} index")
    if index >= len(seq):
        raise GltfError(f"{what} {index} does not exist (the file has {len(seq)})")
    return seq[index]


def _dict(value) -> dict:
    return value if isinstance(value, dict) else {}


def _node_matrix(node: pygltflib.Node, index: int) -> np.ndarray:
    matrix = _floats(node.matrix or None, 16, f"node {index} matrix")
    if matrix is not None:
        return np.asarray(matrix, dtype=np.float64).reshape(4, 4).T
    t = np.eye(4)
    translation = _floats(node.translation or None, 3, f"node {index} translation")
    if translation:
        t[:3, 3] = translation
    r = np.eye(4)
    rotation = _floats(node.rotation or None, 4, f"node {index} rotation")
    if rotation:
        x, y, z, w = rotation
        r[:3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    s = np.eye(4)
    scale = _floats(node.scale or None, 3, f"node {index} scale")
    if scale:
        s[0, 0], s[1, 1], s[2, 2] = scale
    return t @ r @ s


class _Reader:
    def __init__(
        self, gltf: pygltflib.GLTF2, base: Path, confine: Callable[[Path], Path] | None
    ) -> None:
        self.gltf, self.base, self.confine = gltf, base, confine
        self._buffers: dict[int, bytes] = {}

    def local_file(self, uri, what: str) -> Path:
        """A relative URI inside the glTF's folder (a baked set never points outside itself)."""
        if not isinstance(uri, str) or not uri or uri.startswith("/") or "\\" in uri:
            raise GltfError(f"{what} has an unusable uri {uri!r}"[:200])
        path = (self.base / unquote(uri)).resolve()
        if not path.is_relative_to(self.base.resolve()):
            raise GltfError(f"{what} uri {uri!r} points outside the glTF's folder"[:200])
        return self.confine(path) if self.confine else path

    def buffer(self, index: int) -> bytes:
        if index not in self._buffers:
            buf = _item(self.gltf.buffers, index, "buffer")
            uri = buf.uri
            if uri is None:
                data = self.gltf.binary_blob()
                if data is None:
                    raise GltfError(f"buffer {index} has no uri and the file no binary chunk")
            elif isinstance(uri, str) and uri.startswith("data:"):
                try:
                    data = base64.b64decode(uri.split(",", 1)[1], validate=True)
                except (IndexError, ValueError):
                    raise GltfError(f"buffer {index} has a broken data: uri") from None
            else:
                path = self.local_file(uri, f"buffer {index}")
                if not path.is_file():
                    raise GltfError(f"buffer file {uri!r} not found")
                data = path.read_bytes()
            length = _int(buf.byteLength, f"buffer {index} byteLength")
            if len(data) < length:
                raise GltfError(f"buffer {index} holds {len(data)} bytes, its byteLength {length}")
            self._buffers[index] = data
        return self._buffers[index]

    def accessor(self, index, types: tuple[str, ...], what: str) -> np.ndarray:
        """Decode an accessor of one of `types`; every byte it reads must lie in its view."""
        acc = _item(self.gltf.accessors, index, "accessor")
        if acc.type not in types or acc.componentType not in _COMPONENT:
            raise GltfError(
                f"accessor {index} ({what}) is {acc.type} of component {acc.componentType!r}, "
                f"want {'/'.join(types)}"[:200]
            )
        width = _WIDTH[acc.type]
        dtype = np.dtype(_COMPONENT[acc.componentType]).newbyteorder("<")
        count = _int(acc.count, f"accessor {index} count")
        if acc.bufferView is None:
            return np.zeros((count, width), dtype)
        view = _item(self.gltf.bufferViews, acc.bufferView, "bufferView")
        data = self.buffer(view.buffer)
        view_offset = _int(view.byteOffset or 0, f"bufferView {acc.bufferView} byteOffset")
        view_length = _int(view.byteLength, f"bufferView {acc.bufferView} byteLength")
        if view_offset + view_length > len(data):
            raise GltfError(f"bufferView {acc.bufferView} reads past the end of its buffer")
        offset = view_offset + _int(acc.byteOffset or 0, f"accessor {index} byteOffset")
        element = dtype.itemsize * width
        stride = _int(view.byteStride or 0, f"bufferView {acc.bufferView} byteStride") or element
        if stride < element:
            raise GltfError(f"bufferView {acc.bufferView} byteStride {stride} < element {element}")
        end = offset + stride * (count - 1) + element if count else offset
        if end > view_offset + view_length:
            raise GltfError(f"accessor {index} reads past the end of its buffer")
        arr = np.ndarray((count, width), dtype, data, offset, (stride, dtype.itemsize))
        arr = arr.astype(np.float32 if dtype.kind == "f" else dtype.newbyteorder("="))
        if acc.normalized and dtype.kind != "f":
            arr = arr.astype(np.float32) / np.iinfo(dtype).max
        return arr

    def texture(self, info, srgb: bool) -> TextureRef | None:
        if info is None:
            return None
        tex = _item(self.gltf.textures, info.index, "texture")
        image = _item(self.gltf.images, tex.source, "image")
        if not image.uri:
            raise GltfError("embedded images are not supported; export GLTF_SEPARATE")
        if isinstance(image.uri, str) and image.uri.startswith("data:"):
            raise GltfError("data: uri images are not supported; export GLTF_SEPARATE")
        path = self.local_file(image.uri, f"image {tex.source}")
        scale = getattr(info, "scale", None)
        if scale is None:  # occlusionTexture names it strength; 0 is valid for both
            scale = getattr(info, "strength", None)
        scale = 1.0 if scale is None else scale
        if not isinstance(scale, int | float) or not np.isfinite(scale):
            raise GltfError(f"texture {info.index} has a non-numeric scale {scale!r}"[:200])
        texcoord = _int(info.texCoord or 0, f"texture {info.index} texCoord")
        return TextureRef(path, srgb, texcoord, float(scale))


def _factor(value, default: float, what: str) -> float:
    if value is None:
        return default
    if not isinstance(value, int | float) or isinstance(value, bool) or not np.isfinite(value):
        raise GltfError(f"{what} must be a finite number, not {value!r}"[:200])
    return float(value)


def _emissive_strength(m: pygltflib.Material, what: str) -> float:
    """KHR_materials_emissive_strength: a scale on emissiveFactor (1 without the extension)."""
    ext = _dict(_dict(m.extensions).get("KHR_materials_emissive_strength"))
    strength = _factor(ext.get("emissiveStrength"), 1.0, f"{what} emissiveStrength")
    if strength < 0.0:
        raise GltfError(f"{what} emissiveStrength is negative ({strength})")
    return strength


def _material(reader: _Reader, m: pygltflib.Material, index: int) -> Material:
    pbr = m.pbrMetallicRoughness or pygltflib.PbrMetallicRoughness()
    what = f"material {index}"
    return Material(
        name=m.name if isinstance(m.name, str) else "",
        base_color=tuple(_floats(pbr.baseColorFactor, 4, f"{what} baseColorFactor") or (1,) * 4),
        metallic=_factor(pbr.metallicFactor, 1.0, f"{what} metallicFactor"),
        roughness=_factor(pbr.roughnessFactor, 1.0, f"{what} roughnessFactor"),
        emissive=tuple(
            c * _emissive_strength(m, what)
            for c in _floats(m.emissiveFactor, 3, f"{what} emissiveFactor") or (0, 0, 0)
        ),
        emissive_texture=reader.texture(m.emissiveTexture, srgb=True),
        base_color_texture=reader.texture(pbr.baseColorTexture, srgb=True),
        metallic_roughness_texture=reader.texture(pbr.metallicRoughnessTexture, srgb=False),
        normal_texture=reader.texture(m.normalTexture, srgb=False),
        occlusion_texture=reader.texture(m.occlusionTexture, srgb=False),
        double_sided=bool(m.doubleSided),
        alpha_mode=m.alphaMode if m.alphaMode in ("OPAQUE", "MASK", "BLEND") else "OPAQUE",
        extras=_dict(m.extras),
    )


# KHR_lights_punctual's photometric units to radiometric ones: Blender's glTF exporter and
# importer (SPEC mode) and the extension's examples use 683 lm/W, the luminous efficacy at 555 nm.
LUMENS_PER_WATT = 683.0


def _light(spec, index: int, name: str, world: np.ndarray) -> Light:
    spec = _dict(spec)
    what = f"KHR_lights_punctual light {index}"
    if spec.get("type") not in ("point", "spot", "directional"):
        raise GltfError(f"{what} has type {spec.get('type')!r}"[:200])
    spot = _dict(spec.get("spot"))
    travel = world[:3, :3] @ np.array([0.0, 0.0, -1.0])  # KHR_lights_punctual: lights point -Z
    norm = np.linalg.norm(travel)
    light_range = spec.get("range")
    return Light(
        name=spec["name"] if isinstance(spec.get("name"), str) else name,
        type=spec["type"],
        color=tuple(_floats(spec.get("color"), 3, f"{what} color") or (1.0, 1.0, 1.0)),
        intensity=_factor(spec.get("intensity"), 1.0, f"{what} intensity") / LUMENS_PER_WATT,
        position=world[:3, 3].copy(),
        direction=travel / norm if norm > 1e-12 else np.array([0.0, -1.0, 0.0]),
        range=None if light_range is None else _factor(light_range, 0.0, f"{what} range"),
        inner_cone=_factor(spot.get("innerConeAngle"), 0.0, f"{what} innerConeAngle"),
        outer_cone=_factor(spot.get("outerConeAngle"), np.pi / 4, f"{what} outerConeAngle"),
    )


def _camera(spec, index: int, name: str, world: np.ndarray) -> CameraNode | None:
    """The node's camera when it is a perspective one (orthographic cameras are not used)."""
    if getattr(spec, "type", None) != "perspective" or spec.perspective is None:
        return None
    p, what = spec.perspective, f"camera {index}"
    yfov = _factor(p.yfov, 0.0, f"{what} yfov")
    if not 0.0 < yfov < np.pi:
        raise GltfError(f"{what} yfov {yfov} is not in (0, pi)")
    return CameraNode(
        name=spec.name or name,
        yfov=yfov,
        aspect=None if p.aspectRatio is None else _factor(p.aspectRatio, 1.0, f"{what} aspect"),
        znear=_factor(p.znear, 0.01, f"{what} znear"),
        zfar=None if p.zfar is None else _factor(p.zfar, 0.0, f"{what} zfar"),
        world=world.copy(),
    )


def _primitive(reader: _Reader, prim, mesh, node, world, n_materials: int) -> Primitive | None:
    what = f"mesh {mesh.name!r}"
    attrs = prim.attributes
    if attrs is None or attrs.POSITION is None:
        raise GltfError(f"{what} has a primitive without POSITION")
    pos = reader.accessor(attrs.POSITION, ("VEC3",), "POSITION")
    n = len(pos)
    if not np.all(np.isfinite(pos)):
        raise GltfError(f"{what} has non-finite vertex positions")

    def attribute(index, kind: str, width: int) -> np.ndarray:
        if index is None:
            return np.zeros((n, width), np.float32)
        values = reader.accessor(index, (kind,), f"{what} attribute")
        if len(values) != n:
            raise GltfError(f"{what}: an attribute has {len(values)} values for {n} vertices")
        return values.astype(np.float32)

    nrm = attribute(attrs.NORMAL, "VEC3", 3)
    tan = attribute(attrs.TANGENT, "VEC4", 4)
    uv = attribute(attrs.TEXCOORD_0, "VEC2", 2)
    uv1 = None if attrs.TEXCOORD_1 is None else attribute(attrs.TEXCOORD_1, "VEC2", 2)
    if prim.indices is not None:
        idx = reader.accessor(prim.indices, ("SCALAR",), "indices").ravel()
        if idx.dtype.kind != "u":
            raise GltfError(f"{what} has signed or float indices")
    else:
        idx = np.arange(n, dtype=np.uint32)
    if idx.size % 3:
        raise GltfError(f"{what} has {idx.size} indices, not a whole number of triangles")
    if idx.size and idx.max() >= n:
        raise GltfError(f"{what} has an index past its vertices")
    if n == 0 or idx.size == 0:
        return None  # an empty primitive draws nothing
    material = n_materials - 1 if prim.material is None else prim.material
    if _int(material, f"{what} material") >= n_materials:
        raise GltfError(f"{what} uses material {material}, the file has {n_materials - 1}")
    normal_matrix = np.linalg.pinv(world[:3, :3]).T  # pinv: a zero scale hides, never raises
    wpos = pos @ world[:3, :3].T + world[:3, 3]
    wn = nrm @ normal_matrix.T
    wn /= np.maximum(np.linalg.norm(wn, axis=1, keepdims=True), 1e-12)
    wt = tan.copy()
    wt[:, :3] = tan[:, :3] @ world[:3, :3].T
    wt[:, :3] /= np.maximum(np.linalg.norm(wt[:, :3], axis=1, keepdims=True), 1e-12)
    if np.linalg.det(world[:3, :3]) < 0:
        wt[:, 3] *= -1.0
    return Primitive(
        mesh_name=mesh.name if isinstance(mesh.name, str) else "",
        node_name=node.name if isinstance(node.name, str) else "",
        positions=wpos.astype(np.float32),
        normals=wn.astype(np.float32),
        tangents=wt.astype(np.float32),
        uvs=uv,
        indices=idx.astype(np.uint32),
        lightmap_uvs=uv1,
        material=material,
        extras=_dict(node.extras),
    )


def _walk(gltf: pygltflib.GLTF2, path: Path, confine: Callable[[Path], Path] | None) -> Model:
    reader = _Reader(gltf, path.parent, confine)
    materials = [_material(reader, m, i) for i, m in enumerate(gltf.materials or [])]
    materials.append(Material("default"))
    extensions = _dict(gltf.extensions).get("KHR_lights_punctual")
    lights_spec = _dict(extensions).get("lights")
    lights_spec = lights_spec if isinstance(lights_spec, list) else []
    primitives: list[Primitive] = []
    lights: list[Light] = []
    cameras: list[CameraNode] = []
    scene = _item(gltf.scenes, gltf.scene or 0, "scene") if gltf.scenes else None
    stack = [(n, np.eye(4)) for n in (scene.nodes or [] if scene else [])]
    seen: set[int] = set()
    while stack:
        index, parent = stack.pop()
        node = _item(gltf.nodes, index, "node")
        if index in seen:  # glTF 2.0 §3.5.2: nodes form disjoint trees
            raise GltfError(f"node {index} appears twice in the scene (a cycle or a shared node)")
        seen.add(index)
        world = parent @ _node_matrix(node, index)
        if not np.all(np.isfinite(world)):
            raise GltfError(f"node {index} has a non-finite transform")
        stack.extend((c, world) for c in node.children or [])
        light_ext = _dict(node.extensions).get("KHR_lights_punctual")
        if light_ext is not None:
            light = _dict(light_ext).get("light")
            spec = _item(lights_spec, light, "KHR_lights_punctual light")
            lights.append(_light(spec, light, node.name or "", world))
        if node.camera is not None:
            spec = _item(gltf.cameras, node.camera, "camera")
            camera = _camera(spec, node.camera, node.name or "", world)
            if camera is not None:
                cameras.append(camera)
        if node.mesh is None:
            continue
        mesh = _item(gltf.meshes, node.mesh, "mesh")
        for prim in mesh.primitives or []:
            if prim.mode not in (None, 4):
                continue  # triangles only
            built = _primitive(reader, prim, mesh, node, world, len(materials))
            if built is not None:
                primitives.append(built)
    if not primitives:
        raise GltfError("the scene has no triangle meshes")
    return Model(primitives, materials, lights, cameras)


def load_model(path: Path | str, confine: Callable[[Path], Path] | None = None) -> Model:
    """Load a .gltf into world-space primitives. Raises GltfError "<path>: <problem>".

    `confine` (BakedSet.listed) maps each file a uri names to the path to read, raising when
    the file is not one the baked set lists and hashed; without it any file in the glTF's
    folder is read.
    """
    path = Path(path)
    try:
        gltf = pygltflib.GLTF2().load(str(path))
    except Exception as exc:  # noqa: BLE001 - pygltflib raises assorted errors on bad JSON
        problem = f"not a readable glTF ({type(exc).__name__}: {exc})"[:300]
        raise GltfError(problem, path) from None
    if not isinstance(gltf, pygltflib.GLTF2):
        raise GltfError("not a readable glTF", path)
    try:
        return _walk(gltf, path, confine)
    except GltfError as exc:
        raise GltfError(exc.problem, path) from None
    except (AttributeError, IndexError, KeyError, TypeError, ValueError, OverflowError) as exc:
        # pygltflib keeps whatever types the JSON had; the checks above name the common
        # faults, this names the rest instead of letting them escape as a traceback.
        problem = f"malformed glTF ({type(exc).__name__}: {exc})"[:300]
        raise GltfError(problem, path) from None

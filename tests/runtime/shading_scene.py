"""A baked set written by the test for the shading reference: every input known exactly.

- Geometry: a 4 m plane at y = 0 with UVs, tangents and textures, and a metal sphere.
- Textures on the plane: a uniform sRGB base colour, a uniform ARM image (R occlusion,
  G roughness, B metallic: three different values) and a normal map of four stripes along u
  with known tangent-space slopes (+v, -v, +u, flat).
- Lamps (KHR_lights_punctual): a point lamp and a spot lamp. The sun is off (strength 0).
- Environment: the analytic sky of analytic_environment.py (its prefiltered cube, SH9 and
  the split-sum LUT, all computed in closed form or integrated in numpy).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image
from scipy.spatial.transform import Rotation

from seacabin.bake.formats.ktx2 import write_ktx2
from seacabin.bake.pipeline import StepResult, build_manifest, sha256_file
from seacabin.runtime.contract import (
    Box,
    BrdfLutData,
    CameraPreset,
    IblData,
    IblSky,
    MarkersData,
    SceneData,
    SunMarker,
    encode,
)

from .analytic_environment import (
    CUBE_LEVELS,
    CUBE_SIZE,
    LUT_SIZE,
    brdf_lut,
    sh9_irradiance_coefficients,
    specular_levels,
)

PLANE_HALF = 2.0
TEX_SIZE = 64
BASE_SRGB = (180, 120, 60)  # 8-bit sRGB of the plane's base colour texture
ARM_BYTES = (200, 90, 40)  # occlusion, roughness, metallic (linear, /255)
SLOPE = 0.5
NORMAL_SCALE = 0.8  # glTF normalTexture.scale: multiplies the map's x and y
# Tangent-space normals of the four stripes along u (before normalisation).
STRIPES = ((0.0, SLOPE, 1.0), (0.0, -SLOPE, 1.0), (SLOPE, 0.0, 1.0), (0.0, 0.0, 1.0))
SPHERE = {"center": (1.1, 0.45, 1.1), "radius": 0.45, "color": (0.95, 0.64, 0.54)}
SPHERE_ROUGHNESS, SPHERE_METALLIC = 0.5, 1.0
# The lamps' intensities below are radiometric (W/sr), the reference's unit; the glTF holds
# KHR_lights_punctual's candela at the 683 lm/W Blender's glTF exporter uses.
CANDELA_PER_W_SR = 683.0
POINT = {"position": (-0.8, 0.5, -1.9), "color": (1.0, 0.9, 0.8), "intensity": 4.0}
SPOT = {
    "position": (0.8, 2.0, -0.4),
    "target": (0.8, 0.0, -0.2),
    "color": (0.8, 0.9, 1.0),
    "intensity": 20.0,
    "inner": np.radians(18.0),
    "outer": np.radians(32.0),
}
CAMERAS = {
    "head_on": {"position": (0.0, 4.6, 0.3), "target": (0.0, 0.0, 0.0), "yfov": 0.95},
    "grazing": {"position": (0.0, 0.8, 4.4), "target": (0.0, -0.1, 0.0), "yfov": 0.6},
}


def _plane():
    h = PLANE_HALF
    pos = np.array([[-h, 0, -h], [h, 0, -h], [h, 0, h], [-h, 0, h]], np.float32)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)  # u = x, v = z (glTF: v down)
    nrm = np.tile([0.0, 1.0, 0.0], (4, 1)).astype(np.float32)
    # Tangent +x (increasing u); w = +1 puts cross(N, T) = -z, toward decreasing v: image up.
    tan = np.tile([1.0, 0.0, 0.0, 1.0], (4, 1)).astype(np.float32)
    return pos, nrm, tan, uv, np.array([0, 2, 1, 0, 3, 2], np.uint32)


def _sphere(segments: int = 96, rings: int = 48):
    theta = np.linspace(0.0, np.pi, rings + 1)
    phi = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(t) * np.cos(p), np.cos(t), -np.sin(t) * np.sin(p)], -1).reshape(-1, 3)
    idx = []
    for i in range(rings):
        for j in range(segments):
            a, b = i * (segments + 1) + j, (i + 1) * (segments + 1) + j
            idx += [a, b, a + 1, a + 1, b, b + 1]
    pos = np.asarray(SPHERE["center"]) + SPHERE["radius"] * n
    return pos.astype(np.float32), n.astype(np.float32), np.asarray(idx, np.uint32)


def write_textures(root: Path) -> None:
    Image.new("RGB", (TEX_SIZE, TEX_SIZE), BASE_SRGB).save(root / "base.png")
    Image.new("RGB", (TEX_SIZE, TEX_SIZE), ARM_BYTES).save(root / "arm.png")
    normal = np.zeros((TEX_SIZE, TEX_SIZE, 3), np.uint8)
    width = TEX_SIZE // len(STRIPES)
    for k, t in enumerate(STRIPES):
        normal[:, k * width : (k + 1) * width] = np.round(
            (np.asarray(t) / np.linalg.norm(t) + 1) / 2 * 255
        )
    Image.fromarray(normal).save(root / "normal.png")


def stripe_normals() -> np.ndarray:
    """(4, 3) tangent-space normals as the 8-bit normal map stores them, decoded."""
    out = []
    for t in STRIPES:
        byte = np.round((np.asarray(t) / np.linalg.norm(t) + 1) / 2 * 255)
        out.append(byte / 255 * 2 - 1)
    return np.array(out)


def _look_rotation(forward: np.ndarray) -> list[float]:
    """Quaternion (x, y, z, w) turning the node's -Z onto `forward`."""
    z = -np.asarray(forward, float) / np.linalg.norm(forward)
    x = np.cross([0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    m = np.stack([x, np.cross(z, x), z], 1)  # columns: the node's axes in world
    return Rotation.from_matrix(m).as_quat().tolist()


def write_gltf(root: Path) -> None:
    blob = bytearray()
    views, accessors = [], []

    def add(arr: np.ndarray, kind: str, component: int, target: int | None, bounds=False) -> int:
        while len(blob) % 4:
            blob.append(0)
        view = {"buffer": 0, "byteOffset": len(blob), "byteLength": arr.nbytes}
        if target:
            view["target"] = target
        blob.extend(arr.tobytes())
        views.append(view)
        acc = {"bufferView": len(views) - 1, "componentType": component, "count": len(arr)}
        acc["type"] = kind
        if bounds:
            acc["min"], acc["max"] = arr.min(0).tolist(), arr.max(0).tolist()
        accessors.append(acc)
        return len(accessors) - 1

    f32, u32, vbo, ibo = 5126, 5125, 34962, 34963
    pos, nrm, tan, uv, idx = _plane()
    plane = {
        "POSITION": add(pos, "VEC3", f32, vbo, True),
        "NORMAL": add(nrm, "VEC3", f32, vbo),
        "TANGENT": add(tan, "VEC4", f32, vbo),
        "TEXCOORD_0": add(uv, "VEC2", f32, vbo),
    }
    plane_idx = add(idx, "SCALAR", u32, ibo)
    spos, snrm, sidx = _sphere()
    sphere = {"POSITION": add(spos, "VEC3", f32, vbo, True), "NORMAL": add(snrm, "VEC3", f32, vbo)}
    sphere_idx = add(sidx, "SCALAR", u32, ibo)
    spot_dir = np.subtract(SPOT["target"], SPOT["position"])
    gltf = {
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {
            "KHR_lights_punctual": {
                "lights": [
                    {
                        "type": "point",
                        "color": list(POINT["color"]),
                        "intensity": POINT["intensity"] * CANDELA_PER_W_SR,
                    },
                    {
                        "type": "spot",
                        "color": list(SPOT["color"]),
                        "intensity": SPOT["intensity"] * CANDELA_PER_W_SR,
                        "spot": {"innerConeAngle": SPOT["inner"], "outerConeAngle": SPOT["outer"]},
                    },
                ]
            }
        },
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 2, 3]}],
        "nodes": [
            {"name": "Ground", "mesh": 0},
            {"name": "Sphere", "mesh": 1},
            {
                "name": "Point",
                "translation": list(POINT["position"]),
                "extensions": {"KHR_lights_punctual": {"light": 0}},
            },
            {
                "name": "Spot",
                "translation": list(SPOT["position"]),
                "rotation": _look_rotation(spot_dir),
                "extensions": {"KHR_lights_punctual": {"light": 1}},
            },
        ],
        "meshes": [
            {
                "name": "Ground",
                "primitives": [{"attributes": plane, "indices": plane_idx, "material": 0}],
            },
            {
                "name": "Sphere",
                "primitives": [{"attributes": sphere, "indices": sphere_idx, "material": 1}],
            },
        ],
        "materials": [
            {
                "name": "Ground",
                "pbrMetallicRoughness": {
                    "baseColorTexture": {"index": 0},
                    "metallicRoughnessTexture": {"index": 1},
                },
                "normalTexture": {"index": 2, "scale": NORMAL_SCALE},
                "occlusionTexture": {"index": 1},
            },
            {
                "name": "Sphere",
                "pbrMetallicRoughness": {
                    "baseColorFactor": [*SPHERE["color"], 1.0],
                    "metallicFactor": SPHERE_METALLIC,
                    "roughnessFactor": SPHERE_ROUGHNESS,
                },
            },
        ],
        "textures": [{"source": 0}, {"source": 1}, {"source": 2}],
        "images": [{"uri": "base.png"}, {"uri": "arm.png"}, {"uri": "normal.png"}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob), "uri": "scene.bin"}],
    }
    (root / "scene.bin").write_bytes(bytes(blob))
    (root / "scene.gltf").write_text(json.dumps(gltf, indent=1))


def camera_presets() -> list[CameraPreset]:
    out = []
    for order, (name, c) in enumerate(CAMERAS.items()):
        forward = np.subtract(c["target"], c["position"])
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 1.0, 0.0])
        up = np.cross(right / np.linalg.norm(right), forward)
        out.append(
            CameraPreset(
                name, order, tuple(c["position"]), tuple(forward), tuple(up), c["yfov"], 0.1, 100.0
            )
        )
    return tuple(out)


def build(root: Path) -> Path:
    """The complete baked/<scene>/ folder; returns it."""
    root.mkdir(parents=True, exist_ok=True)
    write_textures(root)
    write_gltf(root)
    ibl_dir = root / "ibl" / "sky"
    ibl_dir.mkdir(parents=True)
    write_ktx2(ibl_dir / "specular.ktx2", specular_levels())
    sh = sh9_irradiance_coefficients()
    (ibl_dir / "sh9.json").write_text(json.dumps({"irradiance": sh.tolist()}))
    write_ktx2(
        root / "ibl" / "brdf_lut.ktx2", [brdf_lut()[None].astype(np.float16)], orientation="ru"
    )
    markers = MarkersData(
        sun=SunMarker("Sun", (0.0, 1.0, 0.0), (1.0, 1.0, 1.0), 0.0, 0.0),
        mirrors=(),
        sea=None,
        camera_box=Box((-3.0, 0.0, -3.0), (3.0, 5.0, 4.0)),
        probes=(),
        cameras=camera_presets(),
    )

    def files(*rels: str) -> dict[str, str]:
        return {rel: sha256_file(root / rel) for rel in rels}

    sky = IblSky(
        files=("ibl/sky/specular.ktx2", "ibl/sky/sh9.json"),
        size=CUBE_SIZE,
        specular_levels=CUBE_LEVELS,
        samples=0,  # closed form, not sampled
        sh9_irradiance=tuple(map(tuple, sh.tolist())),
    )
    scene = SceneData(SceneData.GLTF, "radiometric: sun W/m^2, lamps W/sr", {}, (), 0, {})
    lut = BrdfLutData(BrdfLutData.FILE, LUT_SIZE, "R16G16_SFLOAT", "N.V", "roughness", "A", "B")
    results = [
        StepResult("markers", "fixture", root, {}, encode(markers), {}),
        StepResult(
            "scene",
            "fixture",
            root,
            files("scene.gltf", "scene.bin", "base.png", "arm.png", "normal.png"),
            encode(scene),
            {},
        ),
        StepResult(
            "brdf_lut",
            "fixture",
            root,
            files("ibl/brdf_lut.ktx2"),
            encode(lut),
            {},
        ),
        StepResult(
            "ibl",
            "fixture",
            root,
            files("ibl/sky/specular.ktx2", "ibl/sky/sh9.json"),
            encode(IblData(sky, ())),
            {},
        ),
    ]
    manifest = build_manifest(root.name, "preview", Path("fixture.blend"), "0" * 64, results)
    (root / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return root

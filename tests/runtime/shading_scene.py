"""A baked set written by the test for the shading reference: every input known exactly.

- Geometry: a 4 m plane at y = 0 with UVs, tangents and textures, and a metal sphere.
- Textures on the plane: a uniform sRGB base colour, a uniform ARM image (R occlusion,
  G roughness, B metallic: three different values) and a normal map of four stripes along u
  with known tangent-space slopes (+v, -v, +u, flat).
- Lamps (KHR_lights_punctual): a point lamp and a spot lamp. The sun is off (strength 0).
- Environment: the analytic radiance L(d) = A0 + A1 d_y + A2 P2(d_z), P2(z) = (3z^2 - 1) / 2,
  whose GGX-prefiltered cube (mip m at perceptual roughness m / (levels - 1)) and SH9 are
  computed here in closed form (Funk-Hecke: a lobe symmetric about r scales band l by
  lambda_l(alpha), found by 1D quadrature), and a split-sum LUT integrated here in numpy.

The cube faces follow the OpenGL cube map convention (GL 4.6 spec, table 8.19), written out
here independently of the bake's cube code.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from PIL import Image
from scipy.spatial.transform import Rotation

from bake.formats.ktx2 import write_ktx2
from bake.pipeline import StepResult, build_manifest, sha256_file

ENV = (1.0, 0.7, 0.4)  # A0, A1, A2
CUBE_SIZE = 64
CUBE_LEVELS = 7  # 64 .. 1, the bake's full chain
LUT_SIZE = 64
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


# --- the environment ---------------------------------------------------------------------------


def ggx_band_factors(alpha: float, n: int = 20000) -> tuple[float, float]:
    """lambda_1, lambda_2: how a GGX prefilter lobe (N = V = R, weight N.L, h drawn from D)
    scales SH bands 1 and 2. Midpoint quadrature over the half-vector angle."""
    if alpha < 1e-6:
        return 1.0, 1.0
    theta = (np.arange(n) + 0.5) / n * (np.pi / 4)  # N.L = cos(2 theta) > 0 up to pi/4
    a2 = alpha * alpha
    ct = np.cos(theta)
    d = a2 / (np.pi * (ct * ct * (a2 - 1) + 1) ** 2)
    cl = np.cos(2 * theta)  # cosine between l and r
    w = d * ct * np.sin(theta) * cl
    return float((w * cl).sum() / w.sum()), float((w * 0.5 * (3 * cl * cl - 1)).sum() / w.sum())


def prefiltered_radiance(dirs: np.ndarray, perceptual_roughness: float) -> np.ndarray:
    """GGX-prefiltered analytic environment along unit dirs (..., 3): (...,) radiance."""
    l1, l2 = ggx_band_factors(perceptual_roughness**2)
    a0, a1, a2 = ENV
    return a0 + a1 * l1 * dirs[..., 1] + a2 * l2 * 0.5 * (3 * dirs[..., 2] ** 2 - 1)


def irradiance_over_pi(n: np.ndarray) -> np.ndarray:
    """E(n)/pi of the analytic environment: band l scaled by A_l/pi = 1, 2/3, 1/4."""
    a0, a1, a2 = ENV
    return a0 + a1 * (2 / 3) * n[..., 1] + a2 * 0.25 * 0.5 * (3 * n[..., 2] ** 2 - 1)


def sh9_irradiance_coefficients() -> np.ndarray:
    """(9, 3) E/pi coefficients on the real SH basis (index l(l+1)+m of world x, y, z)."""
    a0, a1, a2 = ENV
    c = np.zeros(9)
    c[0] = a0 / 0.282095  # Y00
    c[1] = a1 * (2 / 3) / 0.488603  # Y1-1 = 0.488603 y
    c[6] = a2 * 0.25 * 0.5 / 0.315392  # Y20 = 0.315392 (3 z^2 - 1)
    return np.repeat(c[:, None], 3, axis=1)


def gl_cube_directions(size: int) -> np.ndarray:
    """(6, size, size, 3) unit directions of texel centres; row 0 is t = 0 (first uploaded)."""
    t, s = np.meshgrid(
        (np.arange(size) + 0.5) / size, (np.arange(size) + 0.5) / size, indexing="ij"
    )
    sc, tc, one = 2 * s - 1, 2 * t - 1, np.ones((size, size))
    faces = [
        (one, -tc, -sc),  # +X
        (-one, -tc, sc),  # -X
        (sc, one, tc),  # +Y
        (sc, -one, -tc),  # -Y
        (sc, -tc, one),  # +Z
        (-sc, -tc, -one),  # -Z
    ]
    d = np.stack([np.stack(f, -1) for f in faces])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def specular_levels() -> list[np.ndarray]:
    """The prefiltered cube's mips, RGBA float16, mip m at roughness m / (levels - 1)."""
    out = []
    for m in range(CUBE_LEVELS):
        dirs = gl_cube_directions(CUBE_SIZE >> m)
        value = prefiltered_radiance(dirs, m / (CUBE_LEVELS - 1))
        rgba = np.ones(dirs.shape[:3] + (4,), np.float32)
        rgba[..., :3] = value[..., None]
        out.append(rgba.astype(np.float16))
    return out


def split_sum_terms(ndv: np.ndarray, roughness: np.ndarray, samples: int) -> np.ndarray:
    """(A, B) with F0 A + B the GGX specular directional albedo (Karis 2013), glTF BRDF:
    GGX D, height-correlated Smith, Schlick F. Hammersley points, GGX importance sampling."""
    ndv, roughness = np.broadcast_arrays(np.asarray(ndv, float), np.asarray(roughness, float))
    i = np.arange(samples)
    u1 = i / samples
    bits = i.astype(np.uint32)  # radical inverse base 2
    bits = ((bits << 16) | (bits >> 16)) & 0xFFFFFFFF
    bits = ((bits & 0x55555555) << 1) | ((bits & 0xAAAAAAAA) >> 1)
    bits = ((bits & 0x33333333) << 2) | ((bits & 0xCCCCCCCC) >> 2)
    bits = ((bits & 0x0F0F0F0F) << 4) | ((bits & 0xF0F0F0F0) >> 4)
    bits = ((bits & 0x00FF00FF) << 8) | ((bits & 0xFF00FF00) >> 8)
    u2 = bits.astype(np.float64) / 2**32
    a = np.maximum(roughness**2, 1e-3)[..., None]
    a2 = a * a
    nv = ndv[..., None]
    cos_h = np.sqrt((1 - u2) / (1 + (a2 - 1) * u2))
    sin_h = np.sqrt(1 - cos_h**2)
    phi = 2 * np.pi * u1
    vx = np.sqrt(1 - nv**2)  # V = (vx, 0, nv)
    vdh = vx * sin_h * np.cos(phi) + nv * cos_h
    ndl = 2 * vdh * cos_h - nv
    ok = (ndl > 0) & (vdh > 0)
    ndl_c = np.clip(ndl, 0, 1)
    vis = 0.5 / (
        ndl_c * np.sqrt(nv**2 * (1 - a2) + a2) + nv * np.sqrt(ndl_c**2 * (1 - a2) + a2) + 1e-30
    )
    g = np.where(ok, vis * 4 * vdh * ndl_c / cos_h, 0.0)
    fc = (1 - np.clip(vdh, 0, 1)) ** 5
    return np.stack([((1 - fc) * g).mean(-1), (fc * g).mean(-1)], -1)


def brdf_lut() -> np.ndarray:
    """(LUT_SIZE, LUT_SIZE, 2): row j roughness (j + 0.5) / size, column i N.V likewise."""
    c = (np.arange(LUT_SIZE) + 0.5) / LUT_SIZE
    rough, ndv = np.meshgrid(c, c, indexing="ij")
    return split_sum_terms(ndv, rough, 1024).astype(np.float32)


# --- the glTF ----------------------------------------------------------------------------------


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
                        "intensity": POINT["intensity"],
                    },
                    {
                        "type": "spot",
                        "color": list(SPOT["color"]),
                        "intensity": SPOT["intensity"],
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


def camera_presets() -> list[dict]:
    out = []
    for name, c in CAMERAS.items():
        forward = np.subtract(c["target"], c["position"])
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 1.0, 0.0])
        up = np.cross(right / np.linalg.norm(right), forward)
        out.append(
            {
                "name": name,
                "position": list(c["position"]),
                "forward": forward.tolist(),
                "up": up.tolist(),
                "yfov": c["yfov"],
                "near": 0.1,
                "far": 100.0,
            }
        )
    return out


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
    markers = {
        "sun": {
            "name": "Sun",
            "direction": [0.0, 1.0, 0.0],
            "color": [1.0, 1.0, 1.0],
            "strength": 0.0,
        },
        "camera_box": {"min": [-3, 0, -3], "max": [3, 5, 4]},
        "cameras": camera_presets(),
        "mirrors": [],
        "probes": [],
        "sea": None,
    }

    def files(*rels: str) -> dict[str, str]:
        return {rel: sha256_file(root / rel) for rel in rels}

    sky = {
        "files": ["ibl/sky/specular.ktx2", "ibl/sky/sh9.json"],
        "size": CUBE_SIZE,
        "specular_levels": CUBE_LEVELS,
        "sh9_irradiance": sh.tolist(),
    }
    results = [
        StepResult("markers", "fixture", root, {}, markers, {}),
        StepResult(
            "scene",
            "fixture",
            root,
            files("scene.gltf", "scene.bin", "base.png", "arm.png", "normal.png"),
            {"gltf": "scene.gltf"},
            {},
        ),
        StepResult(
            "brdf_lut",
            "fixture",
            root,
            files("ibl/brdf_lut.ktx2"),
            {"file": "ibl/brdf_lut.ktx2"},
            {},
        ),
        StepResult(
            "ibl",
            "fixture",
            root,
            files("ibl/sky/specular.ktx2", "ibl/sky/sh9.json"),
            {"sky": sky, "probes": []},
            {},
        ),
    ]
    manifest = build_manifest(root.name, "preview", Path("fixture.blend"), "0" * 64, results)
    (root / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return root
